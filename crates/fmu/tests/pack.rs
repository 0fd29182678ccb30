//! The packer: every controller kind, both FMI versions; the archive's layout and its faults.
//!
//! With `ABSBENCH_FMU_KEEP=DIR` the FMUs are also left in DIR (to run `fmpy validate` on them).

use std::io::Read;
use std::path::{Path, PathBuf};

use absbench_control::{ControllerConfig, ControllerKind};
use absbench_fmu::FmiVersion;
use absbench_fmu::config::{ResourceFile, ResourceSource, UnitConfig};
use absbench_fmu::pack::{PackError, binary_entry, pack};

/// The cdylib cargo built beside this test (target/<profile>/libabsbench_fmu.so).
fn real_library() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().unwrap().parent().unwrap();
    dir.join("libabsbench_fmu.so")
}

/// A stand-in for the library (the packer copies its bytes; deflating the 26 MB debug build
/// 14 times would dominate the test).
fn library() -> PathBuf {
    static LIB: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    LIB.get_or_init(|| {
        let p = std::env::temp_dir().join(format!("absbench-fmu-test-{}.so", std::process::id()));
        std::fs::write(&p, b"\x7fELF stand-in").unwrap();
        p
    })
    .clone()
}

fn entries(fmu: &Path) -> Vec<String> {
    let f = std::fs::File::open(fmu).unwrap();
    let mut z = zip::ZipArchive::new(f).unwrap();
    (0..z.len())
        .map(|i| z.by_index(i).unwrap().name().unwrap().into_owned())
        .collect()
}

fn read_entry(fmu: &Path, name: &str) -> String {
    let f = std::fs::File::open(fmu).unwrap();
    let mut z = zip::ZipArchive::new(f).unwrap();
    let mut s = String::new();
    z.by_name(name).unwrap().read_to_string(&mut s).unwrap();
    s
}

