//! `modelDescription.xml` for FMI 2.0 and FMI 3.0 Co-Simulation, from a unit's variables.
//!
//! - inputs: `variability="continuous"` (Real) or `"discrete"`, with their start value;
//! - outputs: `initial="calculated"` (no start), listed in the model structure's outputs and
//!   initial unknowns;
//! - parameters: `variability="fixed"`, `initial="exact"`, start = the default, min/max where
//!   the unit knows them;
//! - every unit used is declared in `<UnitDefinitions>` with its SI base-unit exponents;
//! - the GUID / instantiation token ties the description to `resources/absbench-fmu.toml`;
//! - `<DefaultExperiment>` carries the communication step.
//!
//! FMI 3.0 also gets the independent variable `time` (value reference [`TIME_VALUE_REFERENCE`]).

use std::fmt::Write as _;

use crate::{Causality, FmiVersion, MODEL_IDENTIFIER, VarType, Variable};

/// The value reference of FMI 3's independent variable `time` (outside every unit's range).
pub const TIME_VALUE_REFERENCE: u32 = 1_000_000;

/// What the description says about the FMU besides its variables.
#[derive(Debug, Clone)]
pub struct DescriptionInfo<'a> {
    /// FMI 2.0 or 3.0.
    pub version: FmiVersion,
    /// The model name.
    pub model_name: &'a str,
    /// What it is, one line.
    pub description: &'a str,
    /// GUID / instantiation token.
    pub token: &'a str,
    /// The communication step, s.
    pub step_s: f64,
    /// The stop time of the default experiment, s (`None`: not given).
    pub stop_time_s: Option<f64>,
}

/// Escapes text for an XML attribute.
fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            c if (c as u32) < 0x20 => o.push(' '),
            c => o.push(c),
        }
    }
    o
}

/// A number as XML wants it: shortest round-trip form, never `NaN`/`inf` (those become the
/// largest finite value of their sign, NaN 0).
fn num(x: f64) -> String {
    let x = if x.is_nan() {
        0.0
    } else if x.is_infinite() {
        f64::MAX.copysign(x)
    } else {
        x
    };
    let s = format!("{x:?}");
    s
}

