//! The controller unit: a `ControllerConfig` of any kind behind the [`crate::Model`] trait.
//!
//! Variables, in value-reference order:
//! - inputs: `wheel_omega_meas_rad_s`, `pressure_meas_pa`, `pressure_demand_pa` (the trace's
//!   channel names of what a controller sees); the oracle also `belt_speed_mps`,
//!   `wheel_omega_rad_s`, `slip_peak`, `mu_peak`, `pressure_caliper_pa` (the truth);
//! - outputs: `pressure_cmd_pa`, then the `Signals` channels (`mu_est`, `belt_speed_est_mps`,
//!   `slip_est`, `road_type`, `slip_ref`, `slip_error`, `slip_error_delta`, `pressure_block_pa`,
//!   `abs_active`; `fault` as an Integer of the fault bits);
//! - parameters: `model.*` (the controller's model of the bench), then every number and boolean
//!   of the kind's parameter struct, flattened with dots (`estimator.forgetting`), the serde
//!   names (the scenario keys) and their units from the name's suffix.
//!
//! Setting a parameter builds the configuration it gives and runs the control crate's own
//! `validate()`: a value out of range is refused with that message, and the parameter keeps its
//! value. [`crate::Model::exit_initialization`] builds the controller; each `do_step` runs one
//! control period with the inputs set before it and holds the outputs until the next.

use std::path::Path;

use absbench_control::baseline::{
    BangBangParams, BoschParams, OracleParams, PassThroughParams, PiParams,
};
use absbench_control::{
    BenchModel, ControllerConfig, ControllerKind, ControllerPlan, LoadedFis, PaperFuzzy,
    PaperFuzzyParams,
};
use absbench_core::{Controller, Measurement, Signals, Truth};

use crate::config::{ControllerSection, ModelSection};
use crate::param_docs::parameter_description;
use crate::{Causality, Model, VarType, Variable};

/// The unit of a variable from its name's suffix (SI, as the codebase names them).
#[must_use]
pub fn unit_of(name: &str) -> &'static str {
    const SUFFIXES: &[(&str, &str)] = &[
        ("_nm_per_pa", "N.m/Pa"),
        ("_pa_per_s", "Pa/s"),
        ("_bar_per_s", "bar/s"),
        ("_per_s", "1/s"),
        ("_kg_m2", "kg.m2"),
        ("_mps2", "m/s2"),
        ("_mps", "m/s"),
        ("_rad_s", "rad/s"),
        ("_pa", "Pa"),
        ("_bar", "bar"),
        ("_nm", "N.m"),
        ("_n", "N"),
        ("_m", "m"),
        ("_s", "s"),
        ("_rad", "rad"),
    ];
    SUFFIXES
        .iter()
        .find(|(s, _)| name.ends_with(s))
        .map_or("", |(_, u)| u)
}

const IN_WHEEL: u32 = 0;
const IN_PRESSURE: u32 = 1;
const IN_DEMAND: u32 = 2;
const BASE_INPUTS: [(&str, &str); 3] = [
    (
        "wheel_omega_meas_rad_s",
        "Measured wheel angular speed (the wheel-speed sensor)",
    ),
    ("pressure_meas_pa", "Measured brake (caliper line) pressure"),
    ("pressure_demand_pa", "The driver's brake-pressure demand"),
];
const TRUTH_INPUTS: [(&str, &str); 5] = [
    ("belt_speed_mps", "True belt speed (oracle only)"),
    (
        "wheel_omega_rad_s",
        "True wheel angular speed (oracle only)",
    ),
    (
        "slip_peak",
        "Slip at the peak of the current surface's curve (oracle only)",
    ),
    (
        "mu_peak",
        "Peak friction of the current surface (oracle only)",
    ),
    ("pressure_caliper_pa", "True caliper pressure (oracle only)"),
];
const OUTPUTS: [(&str, &str); 11] = [
    ("pressure_cmd_pa", "The pressure command to the valve"),
    ("mu_est", "Estimated friction coefficient"),
    ("belt_speed_est_mps", "Estimated belt speed"),
    ("slip_est", "Estimated slip"),
    ("road_type", "Road type (0 low adherence .. 1 high)"),
    ("slip_ref", "Slip reference"),
    ("slip_error", "Slip error e = s_ref - s_est"),
    (
        "slip_error_delta",
        "Change of the slip error over one sample",
    ),
    ("pressure_block_pa", "Raw output of the pressure block"),
    ("abs_active", "1 while ABS modulates the pressure"),
    ("fault", "Fault flags (bits, 0 = healthy)"),
];

