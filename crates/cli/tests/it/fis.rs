//! Tests of `absbench fis`: eval (file and stdin, --points), check, surface, bench, and the
//! malformed-input cases (exit code 2, a message naming the file and line, never a panic).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Stdio;

use crate::util::{absbench, repo_root, run};

fn fixture(stem: &str) -> PathBuf {
    repo_root()
        .join("fixtures/fis/conformance")
        .join(format!("{stem}.fis"))
}

fn numbers(text: &str) -> Vec<Vec<f64>> {
    text.lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| l.split_whitespace().map(|v| v.parse().unwrap()).collect())
        .collect()
}

fn assert_close(got: &[Vec<f64>], want: &[Vec<f64>], what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: rows");
    for (g, w) in got.iter().zip(want) {
        assert_eq!(g.len(), w.len(), "{what}: columns");
        for (a, b) in g.iter().zip(w) {
            assert!(
                (a - b).abs() <= 1e-12 * b.abs().max(1.0),
                "{what}: {a} vs {b}"
            );
        }
    }
}

fn stdin_run(args: &[&str], input: &str) -> (std::process::ExitStatus, String, String) {
    let mut child = absbench()
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    (
        out.status,
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

#[test]
fn eval_matches_the_fixtures_from_a_file_and_from_stdin() {
    for stem in [
        "allmf_centroid",
        "sugeno_wtaver",
        "prod_probor_sum_bisector",
        "no_rule_fired",
    ] {
        let dir = repo_root().join("fixtures/fis/conformance");
        let inputs = dir.join(format!("{stem}.inputs.tsv"));
        let want =
            numbers(&std::fs::read_to_string(dir.join(format!("{stem}.expected.tsv"))).unwrap());
        let (out, stdout, stderr) = run(absbench()
            .args(["fis", "eval"])
            .arg(fixture(stem))
            .arg("--input")
            .arg(&inputs));
        assert!(out.status.success(), "{stderr}");
        assert_close(&numbers(&stdout), &want, stem);
        let text = std::fs::read_to_string(&inputs)
            .unwrap()
            .replace('\t', ", ");
        let (status, stdout2, stderr) =
            stdin_run(&["fis", "eval", fixture(stem).to_str().unwrap()], &text);
        assert!(status.success(), "{stderr}");
        assert_eq!(stdout2, stdout, "{stem}: stdin and file give the same text");
    }
}

#[test]
fn eval_with_points_matches_the_pinned_fixture() {
    let dir = repo_root().join("fixtures/fis/conformance");
    let want = numbers(
        &std::fs::read_to_string(dir.join("paper_pressure.points51.expected.tsv")).unwrap(),
    );
    let (out, stdout, stderr) = run(absbench()
        .args(["fis", "eval"])
        .arg(fixture("paper_pressure"))
        .args(["--points", "51", "--input"])
        .arg(dir.join("paper_pressure.inputs.tsv")));
    assert!(out.status.success(), "{stderr}");
    assert_close(&numbers(&stdout), &want, "points 51");
}

#[test]
fn eval_output_format() {
    let (status, stdout, stderr) = stdin_run(
        &["fis", "eval", fixture("no_rule_fired").to_str().unwrap()],
        "# header comment\n5 5   # nothing fires\n\n3,3\n",
    );
    assert!(status.success(), "{stderr}");
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(
        lines[0], "2\t15",
        "midpoints print as shortest round-trip numbers"
    );
    assert_eq!(lines.len(), 2);
    let v: Vec<f64> = lines[1].split('\t').map(|x| x.parse().unwrap()).collect();
    assert_eq!(v.len(), 2);
}

#[test]
fn check_prints_a_summary() {
    let (out, stdout, stderr) = run(absbench()
        .args(["fis", "check"])
        .arg(fixture("allmf_centroid")));
    assert!(out.status.success(), "{stderr}");
    for needle in [
        "ok",
        "inputs: 3",
        "outputs: 1",
        "rules: 10",
        "terms: 22",
        "gauss2mf",
        "'o_pi' pimf [18 20 22 26]",
    ] {
        assert!(stdout.contains(needle), "missing {needle:?} in\n{stdout}");
    }
}

#[test]
fn surface_writes_picture_and_csv() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["s.png", "s.svg"] {
        let out = dir.path().join(name);
        let (o, _, stderr) = run(absbench()
            .args(["fis", "surface"])
            .arg(repo_root().join("crates/control/fis/pressure.fis"))
            .arg("--out")
            .arg(&out)
            .args(["--grid", "12"]));
        assert!(o.status.success(), "{stderr}");
        assert!(std::fs::metadata(&out).unwrap().len() > 1000);
        let csv = std::fs::read_to_string(out.with_extension("csv")).unwrap();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], "error,derror,pressure");
        assert_eq!(lines.len(), 1 + 12 * 12);
        assert!(lines[1].starts_with("-1,-1,"));
    }
    let (o, _, stderr) = run(absbench()
        .args(["fis", "surface"])
        .arg(fixture("allmf_centroid"))
        .arg("--out")
        .arg(dir.path().join("x.jpg")));
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr.contains(".png or .svg"), "{stderr}");
}

