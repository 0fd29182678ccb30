//! Output folders (`src/output.rs`, compiled into this test binary): manifest, refusals, atomic and
//! streaming writes, clearing a previous run.

use std::fs;
use std::io::Write;
use std::path::Path;

use absbench_sim::sink::{CsvSink, TraceSink};

#[allow(dead_code)]
#[path = "../../src/output.rs"]
mod imp;

use imp::{MANIFEST_NAME, OutputDir};

fn manifest(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&fs::read_to_string(dir.join(MANIFEST_NAME)).unwrap()).unwrap()
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn creates_nested_folders_and_records_every_file() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("a/b/out");
    let out = OutputDir::prepare(&dir, "run", false).unwrap();
    assert_eq!(out.path(), dir);
    let p = out
        .write_atomic(Path::new("summary.json"), b"{}\n")
        .unwrap();
    assert_eq!(p, dir.join("summary.json"));
    assert_eq!(fs::read(&p).unwrap(), b"{}\n");
    out.write_atomic(Path::new("figure/run.svg"), b"<svg/>")
        .unwrap();
    let sim = out.subdir(Path::new("simulated")).unwrap();
    assert_eq!(sim.path(), dir.join("simulated"));
    sim.write_atomic(Path::new("summary.json"), b"{}").unwrap();
    let m = manifest(&dir);
    assert_eq!(m["tool"], "absbench");
    assert_eq!(m["command"], "run");
    assert_eq!(
        m["files"],
        serde_json::json!(["summary.json", "figure/run.svg", "simulated/summary.json"])
    );
    assert_eq!(m["folders"], serde_json::json!(["figure", "simulated"]));
    // No temporary files left behind.
    assert_eq!(
        names(&dir),
        [MANIFEST_NAME, "figure", "simulated", "summary.json"]
    );
    assert_eq!(sim.owned_files(), [dir.join("simulated/summary.json")]);
}

#[test]
fn a_file_at_the_folder_path_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let f = tmp.path().join("out");
    fs::write(&f, "mine").unwrap();
    let e = OutputDir::prepare(&f, "run", true).unwrap_err().to_string();
    assert!(e.contains("exists and is not a folder"), "{e}");
    assert!(e.contains(&f.display().to_string()), "{e}");
    assert_eq!(fs::read_to_string(&f).unwrap(), "mine");
}

#[test]
fn a_symlinked_folder_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let real = tmp.path().join("real");
    fs::create_dir(&real).unwrap();
    let link = tmp.path().join("link");
    std::os::unix::fs::symlink(&real, &link).unwrap();
    let e = OutputDir::prepare(&link, "run", true)
        .unwrap_err()
        .to_string();
    assert!(e.contains("symbolic link"), "{e}");
    assert!(names(&real).is_empty());
}

#[test]
fn a_foreign_folder_needs_force_and_keeps_its_files() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("docs");
    fs::create_dir(&dir).unwrap();
    fs::write(dir.join("notes.txt"), "mine").unwrap();
    let e = OutputDir::prepare(&dir, "paper", false)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("not empty and was not written by absbench"),
        "{e}"
    );
    assert!(e.contains(&dir.display().to_string()), "{e}");
    assert!(!dir.join(MANIFEST_NAME).exists());
    // An empty folder is fine without force.
    let empty = tmp.path().join("empty");
    fs::create_dir(&empty).unwrap();
    OutputDir::prepare(&empty, "paper", false).unwrap();

    let out = OutputDir::prepare(&dir, "paper", true).unwrap();
    out.write_atomic(Path::new("report.md"), b"# r").unwrap();
    out.clear_owned().unwrap();
    assert_eq!(names(&dir), [MANIFEST_NAME, "notes.txt"]);
    // Now it is absbench's folder: no force needed any more.
    OutputDir::prepare(&dir, "paper", false).unwrap();
}

