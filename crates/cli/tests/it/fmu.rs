//! `absbench fmu export`: the errors (exit 2, naming the flag or the file) and the zip's layout.
//! The layout tests pack a stand-in library file (packing only copies its bytes); the fmpy tests
//! (scripts/test-fmu) load the real one.

use std::io::Read as _;
use std::path::{Path, PathBuf};

use crate::util::{absbench, repo_root, run, write};

fn fig14() -> PathBuf {
    repo_root().join("scenarios/paper/fig14-dry-wet.toml")
}

/// A stand-in for the shared library.
fn fake_library(dir: &Path, name: &str) -> PathBuf {
    write(dir, name, "\x7fELF stand-in")
}

fn export(args: &[&str]) -> (Option<i32>, String, String) {
    let (out, stdout, stderr) = run(absbench().arg("fmu").arg("export").args(args));
    (out.status.code(), stdout, stderr)
}

/// The archive's member names and the text of the members named in `read`.
fn members(fmu: &Path, read: &[&str]) -> (Vec<String>, Vec<String>) {
    let mut z = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let names: Vec<String> = (0..z.len())
        .map(|i| z.by_index(i).unwrap().name().unwrap().into_owned())
        .collect();
    let texts = read
        .iter()
        .map(|n| {
            let mut s = String::new();
            z.by_name(n)
                .unwrap_or_else(|e| panic!("{n}: {e} in {names:?}"))
                .read_to_string(&mut s)
                .unwrap();
            s
        })
        .collect();
    (names, texts)
}