#[test]
fn bench_reports_a_rate() {
    let (out, stdout, stderr) = run(absbench()
        .args(["fis", "bench"])
        .arg(fixture("bench_35rules"))
        .args(["--evals", "20000"]));
    assert!(out.status.success(), "{stderr}");
    assert!(
        stdout.contains("evals/s") && stdout.contains("20000 evals"),
        "{stdout}"
    );
}

/// The malformed cases: exit code 2, `error: FILE: line N: …`, no panic.
#[test]
fn malformed_files_exit_2_naming_file_and_line() {
    let good =
        std::fs::read_to_string(repo_root().join("crates/control/fis/road_type.fis")).unwrap();
    let cases: Vec<(&str, String, usize, &str)> = vec![
        (
            "missing_section",
            format!(
                "{}{}",
                &good[..good.find("[Input2]").unwrap()],
                &good[good.find("[Output1]").unwrap()..]
            ),
            5,
            "NumInputs=2 but section [Input2] is missing",
        ),
        ("counts", good.replace("NumMFs=3", "NumMFs=4"), 26, "no MF4"),
        (
            "unknown_mf",
            good.replace("'trimf',[0.05", "'tri',[0.05"),
            19,
            "unknown membership function 'tri'",
        ),
        (
            "unknown_method",
            good.replace("ImpMethod='min'", "ImpMethod='lukasiewicz'"),
            10,
            "unknown ImpMethod",
        ),
        (
            "params",
            good.replace("[0.02 0.2 0.8]", "[0.02 0.2]"),
            28,
            "trimf takes 3 parameters, got 2",
        ),
        (
            "missing_term",
            good.replace("4 3, 4 (1) : 1", "4 4, 4 (1) : 1"),
            49,
            "which has 3 terms",
        ),
        (
            "range",
            good.replace("Range=[0 1.5]", "Range=[1.5 0]"),
            16,
            "min > max",
        ),
        (
            "non_numeric",
            good.replace("NumRules=9", "NumRules=nine"),
            7,
            "'nine' is not a number",
        ),
        ("empty", String::new(), 1, "empty file"),
    ];
    let dir = tempfile::tempdir().unwrap();
    for (name, text, line, needle) in cases {
        let path = dir.path().join(format!("{name}.fis"));
        std::fs::write(&path, text).unwrap();
        for sub in ["check", "eval"] {
            let mut cmd = absbench();
            cmd.args(["fis", sub]).arg(&path).stdin(Stdio::null());
            let (out, _, stderr) = run(&mut cmd);
            assert_eq!(out.status.code(), Some(2), "{name} {sub}: {stderr}");
            let want = format!("error: {}: line {line}: ", path.display());
            assert!(
                stderr.starts_with(&want),
                "{name} {sub}: {stderr:?} should start with {want:?}"
            );
            assert!(stderr.contains(needle), "{name} {sub}: {stderr}");
            assert!(!stderr.contains("panicked"), "{stderr}");
        }
    }
    let bin = dir.path().join("binary.fis");
    std::fs::write(&bin, [0x7f, b'E', b'L', b'F', 0, 0, 0xff, 0xfe]).unwrap();
    let (out, _, stderr) = run(absbench().args(["fis", "check"]).arg(&bin));
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr.contains("line 1: not a text file"), "{stderr}");
    let (out, _, stderr) = run(absbench()
        .args(["fis", "check"])
        .arg(dir.path().join("nope.fis")));
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr.contains("nope.fis: cannot read file"), "{stderr}");
}

