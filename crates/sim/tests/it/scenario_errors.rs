//! Bad input: every problem names the file and the line, and all problems are reported at once.

use std::path::Path;

use absbench_sim::{Scenario, ScenarioError};

use crate::util::{parse, problems};

fn err(text: &str) -> ScenarioError {
    match parse(text) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e,
    }
}

/// Asserts exactly one problem, on `line`, whose message contains `needle`.
fn one_problem(text: &str, line: usize, needle: &str) {
    let e = err(text);
    let p = problems(&e);
    assert_eq!(p.len(), 1, "{p:?}");
    assert_eq!(p[0].0, line, "{p:?}");
    assert!(p[0].1.contains(needle), "{:?} lacks {needle:?}", p[0].1);
    let shown = e.to_string();
    assert!(shown.starts_with(&format!("test.toml:{line}:")), "{shown}");
}

const MINIMAL: &str = r#"name = "wet-to-ice"
initial_speed_mps = 27.2
duration_s = 10.0
[controller]
kind = "paper-fuzzy"     # or none, bang-bang, pi, bosch, oracle
[[surface]]
from_s = 0.0             # or from_m = belt distance
road = "wet-asphalt"     # dry-asphalt, wet-asphalt, dry-concrete, dry-cobblestone, wet-cobblestone, snow, ice
[[surface]]
from_s = 2.5
road = "ice"
"#;

#[test]
fn the_minimal_form_parses_with_its_defaults() {
    let s = parse(MINIMAL).unwrap();
    assert_eq!(s.name, "wet-to-ice");
    assert_eq!(s.initial_speed_mps, 27.2);
    assert_eq!(s.duration_s, 10.0);
    assert_eq!(s.controller_kind().name(), "paper-fuzzy");
    assert_eq!(s.segment_names(), ["wet-asphalt", "ice"]);
    // No demand given: full pressure from t = 0.
    assert_eq!(s.demand.at(0.0), s.bench.max_pressure_pa);
    assert_eq!(s.demand.at(7.0), s.bench.max_pressure_pa);
    assert_eq!(s.stop_speed_mps, 0.1);
    assert_eq!(s.ticks_per_control(), 100);
    assert_eq!(s.total_ticks(), 100_000);
}

#[test]
fn kph_is_accepted_and_converted() {
    let text = MINIMAL.replace("initial_speed_mps = 27.2", "initial_speed_kph = 97.92");
    let s = parse(&text).unwrap();
    assert!((s.initial_speed_mps - 27.2).abs() < 1e-12);
}

#[test]
fn malformed_toml_names_the_line() {
    let text = MINIMAL.replace("duration_s = 10.0", "duration_s = = 10.0");
    let e = err(&text);
    assert_eq!(problems(&e)[0].0, 3, "{e}");
}

#[test]
fn unknown_key_names_the_line() {
    let text = MINIMAL.replace("duration_s = 10.0", "duration_s = 10.0\nduraton_s = 3.0");
    one_problem(&text, 4, "duraton_s");
    let text = MINIMAL.replace("road = \"ice\"", "road = \"ice\"\nfriction = 2");
    one_problem(&text, 12, "friction");
}

#[test]
fn unknown_road_names_the_line() {
    one_problem(
        &MINIMAL.replace("\"ice\"", "\"lava\""),
        11,
        "unknown road `lava`",
    );
}

#[test]
fn unknown_controller_names_the_line() {
    one_problem(
        &MINIMAL.replace("\"paper-fuzzy\"", "\"magic\""),
        5,
        "unknown controller `magic`",
    );
}

#[test]
fn unknown_controller_key_names_the_line() {
    let text = MINIMAL.replace("kind = \"paper-fuzzy\"", "kind = \"pi\"\nforgetting = 0.9");
    one_problem(&text, 6, "controller.forgetting");
}

#[test]
fn negative_speed_names_the_line() {
    one_problem(&MINIMAL.replace("27.2", "-3.0"), 2, "initial_speed_mps");
}

#[test]
fn initial_speed_must_exceed_the_stop_speed() {
    let text = MINIMAL.replace("27.2", "0.5").replace(
        "duration_s = 10.0",
        "duration_s = 10.0\nstop_speed_mps = 1.0",
    );
    one_problem(&text, 2, "must exceed the stop speed");
}

#[test]
fn wrong_type_names_the_line() {
    let e = err(&MINIMAL.replace("27.2", "\"fast\""));
    assert_eq!(problems(&e)[0].0, 2, "{e}");
}

#[test]
fn overlapping_surfaces_name_the_line() {
    one_problem(
        &MINIMAL.replace("from_s = 2.5", "from_s = 0.0"),
        10,
        "overlap",
    );
    // A ramp that runs past the next start also overlaps.
    let text = MINIMAL.replace("from_s = 2.5", "from_s = 2.5\nramp_s = 1.0")
        + "[[surface]]\nfrom_s = 3.0\nroad = \"snow\"\n";
    one_problem(&text, 14, "overlap");
}

#[test]
fn first_surface_must_start_at_zero_and_kinds_not_mix() {
    one_problem(
        &MINIMAL.replace("from_s = 0.0 ", "from_s = 1.0 "),
        7,
        "must start at 0",
    );
    one_problem(
        &MINIMAL.replace("from_s = 2.5", "from_m = 30.0"),
        10,
        "mixes time and distance",
    );
}

#[test]
fn missing_surfaces_and_speed_are_reported_together() {
    let e = err("name = \"x\"\nduration_s = 1.0\n");
    let p = problems(&e);
    assert_eq!(p.len(), 2, "{p:?}");
    assert!(p.iter().any(|(_, m)| m.contains("initial_speed")));
    assert!(p.iter().any(|(_, m)| m.contains("surface")));
}

