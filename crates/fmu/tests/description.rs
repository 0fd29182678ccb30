//! Model descriptions (FMI 2.0 and 3.0) from a unit's variables: parameters with their units and
//! defaults, outputs and the model structure, the token, the default experiment.

use absbench_control::{ControllerConfig, ControllerKind};
use absbench_fmu::config::{UnitConfig, token};
use absbench_fmu::description::{DescriptionInfo, check, model_description};
use absbench_fmu::pack::stage_resources;
use absbench_fmu::{Causality, FmiVersion, VarType, Variable};

fn variables(kind: ControllerKind) -> Vec<Variable> {
    let cfg = ControllerConfig::default_for(kind);
    let dir = tempfile::tempdir().unwrap();
    let (unit, files) = UnitConfig::controller(&cfg, FmiVersion::V2).unwrap();
    stage_resources(dir.path(), &unit, &files).unwrap();
    unit.build(dir.path()).unwrap().variables().to_vec()
}

fn describe(v: FmiVersion, vars: &[Variable]) -> String {
    model_description(
        &DescriptionInfo {
            version: v,
            model_name: "abs_controller",
            description: "a <test> & more",
            token: "{0-1-2-3-4}",
            step_s: 0.01,
            stop_time_s: Some(10.0),
        },
        vars,
    )
    .unwrap()
}

/// The one line of `xml` that declares variable `name` (FMI 3) or opens its ScalarVariable
/// and its type element (FMI 2).
fn decl<'a>(xml: &'a str, name: &str) -> &'a str {
    let key = format!("name=\"{name}\"");
    let at = xml.find(&key).unwrap_or_else(|| panic!("no {name}"));
    let end = xml[at..].find("/>").unwrap() + at;
    &xml[at..end]
}

