//! `absbench r13h`: the files it writes, its exit codes (0 whatever the verdicts, 1 under --strict
//! on a failed verdict, 2 for bad input) and its errors with file and line.

use crate::util::{absbench, run, write};

/// A small suite (one surface, a short k series) so that the tests stay quick in a debug build.
const SMALL: &str = "controllers = [\"oracle\", \"none\"]\nsurfaces = [\"dry-asphalt\"]\n\
                     [adhesion]\nk_steps_per_level = 12\nk_levels = 2\nzal_runs = 2\n";

#[test]
fn r13h_writes_json_and_reports_and_exits_by_verdict_only_under_strict() {
    let tmp = tempfile::tempdir().unwrap();
    let suite = write(tmp.path(), "small.toml", SMALL);
    let out = tmp.path().join("out");
    let (o, stdout, stderr) = run(absbench()
        .args(["r13h", "--suite"])
        .arg(&suite)
        .arg("--out")
        .arg(&out));
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    assert!(
        stdout.contains("oracle") && stdout.contains("none"),
        "{stdout}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("r13h.json")).unwrap()).unwrap();
    assert_eq!(json["schema_version"], 1);
    assert_eq!(json["controllers"][0]["controller"], "oracle");
    assert_eq!(json["controllers"][0]["verdict"], "pass");
    assert_eq!(json["controllers"][1]["verdict"], "fail");
    assert!(
        json["split_mu"]
            .as_str()
            .unwrap()
            .contains("does not apply to one wheel")
    );
    let t = &json["controllers"][1]["tests"][1];
    assert_eq!(t["id"], "lock/dry-asphalt/40kph");
    assert_eq!(t["verdict"], "fail");
    assert!(t["measured"].as_f64().unwrap() > t["limit"].as_f64().unwrap());
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        md.contains("| none | FAIL |") && md.contains("Split-µ"),
        "{md}"
    );
    assert!(
        md.contains("![lock-dry-asphalt-40kph](lock-dry-asphalt-40kph.png)"),
        "{md}"
    );
    assert!(out.join("k-series.png").is_file() && out.join("k-series.svg").is_file());
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(
        html.contains("<svg") && !html.contains("src="),
        "not self-contained"
    );

    // --strict: `none` fails, so 1; the oracle alone passes, so 0.
    let (o, _, stderr) = run(absbench()
        .args(["r13h", "--strict", "--suite"])
        .arg(&suite)
        .arg("--out")
        .arg(&out));
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    let (o, _, stderr) = run(absbench()
        .args(["r13h", "--strict", "--controllers", "oracle", "--suite"])
        .arg(&suite)
        .arg("--out")
        .arg(&out));
    assert_eq!(o.status.code(), Some(0), "{stderr}");
}

#[test]
fn bad_suites_and_names_exit_2_with_file_and_line() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let bad = write(
        tmp.path(),
        "bad.toml",
        "surfaces = [\"dry-asphalt\"]\n\n[lock]\nlock_duration_s = -1.0\n",
    );
    let (o, _, stderr) = run(absbench()
        .args(["r13h", "--suite"])
        .arg(&bad)
        .arg("--out")
        .arg(&out));
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("bad.toml:4: `lock_duration_s` = -1"),
        "{stderr}"
    );
    let typo = write(tmp.path(), "typo.toml", "[adhesion]\nmin_epsilonn = 0.8\n");
    let (o, _, stderr) = run(absbench()
        .args(["r13h", "--suite"])
        .arg(&typo)
        .arg("--out")
        .arg(&out));
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("typo.toml:2:") && stderr.contains("min_epsilonn"),
        "{stderr}"
    );
    let (o, _, stderr) = run(absbench()
        .args(["r13h", "--controllers", "abs9000", "--out"])
        .arg(&out));
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("unknown controller `abs9000`"), "{stderr}");
    let (o, _, stderr) = run(absbench()
        .args(["r13h", "--surfaces", "mud", "--out"])
        .arg(&out));
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("unknown surface `mud`"), "{stderr}");
    let missing = tmp.path().join("missing.toml");
    let (o, _, stderr) = run(absbench()
        .args(["r13h", "--suite"])
        .arg(&missing)
        .arg("--out")
        .arg(&out));
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("missing.toml"), "{stderr}");
}

#[test]
fn a_mu_pair_that_does_not_qualify_is_refused_with_its_ratio_and_exit_2() {
    let tmp = tempfile::tempdir().unwrap();
    let suite = write(
        tmp.path(),
        "pair.toml",
        "controllers = [\"oracle\"]\nsurfaces = [\"dry-asphalt\"]\n[adhesion]\nk_levels = 2\nk_steps_per_level = 10\n\
         [mu_jump]\nhigh = \"dry-asphalt\"\nlow = \"wet-asphalt\"\n",
    );
    let (o, _, stderr) = run(absbench()
        .args(["r13h", "--suite"])
        .arg(&suite)
        .arg("--out")
        .arg(tmp.path().join("out")));
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("pair.toml: mu_jump: the pair dry-asphalt / wet-asphalt does not qualify")
            && stderr.contains("k_H / k_L = 1.4"),
        "{stderr}"
    );
}
