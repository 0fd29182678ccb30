//! Tests of `absbench run | compare | paper`.

use std::fs;

use crate::util::{absbench, repo_root, run, write};

const MINIMAL: &str = r#"name = "wet-to-ice"
initial_speed_mps = 27.2
duration_s = 10.0
[controller]
kind = "paper-fuzzy"
[[surface]]
from_s = 0.0
road = "wet-asphalt"
[[surface]]
from_s = 2.5
road = "ice"
"#;

#[test]
fn run_writes_trace_summary_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let text = MINIMAL.replace("duration_s = 10.0", "duration_s = 3.0");
    let scen = write(dir.path(), "s.toml", &text);
    let out = dir.path().join("out");
    let (o, stdout, stderr) = run(absbench().arg("run").arg(&scen).arg("--out").arg(&out));
    assert!(o.status.success(), "{stderr}");
    assert!(stdout.contains("adhesion utilisation"), "{stdout}");
    let csv = fs::read_to_string(out.join("trace.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for col in [
        "t_s",
        "belt_speed_mps",
        "belt_speed_est_mps",
        "wheel_speed_mps",
        "slip",
        "slip_est",
        "mu",
        "mu_peak",
        "mu_est",
        "road_type",
        "slip_ref",
        "pressure_cmd_pa",
        "pressure_caliper_pa",
        "brake_torque_nm",
        "pressure_block_pa",
    ] {
        assert!(
            header.split(',').any(|c| c == col),
            "{col} missing: {header}"
        );
    }
    assert!(csv.lines().count() > 1000);
    let json: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for key in [
        "stopping_distance_m",
        "stopping_time_s",
        "adhesion_utilization",
        "adhesion_utilization_r13h",
        "wheel_lock_time_s",
        "segments",
        "belt_speed_estimate_rmse_mps",
        "mu_estimate_rmse",
        "road_type_accuracy",
    ] {
        assert!(json.get(key).is_some(), "{key} missing");
    }
    let seg = &json["segments"][0];
    for key in [
        "road",
        "from_s",
        "slip_p10",
        "slip_p50",
        "slip_p90",
        "mu_utilization",
    ] {
        assert!(seg.get(key).is_some(), "segments[0].{key} missing");
    }
    assert_eq!(seg["road"], "wet-asphalt");
    assert_eq!(json["segments"][1]["road"], "ice");
    for f in ["figure.png", "figure.svg"] {
        assert!(fs::metadata(out.join(f)).unwrap().len() > 1000, "{f}");
    }
}

#[test]
fn run_controller_override_is_used() {
    let dir = tempfile::tempdir().unwrap();
    let scen = write(dir.path(), "s.toml", &MINIMAL.replace("10.0", "1.0"));
    let out = dir.path().join("o");
    let (o, _, stderr) = run(absbench()
        .args(["run", "--controller", "none", "--no-plots", "--out"])
        .arg(&out)
        .arg(&scen));
    assert!(o.status.success(), "{stderr}");
    let json: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["controller"], "none");
    assert_eq!(
        json["belt_speed_estimate_rmse_mps"],
        serde_json::Value::Null
    );
}

/// Each bad input: exit code 2, one `error:` message naming the file and the line, no panic.
#[test]
fn bad_scenarios_exit_2_naming_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&str, String, &str); 6] = [
        (
            "syntax.toml",
            MINIMAL.replace("duration_s = 10.0", "duration_s = ="),
            ":3:",
        ),
        ("road.toml", MINIMAL.replace("\"ice\"", "\"lava\""), ":11:"),
        (
            "ctrl.toml",
            MINIMAL.replace("\"paper-fuzzy\"", "\"magic\""),
            ":5:",
        ),
        ("speed.toml", MINIMAL.replace("27.2", "-27.2"), ":2:"),
        (
            "overlap.toml",
            MINIMAL.replace("from_s = 2.5", "from_s = 0.0"),
            ":10:",
        ),
        (
            "csv.toml",
            MINIMAL.replace("road = \"ice\"", "csv = \"nope.csv\""),
            ":11:",
        ),
    ];
    for (name, text, line) in cases {
        let scen = write(dir.path(), name, &text);
        let (o, _, stderr) = run(absbench()
            .arg("run")
            .arg(&scen)
            .arg("--out")
            .arg(dir.path().join("x")));
        assert_eq!(o.status.code(), Some(2), "{name}: {stderr}");
        assert!(stderr.starts_with("error: "), "{name}: {stderr}");
        assert!(
            stderr.contains(&format!("{name}{line}")),
            "{name}: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{name}: {stderr}");
    }
}