#[test]
fn a_foreign_manifest_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    fs::write(dir.join(MANIFEST_NAME), "not json").unwrap();
    let e = format!("{:#}", OutputDir::prepare(dir, "run", false).unwrap_err());
    assert!(e.contains("not an absbench manifest"), "{e}");
    fs::write(
        dir.join(MANIFEST_NAME),
        r#"{"tool":"other","version":"1","command":"x","files":[],"folders":[]}"#,
    )
    .unwrap();
    let e = OutputDir::prepare(dir, "run", false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("not absbench"), "{e}");
}

#[test]
fn a_rerun_into_its_own_folder_clears_exactly_its_files() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("out/paper");
    {
        let out = OutputDir::prepare(&dir, "paper", false).unwrap();
        out.write_atomic(Path::new("report.md"), b"one").unwrap();
        let fig = out.subdir(Path::new("fig14")).unwrap();
        fig.write_atomic(Path::new("summary.json"), b"{}").unwrap();
        let sim = fig.subdir(Path::new("simulated")).unwrap();
        let mut s = sim.create_streaming(Path::new("trace.csv")).unwrap();
        s.write_all(b"t_s\n0\n").unwrap();
        s.commit().unwrap();
        // A killed run: the streaming file never committed.
        let mut s = fig.create_streaming(Path::new("trace.csv")).unwrap();
        s.write_all(b"t_s\n0\n").unwrap();
        drop(s);
        assert!(dir.join("fig14/trace.csv.partial").exists());
    }
    // The user's own files, beside and inside absbench's folders.
    fs::write(dir.join("mine.txt"), "keep").unwrap();
    fs::create_dir(dir.join("fig15")).unwrap();
    fs::write(dir.join("fig15/keep.txt"), "keep").unwrap();
    fs::write(dir.join("fig14/keep.txt"), "keep").unwrap();

    let out = OutputDir::prepare(&dir, "paper", false).unwrap();
    out.clear_owned().unwrap();
    assert_eq!(names(&dir), [MANIFEST_NAME, "fig14", "fig15", "mine.txt"]);
    // fig14 held a user file, so it stays (with only that file); simulated/ is gone.
    assert_eq!(names(&dir.join("fig14")), ["keep.txt"]);
    assert_eq!(names(&dir.join("fig15")), ["keep.txt"]);
    let m = manifest(&dir);
    assert_eq!(m["files"], serde_json::json!([]));
    assert_eq!(m["folders"], serde_json::json!(["fig14"]));
    // And the next run writes again.
    out.write_atomic(Path::new("fig14/simulated/summary.json"), b"{}")
        .unwrap();
    assert!(dir.join("fig14/simulated/summary.json").is_file());
}

#[test]
fn clear_owned_of_a_subfolder_leaves_the_rest() {
    let tmp = tempfile::tempdir().unwrap();
    let out = OutputDir::prepare(tmp.path(), "compare", false).unwrap();
    out.write_atomic(Path::new("comparison.md"), b"x").unwrap();
    let pi = out.subdir(Path::new("pi")).unwrap();
    pi.write_atomic(Path::new("summary.json"), b"x").unwrap();
    let pif = out.subdir(Path::new("pi-fuzzy")).unwrap();
    pif.write_atomic(Path::new("summary.json"), b"x").unwrap();
    pi.clear_owned().unwrap();
    // The subfolder itself stays (it is `pi.path()`), emptied.
    assert!(names(&tmp.path().join("pi")).is_empty());
    assert!(tmp.path().join("pi-fuzzy/summary.json").exists());
    assert!(tmp.path().join("comparison.md").exists());
}