/// Where a parameter lives.
#[derive(Debug, Clone)]
enum ParamPath {
    /// A field of `[controller.model]`.
    Model(usize),
    /// A dotted path in `[controller.params]`.
    Params(Vec<String>),
}

const MODEL_FIELDS: [&str; 7] = [
    "normal_load_n",
    "rolling_radius_m",
    "wheel_inertia_kg_m2",
    "brake_gain_nm_per_pa",
    "drum_radius_m",
    "belt_inertia_kg_m2",
    "max_pressure_pa",
];

fn model_field(m: &mut ModelSection, i: usize) -> &mut f64 {
    match i {
        0 => &mut m.normal_load_n,
        1 => &mut m.rolling_radius_m,
        2 => &mut m.wheel_inertia_kg_m2,
        3 => &mut m.brake_gain_nm_per_pa,
        4 => &mut m.drum_radius_m,
        5 => &mut m.belt_inertia_kg_m2,
        _ => &mut m.max_pressure_pa,
    }
}

/// The configuration a parameter table and a model give, checked by the control crate.
fn make_config(
    kind: ControllerKind,
    params: &toml::Table,
    model: &ModelSection,
    step_s: f64,
) -> Result<ControllerConfig, String> {
    let v = toml::Value::Table(params.clone());
    let bad = |e: toml::de::Error| {
        format!(
            "[controller.params]: {}",
            e.to_string().trim_end().replace('\n', " ")
        )
    };
    let mut config = match kind {
        ControllerKind::None => {
            ControllerConfig::None(v.try_into::<PassThroughParams>().map_err(bad)?)
        }
        ControllerKind::PaperFuzzy => {
            ControllerConfig::PaperFuzzy(v.try_into::<PaperFuzzyParams>().map_err(bad)?)
        }
        ControllerKind::FuzzyTuned => {
            ControllerConfig::FuzzyTuned(v.try_into::<PaperFuzzyParams>().map_err(bad)?)
        }
        ControllerKind::BangBang => {
            ControllerConfig::BangBang(v.try_into::<BangBangParams>().map_err(bad)?)
        }
        ControllerKind::Pi => ControllerConfig::Pi(v.try_into::<PiParams>().map_err(bad)?),
        ControllerKind::Bosch => ControllerConfig::Bosch(v.try_into::<BoschParams>().map_err(bad)?),
        ControllerKind::Oracle => {
            ControllerConfig::Oracle(v.try_into::<OracleParams>().map_err(bad)?)
        }
    };
    let bench_model = BenchModel::from(*model);
    bench_model.validate().map_err(|e| e.to_string())?;
    config.set_bench(bench_model, step_s);
    config.validate().map_err(|e| e.to_string())?;
    Ok(config)
}

/// The kind's parameter struct as a table (every field, defaults filled in).
fn canonical_table(config: &ControllerConfig) -> Result<toml::Table, String> {
    let t = match config {
        ControllerConfig::None(p) => toml::Table::try_from(p),
        ControllerConfig::PaperFuzzy(p) | ControllerConfig::FuzzyTuned(p) => {
            toml::Table::try_from(p)
        }
        ControllerConfig::BangBang(p) => toml::Table::try_from(p),
        ControllerConfig::Pi(p) => toml::Table::try_from(p),
        ControllerConfig::Bosch(p) => toml::Table::try_from(p),
        ControllerConfig::Oracle(p) => toml::Table::try_from(p),
    };
    let mut t = t.map_err(|e| format!("controller parameters: {e}"))?;
    t.remove("road_fis");
    t.remove("pressure_fis");
    Ok(t)
}

/// Every number and boolean of `table`, depth first, with its dotted path.
fn flatten(
    table: &toml::Table,
    prefix: &mut Vec<String>,
    out: &mut Vec<(Vec<String>, VarType, f64)>,
) {
    for (k, v) in table {
        prefix.push(k.clone());
        match v {
            toml::Value::Float(x) => out.push((prefix.clone(), VarType::Real, *x)),
            #[allow(clippy::cast_precision_loss)]
            toml::Value::Integer(i) => out.push((prefix.clone(), VarType::Integer, *i as f64)),
            toml::Value::Boolean(b) => {
                out.push((prefix.clone(), VarType::Boolean, if *b { 1.0 } else { 0.0 }))
            }
            toml::Value::Table(t) => flatten(t, prefix, out),
            // Names (the RLS variant, the road input) and paths are fixed by the export.
            _ => {}
        }
        prefix.pop();
    }
}

