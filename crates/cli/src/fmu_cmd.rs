//! `absbench fmu export controller|bench`: packs the controllers and a scenario's bench as FMI 2.0
//! or 3.0 Co-Simulation FMUs.
//!
//! The FMU's binary is the workspace's one generic shared library (`absbench-fmu`, built with
//! `cargo build --release -p absbench-fmu`); exporting only writes its configuration and
//! resources (`resources/absbench-fmu.toml`, the `.fis` files, the scenario and the files it
//! refers to) and zips them with the library and the model description. The unit is built from
//! its staged resources before the zip is written: a unit that exports also instantiates.
//!
//! Exit codes: 0 written; 2 bad input (an unknown kind, a scenario's file and line, a missing
//! `.fis` in `--fis-dir`, the library not found, an output that cannot be written).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use absbench_control::{ControllerConfig, ControllerKind, ControllerPlan, shipped};
use absbench_fmu::FmiVersion;
use absbench_fmu::bench::BenchUnitConfig;
use absbench_fmu::config::{ResourceFile, ResourceSource, UnitConfig};
use absbench_sim::Scenario;
use anyhow::{Context, bail};
use clap::{Args, Subcommand};

/// The environment variable that names the shared library when `--library` is not given.
pub const LIBRARY_ENV: &str = "ABSBENCH_FMU_LIBRARY";

/// `absbench fmu …`.
#[derive(Debug, Subcommand)]
pub enum FmuCommand {
    /// Packs a controller or a scenario's bench as a Co-Simulation FMU.
    #[command(subcommand)]
    Export(ExportCommand),
}

/// `absbench fmu export …`.
#[derive(Debug, Subcommand)]
pub enum ExportCommand {
    /// A controller of any kind: inputs the measurements, output the pressure command.
    Controller(ControllerArgs),
    /// A scenario's bench: input the pressure command, outputs the measured and true signals.
    Bench(BenchArgs),
}

/// What both exports take.
#[derive(Debug, Args)]
pub struct CommonArgs {
    /// FMI version: 2 (FMI 2.0, read by every importer) or 3 (FMI 3.0).
    #[arg(long, value_name = "2|3", default_value = "2")]
    pub fmi: String,
    /// The FMU to write (`.fmu`).
    #[arg(long, value_name = "PATH")]
    pub out: PathBuf,
    /// The shared library to pack (default: `libabsbench_fmu.so` beside this executable, or
    /// `$ABSBENCH_FMU_LIBRARY`).
    #[arg(long, value_name = "PATH")]
    pub library: Option<PathBuf>,
}

/// `absbench fmu export controller`.
#[derive(Debug, Args)]
pub struct ControllerArgs {
    /// The controller kind (paper-fuzzy, fuzzy-tuned, none, bang-bang, pi, bosch, oracle).
    #[arg(long, value_name = "KIND")]
    pub kind: String,
    /// A folder with the kind's `.fis` files (paper-fuzzy: road_type.fis and pressure.fis;
    /// fuzzy-tuned: road_type_tuned.fis and pressure_tuned.fis); default the shipped ones.
    #[arg(long, value_name = "DIR")]
    pub fis_dir: Option<PathBuf>,
    /// Take the controller's parameters (and its model of the bench) from this scenario's
    /// `[controller]` instead of the kind's defaults.
    #[arg(long, value_name = "SCENARIO.toml")]
    pub scenario: Option<PathBuf>,
    #[command(flatten)]
    pub common: CommonArgs,
}

/// `absbench fmu export bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// The scenario (TOML): its bench, surfaces, sensors, driver demand and movements.
    pub scenario: PathBuf,
    #[command(flatten)]
    pub common: CommonArgs,
}

/// Runs `absbench fmu …`.
///
/// # Errors
/// Bad input (exit 2), naming the file or the flag.
pub fn run(cmd: FmuCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        FmuCommand::Export(ExportCommand::Controller(a)) => export_controller(&a),
        FmuCommand::Export(ExportCommand::Bench(a)) => export_bench(&a),
    }
}