#[test]
fn every_problem_is_reported_not_just_the_first() {
    let text = MINIMAL
        .replace("27.2", "-1.0")
        .replace("\"ice\"", "\"lava\"")
        .replace("\"paper-fuzzy\"", "\"magic\"");
    let e = err(&text);
    let lines: Vec<usize> = problems(&e).iter().map(|p| p.0).collect();
    assert_eq!(lines, [2, 5, 11], "{e}");
    assert_eq!(e.to_string().lines().count(), 3);
}

#[test]
fn dt_must_divide_the_control_period() {
    let text = MINIMAL.to_owned() + "[bench]\ndt_s = 0.00015\n";
    one_problem(&text, 13, "does not divide");
    let text = MINIMAL.replace(
        "duration_s = 10.0",
        "duration_s = 10.0\ncontrol_period_s = 0.00015",
    );
    one_problem(&text, 4, "does not divide");
    let ok = MINIMAL.to_owned() + "[bench]\ndt_s = 0.0002\n";
    assert_eq!(parse(&ok).unwrap().ticks_per_control(), 50);
}

#[test]
fn bad_demand_points_name_the_line() {
    let text = MINIMAL.to_owned() + "[demand]\npoints_bar = [[0.0, 50.0],\n  [1.0, 500.0]]\n";
    one_problem(&text, 14, "out of range");
    let text = MINIMAL.to_owned() + "[demand]\npoints_bar = [[1.0, 50.0], [0.5, 40.0]]\n";
    one_problem(&text, 13, "increase");
    let text = MINIMAL.to_owned() + "[demand]\ninterpolation = \"cubic\"\nconstant_bar = 50.0\n";
    one_problem(&text, 13, "cubic");
}

#[test]
fn missing_scenario_file_names_the_file() {
    let e = Scenario::from_path(Path::new("/nonexistent/dir/s.toml")).unwrap_err();
    assert!(matches!(e, ScenarioError::Io { .. }));
    assert!(e.to_string().contains("/nonexistent/dir/s.toml"), "{e}");
}

#[test]
fn empty_and_binary_files_are_rejected() {
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty.toml");
    std::fs::write(&empty, "").unwrap();
    let e = Scenario::from_path(&empty).unwrap_err();
    assert!(e.to_string().contains("empty.toml"), "{e}");
    let bin = dir.path().join("bin.toml");
    std::fs::write(&bin, [0xff, 0xfe, 0x00, 0x12]).unwrap();
    let e = Scenario::from_path(&bin).unwrap_err();
    assert!(e.to_string().contains("bin.toml"), "{e}");
}

#[test]
fn missing_csv_names_scenario_line_and_csv_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.toml");
    let text = MINIMAL.replace("road = \"ice\"", "csv = \"curves/nope.csv\"");
    std::fs::write(&path, text).unwrap();
    let e = Scenario::from_path(&path).unwrap_err();
    let shown = e.to_string();
    assert!(shown.contains("s.toml:11:"), "{shown}");
    assert!(shown.contains("curves/nope.csv"), "{shown}");
}

#[test]
fn malformed_csv_names_the_csv_line() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("c.csv"),
        "slip,mu\n0.0,0.0\n0.1,0.8\n0.2,abc\n1.0,0.7\n",
    )
    .unwrap();
    let path = dir.path().join("s.toml");
    std::fs::write(&path, MINIMAL.replace("road = \"ice\"", "csv = \"c.csv\"")).unwrap();
    let shown = Scenario::from_path(&path).unwrap_err().to_string();
    assert!(shown.contains("s.toml:11:"), "{shown}");
    assert!(shown.contains("c.csv:4"), "{shown}");
}

#[test]
fn csv_paths_are_relative_to_the_scenario() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("curves")).unwrap();
    std::fs::write(
        dir.path().join("curves/c.csv"),
        "slip,mu\n0.0,0.0\n0.1,0.8\n0.2,0.9\n1.0,0.7\n",
    )
    .unwrap();
    let path = dir.path().join("s.toml");
    std::fs::write(
        &path,
        MINIMAL.replace("road = \"ice\"", "csv = \"curves/c.csv\""),
    )
    .unwrap();
    let s = Scenario::from_path(&path).unwrap();
    assert_eq!(s.segment_names(), ["wet-asphalt", "c"]);
}

#[test]
fn bad_fis_path_names_the_line() {
    let text = MINIMAL.replace(
        "kind = \"paper-fuzzy\"",
        "kind = \"paper-fuzzy\"\npressure_fis = \"missing.fis\"",
    );
    one_problem(&text, 6, "missing.fis");
}

#[test]
fn controller_cross_checks_name_the_key() {
    // Each value is in range alone; the controller crate rejects the pair, and the message points
    // at the key its check names.
    let text = MINIMAL.replace(
        "kind = \"paper-fuzzy\"",
        "kind = \"oracle\"\nmin_slip_ref = 0.5\nmax_slip_ref = 0.2",
    );
    let e = err(&text);
    let p = problems(&e);
    assert_eq!(p.len(), 1, "{p:?}");
    assert_eq!(p[0].0, 7, "{p:?}");
    assert!(
        p[0].1.starts_with("`controller.max_slip_ref` = 0.2"),
        "{p:?}"
    );
}

#[test]
fn surface_needs_exactly_one_curve() {
    let text = MINIMAL.replace(
        "road = \"ice\"",
        "road = \"ice\"\nburckhardt = { c1 = 1.0, c2 = 20.0, c3 = 0.5 }",
    );
    one_problem(&text, 9, "exactly one");
}