fn set_path(table: &mut toml::Table, path: &[String], value: toml::Value) {
    let Some((last, head)) = path.split_last() else {
        return;
    };
    let mut t = table;
    for k in head {
        let entry = t
            .entry(k.clone())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if !entry.is_table() {
            *entry = toml::Value::Table(toml::Table::new());
        }
        let toml::Value::Table(inner) = entry else {
            return;
        };
        t = inner;
    }
    t.insert(last.clone(), value);
}

/// The controller unit.
pub struct ControllerModel {
    kind: ControllerKind,
    step_s: f64,
    variables: Vec<Variable>,
    /// Every variable's value, by value reference.
    values: Vec<f64>,
    defaults: Vec<f64>,
    /// Parameter value reference → where it lives (index = vr − `first_param`).
    params: Vec<ParamPath>,
    first_param: u32,
    first_output: u32,
    table: toml::Table,
    model: ModelSection,
    default_table: toml::Table,
    default_model: ModelSection,
    config: ControllerConfig,
    systems: Option<(LoadedFis, LoadedFis)>,
    controller: Box<dyn Controller>,
    signals: Signals,
    wants_truth: bool,
}

impl std::fmt::Debug for ControllerModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ControllerModel")
            .field("kind", &self.kind)
            .field("step_s", &self.step_s)
            .finish_non_exhaustive()
    }
}

fn resource_file(resources: &Path, key: &str, name: Option<&str>) -> Result<String, String> {
    let name = name.ok_or_else(|| {
        format!("[controller] needs `{key}`: the name of the .fis file in resources/")
    })?;
    let p = Path::new(name);
    if p.is_absolute()
        || p.components()
            .any(|c| !matches!(c, std::path::Component::Normal(_)))
    {
        return Err(format!(
            "[controller] {key} = \"{name}\": must be a file name inside resources/"
        ));
    }
    let full = resources.join(p);
    if !full.is_file() {
        return Err(format!(
            "the fuzzy system {} ({key}) is missing from the FMU's resources",
            full.display()
        ));
    }
    Ok(full.to_string_lossy().into_owned())
}

impl ControllerModel {
    /// Builds the unit from its section of `resources/absbench-fmu.toml`; the `.fis` files are
    /// read from `resources` now, once.
    ///
    /// # Errors
    /// An unknown kind, parameters that do not validate, a missing or invalid `.fis` (named).
    pub fn new(section: &ControllerSection, step_s: f64, resources: &Path) -> Result<Self, String> {
        let kind = ControllerKind::from_name(&section.kind)
            .ok_or_else(|| format!("[controller] kind = \"{}\": unknown", section.kind))?;
        let mut config = make_config(kind, &section.params, &section.model, step_s)?;
        let table = canonical_table(&config)?;
        let systems = if let ControllerConfig::PaperFuzzy(p) | ControllerConfig::FuzzyTuned(p) =
            &mut config
        {
            p.road_fis =
                Some(resource_file(resources, "road_fis", section.road_fis.as_deref())?.into());
            p.pressure_fis = Some(
                resource_file(resources, "pressure_fis", section.pressure_fis.as_deref())?.into(),
            );
            let plan = ControllerPlan::new(config.clone()).map_err(|e| e.to_string())?;
            plan.paper_systems().map(|(r, p)| (r.clone(), p.clone()))
        } else {
            if section.road_fis.is_some() || section.pressure_fis.is_some() {
                return Err(format!(
                    "[controller] kind = \"{}\" has no fuzzy blocks: remove road_fis / pressure_fis",
                    section.kind
                ));
            }
            None
        };
        let controller = build(&config, systems.as_ref())?;
        let wants_truth = controller.wants_truth();

        let mut variables = Vec::new();
        let mut push = |name: &str, causality, var_type, start: f64, description: &str| {
            let vr = u32::try_from(variables.len()).unwrap_or(u32::MAX);
            variables.push(Variable {
                name: name.to_owned(),
                value_reference: vr,
                causality,
                var_type,
                unit: unit_of(name).to_owned(),
                start,
                min: None,
                max: None,
                description: description.to_owned(),
            });
        };
        for (n, d) in BASE_INPUTS {
            push(n, Causality::Input, VarType::Real, 0.0, d);
        }
        if wants_truth {
            for (n, d) in TRUTH_INPUTS {
                push(n, Causality::Input, VarType::Real, 0.0, d);
            }
        }
        let first_output = BASE_INPUTS.len() + if wants_truth { TRUTH_INPUTS.len() } else { 0 };
        let first_output = u32::try_from(first_output).unwrap_or(u32::MAX);
        for (n, d) in OUTPUTS {
            let ty = if n == "fault" {
                VarType::Integer
            } else {
                VarType::Real
            };
            push(n, Causality::Output, ty, 0.0, d);
        }
        let first_param = u32::try_from(first_output as usize + OUTPUTS.len()).unwrap_or(u32::MAX);
        let mut params = Vec::new();
        let mut model = section.model;
        for (i, f) in MODEL_FIELDS.iter().enumerate() {
            let v = *model_field(&mut model, i);
            let name = format!("model.{f}");
            let d = parameter_description(kind.name(), &name)
                .unwrap_or("The controller's model of the bench");
            push(&name, Causality::Parameter, VarType::Real, v, d);
            params.push(ParamPath::Model(i));
        }
        let mut flat = Vec::new();
        flatten(&table, &mut Vec::new(), &mut flat);
        for (path, ty, v) in flat {
            let name = format!("params.{}", path.join("."));
            let d = parameter_description(kind.name(), &name).unwrap_or("Controller parameter");
            push(&name, Causality::Parameter, ty, v, d);
            params.push(ParamPath::Params(path));
        }
        let values: Vec<f64> = variables.iter().map(|v| v.start).collect();
        let mut me = Self {
            kind,
            step_s,
            defaults: values.clone(),
            values,
            variables,
            params,
            first_param,
            first_output,
            default_table: table.clone(),
            table,
            default_model: model,
            model,
            config,
            systems,
            controller,
            signals: Signals::default(),
            wants_truth,
        };
        me.write_outputs(0.0);
        me.defaults.clone_from(&me.values);
        me.probe_bounds();
        Ok(me)
    }

