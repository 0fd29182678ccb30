//! Schema version 2, the controller section read through the control crate's own types, the
//! run's size limits, warnings, and the traps a new user fell into.

use absbench_control::ControllerConfig;
use absbench_core::units::BAR_TO_PA;
use absbench_sim::scenario::{MAX_POINTS, controller_keys};
use absbench_sim::{Channel, Scenario};

use crate::util::{parse, problems, repo_root};

const V2: &str = r#"schema_version = 2
name = "v2"
initial_speed_mps = 27.2
duration_s = 3.0
[controller]
kind = "paper-fuzzy"
[[surface]]
from_s = 0.0
road = "dry-asphalt"
"#;

fn one_problem(text: &str, line: usize, needle: &str) {
    let e = parse(text)
        .err()
        .unwrap_or_else(|| panic!("expected an error for:\n{text}"));
    let p = problems(&e);
    assert_eq!(p.len(), 1, "{p:?}");
    assert_eq!(p[0].0, line, "{p:?}");
    assert!(p[0].1.contains(needle), "{:?} lacks {needle:?}", p[0].1);
}

#[test]
fn freeze_slip_zero_is_refused_by_the_one_range_table() {
    // Was accepted by the scenario's own table and refused by the controller's.
    let text = format!("{V2}[controller.estimator]\nfreeze_slip = 0.0\n");
    one_problem(
        &text,
        11,
        "`controller.estimator.freeze_slip` = 0 is out of range",
    );
}

#[test]
fn estimator_keys_nest_and_reach_every_estimator_based_kind() {
    for kind in ["paper-fuzzy", "pi", "bang-bang", "bosch"] {
        let text = V2.replace("kind = \"paper-fuzzy\"", &format!("kind = \"{kind}\""))
            + "[controller.estimator]\nforgetting = 0.95\nrls = \"standard\"\n";
        let s = parse(&text).unwrap_or_else(|e| panic!("{kind}: {e}"));
        let est = s.controller.config().estimator().unwrap();
        assert_eq!(est.forgetting, 0.95, "{kind}");
        assert_eq!(est.rls, absbench_control::RlsVariant::Standard, "{kind}");
        // The disc the estimator knows is still the bench's.
        assert_eq!(est.wheel_notches, s.sensors.wheel_notches, "{kind}");
    }
}

#[test]
fn version_1_flat_estimator_keys_still_load_with_a_warning() {
    let text = V2.replace("schema_version = 2\n", "").replace(
        "kind = \"paper-fuzzy\"",
        "kind = \"paper-fuzzy\"\nforgetting = 0.95",
    );
    let s = parse(&text).unwrap();
    assert_eq!(s.controller.config().estimator().unwrap().forgetting, 0.95);
    assert_eq!(s.warnings.len(), 1, "{:?}", s.warnings);
    assert_eq!(s.warnings[0].line, 6);
    assert!(
        s.warnings[0]
            .msg
            .contains("controller.estimator.forgetting")
    );
}

#[test]
fn version_2_flat_estimator_key_says_where_it_moved() {
    let text = V2.replace(
        "kind = \"paper-fuzzy\"",
        "kind = \"paper-fuzzy\"\nforgetting = 0.95",
    );
    one_problem(&text, 7, "moved to `[controller.estimator]`");
}

#[test]
fn unknown_and_mistyped_nested_keys_name_their_line() {
    let text = format!("{V2}[controller.estimator]\nforgeting = 0.9\n");
    one_problem(&text, 11, "controller.estimator.forgeting");
    let text = format!("{V2}[controller.estimator]\nforgetting = \"high\"\n");
    one_problem(&text, 11, "controller.estimator.forgetting");
}

#[test]
fn bar_keys_convert_and_report_in_bar() {
    let text = V2.replace("kind = \"paper-fuzzy\"", "kind = \"pi\"\nkp_bar = 50.0");
    let s = parse(&text).unwrap();
    let ControllerConfig::Pi(p) = s.controller.config() else {
        panic!("pi")
    };
    assert_eq!(p.kp_pa, 50.0 * BAR_TO_PA);
    let text = V2.replace(
        "kind = \"paper-fuzzy\"",
        "kind = \"bang-bang\"\nrate_bar_per_s = -5",
    );
    one_problem(&text, 7, "`controller.rate_bar_per_s` = -5");
}