#[test]
fn fmi2_description_of_the_paper_controller() {
    let vars = variables(ControllerKind::PaperFuzzy);
    let xml = describe(FmiVersion::V2, &vars);
    assert!(xml.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>"));
    assert!(xml.contains("fmiVersion=\"2.0\""));
    assert!(xml.contains("guid=\"{0-1-2-3-4}\""));
    assert!(xml.contains("description=\"a &lt;test&gt; &amp; more\""));
    assert!(xml.contains("modelIdentifier=\"absbench_fmu\""));
    assert!(
        xml.contains("<DefaultExperiment startTime=\"0.0\" stopTime=\"10.0\" stepSize=\"0.01\"/>")
    );
    // Units, with their SI base-unit exponents.
    assert!(xml.contains("<Unit name=\"Pa\">\n      <BaseUnit kg=\"1\" m=\"-1\" s=\"-2\"/>"));
    assert!(xml.contains("<Unit name=\"m/s\">\n      <BaseUnit m=\"1\" s=\"-1\"/>"));
    // Inputs with a start; parameters fixed, exact, start = default, unit from the suffix.
    let d = decl(&xml, "pressure_demand_pa");
    assert!(
        d.contains("causality=\"input\"") && d.contains("variability=\"continuous\""),
        "{d}"
    );
    let d = decl(&xml, "params.slip_ref_gain");
    assert!(
        d.contains("causality=\"parameter\" variability=\"fixed\" initial=\"exact\""),
        "{d}"
    );
    assert!(
        xml.contains("<Real min=\"0.0\" max=\"1.0\" start=\"0.3\"/>"),
        "slip_ref_gain default"
    );
    let d = decl(&xml, "params.cutout_speed_mps");
    assert!(d.contains("parameter"), "{d}");
    let at = xml.find("name=\"params.cutout_speed_mps\"").unwrap();
    assert!(
        xml[at..].contains("<Real unit=\"m/s\" min=\"0.0\" start=\"3.0\"/>"),
        "cutout default and unit"
    );
    let at = xml.find("name=\"model.normal_load_n\"").unwrap();
    assert!(xml[at..].contains("<Real unit=\"N\" start=\"3200.0\"/>"));
    let at = xml.find("name=\"params.estimator.wheel_notches\"").unwrap();
    assert!(
        xml[at..at + 400].contains("<Integer min=\"0\" start="),
        "{}",
        &xml[at..at + 400]
    );
    let at = xml
        .find("name=\"params.estimator.pressure_average\"")
        .unwrap();
    assert!(
        xml[at..at + 400].contains("<Boolean start="),
        "{}",
        &xml[at..at + 400]
    );
    // Outputs: calculated, no start; listed (1-based) in Outputs and InitialUnknowns.
    let d = decl(&xml, "pressure_cmd_pa");
    assert!(
        d.contains("causality=\"output\"") && d.contains("initial=\"calculated\""),
        "{d}"
    );
    let cmd_index = vars
        .iter()
        .position(|v| v.name == "pressure_cmd_pa")
        .unwrap()
        + 1;
    let outputs = vars
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .count();
    assert_eq!(outputs, 11);
    let s = xml.find("<Outputs>").unwrap();
    let e = xml.find("</Outputs>").unwrap();
    assert_eq!(xml[s..e].matches("<Unknown").count(), outputs);
    assert!(xml[s..e].contains(&format!("<Unknown index=\"{cmd_index}\"/>")));
    let s = xml.find("<InitialUnknowns>").unwrap();
    let e = xml.find("</InitialUnknowns>").unwrap();
    assert_eq!(xml[s..e].matches("<Unknown").count(), outputs);
    let at = xml.find("name=\"fault\"").unwrap();
    assert!(xml[at..at + 300].contains("variability=\"discrete\""));
    assert!(xml[at..at + 300].contains("<Integer/>"));
}

#[test]
fn fmi3_description_of_the_pi_controller() {
    let vars = variables(ControllerKind::Pi);
    let xml = describe(FmiVersion::V3, &vars);
    assert!(xml.contains("fmiVersion=\"3.0\""));
    assert!(xml.contains("instantiationToken=\"{0-1-2-3-4}\""));
    assert!(
        xml.contains("<Float64 name=\"time\" valueReference=\"1000000\" causality=\"independent\"")
    );
    // A gain in bar: the unit's factor converts to the SI base units.
    let d = decl(&xml, "params.kp_bar");
    assert!(
        d.contains("unit=\"bar\"") && d.contains("variability=\"fixed\""),
        "{d}"
    );
    assert!(xml.contains(
        "<Unit name=\"bar\">\n      <BaseUnit kg=\"1\" m=\"-1\" s=\"-2\" factor=\"100000.0\"/>"
    ));
    let d = decl(&xml, "fault");
    assert!(
        d.starts_with("name=\"fault\"") && xml.contains("<Int32 name=\"fault\""),
        "{d}"
    );
    let outputs: Vec<_> = vars
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .collect();
    for o in &outputs {
        assert!(xml.contains(&format!(
            "<Output valueReference=\"{}\"/>",
            o.value_reference
        )));
        assert!(xml.contains(&format!(
            "<InitialUnknown valueReference=\"{}\"/>",
            o.value_reference
        )));
    }
    assert!(!xml.contains("<Output valueReference=\"1000000\""));
}

#[test]
fn every_kind_describes_in_both_versions() {
    for kind in ControllerKind::ALL_WITH_TUNED {
        let vars = variables(kind);
        check(&vars).unwrap();
        for v in [FmiVersion::V2, FmiVersion::V3] {
            let xml = describe(v, &vars);
            assert!(xml.ends_with("</fmiModelDescription>\n"), "{kind}");
            assert!(!xml.contains("NaN") && !xml.contains("inf\""), "{kind}");
        }
        // Every kind has at least its model's parameters; the oracle its truth inputs.
        assert!(
            vars.iter()
                .filter(|v| v.causality == Causality::Parameter)
                .count()
                >= 7
        );
        let inputs = vars
            .iter()
            .filter(|v| v.causality == Causality::Input)
            .count();
        assert_eq!(
            inputs,
            if kind == ControllerKind::Oracle { 8 } else { 3 },
            "{kind}"
        );
    }
}

#[test]
fn bad_variable_lists_are_refused() {
    let v = |name: &str, vr: u32, unit: &str, start: f64| Variable {
        name: name.into(),
        value_reference: vr,
        causality: Causality::Parameter,
        var_type: VarType::Real,
        unit: unit.into(),
        start,
        min: None,
        max: None,
        description: String::new(),
    };
    assert!(
        check(&[v("a", 0, "", 1.0), v("a", 1, "", 1.0)])
            .unwrap_err()
            .contains("two variables")
    );
    assert!(
        check(&[v("a", 0, "", 1.0), v("b", 0, "", 1.0)])
            .unwrap_err()
            .contains("taken")
    );
    assert!(
        check(&[v("a", 0, "furlong", 1.0)])
            .unwrap_err()
            .contains("unknown unit")
    );
    assert!(
        check(&[v("a", 0, "", f64::NAN)])
            .unwrap_err()
            .contains("not finite")
    );
    assert!(check(&[v("", 0, "", 1.0)]).unwrap_err().contains("no name"));
    let info = DescriptionInfo {
        version: FmiVersion::V2,
        model_name: "m",
        description: "",
        token: "t",
        step_s: 0.0,
        stop_time_s: None,
    };
    assert!(model_description(&info, &[]).is_err());
}

#[test]
fn token_ties_the_description_to_the_resources() {
    let cfg = ControllerConfig::default_for(ControllerKind::Pi);
    let (unit, _) = UnitConfig::controller(&cfg, FmiVersion::V2).unwrap();
    let a = token(&unit.to_toml().unwrap());
    let mut other = cfg.clone();
    if let ControllerConfig::Pi(p) = &mut other {
        p.kp_pa *= 1.5;
    }
    let (unit2, _) = UnitConfig::controller(&other, FmiVersion::V2).unwrap();
    assert_ne!(a, token(&unit2.to_toml().unwrap()));
}

#[test]
fn every_parameter_of_every_kind_has_its_own_description() {
    for kind in ControllerKind::ALL_WITH_TUNED {
        let vars = variables(kind);
        let params: Vec<&Variable> = vars
            .iter()
            .filter(|v| v.causality == Causality::Parameter)
            .collect();
        assert!(
            !params.is_empty() || kind == ControllerKind::None,
            "{kind:?}"
        );
        for v in params {
            assert!(
                absbench_fmu::param_docs::parameter_description(kind.name(), &v.name).is_some(),
                "{kind:?}: {} has no description of its own",
                v.name
            );
            assert!(
                v.description.len() > 20
                    && v.description != "Controller parameter"
                    && v.description != "The controller's model of the bench",
                "{kind:?}: {}: {:?}",
                v.name,
                v.description
            );
        }
    }
    // The description reaches the XML.
    let xml = describe(FmiVersion::V2, &variables(ControllerKind::Pi));
    assert!(
        decl(&xml, "params.kp_bar").contains("Proportional gain"),
        "{}",
        decl(&xml, "params.kp_bar")
    );
}
