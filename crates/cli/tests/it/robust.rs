//! The run commands under faults: interruption, a full disk, warnings under `--strict`, output
//! folders that are not absbench's, links at output paths, and `compare` never mixing two runs.

use std::fs;
use std::path::Path;
use std::time::{Duration, Instant};

use crate::util::{absbench, run, write};

const SCENARIO: &str = r#"schema_version = 2
name = "robust"
initial_speed_mps = 27.2
duration_s = 10.0
[controller]
kind = "paper-fuzzy"
[[surface]]
from_s = 0.0
road = "wet-asphalt"
"#;

/// `absbench run --no-plots SCENARIO --out OUT` plus `extra` options.
fn run_to(scen: &Path, out: &Path, extra: &[&str]) -> (std::process::Output, String, String) {
    run(absbench()
        .args(["run", "--no-plots"])
        .args(extra)
        .arg(scen)
        .arg("--out")
        .arg(out))
}

fn summary(dir: &Path) -> serde_json::Value {
    let text = fs::read_to_string(dir.join("summary.json")).unwrap();
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("summary.json: {e}\n{text}"))
}

/// A run that lasts: no brake demand, so the belt never stops, for an hour of simulated time
/// (over a minute of wall time even in an optimised build).
fn endless(dir: &Path) -> std::path::PathBuf {
    let text = SCENARIO.replace("duration_s = 10.0", "duration_s = 3600.0")
        + "[demand]\nconstant_bar = 0.0\n";
    write(dir, "endless.toml", &text)
}