fn fmi_version(text: &str) -> anyhow::Result<FmiVersion> {
    match text.trim() {
        "2" | "2.0" => Ok(FmiVersion::V2),
        "3" | "3.0" => Ok(FmiVersion::V3),
        other => bail!("--fmi {other}: give 2 (FMI 2.0) or 3 (FMI 3.0)"),
    }
}

fn kind_names() -> String {
    ControllerKind::ALL_WITH_TUNED
        .iter()
        .map(ControllerKind::name)
        .collect::<Vec<_>>()
        .join(", ")
}

/// The shared library: `--library`, else `$ABSBENCH_FMU_LIBRARY`, else beside this executable.
///
/// # Errors
/// None of them names an existing file.
pub fn find_library(given: Option<&Path>) -> anyhow::Result<PathBuf> {
    const HINT: &str = "build it with `cargo build --release -p absbench-fmu`";
    if let Some(p) = given {
        if p.is_file() {
            return Ok(p.to_path_buf());
        }
        bail!("--library {}: no such file ({HINT})", p.display());
    }
    if let Some(p) = std::env::var_os(LIBRARY_ENV) {
        let p = PathBuf::from(p);
        if p.is_file() {
            return Ok(p);
        }
        bail!("{LIBRARY_ENV}={}: no such file ({HINT})", p.display());
    }
    let name = format!(
        "{}{}{}",
        std::env::consts::DLL_PREFIX,
        absbench_fmu::MODEL_IDENTIFIER,
        std::env::consts::DLL_SUFFIX
    );
    let exe = std::env::current_exe().context("finding this executable's folder")?;
    let dir = exe.parent().unwrap_or(Path::new("."));
    let candidate = dir.join(&name);
    if candidate.is_file() {
        return Ok(candidate);
    }
    bail!(
        "the FMU library {name} is not beside {} (give --library PATH or {LIBRARY_ENV}; {HINT})",
        exe.display()
    )
}

fn export_controller(a: &ControllerArgs) -> anyhow::Result<ExitCode> {
    let fmi = fmi_version(&a.common.fmi)?;
    let kind = ControllerKind::from_name(a.kind.trim()).with_context(|| {
        format!(
            "--kind {}: unknown controller kind (one of {})",
            a.kind,
            kind_names()
        )
    })?;
    let mut config = match &a.scenario {
        Some(path) => {
            let s = Scenario::from_path(path).map_err(|e| anyhow::anyhow!("{e}"))?;
            let s = s.with_controller(kind);
            s.controller.config().clone()
        }
        None => ControllerConfig::default_for(kind),
    };
    if let Some(dir) = &a.fis_dir {
        let (road, pressure) = match kind {
            ControllerKind::PaperFuzzy => (shipped::ROAD_TYPE_FIS_NAME, shipped::PRESSURE_FIS_NAME),
            ControllerKind::FuzzyTuned => (
                shipped::TUNED_ROAD_TYPE_FIS_NAME,
                shipped::TUNED_PRESSURE_FIS_NAME,
            ),
            other => bail!(
                "--fis-dir {}: the {other} controller uses no .fis files",
                dir.display()
            ),
        };
        if !dir.is_dir() {
            bail!("--fis-dir {}: no such folder", dir.display());
        }
        let road_path = dir.join(road);
        let pressure_path = dir.join(pressure);
        for p in [&road_path, &pressure_path] {
            if !p.is_file() {
                bail!("--fis-dir {}: missing {}", dir.display(), p.display());
            }
        }
        if let ControllerConfig::PaperFuzzy(p) | ControllerConfig::FuzzyTuned(p) = &mut config {
            p.road_fis = Some(road_path);
            p.pressure_fis = Some(pressure_path);
        }
    }
    // Loads the .fis files and validates the parameters: what instantiation will do.
    ControllerPlan::new(config.clone()).map_err(|e| anyhow::anyhow!("controller {kind}: {e}"))?;
    let library = find_library(a.common.library.as_deref())?;
    let (unit, files) = UnitConfig::controller(&config, fmi).map_err(|e| anyhow::anyhow!("{e}"))?;
    pack(&unit, &files, &library, &a.common.out)?;
    println!(
        "wrote {} (controller {kind}, FMI {})",
        a.common.out.display(),
        fmi_label(fmi)
    );
    Ok(ExitCode::SUCCESS)
}