    /// The kind.
    #[must_use]
    pub fn kind(&self) -> ControllerKind {
        self.kind
    }

    /// The current configuration (parameters as set).
    #[must_use]
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    fn write_outputs(&mut self, cmd_pa: f64) {
        let s = &self.signals;
        let o = self.first_output as usize;
        let vals = [
            cmd_pa,
            s.mu_est,
            s.belt_speed_est_mps,
            s.slip_est,
            s.road_type,
            s.slip_ref,
            s.slip_error,
            s.slip_error_delta,
            s.pressure_block_pa,
            s.abs_active,
            f64::from(s.fault),
        ];
        self.values[o..o + vals.len()].copy_from_slice(&vals);
    }

    /// The parameter table, model and configuration that setting parameter `vr` to `value`
    /// gives, checked by the control crate.
    fn candidate(
        &self,
        vr: u32,
        value: f64,
    ) -> Result<(toml::Table, ModelSection, ControllerConfig), String> {
        let var = self.variable(vr)?;
        let name = var.name.clone();
        let ty = var.var_type;
        if !value.is_finite() {
            return Err(format!("{name} = {value}: must be a finite number"));
        }
        let mut table = self.table.clone();
        let mut model = self.model;
        match &self.params[(vr - self.first_param) as usize] {
            ParamPath::Model(i) => *model_field(&mut model, *i) = value,
            ParamPath::Params(path) => {
                let v = match ty {
                    VarType::Real => toml::Value::Float(value),
                    VarType::Integer => {
                        if value.fract() != 0.0 || !(0.0..=1e9).contains(&value) {
                            return Err(format!(
                                "{name} = {value}: must be a whole number in [0, 1e9]"
                            ));
                        }
                        #[allow(clippy::cast_possible_truncation)]
                        toml::Value::Integer(value as i64)
                    }
                    VarType::Boolean => toml::Value::Boolean(value != 0.0),
                };
                set_path(&mut table, path, v);
            }
        }
        let mut config = make_config(self.kind, &table, &model, self.step_s)
            .map_err(|e| format!("{name} = {value} is refused: {e}"))?;
        if let (
            ControllerConfig::PaperFuzzy(new) | ControllerConfig::FuzzyTuned(new),
            ControllerConfig::PaperFuzzy(old) | ControllerConfig::FuzzyTuned(old),
        ) = (&mut config, &self.config)
        {
            new.road_fis.clone_from(&old.road_fis);
            new.pressure_fis.clone_from(&old.pressure_fis);
        }
        Ok((table, model, config))
    }