#[test]
fn controller_fmu_layout_fmi2_and_3() {
    let dir = tempfile::tempdir().unwrap();
    let lib = fake_library(dir.path(), "libabsbench_fmu.so");
    let lib_s = lib.to_str().unwrap();
    for (v, platform) in [("2", "linux64"), ("3", "x86_64-linux")] {
        let out = dir.path().join(format!("c{v}.fmu"));
        let (code, stdout, stderr) = export(&[
            "controller",
            "--kind",
            "paper-fuzzy",
            "--fmi",
            v,
            "--library",
            lib_s,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, Some(0), "{stderr}");
        assert!(stdout.contains("wrote"), "{stdout}");
        let (names, texts) = members(
            &out,
            &["modelDescription.xml", "resources/absbench-fmu.toml"],
        );
        let binary = format!("binaries/{platform}/absbench_fmu.so");
        for want in [
            "modelDescription.xml",
            binary.as_str(),
            "resources/absbench-fmu.toml",
            "resources/road_type.fis",
            "resources/pressure.fis",
        ] {
            assert!(
                names.iter().any(|n| n == want),
                "FMI {v}: no {want} in {names:?}"
            );
        }
        let want_version = if v == "2" {
            "fmiVersion=\"2.0\""
        } else {
            "fmiVersion=\"3.0\""
        };
        assert!(texts[0].contains(want_version), "{}", texts[0]);
        assert!(texts[0].contains("pressure_cmd_pa"), "{}", texts[0]);
        assert!(texts[1].contains("paper-fuzzy"), "{}", texts[1]);
    }
}

#[test]
fn controller_parameters_from_a_scenario() {
    let dir = tempfile::tempdir().unwrap();
    let lib = fake_library(dir.path(), "libabsbench_fmu.so");
    let scenario = write(
        dir.path(),
        "s.toml",
        "name = \"s\"\ninitial_speed_mps = 27.2\nduration_s = 3.0\n[controller]\nkind = \"paper-fuzzy\"\n\
         slip_ref_gain = 0.25\n[[surface]]\nfrom_s = 0.0\nroad = \"wet-asphalt\"\n",
    );
    let out = dir.path().join("c.fmu");
    let (code, _, stderr) = export(&[
        "controller",
        "--kind",
        "paper-fuzzy",
        "--scenario",
        scenario.to_str().unwrap(),
        "--library",
        lib.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let (_, texts) = members(&out, &["modelDescription.xml"]);
    let gain = texts[0]
        .split("name=\"params.slip_ref_gain\"")
        .nth(1)
        .expect("a params.slip_ref_gain parameter");
    let start = gain
        .split("start=\"")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap();
    assert_eq!(
        start, "0.25",
        "the scenario's value is the parameter's start"
    );
}

#[test]
fn every_kind_exports_and_the_default_is_fmi2() {
    let dir = tempfile::tempdir().unwrap();
    let lib = fake_library(dir.path(), "libabsbench_fmu.so");
    for kind in [
        "none",
        "paper-fuzzy",
        "bang-bang",
        "pi",
        "bosch",
        "oracle",
        "fuzzy-tuned",
    ] {
        let out = dir.path().join(format!("{kind}.fmu"));
        let (code, _, stderr) = export(&[
            "controller",
            "--kind",
            kind,
            "--library",
            lib.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, Some(0), "{kind}: {stderr}");
        let (names, texts) = members(&out, &["modelDescription.xml"]);
        assert!(texts[0].contains("fmiVersion=\"2.0\""), "{kind}");
        assert!(
            names
                .iter()
                .any(|n| n == "binaries/linux64/absbench_fmu.so"),
            "{kind}"
        );
    }
}

#[test]
fn bench_fmu_carries_the_scenario_and_the_files_it_refers_to() {
    let dir = tempfile::tempdir().unwrap();
    let lib = fake_library(dir.path(), "libabsbench_fmu.so");
    // Fig. 13 refers to a measured µ–s curve in another folder (`../../surfaces/…csv`).
    let scenario = repo_root().join("scenarios/paper/fig13-measured.toml");
    for (v, platform) in [("2", "linux64"), ("3", "x86_64-linux")] {
        let out = dir.path().join(format!("b{v}.fmu"));
        let (code, _, stderr) = export(&[
            "bench",
            scenario.to_str().unwrap(),
            "--fmi",
            v,
            "--library",
            lib.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, Some(0), "{stderr}");
        let (names, texts) = members(
            &out,
            &[
                "resources/fig13-measured.toml",
                "resources/absbench-fmu.toml",
            ],
        );
        let binary = format!("binaries/{platform}/absbench_fmu.so");
        for want in [
            "modelDescription.xml",
            binary.as_str(),
            "resources/imma-belt-measured.csv",
        ] {
            assert!(names.iter().any(|n| n == want), "no {want} in {names:?}");
        }
        assert!(
            texts[0].contains("csv = \"imma-belt-measured.csv\""),
            "{}",
            texts[0]
        );
        assert!(texts[1].contains("fig13-measured.toml"), "{}", texts[1]);
    }
}

#[test]
fn bench_fmu_carries_the_fis_files_of_the_scenarios_controller() {
    // The scenario's [controller] names its .fis files (`../../crates/control/fis/…`): the bench
    // unit parses the whole scenario, so they travel too.
    let dir = tempfile::tempdir().unwrap();
    let lib = fake_library(dir.path(), "libabsbench_fmu.so");
    let scenario = repo_root().join("scenarios/examples/custom-fis.toml");
    let out = dir.path().join("b.fmu");
    let (code, _, stderr) = export(&[
        "bench",
        scenario.to_str().unwrap(),
        "--library",
        lib.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let (names, texts) = members(&out, &["resources/custom-fis.toml"]);
    for want in ["resources/road_type.fis", "resources/pressure.fis"] {
        assert!(names.iter().any(|n| n == want), "no {want} in {names:?}");
    }
    assert!(
        texts[0].contains("road_fis = \"road_type.fis\""),
        "{}",
        texts[0]
    );
    // A scenario whose curve file is gone: exit 2 naming it.
    let moved = write(
        dir.path(),
        "moved.toml",
        "name = \"m\"\ninitial_speed_mps = 20.0\nduration_s = 3.0\n[[surface]]\nfrom_s = 0.0\ncsv = \"gone.csv\"\n",
    );
    let (code, _, stderr) = export(&[
        "bench",
        moved.to_str().unwrap(),
        "--library",
        lib.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains("moved.toml:6") && stderr.contains("gone.csv"),
        "{stderr}"
    );
}

#[test]
fn a_windows_library_goes_to_win64() {
    let dir = tempfile::tempdir().unwrap();
    let lib = fake_library(dir.path(), "absbench_fmu.dll");
    let out = dir.path().join("w.fmu");
    let (code, _, stderr) = export(&[
        "bench",
        fig14().to_str().unwrap(),
        "--library",
        lib.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let (names, _) = members(&out, &[]);
    assert!(
        names.iter().any(|n| n == "binaries/win64/absbench_fmu.dll"),
        "{names:?}"
    );
}

#[test]
fn errors_exit_2_naming_the_flag_or_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let lib = fake_library(dir.path(), "libabsbench_fmu.so");
    let lib = lib.to_str().unwrap();
    let out = dir.path().join("x.fmu");
    let out = out.to_str().unwrap();
    let check = |args: &[&str], wants: &[&str]| {
        let (code, _, stderr) = export(args);
        assert_eq!(code, Some(2), "{args:?}: {stderr}");
        for w in wants {
            assert!(stderr.contains(w), "{args:?}: no `{w}` in {stderr}");
        }
    };
    // An unknown kind, an unknown FMI version.
    check(
        &[
            "controller",
            "--kind",
            "fuzzy-magic",
            "--library",
            lib,
            "--out",
            out,
        ],
        &["--kind fuzzy-magic", "paper-fuzzy"],
    );
    check(
        &[
            "controller",
            "--kind",
            "pi",
            "--fmi",
            "4",
            "--library",
            lib,
            "--out",
            out,
        ],
        &["--fmi 4"],
    );
    // A bad scenario: its file and line.
    let bad = write(
        dir.path(),
        "bad.toml",
        "name = \"b\"\ninitial_speed_mps = 27.2\nduration_s = -1.0\n",
    );
    check(
        &[
            "bench",
            bad.to_str().unwrap(),
            "--library",
            lib,
            "--out",
            out,
        ],
        &["bad.toml:3"],
    );
    check(
        &[
            "bench",
            "no-such-scenario.toml",
            "--library",
            lib,
            "--out",
            out,
        ],
        &["no-such-scenario.toml"],
    );
    // A scenario whose CSV friction curve is missing: the scenario's line and the CSV's name.
    let no_csv = write(
        dir.path(),
        "no-csv.toml",
        "name = \"c\"\ninitial_speed_mps = 27.2\nduration_s = 5.0\n[[surface]]\nfrom_s = 0.0\ncsv = \"nope.csv\"\n",
    );
    check(
        &[
            "bench",
            no_csv.to_str().unwrap(),
            "--library",
            lib,
            "--out",
            out,
        ],
        &["no-csv.toml:6", "nope.csv"],
    );
    // A missing .fis in --fis-dir, a --fis-dir for a kind without one.
    let fis = dir.path().join("fis");
    std::fs::create_dir(&fis).unwrap();
    std::fs::copy(
        repo_root().join("crates/control/fis/road_type.fis"),
        fis.join("road_type.fis"),
    )
    .unwrap();
    let fis_s = fis.to_str().unwrap();
    check(
        &[
            "controller",
            "--kind",
            "paper-fuzzy",
            "--fis-dir",
            fis_s,
            "--library",
            lib,
            "--out",
            out,
        ],
        &["--fis-dir", "pressure.fis"],
    );
    check(
        &[
            "controller",
            "--kind",
            "pi",
            "--fis-dir",
            fis_s,
            "--library",
            lib,
            "--out",
            out,
        ],
        &["--fis-dir", "pi"],
    );
    // `--out` a folder: refused, and the folder left alone.
    check(
        &[
            "controller",
            "--kind",
            "pi",
            "--library",
            lib,
            "--out",
            fis_s,
        ],
        &["exists and is not a regular file (a folder)"],
    );
    assert!(fis.join("road_type.fis").is_file());
    // A .fis that does not parse.
    write(&fis, "pressure.fis", "[System]\nName='broken\n");
    check(
        &[
            "controller",
            "--kind",
            "paper-fuzzy",
            "--fis-dir",
            fis_s,
            "--library",
            lib,
            "--out",
            out,
        ],
        &["pressure.fis", "line 2"],
    );
    // The library not found: --library, the environment variable.
    check(
        &[
            "controller",
            "--kind",
            "pi",
            "--library",
            "/no/such/lib.so",
            "--out",
            out,
        ],
        &["/no/such/lib.so", "cargo build --release -p absbench-fmu"],
    );
    let (o, _, stderr) = run(absbench()
        .env("ABSBENCH_FMU_LIBRARY", "/no/such/env-lib.so")
        .args(["fmu", "export", "controller", "--kind", "pi", "--out", out]));
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("ABSBENCH_FMU_LIBRARY") && stderr.contains("env-lib.so"),
        "{stderr}"
    );
    // An output that cannot be written: no such folder, a folder in the way.
    check(
        &[
            "controller",
            "--kind",
            "pi",
            "--library",
            lib,
            "--out",
            "/no/such/dir/x.fmu",
        ],
        &["/no/such/dir/x.fmu"],
    );
    let (code, _, stderr) = export(&[
        "controller",
        "--kind",
        "pi",
        "--library",
        lib,
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(!Path::new(out).exists(), "nothing written on error");
}
