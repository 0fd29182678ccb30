//! `absbench sweep run|merge|plot`: bad input before any run, shards and merge, resume after
//! SIGINT, failed runs as rows, CSV and Parquet output, plots.

use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

use absbench_sweep::Value;
use absbench_sweep::parts;

use crate::util::{absbench, run, write};

const BASE: &str = r#"
name = "sweep-test"
initial_speed_mps = 8.0
duration_s = 1.5
seed = 3
[controller]
kind = "paper-fuzzy"
[[surface]]
from_s = 0.0
road = "wet-asphalt"
[[surface]]
from_s = 0.5
road = "snow"
[[surface]]
from_s = 1.0
road = "ice"
"#;

fn setup(spec: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "base.toml", BASE);
    let spec = write(dir.path(), "spec.toml", spec);
    (dir, spec)
}

fn rows(dir: &Path) -> Vec<Vec<Value>> {
    parts::read_rows(dir).unwrap().1
}

const SMALL: &str = r#"
scenario = "base.toml"
seed = 5
[[axis]]
path = "controller.kind"
values = ["paper-fuzzy", "pi"]
[[axis]]
path = "initial_speed_mps"
from = 6.0
to = 8.0
step = 1.0
[[axis]]
path = "surface[1].from_s"
draws = 2
low = 0.2
high = 0.8
[kind.pi]
slip_ref = 0.12
"#;

#[test]
fn unknown_key_is_an_error_before_any_run_naming_axis_and_key() {
    let (dir, spec) = setup(
        "scenario = \"base.toml\"\n[[axis]]\npath = \"initial_speed_mps\"\nvalues = [5.0]\n\
         [[axis]]\npath = \"bench.normal_loadd_n\"\nvalues = [3000.0]\n",
    );
    let out = dir.path().join("out");
    let (o, _, err) = run(absbench()
        .args(["sweep", "run"])
        .arg(&spec)
        .arg("--out")
        .arg(&out));
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("spec.toml:5:"), "{err}");
    assert!(err.contains("axis 1 `bench.normal_loadd_n`"), "{err}");
    assert!(err.contains("normal_loadd_n"), "{err}");
    assert!(!out.exists(), "nothing may be written before the runs");
}

#[test]
fn wrong_type_and_bad_index_name_the_axis() {
    let (dir, spec) = setup(
        "scenario = \"base.toml\"\n[[axis]]\npath = \"initial_speed_mps\"\nvalues = [\"fast\"]\n",
    );
    let out = dir.path().join("out");
    let (o, _, err) = run(absbench()
        .args(["sweep", "run"])
        .arg(&spec)
        .arg("--out")
        .arg(&out));
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("axis 0 `initial_speed_mps` = fast"), "{err}");
    let spec = write(
        dir.path(),
        "spec2.toml",
        "scenario = \"base.toml\"\n[[axis]]\npath = \"surface[3].from_s\"\nvalues = [1.0]\n",
    );
    let (o, _, err) = run(absbench()
        .args(["sweep", "run"])
        .arg(&spec)
        .arg("--out")
        .arg(&out));
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("surface[3].from_s"), "{err}");
    assert!(err.contains("index 3 is out of range"), "{err}");
    let spec = write(
        dir.path(),
        "spec3.toml",
        "scenario = \"base.toml\"\n[[axis]]\npath = \"seed\"\nfrom = 1\nto = 10\nstep = 2\n",
    );
    let (o, _, err) = run(absbench()
        .args(["sweep", "run"])
        .arg(&spec)
        .arg("--out")
        .arg(&out));
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("spec3.toml:2: axis 0 `seed`: `to` = 10"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn too_many_runs_are_refused_with_the_count() {
    let (dir, spec) = setup(
        "scenario = \"base.toml\"\n[[axis]]\npath = \"seed\"\nfrom = 0\nto = 1000\nstep = 1\n\
         [[axis]]\npath = \"initial_speed_mps\"\nfrom = 5.0\nto = 15.0\nstep = 0.01\n",
    );
    let out = dir.path().join("out");
    let (o, _, err) = run(absbench()
        .args(["sweep", "run"])
        .arg(&spec)
        .arg("--out")
        .arg(&out));
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("1002001 runs"), "{err}");
    assert!(err.contains("--yes"), "{err}");
    assert!(!out.exists());
}

#[test]
fn shards_merge_to_the_unsharded_rows() {
    let (dir, spec) = setup(SMALL);
    let whole = dir.path().join("whole");
    let (o, _, err) = run(absbench()
        .args(["sweep", "run", "--quiet"])
        .arg(&spec)
        .arg("--out")
        .arg(&whole));
    assert!(o.status.success(), "{err}");
    let all = rows(&whole);
    assert_eq!(all.len(), 12);
    let mut shards = Vec::new();
    for i in 1..=3 {
        let d = dir.path().join(format!("shard{i}"));
        let (o, _, err) = run(absbench()
            .args(["sweep", "run", "--quiet", "--threads", "1", "--shard"])
            .arg(format!("{i}/3"))
            .arg(&spec)
            .arg("--out")
            .arg(&d));
        assert!(o.status.success(), "{err}");
        let r = rows(&d);
        assert_eq!(r.len(), 4);
        for row in &r {
            let Value::Int(k) = row[0] else { panic!() };
            assert_eq!(k % 3, i - 1);
            assert_eq!(*row, all[k as usize], "shard row {k} differs");
        }
        shards.push(d);
    }
    let merged = dir.path().join("merged");
    let (o, _, err) = run(absbench()
        .args(["sweep", "merge"])
        .args(&shards)
        .arg("--out")
        .arg(&merged));
    assert!(o.status.success(), "{err}");
    assert_eq!(rows(&merged), all);
    // A shard of another sweep is refused.
    let other = write(
        dir.path(),
        "other.toml",
        &SMALL.replace("seed = 5", "seed = 6"),
    );
    let d = dir.path().join("other");
    let (o, _, err) = run(absbench()
        .args(["sweep", "run", "--quiet"])
        .arg(&other)
        .arg("--out")
        .arg(&d));
    assert!(o.status.success(), "{err}");
    let (o, _, err) = run(absbench()
        .args(["sweep", "merge"])
        .arg(&shards[0])
        .arg(&d)
        .arg("--out")
        .arg(dir.path().join("bad")));
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("another sweep"), "{err}");
    // A bad shard.
    let (o, _, err) = run(absbench()
        .args(["sweep", "run", "--shard", "4/3"])
        .arg(&spec)
        .arg("--out")
        .arg(dir.path().join("x")));
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--shard 4/3"), "{err}");
}