#[test]
fn packs_every_kind_in_both_versions() {
    let dir = tempfile::tempdir().unwrap();
    let keep = std::env::var_os("ABSBENCH_FMU_KEEP").map(PathBuf::from);
    for kind in ControllerKind::ALL_WITH_TUNED {
        for v in [FmiVersion::V2, FmiVersion::V3] {
            let cfg = ControllerConfig::default_for(kind);
            let (unit, files) = UnitConfig::controller(&cfg, v).unwrap();
            let tag = if v == FmiVersion::V2 { 2 } else { 3 };
            let out = dir.path().join(format!("{kind}_fmi{tag}.fmu"));
            let lib = if keep.is_some() {
                real_library()
            } else {
                library()
            };
            let report = pack(&out, &unit, &lib, &files).unwrap();
            let names = entries(&out);
            assert!(names.contains(&"modelDescription.xml".to_owned()));
            assert!(
                names.contains(&binary_entry(v, Path::new("x.so"))),
                "{names:?}"
            );
            assert!(names.contains(&"resources/absbench-fmu.toml".to_owned()));
            for f in &files {
                assert!(
                    names.contains(&format!("resources/{}", f.name)),
                    "{names:?}"
                );
            }
            let xml = read_entry(&out, "modelDescription.xml");
            assert!(xml.contains(&report.token), "{kind}");
            assert!(xml.contains("pressure_cmd_pa"));
            if let Some(k) = &keep {
                std::fs::create_dir_all(k).unwrap();
                std::fs::copy(&out, k.join(out.file_name().unwrap())).unwrap();
            }
        }
    }
    // Nothing but the FMUs is left in the output folder.
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !n.ends_with(".fmu"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn platform_folders() {
    assert_eq!(
        binary_entry(
            FmiVersion::V2,
            Path::new("target/release/libabsbench_fmu.so")
        ),
        "binaries/linux64/absbench_fmu.so"
    );
    assert_eq!(
        binary_entry(FmiVersion::V3, Path::new("libabsbench_fmu.so")),
        "binaries/x86_64-linux/absbench_fmu.so"
    );
    assert_eq!(
        binary_entry(FmiVersion::V2, Path::new("absbench_fmu.dll")),
        "binaries/win64/absbench_fmu.dll"
    );
    assert_eq!(
        binary_entry(FmiVersion::V3, Path::new("absbench_fmu.dll")),
        "binaries/x86_64-windows/absbench_fmu.dll"
    );
}

#[test]
fn missing_library_says_how_to_build_it() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = ControllerConfig::default_for(ControllerKind::Pi);
    let (unit, files) = UnitConfig::controller(&cfg, FmiVersion::V2).unwrap();
    let out = dir.path().join("c.fmu");
    let e = pack(&out, &unit, &dir.path().join("nope.so"), &files).unwrap_err();
    assert!(matches!(e, PackError::LibraryMissing(_)));
    let msg = e.to_string();
    assert!(msg.contains("nope.so"), "{msg}");
    assert!(
        msg.contains("cargo build --release -p absbench-fmu"),
        "{msg}"
    );
    assert!(!out.exists());
}

#[test]
fn missing_fis_is_named_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = ControllerConfig::default_for(ControllerKind::PaperFuzzy);
    let (unit, _) = UnitConfig::controller(&cfg, FmiVersion::V2).unwrap();
    let out = dir.path().join("c.fmu");
    // A resource file that does not exist on disk.
    let missing = dir.path().join("gone.fis");
    let files = vec![ResourceFile {
        name: "road_type.fis".into(),
        source: ResourceSource::File(missing.clone()),
    }];
    let e = pack(&out, &unit, &library(), &files).unwrap_err();
    assert!(e.to_string().contains("gone.fis"), "{e}");
    // No file at all for the pressure block: instantiation (staged) names it.
    let e = pack(&out, &unit, &library(), &[]).unwrap_err();
    assert!(e.to_string().contains("road_type.fis"), "{e}");
    assert!(!out.exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn unwritable_output_is_an_error_naming_the_folder() {
    let cfg = ControllerConfig::default_for(ControllerKind::Pi);
    let (unit, files) = UnitConfig::controller(&cfg, FmiVersion::V3).unwrap();
    let out = Path::new("/proc/absbench-no-such-dir/c.fmu");
    let e = pack(out, &unit, &library(), &files).unwrap_err();
    assert!(matches!(e, PackError::Write { .. }), "{e}");
    assert!(e.to_string().contains("/proc/absbench-no-such-dir"), "{e}");
}

#[test]
fn an_output_that_is_not_a_regular_file_is_refused_and_left_alone() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = ControllerConfig::default_for(ControllerKind::Pi);
    let (unit, files) = UnitConfig::controller(&cfg, FmiVersion::V2).unwrap();
    // A folder.
    let e = pack(dir.path(), &unit, &library(), &files).unwrap_err();
    assert!(matches!(e, PackError::NotAFile(_, "a folder")), "{e}");
    // A named pipe (as a device node would be): renaming over it would replace the node.
    let fifo = dir.path().join("pipe.fmu");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    if made.is_ok_and(|s| s.success()) {
        let e = pack(&fifo, &unit, &library(), &files).unwrap_err();
        assert!(matches!(e, PackError::NotAFile(_, "a pipe")), "{e}");
        assert!(e.to_string().contains("pipe.fmu"), "{e}");
        use std::os::unix::fs::FileTypeExt;
        let t = std::fs::symlink_metadata(&fifo).unwrap().file_type();
        assert!(t.is_fifo(), "the pipe was replaced");
        // Nothing else was left in the folder.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
    // An existing regular file is replaced whole (the documented behaviour).
    let old = dir.path().join("old.fmu");
    std::fs::write(&old, b"old").unwrap();
    pack(&old, &unit, &library(), &files).unwrap();
    assert!(entries(&old).contains(&"modelDescription.xml".to_owned()));
}

#[test]
fn bad_resource_names_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = ControllerConfig::default_for(ControllerKind::Pi);
    let (unit, _) = UnitConfig::controller(&cfg, FmiVersion::V2).unwrap();
    for name in ["../x.fis", "/etc/passwd", "absbench-fmu.toml", ""] {
        let files = vec![ResourceFile {
            name: name.into(),
            source: ResourceSource::Bytes(vec![]),
        }];
        let e = pack(&dir.path().join("c.fmu"), &unit, &library(), &files).unwrap_err();
        assert!(matches!(e, PackError::ResourceName(_)), "{name}: {e}");
    }
}

#[test]
fn a_failed_pack_leaves_the_previous_fmu_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("c.fmu");
    std::fs::write(&out, b"the previous FMU").unwrap();
    let cfg = ControllerConfig::default_for(ControllerKind::PaperFuzzy);
    let (unit, _) = UnitConfig::controller(&cfg, FmiVersion::V2).unwrap();
    // The .fis files are missing: the staged unit does not build.
    assert!(pack(&out, &unit, &library(), &[]).is_err());
    assert_eq!(std::fs::read(&out).unwrap(), b"the previous FMU");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    // A good pack replaces it whole.
    let (unit, files) = UnitConfig::controller(&cfg, FmiVersion::V2).unwrap();
    pack(&out, &unit, &library(), &files).unwrap();
    assert!(entries(&out).contains(&"modelDescription.xml".to_owned()));
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}