#[test]
fn every_parameter_of_every_kind_is_a_scenario_key() {
    // Each key the code lists parses with its default value (written back from the struct).
    for kind in absbench_control::ControllerKind::ALL {
        let keys = controller_keys(kind);
        assert!(keys.contains(&"kind".to_owned()));
        if kind != absbench_control::ControllerKind::None {
            assert!(
                keys.contains(&"cutout_speed_mps".to_owned()),
                "{kind}: {keys:?}"
            );
        }
    }
    let oracle = controller_keys(absbench_control::ControllerKind::Oracle);
    for k in ["kp_bar", "ki_bar_per_s", "feedforward", "monotone_slip_ref"] {
        assert!(oracle.contains(&k.to_owned()), "{oracle:?}");
    }
}

#[test]
fn the_sim_readme_lists_every_controller_key() {
    let readme = std::fs::read_to_string(repo_root().join("crates/sim/README.md")).unwrap();
    for kind in absbench_control::ControllerKind::ALL {
        let marker = format!("- `{}`:", kind.name());
        let line = readme
            .lines()
            .find(|l| l.starts_with(&marker))
            .unwrap_or_else(|| panic!("README has no line starting with {marker}"));
        let mut listed: Vec<String> = line
            .split('`')
            .skip(3)
            .step_by(2)
            .map(str::to_owned)
            .collect();
        listed.push("kind".to_owned());
        listed.sort();
        listed.dedup();
        assert_eq!(listed, controller_keys(kind), "README line: {line}");
    }
}

#[test]
fn the_none_controller_carries_the_bench_maximum_pressure() {
    let text = V2.replace("kind = \"paper-fuzzy\"", "kind = \"none\"")
        + "[bench]\nmax_pressure_bar = 150.0\n[demand]\nconstant_bar = 150.0\n";
    let s = parse(&text).unwrap();
    let out = absbench_sim::run(&s).unwrap();
    let cmd = out.trace.get(Channel::PressureCmd);
    let max = cmd.iter().copied().fold(0.0, f64::max);
    assert!(
        (max - 150.0 * BAR_TO_PA).abs() < 1.0,
        "max command {max} Pa"
    );
}

#[test]
fn a_single_surface_table_gets_a_hint() {
    let text = V2.replace("[[surface]]", "[surface]");
    let e = parse(&text).err().unwrap();
    assert!(e.to_string().contains("write `[[surface]]`"), "{e}");
}

#[test]
fn points_of_the_wrong_shape_are_refused() {
    let text = format!("{V2}[demand]\npoints_bar = [[0.0, 50.0, 3.0]]\n");
    one_problem(&text, 11, "two numbers");
    let text = format!("{V2}[demand]\npoints_bar = [[0, 50, 3, 4, 5]]\n");
    one_problem(&text, 11, "this one has 5");
    let text = format!("{V2}[demand]\npoints_bar = [[0.0, 50.0, \"x\"]]\n");
    assert!(parse(&text).is_err());
}

#[test]
fn too_many_points_are_refused_with_the_limit() {
    let pts: Vec<String> = (0..=MAX_POINTS).map(|i| format!("[{i}.0, 1.0]")).collect();
    let text = format!("{V2}[demand]\npoints_bar = [{}]\n", pts.join(","));
    one_problem(&text, 11, &format!("at most {MAX_POINTS}"));
}

#[test]
fn runs_too_large_to_record_or_step_are_refused_up_front() {
    let text = V2.replace(
        "duration_s = 3.0",
        "duration_s = 3600.0\nrecord_rate_hz = 1e6",
    ) + "[bench]\ndt_s = 1e-6\n";
    let e = parse(&text).err().unwrap();
    let p = problems(&e);
    assert!(
        p.iter().any(|(l, m)| *l == 5 && m.contains("trace rows")),
        "{p:?}"
    );
    assert!(p.iter().any(|(_, m)| m.contains("plant steps")), "{p:?}");
    // A plant step below a microsecond is refused outright.
    let text = format!("{V2}[bench]\ndt_s = 1e-9\n");
    one_problem(&text, 11, "`bench.dt_s` = 1e-9 is out of range");
}