#[test]
fn resume_after_sigint_gives_the_rows_of_one_uninterrupted_run() {
    let spec_text = "scenario = \"base.toml\"\n[[axis]]\npath = \"seed\"\nfrom = 1\nto = 120\nstep = 1\n\
                     [[axis]]\npath = \"initial_speed_mps\"\nvalues = [6.0, 8.0]\n";
    let (dir, spec) = setup(spec_text);
    let out = dir.path().join("out");
    let child = absbench()
        .args(["sweep", "run", "--quiet", "--threads", "1", "--chunk", "4"])
        .arg(&spec)
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while parts::part_files(&out).map_or(0, |p| p.len()) < 2 {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no parts written"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let status = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let output = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(130), "{err}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "interrupted");
    let partial = rows(&out).len();
    assert!((8..240).contains(&partial), "{partial} rows");
    // Without --resume the folder is refused.
    let (o, _, err) = run(absbench()
        .args(["sweep", "run"])
        .arg(&spec)
        .arg("--out")
        .arg(&out));
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--resume"), "{err}");
    let (o, _, err) = run(absbench()
        .args(["sweep", "run", "--quiet", "--resume"])
        .arg(&spec)
        .arg("--out")
        .arg(&out));
    assert!(o.status.success(), "{err}");
    assert!(err.contains(&format!("{partial} skipped")), "{err}");
    let whole = dir.path().join("whole");
    let (o, _, err) = run(absbench()
        .args(["sweep", "run", "--quiet"])
        .arg(&spec)
        .arg("--out")
        .arg(&whole));
    assert!(o.status.success(), "{err}");
    let resumed = rows(&out);
    assert_eq!(resumed.len(), 240);
    assert_eq!(resumed, rows(&whole));
}

#[test]
fn a_failed_run_is_a_row_with_its_error_and_csv_and_parquet_are_readable() {
    // Each value is valid alone on the base; (0.9, 0.6) puts the surfaces out of order.
    let (dir, spec) = setup(
        "scenario = \"base.toml\"\n[[axis]]\npath = \"surface[1].from_s\"\nvalues = [0.3, 0.9]\n\
         [[axis]]\npath = \"surface[2].from_s\"\nvalues = [1.2, 0.6]\n",
    );
    let out = dir.path().join("out");
    let (o, _, err) = run(absbench()
        .args(["sweep", "run", "--quiet", "--csv", "--traces"])
        .arg(&spec)
        .arg("--out")
        .arg(&out));
    assert!(o.status.success(), "{err}");
    assert!(err.contains("(1 failed"), "{err}");
    let (names, r) = parts::read_rows(&out).unwrap();
    let status = names.iter().position(|n| n == "status").unwrap();
    let error = names.iter().position(|n| n == "error").unwrap();
    let eps = names
        .iter()
        .position(|n| n == "adhesion_utilization")
        .unwrap();
    assert_eq!(r.len(), 4);
    assert_eq!(r[3][status], Value::Str("failed".into()));
    let Value::Str(msg) = &r[3][error] else {
        panic!("{:?}", r[3])
    };
    assert!(msg.contains("invalid scenario"), "{msg}");
    assert_eq!(r[3][eps], Value::Null);
    assert_eq!(r[0][status], Value::Str("completed".into()));
    assert!(r[0][eps].as_f64().is_some());
    // The CSV part: a header and one line per run, the same run indices.
    let csv: Vec<PathBuf> = std::fs::read_dir(out.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "csv"))
        .collect();
    assert_eq!(csv.len(), 1);
    let text = std::fs::read_to_string(&csv[0]).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[0].starts_with("run_index,surface[1].from_s,surface[2].from_s,status,error,"));
    assert_eq!(lines.len(), 5);
    assert!(lines[4].starts_with("3,0.9,0.6,failed,"), "{}", lines[4]);
    // Traces of the runs that ran.
    assert!(out.join("traces/run-000000000000.csv").exists());
    // Plots and the summary with the worst cases.
    let (o, _, err) = run(absbench().args(["sweep", "plot"]).arg(&out).args([
        "--x",
        "surface[1].from_s",
        "--y",
        "surface[2].from_s",
    ]));
    assert!(o.status.success(), "{err}");
    let md = std::fs::read_to_string(out.join("plots/summary.md")).unwrap();
    assert!(md.contains("## Worst 3 runs"), "{md}");
    assert!(md.contains("surface[2].from_s = 1.2"), "{md}");
    assert!(md.contains("## Failed runs (1)"), "{md}");
    for ext in ["png", "svg"] {
        assert!(
            out.join(format!("plots/heatmap-adhesion_utilization.{ext}"))
                .exists()
        );
    }
    let (o, _, err) = run(absbench()
        .args(["sweep", "plot"])
        .arg(&out)
        .args(["--metric", "nope"]));
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("no column `nope`"), "{err}");
}
