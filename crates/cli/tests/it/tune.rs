//! `absbench tune` end to end on a tiny problem, its bad-input errors, and `fuzzy-tuned` runs.

use super::util::{absbench, repo_root, run, write};

const SHORT: &str = r#"schema_version = 2
name = "tiny"
initial_speed_mps = 12.0
duration_s = 1.5
seed = 3

[controller]
kind = "paper-fuzzy"

[[surface]]
from_s = 0.0
road = "wet-asphalt"
"#;

#[test]
fn tune_writes_a_fis_pair_that_reads_back() {
    let d = tempfile::tempdir().unwrap();
    write(d.path(), "short.toml", SHORT);
    let spec = write(
        d.path(),
        "spec.toml",
        "seed = 1\ntrain = [\"short.toml\"]\ntest = [\"short.toml\"]\ntune = [\"road.road\", \"pressure.pressure\"]\n\
         [optimiser]\ngenerations = 3\npopulation = 4\n",
    );
    let out = d.path().join("out");
    let (o, stdout, stderr) = run(absbench()
        .arg("tune")
        .arg(&spec)
        .arg("--out")
        .arg(&out)
        .arg("--generations")
        .arg("2"));
    assert!(o.status.success(), "{stdout}\n{stderr}");
    assert!(stdout.contains("test:"), "{stdout}");
    for f in [
        "road_type_tuned.fis",
        "pressure_tuned.fis",
        "convergence.png",
        "convergence.svg",
        "convergence.csv",
        "report.md",
        "summary.json",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    for f in ["road_type_tuned.fis", "pressure_tuned.fis"] {
        absbench_fuzzy::Fis::from_path(&out.join(f)).unwrap();
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "completed");
    assert_eq!(summary["generations_run"], 2);
    let csv = std::fs::read_to_string(out.join("convergence.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("Held-out test set") && report.contains("ε oracle"),
        "{report}"
    );
    // The tuned pair runs as a user's files of the paper controller.
    let sc = SHORT.replace(
        "kind = \"paper-fuzzy\"",
        &format!(
            "kind = \"fuzzy-tuned\"\nroad_fis = \"{}\"\npressure_fis = \"{}\"",
            out.join("road_type_tuned.fis").display(),
            out.join("pressure_tuned.fis").display()
        ),
    );
    let sc = write(d.path(), "with-tuned.toml", &sc);
    let (o, stdout, stderr) = run(absbench()
        .arg("run")
        .arg(&sc)
        .arg("--out")
        .arg(d.path().join("run")));
    assert!(o.status.success(), "{stdout}\n{stderr}");
}

#[test]
fn bad_spec_exits_2_naming_the_line() {
    let d = tempfile::tempdir().unwrap();
    write(d.path(), "short.toml", SHORT);
    let spec = write(
        d.path(),
        "spec.toml",
        "train = [\"short.toml\"]\ntest = [\"short.toml\"]\n[optimiser]\ngenerations = 0\n",
    );
    let (o, _, stderr) = run(absbench()
        .arg("tune")
        .arg(&spec)
        .arg("--out")
        .arg(d.path().join("out")));
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("spec.toml:4:") && stderr.contains("generations"),
        "{stderr}"
    );
    // Nothing was started: no output folder.
    assert!(!d.path().join("out").exists());
    let (o, _, stderr) = run(absbench()
        .arg("tune")
        .arg(d.path().join("absent.toml"))
        .arg("--out")
        .arg(d.path().join("out")));
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("absent.toml"), "{stderr}");
}

#[test]
fn shipped_spec_reads() {
    // The shipped spec and all its scenarios read (the full run is the README's command).
    let spec = repo_root().join("scenarios/tune/paper-fuzzy.toml");
    let s = absbench_tune::TuneSpec::from_path(&spec).unwrap();
    assert_eq!(s.train.len(), 9);
    assert_eq!(s.test.len(), 6);
}

#[test]
fn fuzzy_tuned_kind_runs() {
    let d = tempfile::tempdir().unwrap();
    let sc = write(
        d.path(),
        "t.toml",
        &SHORT.replace("paper-fuzzy", "fuzzy-tuned"),
    );
    let out = d.path().join("out");
    let (o, stdout, stderr) = run(absbench().arg("run").arg(&sc).arg("--out").arg(&out));
    assert!(o.status.success(), "{stdout}\n{stderr}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["controller"], "fuzzy-tuned");
}

#[test]
fn sigint_stops_after_the_generation_and_writes_the_best_so_far() {
    let d = tempfile::tempdir().unwrap();
    write(d.path(), "short.toml", SHORT);
    let spec = write(
        d.path(),
        "spec.toml",
        "train = [\"short.toml\"]\ntest = [\"short.toml\"]\ntune = [\"road.road\"]\n\
         [optimiser]\ngenerations = 10000\npopulation = 4\n",
    );
    let out = d.path().join("out");
    let mut child = absbench()
        .arg("tune")
        .arg(&spec)
        .arg("--out")
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Wait until the run has started (summary.json says `running`).
    let started = std::time::Instant::now();
    while !out.join("summary.json").is_file() {
        assert!(started.elapsed().as_secs() < 60, "tune never started");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    let kill = std::process::Command::new("kill")
        .arg("-INT")
        .arg(child.id().to_string())
        .status()
        .unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "interrupted");
    assert!(
        summary["reason"].as_str().unwrap().contains("SIGINT"),
        "{summary}"
    );
    assert!(summary["at_s"].as_f64().unwrap() > 0.0);
    let n = summary["generations_run"].as_u64().unwrap();
    assert!((1..10000).contains(&n), "{n}");
    absbench_fuzzy::Fis::from_path(&out.join("road_type_tuned.fis")).unwrap();
}