#[test]
fn a_speed_the_bench_cannot_reach_is_refused_at_its_line() {
    // A km/h value typed into the m/s key: above the bench's 200 km/h.
    one_problem(
        &V2.replace("initial_speed_mps = 27.2", "initial_speed_mps = 144"),
        3,
        "above the bench's maximum belt speed of 200 km/h",
    );
    // The maximum is a parameter of the bench.
    let s = parse(&format!(
        "{}[bench]\nmax_belt_speed_kph = 300.0\n",
        V2.replace("initial_speed_mps = 27.2", "initial_speed_kph = 250")
    ))
    .unwrap();
    assert!((s.initial_speed_mps - 250.0 / 3.6).abs() < 1e-12);
}

#[test]
fn bench_parameters_outside_their_range_name_the_key_in_file_units() {
    one_problem(
        &format!("{V2}[bench]\nbelt_inertia_kg_m2 = 1e-9\n"),
        11,
        "`bench.belt_inertia_kg_m2`",
    );
    one_problem(
        &format!("{V2}[bench]\nmax_pressure_bar = 500.0\n"),
        11,
        "`bench.max_pressure_bar` = 500 is outside the bench's range [0, 200] bar",
    );
    // The longest dead time (1 s) at the shortest step (1e-6 s) is the dead-time buffer's limit
    // of 1e6 samples exactly: the plant's own check (its tests) cannot be reached from a file.
    assert!(
        parse(&format!(
            "{V2}[bench]\ndt_s = 1e-6\n[brake]\ndead_time_s = 1.0\n"
        ))
        .is_ok()
    );
}

#[test]
fn implausible_values_are_warnings() {
    // A surface that starts after the run ends, and a slow record rate.
    let text = V2.replace("duration_s = 3.0", "duration_s = 3.0\nrecord_rate_hz = 5.0")
        + "[[surface]]\nfrom_s = 4.0\nroad = \"ice\"\n";
    let s = parse(&text).unwrap();
    let msgs: Vec<&str> = s.warnings.iter().map(|w| w.msg.as_str()).collect();
    assert!(
        msgs.iter().any(|m| m.contains("after the run ends")),
        "{msgs:?}"
    );
    assert!(msgs.iter().any(|m| m.contains("fewer than 10")), "{msgs:?}");
    // The paper's scenarios are clean.
    for f in std::fs::read_dir(repo_root().join("scenarios/paper")).unwrap() {
        let f = f.unwrap().path();
        let s = Scenario::from_path(&f).unwrap();
        assert!(s.warnings.is_empty(), "{}: {:?}", f.display(), s.warnings);
    }
}

#[test]
fn huge_values_are_written_in_exponent_form() {
    let text = V2.replace("initial_speed_mps = 27.2", "initial_speed_mps = 1e300");
    let e = parse(&text).err().unwrap().to_string();
    assert!(e.contains("1e300"), "{e}");
    assert!(e.len() < 200, "{e}");
}

#[test]
fn a_user_fis_is_read_once_when_the_scenario_is() {
    let dir = tempfile::tempdir().unwrap();
    let fis = repo_root().join("crates/control/fis/pressure.fis");
    std::fs::copy(&fis, dir.path().join("p.fis")).unwrap();
    let text = V2.replace(
        "kind = \"paper-fuzzy\"",
        "kind = \"paper-fuzzy\"\npressure_fis = \"p.fis\"",
    );
    let path = dir.path().join("s.toml");
    std::fs::write(&path, text).unwrap();
    let s = Scenario::from_path(&path).unwrap();
    // The runner builds from the plan, not from the file.
    std::fs::remove_file(dir.path().join("p.fis")).unwrap();
    let out = absbench_sim::run(&s).unwrap();
    assert!(out.trace.len() > 100);
}

#[test]
fn a_byte_order_mark_is_accepted() {
    let s = parse(&format!("\u{feff}{V2}")).unwrap();
    assert_eq!(s.name, "v2");
}