    /// Finds the bounds `validate()` puts on the Real parameters (with the others at their
    /// defaults) by probing: `min = 0` where 0 is accepted and a value just below refused,
    /// `max = 1` likewise; Integer parameters have `min` 0, or 1 where 0 is refused. Other bounds (exclusive, or relative to another parameter) are not
    /// written; a value outside them is still refused when set.
    fn probe_bounds(&mut self) {
        let first = self.first_param as usize;
        for i in first..self.variables.len() {
            let v = &self.variables[i];
            let (vr, start, ty) = (v.value_reference, v.start, v.var_type);
            let ok = |x: f64| self.candidate(vr, x).is_ok();
            let (min, max) = match ty {
                VarType::Real => (
                    (start >= 0.0 && ok(0.0) && !ok(-1e-9)).then_some(0.0),
                    (start <= 1.0 && ok(1.0) && !ok(1.0 + 1e-9)).then_some(1.0),
                ),
                // Whole numbers >= 0 by type; >= 1 where validate() refuses 0.
                VarType::Integer => (Some(if start >= 1.0 && !ok(0.0) { 1.0 } else { 0.0 }), None),
                VarType::Boolean => continue,
            };
            let v = &mut self.variables[i];
            v.min = min;
            v.max = max;
        }
    }

    fn variable(&self, vr: u32) -> Result<&Variable, String> {
        self.variables
            .get(vr as usize)
            .ok_or_else(|| format!("no variable has value reference {vr}"))
    }
}

fn build(
    config: &ControllerConfig,
    systems: Option<&(LoadedFis, LoadedFis)>,
) -> Result<Box<dyn Controller>, String> {
    match (config, systems) {
        (ControllerConfig::PaperFuzzy(p) | ControllerConfig::FuzzyTuned(p), Some((r, q))) => Ok(
            Box::new(PaperFuzzy::from_loaded(p, r, q).map_err(|e| e.to_string())?),
        ),
        _ => ControllerPlan::new(config.clone())
            .and_then(|plan| plan.build())
            .map_err(|e| e.to_string()),
    }
}

impl Model for ControllerModel {
    fn variables(&self) -> &[Variable] {
        &self.variables
    }

    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), String> {
        let var = self.variable(vr)?;
        match var.causality {
            Causality::Input => {
                self.values[vr as usize] = value;
                Ok(())
            }
            Causality::Output => Err(format!("{} is an output: it cannot be set", var.name)),
            Causality::Parameter => {
                let (table, model, config) = self.candidate(vr, value)?;
                self.table = table;
                self.model = model;
                self.config = config;
                self.values[vr as usize] = value;
                Ok(())
            }
        }
    }

    fn get_real(&self, vr: u32) -> Result<f64, String> {
        self.values
            .get(vr as usize)
            .copied()
            .ok_or_else(|| format!("no variable has value reference {vr}"))
    }

    fn exit_initialization(&mut self) -> Result<(), String> {
        self.controller = build(&self.config, self.systems.as_ref())?;
        self.controller.reset();
        self.signals = Signals::default();
        self.write_outputs(0.0);
        Ok(())
    }

    fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<(), String> {
        if !(h_s.is_finite() && (h_s - self.step_s).abs() <= 1e-9 * self.step_s.max(1.0)) {
            return Err(format!(
                "communication step {h_s} s: this controller steps at its control period, {} s",
                self.step_s
            ));
        }
        let v = &self.values;
        let truth = self.wants_truth.then(|| Truth {
            belt_speed_mps: v[3],
            wheel_omega_rad_s: v[4],
            peak_slip: v[5],
            peak_mu: v[6],
            caliper_pressure_pa: v[7],
        });
        let meas = Measurement {
            t_s,
            wheel_omega_rad_s: v[IN_WHEEL as usize],
            brake_pressure_pa: v[IN_PRESSURE as usize],
            driver_demand_pa: v[IN_DEMAND as usize],
            belt_speed_mps: f64::NAN,
            truth,
        };
        let cmd = self.controller.step(&meas, self.step_s, &mut self.signals);
        self.write_outputs(cmd.pressure_pa);
        Ok(())
    }

    fn reset(&mut self) {
        self.table.clone_from(&self.default_table);
        self.model = self.default_model;
        if let Ok(mut c) = make_config(self.kind, &self.table, &self.model, self.step_s) {
            if let (
                ControllerConfig::PaperFuzzy(new) | ControllerConfig::FuzzyTuned(new),
                ControllerConfig::PaperFuzzy(old) | ControllerConfig::FuzzyTuned(old),
            ) = (&mut c, &self.config)
            {
                new.road_fis.clone_from(&old.road_fis);
                new.pressure_fis.clone_from(&old.pressure_fis);
            }
            self.config = c;
        }
        self.values.clone_from(&self.defaults);
        self.controller.reset();
        self.signals = Signals::default();
    }
}