#[test]
fn wrong_number_of_values_in_a_row() {
    let f = repo_root().join("crates/control/fis/road_type.fis");
    let (status, _, stderr) = stdin_run(&["fis", "eval", f.to_str().unwrap()], "0.5 0.5\n\n0.5\n");
    assert_eq!(status.code(), Some(2));
    assert!(
        stderr.contains("error: <stdin>: line 3: expected 2 values"),
        "{stderr}"
    );
    let dir = tempfile::tempdir().unwrap();
    let rows: &Path = &dir.path().join("rows.txt");
    std::fs::write(rows, "0.1,0.2\n0.1 0.2 0.3\n").unwrap();
    let (out, _, stderr) = run(absbench()
        .args(["fis", "eval"])
        .arg(&f)
        .arg("--input")
        .arg(rows));
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr.contains(&format!("{}: line 2: expected 2 values", rows.display())),
        "{stderr}"
    );
    let (status, _, stderr) = stdin_run(&["fis", "eval", f.to_str().unwrap()], "0.1 zero\n");
    assert_eq!(status.code(), Some(2));
    assert!(
        stderr.contains("<stdin>: line 1: 'zero' is not a number"),
        "{stderr}"
    );
}

fn pressure_fis() -> PathBuf {
    repo_root().join("crates/control/fis/pressure.fis")
}

#[test]
fn eval_values_rows_on_the_command_line() {
    let f = pressure_fis();
    // The same three rows from a file, from repeated --values, and from one `;`-separated value.
    let dir = tempfile::tempdir().unwrap();
    let rows = dir.path().join("rows.txt");
    std::fs::write(&rows, "0.05 0.01\n-0.05 0.01\n0 0\n").unwrap();
    let mut outs = Vec::new();
    for args in [
        vec!["--input-file", rows.to_str().unwrap()],
        vec!["--input", rows.to_str().unwrap()],
        vec![
            "--values",
            "0.05 0.01",
            "--values",
            "-0.05,0.01",
            "--values",
            "0 0",
        ],
        vec!["--values", "0.05 0.01; -0.05, 0.01;0 0;"],
    ] {
        let (out, stdout, stderr) = run(absbench().args(["fis", "eval"]).arg(&f).args(&args));
        assert!(out.status.success(), "{args:?}: {stderr}");
        assert!(stderr.is_empty(), "{args:?}: no warning expected: {stderr}");
        assert_eq!(stdout.lines().count(), 3, "{args:?}: {stdout}");
        outs.push(stdout);
    }
    assert!(outs.iter().all(|o| *o == outs[0]), "{outs:?}");
    // Bad rows name the row.
    let (out, _, stderr) = run(absbench()
        .args(["fis", "eval"])
        .arg(&f)
        .args(["--values", "0 0; 0.1"]));
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr.contains("--values row 2: expected 2 values"),
        "{stderr}"
    );
    let (out, _, stderr) = run(absbench()
        .args(["fis", "eval"])
        .arg(&f)
        .args(["--values", "0 zero"]));
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr.contains("--values row 1 ('0 zero'): 'zero' is not a number"),
        "{stderr}"
    );
    // Rows come from one place only.
    let (out, _, stderr) = run(absbench()
        .args(["fis", "eval"])
        .arg(&f)
        .args(["--values", "0 0", "--input-file"])
        .arg(&rows));
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("cannot be used with"), "{stderr}");
}