/// Base-unit exponents (kg, m, s, rad) and factor of the units the units use.
fn base_unit(unit: &str) -> Option<(&'static str, f64)> {
    Some(match unit {
        "Pa" => (r#"kg="1" m="-1" s="-2""#, 1.0),
        "bar" => (r#"kg="1" m="-1" s="-2""#, 1e5),
        "Pa/s" => (r#"kg="1" m="-1" s="-3""#, 1.0),
        "bar/s" => (r#"kg="1" m="-1" s="-3""#, 1e5),
        "1/s" => (r#"s="-1""#, 1.0),
        "kg.m2" => (r#"kg="1" m="2""#, 1.0),
        "m/s2" => (r#"m="1" s="-2""#, 1.0),
        "m/s" => (r#"m="1" s="-1""#, 1.0),
        "rad/s" => (r#"s="-1" rad="1""#, 1.0),
        "N.m/Pa" => (r#"m="3""#, 1.0),
        "N.m" => (r#"kg="1" m="2" s="-2""#, 1.0),
        "N" => (r#"kg="1" m="1" s="-2""#, 1.0),
        "m" => (r#"m="1""#, 1.0),
        "s" => (r#"s="1""#, 1.0),
        "rad" => (r#"rad="1""#, 1.0),
        _ => return None,
    })
}

/// Checks what the generator relies on: value references are unique, names unique and
/// non-empty, every unit known, every start finite where one is written.
///
/// # Errors
/// The first problem, naming the variable.
pub fn check(variables: &[Variable]) -> Result<(), String> {
    let mut names = std::collections::BTreeSet::new();
    let mut vrs = std::collections::BTreeSet::new();
    for v in variables {
        if v.name.is_empty() {
            return Err(format!(
                "variable with value reference {} has no name",
                v.value_reference
            ));
        }
        if !names.insert(v.name.as_str()) {
            return Err(format!("two variables are named {}", v.name));
        }
        if v.value_reference == TIME_VALUE_REFERENCE || !vrs.insert(v.value_reference) {
            return Err(format!(
                "{}: value reference {} is taken",
                v.name, v.value_reference
            ));
        }
        if !v.unit.is_empty() && base_unit(&v.unit).is_none() {
            return Err(format!("{}: unknown unit {}", v.name, v.unit));
        }
        if v.causality != Causality::Output && !v.start.is_finite() {
            return Err(format!("{}: start value {} is not finite", v.name, v.start));
        }
    }
    Ok(())
}

fn unit_definitions(out: &mut String, variables: &[Variable], with_time: bool) {
    let mut units: Vec<&str> = variables
        .iter()
        .map(|v| v.unit.as_str())
        .filter(|u| !u.is_empty())
        .collect();
    if with_time {
        units.push("s");
    }
    units.sort_unstable();
    units.dedup();
    if units.is_empty() {
        return;
    }
    out.push_str("  <UnitDefinitions>\n");
    for u in units {
        let (exps, factor) = base_unit(u).unwrap_or(("", 1.0));
        let factor = if factor == 1.0 {
            String::new()
        } else {
            format!(r#" factor="{}""#, num(factor))
        };
        let _ = writeln!(
            out,
            "    <Unit name=\"{}\">\n      <BaseUnit {exps}{factor}/>\n    </Unit>",
            esc(u)
        );
    }
    out.push_str("  </UnitDefinitions>\n");
}

fn causality(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::Input => "input",
        Causality::Output => "output",
    }
}

fn variability(v: &Variable) -> &'static str {
    match (v.causality, v.var_type) {
        (Causality::Parameter, _) => "fixed",
        (_, VarType::Real) => "continuous",
        _ => "discrete",
    }
}

fn start_text(v: &Variable) -> String {
    match v.var_type {
        VarType::Real => num(v.start),
        #[allow(clippy::cast_possible_truncation)]
        VarType::Integer => format!("{}", v.start.round() as i64),
        VarType::Boolean => (if v.start != 0.0 { "true" } else { "false" }).to_owned(),
    }
}

fn bounds(v: &Variable) -> String {
    let mut s = String::new();
    let fmt = |x: f64| match v.var_type {
        #[allow(clippy::cast_possible_truncation)]
        VarType::Integer => format!("{}", x.round() as i64),
        _ => num(x),
    };
    if v.var_type == VarType::Boolean {
        return s;
    }
    if let Some(m) = v.min.filter(|m| m.is_finite()) {
        let _ = write!(s, r#" min="{}""#, fmt(m));
    }
    if let Some(m) = v.max.filter(|m| m.is_finite()) {
        let _ = write!(s, r#" max="{}""#, fmt(m));
    }
    s
}

/// The model description for `variables`.
///
/// # Errors
/// As [`check`].
pub fn model_description(
    info: &DescriptionInfo<'_>,
    variables: &[Variable],
) -> Result<String, String> {
    check(variables)?;
    if !(info.step_s.is_finite() && info.step_s > 0.0) {
        return Err(format!(
            "communication step {} s: must be positive",
            info.step_s
        ));
    }
    Ok(match info.version {
        FmiVersion::V2 => fmi2(info, variables),
        FmiVersion::V3 => fmi3(info, variables),
    })
}

fn header(out: &mut String, info: &DescriptionInfo<'_>, version: &str, token_attr: &str) {
    out.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        out,
        "<fmiModelDescription\n  fmiVersion=\"{version}\"\n  modelName=\"{}\"\n  {token_attr}=\"{}\"\n  \
         description=\"{}\"\n  generationTool=\"absbench-fmu {}\"\n  variableNamingConvention=\"flat\"{}>",
        esc(info.model_name),
        esc(info.token),
        esc(info.description),
        env!("CARGO_PKG_VERSION"),
        if version == "2.0" {
            "\n  numberOfEventIndicators=\"0\""
        } else {
            ""
        }
    );
}

fn default_experiment(out: &mut String, info: &DescriptionInfo<'_>) {
    let stop = info
        .stop_time_s
        .filter(|s| s.is_finite() && *s > 0.0)
        .map(|s| format!(r#" stopTime="{}""#, num(s)))
        .unwrap_or_default();
    let _ = writeln!(
        out,
        "  <DefaultExperiment startTime=\"0.0\"{stop} stepSize=\"{}\"/>",
        num(info.step_s)
    );
}

fn fmi2(info: &DescriptionInfo<'_>, variables: &[Variable]) -> String {
    let mut out = String::new();
    header(&mut out, info, "2.0", "guid");
    let _ = writeln!(
        out,
        "  <CoSimulation\n    modelIdentifier=\"{MODEL_IDENTIFIER}\"\n    \
         canHandleVariableCommunicationStepSize=\"false\"\n    canInterpolateInputs=\"false\"\n    \
         canRunAsynchronuously=\"false\"\n    canBeInstantiatedOnlyOncePerProcess=\"false\"\n    \
         canNotUseMemoryManagementFunctions=\"true\"\n    canGetAndSetFMUstate=\"false\"\n    \
         canSerializeFMUstate=\"false\"\n    providesDirectionalDerivative=\"false\"/>"
    );
    unit_definitions(&mut out, variables, false);
    default_experiment(&mut out, info);
    out.push_str("  <ModelVariables>\n");
    let mut outputs = Vec::new();
    for (i, v) in variables.iter().enumerate() {
        let index = i + 1;
        let initial = match v.causality {
            Causality::Parameter => " initial=\"exact\"",
            Causality::Output => {
                outputs.push(index);
                " initial=\"calculated\""
            }
            Causality::Input => "",
        };
        let _ = writeln!(
            out,
            "    <!-- {index} -->\n    <ScalarVariable name=\"{}\" valueReference=\"{}\" description=\"{}\" \
             causality=\"{}\" variability=\"{}\"{initial}>",
            esc(&v.name),
            v.value_reference,
            esc(&v.description),
            causality(v.causality),
            variability(v),
        );
        let tag = match v.var_type {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
        };
        let unit = if v.var_type == VarType::Real && !v.unit.is_empty() {
            format!(r#" unit="{}""#, esc(&v.unit))
        } else {
            String::new()
        };
        let start = if v.causality == Causality::Output {
            String::new()
        } else {
            format!(r#" start="{}""#, start_text(v))
        };
        let _ = writeln!(
            out,
            "      <{tag}{unit}{}{start}/>\n    </ScalarVariable>",
            bounds(v)
        );
    }
    out.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    if !outputs.is_empty() {
        out.push_str("    <Outputs>\n");
        for i in &outputs {
            let _ = writeln!(out, "      <Unknown index=\"{i}\"/>");
        }
        out.push_str("    </Outputs>\n    <InitialUnknowns>\n");
        for i in &outputs {
            let _ = writeln!(out, "      <Unknown index=\"{i}\"/>");
        }
        out.push_str("    </InitialUnknowns>\n");
    }
    out.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    out
}

fn fmi3(info: &DescriptionInfo<'_>, variables: &[Variable]) -> String {
    let mut out = String::new();
    header(&mut out, info, "3.0", "instantiationToken");
    let _ = writeln!(
        out,
        "  <CoSimulation\n    modelIdentifier=\"{MODEL_IDENTIFIER}\"\n    \
         canHandleVariableCommunicationStepSize=\"false\"\n    \
         canBeInstantiatedOnlyOncePerProcess=\"false\"\n    canGetAndSetFMUState=\"false\"\n    \
         canSerializeFMUState=\"false\"\n    providesDirectionalDerivatives=\"false\"\n    \
         providesAdjointDerivatives=\"false\"\n    hasEventMode=\"false\"\n    \
         providesIntermediateUpdate=\"false\"/>"
    );
    unit_definitions(&mut out, variables, true);
    default_experiment(&mut out, info);
    out.push_str("  <ModelVariables>\n");
    let _ = writeln!(
        out,
        "    <Float64 name=\"time\" valueReference=\"{TIME_VALUE_REFERENCE}\" causality=\"independent\" \
         variability=\"continuous\" description=\"Simulation time\" unit=\"s\"/>"
    );
    let mut outputs = Vec::new();
    for v in variables {
        let tag = match v.var_type {
            VarType::Real => "Float64",
            VarType::Integer => "Int32",
            VarType::Boolean => "Boolean",
        };
        let initial = match v.causality {
            Causality::Parameter => " initial=\"exact\"",
            Causality::Output => {
                outputs.push(v.value_reference);
                " initial=\"calculated\""
            }
            Causality::Input => "",
        };
        let start = if v.causality == Causality::Output {
            String::new()
        } else {
            format!(r#" start="{}""#, start_text(v))
        };
        let unit = if v.var_type == VarType::Real && !v.unit.is_empty() {
            format!(r#" unit="{}""#, esc(&v.unit))
        } else {
            String::new()
        };
        let _ = writeln!(
            out,
            "    <{tag} name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"{}\" \
             variability=\"{}\"{initial}{unit}{}{start}/>",
            esc(&v.name),
            v.value_reference,
            esc(&v.description),
            causality(v.causality),
            variability(v),
            bounds(v),
        );
    }
    out.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    for vr in &outputs {
        let _ = writeln!(out, "    <Output valueReference=\"{vr}\"/>");
    }
    for vr in &outputs {
        let _ = writeln!(out, "    <InitialUnknown valueReference=\"{vr}\"/>");
    }
    out.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    out
}