#[test]
fn malformed_csv_names_the_csv_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    write(
        dir.path(),
        "c.csv",
        "slip,mu\n0,0\n0.1,0.9\n0.05,0.8\n1,0.7\n",
    );
    let scen = write(
        dir.path(),
        "s.toml",
        &MINIMAL.replace("road = \"ice\"", "csv = \"c.csv\""),
    );
    let (o, _, stderr) = run(absbench().arg("run").arg(&scen));
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("s.toml:11:"), "{stderr}");
    assert!(stderr.contains("c.csv:"), "{stderr}");
}

#[test]
fn missing_scenario_and_unknown_controller_exit_2() {
    let (o, _, stderr) = run(absbench().args(["run", "/nonexistent/s.toml"]));
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr.contains("/nonexistent/s.toml"), "{stderr}");
    let dir = tempfile::tempdir().unwrap();
    let scen = write(dir.path(), "s.toml", MINIMAL);
    let (o, _, stderr) = run(absbench()
        .arg("run")
        .arg(&scen)
        .args(["--controller", "magic"]));
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr.contains("unknown controller `magic`"), "{stderr}");
}

#[test]
fn compare_writes_one_table_and_overlays() {
    let dir = tempfile::tempdir().unwrap();
    let scen = write(dir.path(), "s.toml", &MINIMAL.replace("10.0", "2.0"));
    let out = dir.path().join("cmp");
    let (o, stdout, stderr) = run(absbench()
        .arg("compare")
        .arg(&scen)
        .args(["--controllers", "paper-fuzzy,none,oracle", "--out"])
        .arg(&out));
    assert!(o.status.success(), "{stderr}");
    for k in ["paper-fuzzy", "none", "oracle"] {
        assert!(stdout.contains(k), "{stdout}");
        assert!(out.join(k).join("summary.json").is_file());
    }
    let csv = fs::read_to_string(out.join("comparison.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4, "{csv}");
    assert!(out.join("comparison.md").is_file());
    assert!(out.join("comparison.json").is_file());
    assert!(out.join("overlay.png").is_file() && out.join("overlay.svg").is_file());
}

#[test]
fn paper_writes_every_test_and_a_self_contained_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("paper");
    let (o, stdout, stderr) = run(absbench()
        .arg("paper")
        .arg("--scenarios")
        .arg(repo_root().join("scenarios/paper"))
        .arg("--out")
        .arg(&out));
    assert!(o.status.success(), "{stderr}");
    for t in [
        "fig13-measured",
        "fig14-dry-wet",
        "fig15-wet-snow",
        "fig16-wet-ice",
    ] {
        assert!(stdout.contains(t), "{stdout}");
        for f in [
            "trace.csv",
            "summary.json",
            "figure.png",
            "figure.svg",
            "simulated/summary.json",
        ] {
            assert!(out.join(t).join(f).is_file(), "{t}/{f}");
        }
    }
    assert!(stdout.contains("slip p50"), "{stdout}");
    let md = fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("0.14–0.18"), "the paper's numbers are quoted");
    let html = fs::read_to_string(out.join("report.html")).unwrap();
    // The paper's four figures, and per curve test its figure and the controllers' overlay.
    assert_eq!(html.matches("<svg").count(), 4 + 2 * 4);
    assert!(!html.contains("src=\"http") && !html.contains("href=\"http"));
    // The braking-in-a-curve section, marked as not the paper's, with every controller.
    assert!(
        md.contains("## Braking in a curve (not in the paper's figures)"),
        "{md}"
    );
    for t in [
        "curve-dry-4deg",
        "curve-dry-8deg",
        "curve-wet-4deg",
        "curve-wet-8deg",
    ] {
        assert!(md.contains(&format!("### {t}")), "{t}");
        for f in [
            "trace.csv",
            "summary.json",
            "figure.png",
            "figure.svg",
            "controllers.png",
            "controllers.svg",
        ] {
            assert!(out.join("curve").join(t).join(f).is_file(), "curve/{t}/{f}");
        }
        for k in ["none", "paper-fuzzy", "bang-bang", "pi", "bosch", "oracle"] {
            assert!(md.contains(&format!("| {t} | {k} |")), "{t} {k}");
        }
        let summary = fs::read_to_string(out.join("curve").join(t).join("summary.json")).unwrap();
        assert!(summary.contains("\"side_force_kept\""), "{summary}");
    }
    let csv = fs::read_to_string(out.join("curve/summary.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 4 * 6, "{csv}");
    assert!(stdout.contains("braking in a curve"), "{stdout}");
}

#[test]
fn paper_report_names_its_build_explains_its_terms_and_points_nowhere_outside() {
    // One of the paper's tests is enough for the report's frame.
    let dir = tempfile::tempdir().unwrap();
    let scenarios = dir.path().join("scenarios");
    fs::create_dir(&scenarios).unwrap();
    fs::copy(
        repo_root().join("scenarios/paper/fig14-dry-wet.toml"),
        scenarios.join("fig14-dry-wet.toml"),
    )
    .unwrap();
    let out = dir.path().join("paper");
    let (o, _, stderr) = run(absbench()
        .arg("paper")
        .arg("--scenarios")
        .arg(&scenarios)
        .arg("--out")
        .arg(&out));
    assert!(o.status.success(), "{stderr}");
    // No `curve` folder beside the scenarios: the curve section is skipped, and says so.
    assert!(
        stderr.contains("braking-in-a-curve section is skipped"),
        "{stderr}"
    );
    let md = fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("Not run: no curve scenarios at"), "{md}");
    let html = fs::read_to_string(out.join("report.html")).unwrap();
    let head: String = md.lines().take(4).collect::<Vec<_>>().join("\n");
    assert!(
        head.contains(&format!("absbench {}", env!("CARGO_PKG_VERSION")))
            && head.contains("(commit ")
            && head.contains("run on 20"),
        "{head}"
    );
    for term in [
        "adhesion utilisation",
        "R13-H window",
        "µ/µ*",
        "road type right",
        "max slip above cut-out",
    ] {
        assert!(md.contains(&format!("| {term}")), "glossary lacks {term}");
    }
    assert!(md.contains("settle window"));
    for text in [&md, &html] {
        for bad in ["shared/", "MODEL.md", "issue", "#5"] {
            assert!(!text.contains(bad), "the report mentions `{bad}`");
        }
    }
}

#[test]
fn figures_mark_events_and_keep_plain_ticks() {
    let dir = tempfile::tempdir().unwrap();
    let text = MINIMAL
        .replace("initial_speed_mps = 27.2", "initial_speed_mps = 15.0")
        .replace(
            "from_s = 2.5\nroad = \"ice\"",
            "from_s = 1.0\nroad = \"snow\"",
        );
    let scen = write(dir.path(), "s.toml", &text);
    let out = dir.path().join("out");
    let (o, _, stderr) = run(absbench().arg("run").arg(&scen).arg("--out").arg(&out));
    assert!(o.status.success(), "{stderr}");
    let svg = fs::read_to_string(out.join("figure.svg")).unwrap();
    // The texts of the figure, trimmed.
    let texts: Vec<&str> = svg
        .split("<text")
        .skip(1)
        .filter_map(|t| t.split_once('>')?.1.split_once("</text>"))
        .map(|(body, _)| body.trim())
        .collect();
    assert!(
        texts.contains(&"µ jump → snow"),
        "the surface change is marked"
    );
    assert!(
        texts.contains(&"ABS cut-out (3 m/s)"),
        "the cut-out is marked"
    );
    assert!(
        texts
            .iter()
            .any(|t| t.starts_with("wet-to-ice (controller paper-fuzzy)")),
        "the title names the test: {texts:?}"
    );
    assert!(texts.contains(&"100"), "plain pressure ticks: {texts:?}");
    let padded: Vec<&&str> = texts
        .iter()
        .filter(|t| t.parse::<f64>().is_ok() && t.contains('.') && t.ends_with('0'))
        .collect();
    assert!(padded.is_empty(), "ticks with trailing zeros: {padded:?}");
}

#[test]
fn paper_with_a_missing_curve_folder_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let (o, _, stderr) = run(absbench()
        .arg("paper")
        .arg("--curve")
        .arg(dir.path().join("nowhere"))
        .arg("--out")
        .arg(dir.path().join("paper")));
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("nowhere"), "{stderr}");
}