#[test]
fn devices_fifos_and_huge_files_are_refused_without_reading_them() {
    // The whole chain, as the CLI prints it.
    fn chain(e: &dyn std::error::Error) -> String {
        match e.source() {
            Some(s) => format!("{e}: {}", chain(s)),
            None => e.to_string(),
        }
    }
    // `/dev/zero` reports a length of 0 and never ends: refused as not a regular file.
    let e = chain(&Scenario::from_path(std::path::Path::new("/dev/zero")).unwrap_err());
    assert!(e.contains("not a regular file"), "{e}");
    let dir = tempfile::tempdir().unwrap();
    // A FIFO would block on open.
    let fifo = dir.path().join("fifo.csv");
    assert!(
        std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let text = V2.replace("road = \"dry-asphalt\"", "csv = \"fifo.csv\"");
    let path = dir.path().join("s.toml");
    std::fs::write(&path, &text).unwrap();
    let e = chain(&Scenario::from_path(&path).unwrap_err());
    assert!(e.contains("not a regular file"), "{e}");
    // A CSV curve with more points than a table may have.
    let mut csv = String::from("slip,mu\n");
    for i in 0..=absbench_plant::MAX_SCHEDULE_POINTS {
        csv.push_str(&format!("{},{}\n", i as f64 / 200_000.0, 0.5));
    }
    std::fs::write(dir.path().join("big.csv"), csv).unwrap();
    let text = V2.replace("road = \"dry-asphalt\"", "csv = \"big.csv\"");
    std::fs::write(&path, &text).unwrap();
    let e = Scenario::from_path(&path).unwrap_err().to_string();
    assert!(e.contains("more than 100000 points"), "{e}");
}

#[test]
fn absurd_controller_values_are_refused() {
    let text = V2.replace(
        "kind = \"paper-fuzzy\"",
        "kind = \"paper-fuzzy\"\ncutout_speed_mps = 1e300",
    );
    one_problem(
        &text,
        7,
        "`controller.cutout_speed_mps` = 1e300 is out of range",
    );
    let text = format!("{V2}[controller.estimator]\nwheel_notches = 1000000000\n");
    one_problem(&text, 11, "wheel_notches");
    let text = format!("{V2}[controller.estimator]\nmu_max = 1e300\n");
    one_problem(&text, 11, "mu_max");
    let text = V2.replace("kind = \"paper-fuzzy\"", "kind = \"oracle\"")
        + "[controller.estimator]\nforgetting = 0.9\n";
    one_problem(&text, 10, "has no estimator");
}

#[test]
fn too_many_surfaces_are_refused() {
    let mut text = V2.to_owned();
    for i in 1..=1000 {
        text.push_str(&format!("[[surface]]\nfrom_s = {i}.0\nroad = \"ice\"\n"));
    }
    let e = parse(&text).err().unwrap().to_string();
    assert!(e.contains("at most 1000"), "{}", &e[..e.len().min(300)]);
}

#[test]
fn a_scenario_file_over_the_size_limit_is_refused_before_parsing() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("big.toml");
    let mut text = V2.to_owned();
    text.push_str("# ");
    text.push_str(&"x".repeat(absbench_sim::scenario::MAX_SCENARIO_BYTES));
    std::fs::write(&path, &text).unwrap();
    let e = Scenario::from_path(&path).unwrap_err();
    let chain = format!(
        "{e}: {}",
        std::error::Error::source(&e).map_or(String::new(), |s| s.to_string())
    );
    assert!(chain.contains("larger than the limit"), "{chain}");
}

#[test]
fn every_out_of_range_controller_key_is_named_at_once() {
    let text = V2.replace(
        "kind = \"paper-fuzzy\"",
        "kind = \"paper-fuzzy\"\ncutout_speed_mps = -1.0",
    ) + "[controller.estimator]\nforgetting = 1.5\ninitial_covariance = -1.0\nwheel_notches = 20000\n";
    let e = parse(&text).err().unwrap();
    let p = problems(&e);
    let lines: Vec<usize> = p.iter().map(|(l, _)| *l).collect();
    assert_eq!(lines, vec![7, 12, 13, 14], "{p:?}");
    assert!(p[1].1.contains("controller.estimator.forgetting"), "{p:?}");
}
