//! Builds the `.fmu`: a zip (deflate) of `modelDescription.xml`, the shared library under
//! `binaries/<platform>/absbench_fmu.<ext>`, `resources/absbench-fmu.toml` and the unit's files.
//!
//! The resources are staged in a temporary folder and the unit is built from there exactly as
//! an importer's instantiation builds it, so an FMU that would fail to instantiate (a missing
//! `.fis`, a bad scenario, parameters out of range) is never written. The archive is written to
//! a temporary file beside the output and renamed over it when complete: an interrupted or
//! failed pack (disk full) leaves no partial `.fmu`.

use std::fs::File;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use thiserror::Error;
use zip::CompressionMethod;
use zip::write::{SimpleFileOptions, ZipWriter};

use crate::config::{ResourceFile, ResourceSource, UnitConfig, UnitKind, token};
use crate::description::{DescriptionInfo, model_description};
use crate::{FmiVersion, MODEL_IDENTIFIER, RESOURCE_CONFIG};

/// What can go wrong while packing.
#[derive(Debug, Error)]
pub enum PackError {
    /// The shared library is not there.
    #[error(
        "the FMU's shared library {} is missing: build it with `cargo build --release -p absbench-fmu`",
        .0.display()
    )]
    LibraryMissing(PathBuf),
    /// A resource file cannot be read.
    #[error("cannot read the resource file {}: {source}", path.display())]
    Resource {
        /// The file.
        path: PathBuf,
        /// Why.
        source: io::Error,
    },
    /// A resource name that is not a plain relative path.
    #[error("resource name `{0}`: must be a relative path inside resources/ without `..`")]
    ResourceName(String),
    /// The configuration or the unit it describes is invalid.
    #[error("{0}")]
    Unit(String),
    /// The output path exists and is not a regular file (a folder, a device, a pipe): renaming
    /// the archive over it would replace that node, so it is refused before anything is written.
    #[error(
        "{}: exists and is not a regular file ({}); the FMU would replace it: give a file name",
        .0.display(),
        .1
    )]
    NotAFile(PathBuf, &'static str),
    /// Writing failed (the message names the file; a full disk shows as "No space left on device").
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        source: io::Error,
    },
}

/// What [`pack`] wrote.
#[derive(Debug, Clone)]
pub struct PackReport {
    /// The `.fmu`.
    pub path: PathBuf,
    /// The GUID / instantiation token.
    pub token: String,
    /// The number of variables of the unit.
    pub variables: usize,
    /// The archive's size, bytes.
    pub bytes: u64,
}

/// The folder of `binaries/` the library goes to, and its file name, for `library`'s platform
/// (from its extension: `.dll` Windows, `.dylib` macOS, else Linux).
#[must_use]
pub fn binary_entry(version: FmiVersion, library: &Path) -> String {
    let ext = library.extension().and_then(|e| e.to_str()).unwrap_or("so");
    let platform = match (version, ext) {
        (FmiVersion::V2, "dll") => "win64",
        (FmiVersion::V3, "dll") => "x86_64-windows",
        (FmiVersion::V2, "dylib") => "darwin64",
        (FmiVersion::V3, "dylib") => "x86_64-darwin",
        (FmiVersion::V2, _) => "linux64",
        (FmiVersion::V3, _) => "x86_64-linux",
    };
    let ext = if matches!(ext, "dll" | "dylib") {
        ext
    } else {
        "so"
    };
    format!("binaries/{platform}/{MODEL_IDENTIFIER}.{ext}")
}

fn check_name(name: &str) -> Result<(), PackError> {
    let p = Path::new(name);
    let ok = !name.is_empty()
        && name != RESOURCE_CONFIG
        && !p.is_absolute()
        && p.components()
            .all(|c| matches!(c, std::path::Component::Normal(_)));
    if ok {
        Ok(())
    } else {
        Err(PackError::ResourceName(name.to_owned()))
    }
}

/// Writes the resources folder of an FMU into `dir` (which must exist): the configuration file
/// and every resource file. Returns each file's name and bytes, the configuration first.
///
/// # Errors
/// A bad resource name, a resource that cannot be read, a write error.
pub fn stage_resources(
    dir: &Path,
    config: &UnitConfig,
    resources: &[ResourceFile],
) -> Result<Vec<(String, Vec<u8>)>, PackError> {
    let text = config.to_toml().map_err(PackError::Unit)?;
    let mut files: Vec<(String, Vec<u8>)> = Vec::with_capacity(resources.len() + 1);
    files.push((RESOURCE_CONFIG.to_owned(), text.into_bytes()));
    for r in resources {
        check_name(&r.name)?;
        let bytes = match &r.source {
            ResourceSource::Bytes(b) => b.clone(),
            ResourceSource::File(p) => std::fs::read(p).map_err(|source| PackError::Resource {
                path: p.clone(),
                source,
            })?,
        };
        if files.iter().any(|(n, _)| *n == r.name) {
            return Err(PackError::ResourceName(format!("{} (given twice)", r.name)));
        }
        files.push((r.name.clone(), bytes));
    }
    for (name, bytes) in &files {
        let path = dir.join(name);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(|source| PackError::Write {
                path: parent.to_path_buf(),
                source,
            })?;
        }
        std::fs::write(&path, bytes).map_err(|source| PackError::Write { path, source })?;
    }
    Ok(files)
}