#[test]
fn symlinks_inside_are_never_followed() {
    let tmp = tempfile::tempdir().unwrap();
    let outside = tmp.path().join("outside");
    fs::create_dir(&outside).unwrap();
    fs::write(outside.join("victim.txt"), "safe").unwrap();
    let dir = tmp.path().join("out");
    let out = OutputDir::prepare(&dir, "run", false).unwrap();

    // A link at the output path.
    std::os::unix::fs::symlink(outside.join("victim.txt"), dir.join("summary.json")).unwrap();
    let e = out
        .write_atomic(Path::new("summary.json"), b"x")
        .unwrap_err()
        .to_string();
    assert!(e.contains("symbolic link"), "{e}");
    let e = out
        .create_streaming(Path::new("summary.json"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("symbolic link"), "{e}");
    // A link as a subfolder.
    std::os::unix::fs::symlink(&outside, dir.join("simulated")).unwrap();
    let e = out
        .write_atomic(Path::new("simulated/victim.txt"), b"x")
        .unwrap_err()
        .to_string();
    assert!(e.contains("symbolic link"), "{e}");
    assert!(out.subdir(Path::new("simulated")).is_err());
    assert_eq!(
        fs::read_to_string(outside.join("victim.txt")).unwrap(),
        "safe"
    );

    // A listed folder replaced by a link since: clear_owned refuses to go through it.
    out.write_atomic(Path::new("fig/a.svg"), b"x").unwrap();
    fs::remove_file(dir.join("fig/a.svg")).unwrap();
    fs::remove_dir(dir.join("fig")).unwrap();
    fs::write(outside.join("a.svg"), "safe").unwrap();
    std::os::unix::fs::symlink(&outside, dir.join("fig")).unwrap();
    let e = out.clear_owned().unwrap_err().to_string();
    assert!(e.contains("symbolic link"), "{e}");
    assert_eq!(fs::read_to_string(outside.join("a.svg")).unwrap(), "safe");
}

#[test]
fn paths_must_stay_inside() {
    let tmp = tempfile::tempdir().unwrap();
    let out = OutputDir::prepare(&tmp.path().join("out"), "run", false).unwrap();
    for bad in ["../x", "/etc/x", "a/../../x", "", "."] {
        assert!(out.write_atomic(Path::new(bad), b"x").is_err(), "{bad}");
        assert!(out.create_streaming(Path::new(bad)).is_err(), "{bad}");
    }
    assert!(!tmp.path().join("x").exists());
    // A folder where the file should go.
    fs::create_dir(tmp.path().join("out/trace.csv")).unwrap();
    let e = out
        .write_atomic(Path::new("trace.csv"), b"x")
        .unwrap_err()
        .to_string();
    assert!(e.contains("is a folder"), "{e}");
}

#[test]
fn a_streaming_trace_is_readable_before_commit_and_renamed_by_it() {
    let tmp = tempfile::tempdir().unwrap();
    let out = OutputDir::prepare(tmp.path(), "run", false).unwrap();
    out.set_fsync(false);
    let f = out.create_streaming(Path::new("trace.csv")).unwrap();
    let partial = f.partial_path().to_owned();
    assert_eq!(partial, tmp.path().join("trace.csv.partial"));
    let mut sink = CsvSink::new(f, &["t_s", "v_mps"]).unwrap();
    sink.write_rows(&[&[0.0, 0.001], &[27.2, 27.19]]).unwrap();
    sink.flush().unwrap();
    assert_eq!(
        fs::read_to_string(&partial).unwrap(),
        "t_s,v_mps\n0,27.2\n0.001,27.19\n"
    );
    assert!(!tmp.path().join("trace.csv").exists());
    let f = sink.into_inner().unwrap();
    f.sync().unwrap();
    let done = f.commit().unwrap();
    assert_eq!(done, tmp.path().join("trace.csv"));
    assert!(!partial.exists());
    assert_eq!(
        fs::read_to_string(&done).unwrap(),
        "t_s,v_mps\n0,27.2\n0.001,27.19\n"
    );
}

#[test]
fn write_atomic_replaces_a_previous_file_whole() {
    let tmp = tempfile::tempdir().unwrap();
    let out = OutputDir::prepare(tmp.path(), "run", false).unwrap();
    out.write_atomic(Path::new("s.json"), b"old and long")
        .unwrap();
    // A stale temporary file of a killed run is no obstacle.
    fs::write(tmp.path().join(".s.json.absbench-tmp"), "stale").unwrap();
    out.write_atomic(Path::new("s.json"), b"new").unwrap();
    assert_eq!(fs::read(tmp.path().join("s.json")).unwrap(), b"new");
    assert!(!tmp.path().join(".s.json.absbench-tmp").exists());
}