fn fmi_label(v: FmiVersion) -> &'static str {
    match v {
        FmiVersion::V2 => "2.0",
        FmiVersion::V3 => "3.0",
    }
}

/// The string values of a scenario that name files (relative to its folder): the surfaces'
/// `csv` curves and the controller's `road_fis` / `pressure_fis`.
fn referenced_files(text: &str) -> Vec<String> {
    let Ok(table) = text.parse::<toml::Table>() else {
        return Vec::new();
    };
    let mut out = Vec::new();
    if let Some(toml::Value::Array(surfaces)) = table.get("surface") {
        for s in surfaces {
            if let Some(toml::Value::String(c)) = s.get("csv") {
                out.push(c.clone());
            }
        }
    }
    if let Some(c) = table.get("controller") {
        for key in ["road_fis", "pressure_fis"] {
            if let Some(toml::Value::String(f)) = c.get(key) {
                out.push(f.clone());
            }
        }
    }
    out.sort();
    out.dedup();
    out
}

fn export_bench(a: &BenchArgs) -> anyhow::Result<ExitCode> {
    let fmi = fmi_version(&a.common.fmi)?;
    let path = &a.scenario;
    let scenario = Scenario::from_path(path).map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let base = path.parent().unwrap_or(Path::new(""));
    let scenario_name = path.file_name().map_or_else(
        || "scenario.toml".to_owned(),
        |n| n.to_string_lossy().into_owned(),
    );
    // Each file the scenario refers to goes into resources/ beside it under its own name, and the
    // scenario's copy refers to it there.
    let mut files = Vec::new();
    let mut taken = vec![
        scenario_name.clone(),
        absbench_fmu::RESOURCE_CONFIG.to_owned(),
    ];
    for (i, reference) in referenced_files(&text).into_iter().enumerate() {
        let source = base.join(&reference);
        let stem = Path::new(&reference)
            .file_name()
            .map_or_else(|| format!("file{i}"), |n| n.to_string_lossy().into_owned());
        let mut name = stem.clone();
        if taken.contains(&name) {
            name = format!("{i}_{stem}");
        }
        taken.push(name.clone());
        for quote in ['"', '\''] {
            text = text.replace(
                &format!("{quote}{reference}{quote}"),
                &format!("{quote}{name}{quote}"),
            );
        }
        files.push(ResourceFile {
            name,
            source: ResourceSource::File(source),
        });
    }
    files.push(ResourceFile {
        name: scenario_name.clone(),
        source: ResourceSource::Bytes(text.into_bytes()),
    });
    let library = find_library(a.common.library.as_deref())?;
    let unit = UnitConfig::bench(
        BenchUnitConfig {
            scenario: scenario_name,
        },
        scenario.control_period_s,
        fmi,
    );
    pack(&unit, &files, &library, &a.common.out)?;
    println!(
        "wrote {} (bench of {}, FMI {})",
        a.common.out.display(),
        path.display(),
        fmi_label(fmi)
    );
    Ok(ExitCode::SUCCESS)
}

/// Writes the FMU.
fn pack(
    unit: &UnitConfig,
    files: &[ResourceFile],
    library: &Path,
    out: &Path,
) -> anyhow::Result<()> {
    // The pack builds the unit from its staged resources, as instantiation will: a unit that
    // would not instantiate is never written.
    absbench_fmu::pack::pack(out, unit, library, files)
        .map(|_| ())
        .map_err(|e| match e {
            // Its message starts with the path already.
            absbench_fmu::pack::PackError::NotAFile(..) => anyhow::anyhow!("{e}"),
            e => anyhow::anyhow!("{}: {e}", out.display()),
        })
}