/// An existing `out` must be a regular file (or a link to one): the finished archive is renamed
/// over it, which would otherwise replace a folder's entry, a device node or a pipe.
fn check_output(out: &Path) -> Result<(), PackError> {
    let Ok(meta) = std::fs::metadata(out) else {
        return Ok(()); // absent (or unreadable: the write reports it)
    };
    if meta.is_file() {
        return Ok(());
    }
    let what = if meta.is_dir() {
        "a folder"
    } else {
        #[cfg(unix)]
        {
            use std::os::unix::fs::FileTypeExt;
            let t = meta.file_type();
            if t.is_char_device() || t.is_block_device() {
                "a device"
            } else if t.is_fifo() {
                "a pipe"
            } else if t.is_socket() {
                "a socket"
            } else {
                "not a file"
            }
        }
        #[cfg(not(unix))]
        {
            "not a file"
        }
    };
    Err(PackError::NotAFile(out.to_path_buf(), what))
}

/// Writes the FMU for `config` to `out`: `library` is the built shared library, `resources`
/// the files the unit needs in `resources/` (its `.fis` files, its scenario and curves).
///
/// # Errors
/// [`PackError`]: a missing library or resource, an invalid unit (the message as instantiation
/// would log it), a write error.
pub fn pack(
    out: &Path,
    config: &UnitConfig,
    library: &Path,
    resources: &[ResourceFile],
) -> Result<PackReport, PackError> {
    if !library.is_file() {
        return Err(PackError::LibraryMissing(library.to_path_buf()));
    }
    check_output(out)?;
    config.check().map_err(PackError::Unit)?;
    let version = config.fmi_version().map_err(PackError::Unit)?;
    let text = config.to_toml().map_err(PackError::Unit)?;
    let token = token(&text);

    // Stage the resources and build the unit from them, as instantiation will.
    let stage = tempfile::tempdir().map_err(|source| PackError::Write {
        path: std::env::temp_dir(),
        source,
    })?;
    let files = stage_resources(stage.path(), config, resources)?;
    let model = config.build(stage.path()).map_err(PackError::Unit)?;
    let variables = model.variables().to_vec();
    drop(model);
    let name = config.model_name();
    let description = match config.unit.kind {
        UnitKind::Controller => format!(
            "absbench ABS controller ({}) as a Co-Simulation unit",
            config.controller.as_ref().map_or("?", |c| c.kind.as_str())
        ),
        UnitKind::Bench => {
            "absbench tyre test bench (plant, sensors, scenario) as a Co-Simulation unit".to_owned()
        }
    };
    let xml = model_description(
        &DescriptionInfo {
            version,
            model_name: &name,
            description: &description,
            token: &token,
            step_s: config.unit.step_s,
            stop_time_s: None,
        },
        &variables,
    )
    .map_err(PackError::Unit)?;

    let dir = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let werr = |path: &Path| {
        let path = path.to_path_buf();
        move |source: io::Error| PackError::Write { path, source }
    };
    let tmp = tempfile::Builder::new()
        .prefix(".absbench-fmu-")
        .suffix(".partial")
        .tempfile_in(&dir)
        .map_err(werr(&dir))?;
    let lib_bytes = std::fs::read(library).map_err(|source| PackError::Resource {
        path: library.to_path_buf(),
        source,
    })?;
    {
        let file: &File = tmp.as_file();
        let mut zip = ZipWriter::new(file);
        let opts = SimpleFileOptions::default()
            .compression_method(CompressionMethod::Deflated)
            .unix_permissions(0o644);
        let zerr = |e: zip::result::ZipError| PackError::Write {
            path: out.to_path_buf(),
            source: match e {
                zip::result::ZipError::Io(e) => e,
                other => io::Error::other(other.to_string()),
            },
        };
        // The library (tens of MB in a dev build) with the fastest deflate level; the rest default.
        let fast = opts.compression_level(Some(1));
        let mut add = |entry: &str, bytes: &[u8]| -> Result<(), PackError> {
            let o = if entry.starts_with("binaries/") {
                fast
            } else {
                opts
            };
            zip.start_file(entry, o).map_err(zerr)?;
            zip.write_all(bytes).map_err(werr(out))
        };
        add("modelDescription.xml", xml.as_bytes())?;
        add(&binary_entry(version, library), &lib_bytes)?;
        for (name, bytes) in &files {
            add(&format!("resources/{name}"), bytes)?;
        }
        zip.finish().map_err(zerr)?;
    }
    // A temporary file is private (0600); an FMU is an ordinary file.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        tmp.as_file()
            .set_permissions(std::fs::Permissions::from_mode(0o644))
            .map_err(werr(out))?;
    }
    tmp.as_file().sync_all().map_err(werr(out))?;
    let bytes = tmp.as_file().metadata().map_err(werr(out))?.len();
    tmp.persist(out).map_err(|e| PackError::Write {
        path: out.to_path_buf(),
        source: e.error,
    })?;
    Ok(PackReport {
        path: out.to_path_buf(),
        token,
        variables: variables.len(),
        bytes,
    })
}