#[test]
fn eval_warns_like_evalfis_and_evaluates_as_it_is() {
    let f = pressure_fis();
    let (out, stdout, stderr) = run(absbench()
        .args(["fis", "eval"])
        .arg(&f)
        .args(["--values", "-1.5 0.5; nan 0; 0.3 0"]));
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains(
            "warning: --values row 1: input 1 'error' = -1.5 is outside its range [-1 0.3]"
        ),
        "{stderr}"
    );
    assert!(
        stderr.contains("warning: --values row 2: input 1 'error' is NaN"),
        "{stderr}"
    );
    assert!(!stderr.contains("row 3"), "in range, no warning: {stderr}");
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines[1], "NaN");
    // Not clamped: the same number as the library gives for the value itself.
    let fis = absbench_fuzzy::Fis::from_path(&f).unwrap();
    let want = fmt(fis.eval(&[-1.5, 0.5])[0]);
    assert_eq!(lines[0], want);
    // No rule fired: the warning, and the midpoint (the rows of a file name their line).
    let (status, stdout, stderr) = stdin_run(
        &["fis", "eval", fixture("no_rule_fired").to_str().unwrap()],
        "3 3\n5 5\n",
    );
    assert!(status.success(), "{stderr}");
    assert_eq!(stdout.lines().nth(1), Some("2\t15"));
    assert!(
        stderr.contains("warning: <stdin>: line 2: no rule fired"),
        "{stderr}"
    );
    assert!(!stderr.contains("line 1"), "{stderr}");
    // Many warnings: the first 20, then a count.
    let rows = "9 9\n".repeat(30);
    let (status, _, stderr) = stdin_run(&["fis", "eval", f.to_str().unwrap()], &rows);
    assert!(status.success(), "{stderr}");
    assert_eq!(
        stderr
            .lines()
            .filter(|l| l.starts_with("warning: <stdin>"))
            .count(),
        20
    );
    assert!(
        stderr.contains("more warnings not shown (90 in all)"),
        "{stderr}"
    );
}

/// Round-trip text of a number, as `fis eval` prints it.
fn fmt(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && a.is_finite() && !(1e-5..1e16).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

#[test]
fn a_missing_file_names_the_os_error_once() {
    let dir = tempfile::tempdir().unwrap();
    let nope = dir.path().join("nope.fis");
    let png = dir.path().join("s.png");
    for args in [
        vec!["eval", nope.to_str().unwrap(), "--values", "0 0"],
        vec!["check", nope.to_str().unwrap()],
        vec![
            "surface",
            nope.to_str().unwrap(),
            "--out",
            png.to_str().unwrap(),
        ],
        vec!["bench", nope.to_str().unwrap()],
    ] {
        let (out, _, stderr) = run(absbench().arg("fis").args(&args).stdin(Stdio::null()));
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert_eq!(
            stderr.matches("No such file").count(),
            1,
            "{args:?}: {stderr}"
        );
        assert!(stderr.contains("nope.fis: cannot read file"), "{stderr}");
    }
    let rows = dir.path().join("rows.txt");
    let (out, _, stderr) = run(absbench()
        .args(["fis", "eval"])
        .arg(pressure_fis())
        .arg("--input-file")
        .arg(&rows));
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(stderr.matches("No such file").count(), 1, "{stderr}");
    assert!(stderr.contains("rows.txt: cannot open"), "{stderr}");
}

#[test]
fn surface_names_every_path_when_the_folder_is_missing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("no/such/dir/s.png");
    let (o, _, stderr) = run(absbench()
        .args(["fis", "surface"])
        .arg(pressure_fis())
        .arg("--out")
        .arg(&out));
    assert_eq!(o.status.code(), Some(2));
    for p in [
        out.clone(),
        out.with_extension("csv"),
        out.parent().unwrap().into(),
    ] {
        assert!(
            stderr.contains(&p.display().to_string()),
            "{} not named in {stderr}",
            p.display()
        );
    }
    assert!(stderr.contains("does not exist"), "{stderr}");
    assert!(!dir.path().join("no").exists());
}

#[test]
fn surface_labels_the_axes_with_names_and_units() {
    let text = std::fs::read_to_string(pressure_fis())
        .unwrap()
        .replace("Name='error'", "Name='belt_speed_mps'")
        .replace("Name='pressure'\nRange", "Name='command_bar'\nRange");
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("units.fis");
    std::fs::write(&f, text).unwrap();
    let out = dir.path().join("s.svg");
    let (o, _, stderr) = run(absbench()
        .args(["fis", "surface"])
        .arg(&f)
        .arg("--out")
        .arg(&out)
        .args(["--grid", "6"]));
    assert!(o.status.success(), "{stderr}");
    // The SVG backend writes each text on a line of its own.
    let svg = std::fs::read_to_string(&out).unwrap();
    // Axis titles: the names, with the unit their suffix stands for; the output on the vertical
    // axis and on the colour bar.
    assert!(svg.contains("\nbelt_speed_mps [m/s]\n"), "x axis title");
    assert!(svg.contains("\nderror\n"), "z axis title: the name alone");
    assert_eq!(
        svg.matches("\ncommand_bar [bar]\n").count(),
        2,
        "vertical axis and colour bar"
    );
}