fn interrupt(signal: &str, code: i32) {
    let dir = tempfile::tempdir().unwrap();
    let scen = endless(dir.path());
    let out = dir.path().join("out");
    let mut child = absbench()
        .args(["run", "--no-plots"])
        .arg(&scen)
        .arg("--out")
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait (bounded) until the run has written rows, then signal it.
    let start = Instant::now();
    let partial = out.join("trace.csv.partial");
    while fs::metadata(&partial).map_or(true, |m| m.len() < 100_000) {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no trace rows after 60 s"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let status = std::process::Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let start = Instant::now();
    let exit = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "did not stop on {signal}"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    assert_eq!(exit.code(), Some(code), "{signal}");
    let json = summary(&out);
    assert_eq!(json["status"], "interrupted", "{json}");
    let at_s = json["at_s"].as_f64().unwrap();
    assert!(at_s > 0.0 && at_s < 3600.0, "{json}");
    assert!(
        json["reason"].as_str().unwrap().contains("interrupted"),
        "{json}"
    );
    // The trace is complete up to the stop, under its final name, every row readable.
    let csv = fs::read_to_string(out.join("trace.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert!(rows.len() > 100, "{} rows", rows.len());
    let width = rows[0].split(',').count();
    for r in &rows[1..] {
        assert_eq!(r.split(',').count(), width, "torn row {r}");
        for v in r.split(',') {
            let _: f64 = v
                .parse()
                .unwrap_or_else(|_| panic!("bad number {v} in {r}"));
        }
    }
    let last_t: f64 = rows
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        (last_t - at_s).abs() < 0.05,
        "last row at {last_t}, stopped at {at_s}"
    );
}

#[test]
fn sigterm_mid_run_keeps_a_readable_trace_and_an_interrupted_summary() {
    interrupt("-TERM", 143);
}

#[test]
fn sigint_mid_run_exits_130_with_the_data_written() {
    interrupt("-INT", 130);
}

#[test]
fn parquet_traces_are_written_whole_with_their_footer() {
    let dir = tempfile::tempdir().unwrap();
    let scen = write(dir.path(), "s.toml", SCENARIO);
    let out = dir.path().join("out");
    let (o, _, stderr) = run_to(&scen, &out, &["--format", "parquet"]);
    assert!(o.status.success(), "{stderr}");
    let bytes = fs::read(out.join("trace.parquet")).unwrap();
    assert_eq!(&bytes[..4], b"PAR1");
    assert_eq!(&bytes[bytes.len() - 4..], b"PAR1");
    assert!(!out.join("trace.csv").exists());
    assert_eq!(summary(&out)["status"], "completed");
}

#[test]
fn a_full_disk_fails_the_run_with_its_reason_and_keeps_what_was_written() {
    // A file-size limit stands in for a full disk: absbench handles SIGXFSZ, so writes past it
    // fail with EFBIG instead of killing the process.
    let dir = tempfile::tempdir().unwrap();
    let scen = write(dir.path(), "s.toml", SCENARIO);
    let out = dir.path().join("out");
    let bin = env!("CARGO_BIN_EXE_absbench");
    let script = format!(
        "ulimit -f 200; exec '{bin}' run --no-plots '{}' --out '{}'",
        scen.display(),
        out.display()
    );
    let (o, _, stderr) = run(std::process::Command::new("sh").arg("-c").arg(&script));
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("run failed"), "{stderr}");
    assert!(stderr.to_lowercase().contains("file too large"), "{stderr}");
    let json = summary(&out);
    assert_eq!(json["status"], "failed", "{json}");
    assert!(json["reason"].as_str().unwrap().contains("trace"), "{json}");
    assert!(json["at_s"].as_f64().unwrap() > 0.0, "{json}");
    // The metrics cover every row computed, not only those that reached the disk.
    assert!(json["simulated_time_s"].as_f64().unwrap() > 3.0, "{json}");
    // What reached the disk is whole rows up to the limit, in the partial file.
    let partial = fs::read_to_string(out.join("trace.csv.partial")).unwrap();
    assert!(partial.len() > 50_000, "{}", partial.len());
}

#[test]
fn warnings_exit_1_under_strict_only() {
    let dir = tempfile::tempdir().unwrap();
    // A slow record rate and no standstill within the duration: two warnings.
    let text = SCENARIO.replace(
        "duration_s = 10.0",
        "duration_s = 1.0\nrecord_rate_hz = 5.0",
    );
    let scen = write(dir.path(), "s.toml", &text);
    let out = dir.path().join("out");
    let (o, _, stderr) = run_to(&scen, &out, &[]);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    assert!(
        stderr.contains("warning:") && stderr.contains("no standstill"),
        "{stderr}"
    );
    assert!(stderr.contains("s.toml:5:"), "{stderr}");
    let json = summary(&out);
    assert_eq!(json["warnings"].as_array().unwrap().len(), 2, "{json}");
    let (o, _, stderr) = run_to(&scen, &out, &["--strict"]);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    // A clean run passes --strict.
    let scen = write(dir.path(), "clean.toml", SCENARIO);
    let (o, _, stderr) = run(absbench()
        .args(["run", "--no-plots", "--strict"])
        .arg(&scen)
        .arg("--out")
        .arg(dir.path().join("clean")));
    assert_eq!(o.status.code(), Some(0), "{stderr}");
}

#[test]
fn a_foreign_folder_is_refused_unless_forced_and_absbench_folders_are_reused() {
    let dir = tempfile::tempdir().unwrap();
    let scen = write(dir.path(), "s.toml", SCENARIO);
    let out = dir.path().join("mine");
    fs::create_dir(&out).unwrap();
    fs::write(out.join("notes.txt"), "keep me").unwrap();
    let (o, _, stderr) = run_to(&scen, &out, &[]);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("--force"), "{stderr}");
    assert!(!out.join("trace.csv").exists());
    let (o, _, stderr) = run_to(&scen, &out, &["--force"]);
    assert!(o.status.success(), "{stderr}");
    assert_eq!(
        fs::read_to_string(out.join("notes.txt")).unwrap(),
        "keep me"
    );
    // Its own folder again: no --force needed.
    let (o, _, stderr) = run_to(&scen, &out, &[]);
    assert!(o.status.success(), "{stderr}");
    // A file where the folder should be.
    let file = dir.path().join("afile");
    fs::write(&file, "x").unwrap();
    let (o, _, stderr) = run_to(&scen, &file, &[]);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("not a folder"), "{stderr}");
    assert!(!stderr.contains("creating output folder"), "{stderr}");
}

#[test]
fn a_link_at_an_output_path_is_never_followed() {
    let dir = tempfile::tempdir().unwrap();
    let scen = write(dir.path(), "s.toml", SCENARIO);
    let out = dir.path().join("out");
    let (o, _, stderr) = run_to(&scen, &out, &[]);
    assert!(o.status.success(), "{stderr}");
    let victim = dir.path().join("victim.txt");
    fs::write(&victim, "precious").unwrap();
    fs::remove_file(out.join("summary.json")).unwrap();
    std::os::unix::fs::symlink(&victim, out.join("summary.json")).unwrap();
    std::os::unix::fs::symlink(&victim, out.join("trace.csv.partial")).unwrap();
    let (o, _, stderr) = run_to(&scen, &out, &[]);
    // The links are removed (they sit where absbench's own files were), never written through.
    assert!(o.status.success(), "{stderr}");
    assert_eq!(fs::read_to_string(&victim).unwrap(), "precious");
    for f in ["summary.json", "trace.csv"] {
        let meta = fs::symlink_metadata(out.join(f)).unwrap();
        assert!(meta.file_type().is_file(), "{f} is not a plain file");
    }
    // A link to a folder in place of the output folder itself is refused.
    let linked = dir.path().join("linked");
    std::os::unix::fs::symlink(dir.path(), &linked).unwrap();
    let (o, _, stderr) = run_to(&scen, &linked, &[]);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("symbolic link"), "{stderr}");
}

#[test]
fn compare_never_mixes_two_runs() {
    let dir = tempfile::tempdir().unwrap();
    let scen = write(dir.path(), "s.toml", SCENARIO);
    let out = dir.path().join("cmp");
    let (o, _, stderr) = run(absbench()
        .args(["compare", "--controllers", "pi,bosch"])
        .arg(&scen)
        .arg("--out")
        .arg(&out));
    assert!(o.status.success(), "{stderr}");
    assert!(out.join("bosch/summary.json").exists());
    let (o, _, stderr) = run(absbench()
        .args(["compare", "--controllers", "pi,oracle"])
        .arg(&scen)
        .arg("--out")
        .arg(&out));
    assert!(o.status.success(), "{stderr}");
    assert!(
        !out.join("bosch").exists(),
        "the previous run's controller is left over"
    );
    assert!(out.join("oracle/summary.json").exists());
    let table = fs::read_to_string(out.join("comparison.csv")).unwrap();
    assert!(!table.contains("bosch"), "{table}");
}

#[test]
fn controller_faults_are_warnings_with_their_kinds_and_fail_strict() {
    // A user pressure block with one rule (large negative error → zero): for any other error no
    // rule fires, and the controller says so.
    let dir = tempfile::tempdir().unwrap();
    let shipped =
        fs::read_to_string(crate::util::repo_root().join("crates/control/fis/pressure.fis"))
            .unwrap();
    let rules_at = shipped.find("[Rules]").unwrap();
    let one_rule =
        shipped[..rules_at].replace("NumRules=9", "NumRules=1") + "[Rules]\n1 0, 1 (1) : 1\n";
    write(dir.path(), "one-rule.fis", &one_rule);
    let text = SCENARIO.replace(
        "kind = \"paper-fuzzy\"",
        "kind = \"paper-fuzzy\"\npressure_fis = \"one-rule.fis\"",
    );
    let scen = write(dir.path(), "s.toml", &text);
    let out = dir.path().join("out");
    let (o, _, stderr) = run_to(&scen, &out, &["--strict"]);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("controller faults"), "{stderr}");
    assert!(stderr.contains("fuzzy-no-rule-fired"), "{stderr}");
    let json = summary(&out);
    assert!(json["fault_time_s"].as_f64().unwrap() > 0.0, "{json}");
    assert!(
        json["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|w| w.as_str().unwrap().contains("fuzzy-no-rule-fired")),
        "{json}"
    );
}
