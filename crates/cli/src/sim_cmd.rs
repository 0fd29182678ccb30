//! `absbench run | compare | paper`: closed-loop runs of scenario files, their traces, metrics, plots
//! and the paper's tests.
//!
//! Exit codes: 0 done; 1 a warning under `--strict` (an implausible value, a run without
//! standstill, a poor estimate, a controller fault); 2 bad input or setup, or a run that failed
//! (file, line and reason named); 130 / 143 interrupted by SIGINT / SIGTERM, after the data are
//! written.

mod curve;
mod exec;
mod figures;
pub(crate) mod plot;
pub(crate) mod report;

use std::fs;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use absbench_control::ControllerKind;
use absbench_sim::Scenario;
use absbench_sim::metrics::Summary;
use absbench_sim::sink::TraceFormat;
use anyhow::{Context, bail};
use clap::{Args, Subcommand, ValueEnum};
use rayon::prelude::*;

pub(crate) use exec::{
    FileSink, Outcome, RunOptions, Status, run_warnings, simulate, write_summary_with,
};

use crate::output::OutputDir;
use crate::signals;

/// Simulation subcommands.
#[derive(Debug, Subcommand)]
pub enum SimCommand {
    /// Runs the paper's tests (Figs. 13–16) and writes their figures and a report (start here).
    Paper(PaperArgs),
    /// Runs one scenario: writes the trace, summary.json and plots (PNG, SVG), prints a summary table.
    Run(RunArgs),
    /// Runs several controllers on the same scenario: one table and overlay plots.
    Compare(CompareArgs),
}

/// The trace file's format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FormatArg {
    /// `trace.csv`, 9 significant digits.
    Csv,
    /// `trace.parquet`, full precision, in columns (pandas, polars, MATLAB read it directly).
    Parquet,
}

impl From<FormatArg> for TraceFormat {
    fn from(f: FormatArg) -> Self {
        match f {
            FormatArg::Csv => TraceFormat::Csv,
            FormatArg::Parquet => TraceFormat::Parquet,
        }
    }
}

/// Options every simulation command shares.
#[derive(Debug, Args)]
pub struct CommonArgs {
    /// Trace format.
    #[arg(long, value_enum, default_value = "csv")]
    pub format: FormatArg,
    /// Exit with code 1 when there is a warning (an implausible value, no standstill, a poor
    /// estimate, a controller fault).
    #[arg(long)]
    pub strict: bool,
    /// Write into an output folder that absbench did not write (its files may be overwritten).
    #[arg(long)]
    pub force: bool,
}

/// `absbench run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The scenario file (TOML).
    pub scenario: PathBuf,
    /// Overrides the scenario's controller: none, paper-fuzzy, bang-bang, pi, bosch, oracle.
    #[arg(long)]
    pub controller: Option<String>,
    /// Output folder (default: out/NAME, NAME being the scenario's name).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Skip the plots (and the run of the simplified model they show beside the bench).
    #[arg(long)]
    pub no_plots: bool,
    #[command(flatten)]
    pub common: CommonArgs,
}

/// `absbench compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// The scenario file (TOML).
    pub scenario: PathBuf,
    /// Controllers to compare, comma-separated (e.g. paper-fuzzy,bosch,oracle).
    #[arg(long, value_delimiter = ',', required = true)]
    pub controllers: Vec<String>,
    /// Output folder (default: out/NAME-compare, NAME being the scenario's name).
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub common: CommonArgs,
}

/// `absbench paper`.
#[derive(Debug, Args)]
pub struct PaperArgs {
    /// Output folder.
    #[arg(long, default_value = "out/paper")]
    pub out: PathBuf,
    /// Folder of the paper's scenarios (default: scenarios/paper, from the current folder or the
    /// source tree).
    #[arg(long)]
    pub scenarios: Option<PathBuf>,
    /// Folder of the braking-in-a-curve scenarios, a section of the report that is not in the
    /// paper's figures (default: `curve` beside the paper's folder; the section is skipped, with
    /// a warning, when that folder does not exist).
    #[arg(long)]
    pub curve: Option<PathBuf>,
    #[command(flatten)]
    pub common: CommonArgs,
}

/// Runs one simulation subcommand.
pub fn run(cmd: SimCommand) -> anyhow::Result<ExitCode> {
    // The handlers are installed once the inputs are read (`start_runs`): until then a signal
    // ends the process as usual, since nothing has been computed yet (and reading a file cannot
    // be interrupted by a flag).
    match cmd {
        SimCommand::Run(a) => cmd_run(&a),
        SimCommand::Compare(a) => cmd_compare(&a),
        SimCommand::Paper(a) => cmd_paper(&a),
    }
}

/// Writes to stdout, ignoring a closed pipe (`absbench paper | head` must not panic).
pub(crate) fn say(text: &str) {
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    let _ = out.write_all(text.as_bytes());
    let _ = out.flush();
}

/// Writes a warning line to stderr, ignoring write errors.
pub(crate) fn warn(text: &str) {
    use std::io::Write as _;
    let _ = writeln!(std::io::stderr().lock(), "warning: {text}");
}

pub(crate) fn parse_kind(name: &str) -> anyhow::Result<ControllerKind> {
    ControllerKind::from_name(name.trim()).ok_or_else(|| {
        let names: Vec<&str> = ControllerKind::ALL_WITH_TUNED
            .iter()
            .map(|k| k.name())
            .collect();
        anyhow::anyhow!(
            "unknown controller `{name}` (expected one of {})",
            names.join(", ")
        )
    })
}

/// A scenario name made safe as one folder name.
pub(crate) fn folder_name(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() {
        "scenario".to_owned()
    } else {
        s
    }
}

/// Prepares an output folder for `command`, clearing what absbench wrote there before, so that
/// two runs never mix; from here on SIGINT and SIGTERM stop the runs cooperatively.
pub(crate) fn prepare_out(path: &Path, command: &str, force: bool) -> anyhow::Result<OutputDir> {
    signals::install()?;
    let dir = OutputDir::prepare(path, command, force)?;
    dir.clear_owned()?;
    Ok(dir)
}

/// Renders a figure with `f` (which writes `STEM.png` and `STEM.svg`) and moves both into place
/// as `NAME.png` and `NAME.svg`.
pub(crate) fn figure(
    dir: &OutputDir,
    name: &str,
    f: impl FnOnce(&Path) -> anyhow::Result<[PathBuf; 2]>,
) -> anyhow::Result<[PathBuf; 2]> {
    let stem = dir.render_stem(name);
    let [png, svg] = f(&stem)?;
    Ok([
        dir.adopt(&png, Path::new(&format!("{name}.png")))?,
        dir.adopt(&svg, Path::new(&format!("{name}.svg")))?,
    ])
}

/// The exit code after the runs: 130/143 if a signal stopped them, else 2 if a run failed, else 1
/// if `strict` and there is a warning, else 0. Prints the failures and warnings.
fn finish(outcomes: &[&Outcome], strict: bool, what: &str) -> anyhow::Result<ExitCode> {
    for o in outcomes {
        for w in &o.warnings {
            warn(&format!(
                "{} ({}): {w}",
                o.scenario.name, o.summary.controller
            ));
        }
    }
    if let Some(code) = signals::exit_code() {
        eprintln!("interrupted: the runs so far are written to {what}");
        return Ok(ExitCode::from(code));
    }
    let failed: Vec<String> = outcomes
        .iter()
        .filter_map(|o| {
            o.error.as_ref().map(|e| {
                format!(
                    "{} ({}): run failed: {e}",
                    o.scenario.path.display(),
                    o.summary.controller
                )
            })
        })
        .collect();
    if !failed.is_empty() {
        bail!("{} (partial results written to {what})", failed.join("; "));
    }
    if strict && outcomes.iter().any(|o| !o.warnings.is_empty()) {
        eprintln!("--strict: there were warnings");
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}

fn opt(v: Option<f64>, digits: usize) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:.digits$}"),
        _ => "-".to_owned(),
    }
}

/// The short summary table of one run.
pub(crate) fn summary_table(s: &Summary) -> String {
    let mut out = String::new();
    out.push_str(&format!(
        "scenario {}  controller {}\n",
        s.scenario, s.controller
    ));
    out.push_str(&format!(
        "  stopping distance {} m, time {} s{}\n",
        opt(s.stopping_distance_m, 2),
        opt(s.stopping_time_s, 3),
        if s.stopped { "" } else { " (no standstill)" }
    ));
    out.push_str(&format!(
        "  adhesion utilisation {} (R13-H window {}), mean deceleration {} m/s²\n",
        opt(s.adhesion_utilization, 3),
        opt(s.adhesion_utilization_r13h, 3),
        opt(s.mean_deceleration_mps2, 2)
    ));
    out.push_str(&format!(
        "  wheel lock time {:.3} s, max slip above cut-out {}, side force kept {}\n",
        s.wheel_lock_time_s,
        opt(s.max_slip_above_cutout, 3),
        opt(s.side_force_kept, 3)
    ));
    out.push_str(&format!(
        "  v̂ RMSE {} m/s, µ̂ RMSE {}, road type accuracy {}, pressure cycles {} /s\n",
        opt(s.belt_speed_estimate_rmse_mps, 3),
        opt(s.mu_estimate_rmse, 3),
        opt(s.road_type_accuracy, 3),
        opt(s.pressure_cycles_per_s, 1)
    ));
    out.push_str("  segment              class  from_s  slip p10   p50   p90  µ/µ*\n");
    for g in &s.segments {
        out.push_str(&format!(
            "  {:<20} {:<5} {:>7} {:>9} {:>5} {:>5} {:>5}\n",
            g.road,
            g.road_class.map_or("-", |c| c.name()),
            opt(g.from_s, 2),
            opt(g.slip_p10, 3),
            opt(g.slip_p50, 3),
            opt(g.slip_p90, 3),
            opt(g.mu_utilization, 3)
        ));
    }
    out
}

fn cmd_run(a: &RunArgs) -> anyhow::Result<ExitCode> {
    let mut scenario = Scenario::from_path(&a.scenario)?;
    if let Some(k) = &a.controller {
        scenario = scenario.with_controller(parse_kind(k)?);
    }
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(folder_name(&scenario.name)));
    let dir = prepare_out(&out, "run", a.common.force)?;
    let opts = RunOptions {
        format: a.common.format.into(),
        progress: true,
    };
    let o = simulate(&scenario, Some(&dir), opts)?;
    let mut sim = None;
    if !a.no_plots && o.status == Status::Completed {
        // The paper's figures set the bench ("real") beside the simplified model ("simulated": ideal
        // brake and sensors) run with the same controller.
        let sdir = dir.subdir(Path::new("simulated"))?;
        let mut s = simulate(
            &scenario.simplified(),
            Some(&sdir),
            RunOptions {
                progress: false,
                ..opts
            },
        )?;
        s.model = "simulated model";
        figure(&dir, "figure", |stem| {
            figures::run_figure(stem, &o, Some(&s))
        })?;
        sim = Some(s);
    }
    say(&summary_table(&o.summary));
    say(&format!("wrote {}\n", out.display()));
    let mut all = vec![&o];
    all.extend(sim.as_ref());
    finish(&all, a.common.strict, &out.display().to_string())
}

fn cmd_compare(a: &CompareArgs) -> anyhow::Result<ExitCode> {
    let scenario = Scenario::from_path(&a.scenario)?;
    let mut kinds: Vec<ControllerKind> = Vec::with_capacity(a.controllers.len());
    for k in &a.controllers {
        let kind = parse_kind(k)?;
        if !kinds.contains(&kind) {
            kinds.push(kind);
        }
    }
    if kinds.is_empty() {
        bail!("--controllers: give at least one controller");
    }
    let out = a.out.clone().unwrap_or_else(|| {
        Path::new("out").join(format!("{}-compare", folder_name(&scenario.name)))
    });
    let dir = prepare_out(&out, "compare", a.common.force)?;
    let opts = RunOptions {
        format: a.common.format.into(),
        progress: false,
    };
    let outcomes: Vec<Outcome> = kinds
        .par_iter()
        .map(|&k| {
            let sub = dir.subdir(Path::new(k.name()))?;
            simulate(&scenario.with_controller(k), Some(&sub), opts)
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let table = report::comparison(&outcomes);
    dir.write_atomic(Path::new("comparison.md"), table.markdown.as_bytes())?;
    dir.write_atomic(Path::new("comparison.csv"), table.csv.as_bytes())?;
    let summaries: Vec<&Summary> = outcomes.iter().map(|o| &o.summary).collect();
    let json = serde_json::to_string_pretty(&summaries)? + "\n";
    dir.write_atomic(Path::new("comparison.json"), json.as_bytes())?;
    figure(&dir, "overlay", |stem| {
        figures::overlay_figure(stem, &outcomes)
    })?;
    say(&table.text);
    say(&format!("wrote {}\n", out.display()));
    let all: Vec<&Outcome> = outcomes.iter().collect();
    finish(&all, a.common.strict, &out.display().to_string())
}

fn paper_dir(a: &PaperArgs) -> PathBuf {
    if let Some(d) = &a.scenarios {
        return d.clone();
    }
    let local = PathBuf::from("scenarios/paper");
    if local.is_dir() {
        return local;
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper")
}

fn cmd_paper(a: &PaperArgs) -> anyhow::Result<ExitCode> {
    let dir = paper_dir(a);
    let mut files: Vec<PathBuf> = fs::read_dir(&dir)
        .with_context(|| format!("reading the paper's scenarios in {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    if files.is_empty() {
        bail!("{}: no .toml scenarios found", dir.display());
    }
    let scenarios = files
        .iter()
        .map(|f| Scenario::from_path(f).map_err(anyhow::Error::from))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let (curve_scenarios, curve_skipped) = match &a.curve {
        Some(d) => (curve::read_scenarios(d)?, None),
        None => {
            let d = dir.parent().unwrap_or(Path::new(".")).join("curve");
            if d.is_dir() {
                (curve::read_scenarios(&d)?, None)
            } else {
                let why = format!("no curve scenarios at {}", d.display());
                warn(&format!("{why}: the braking-in-a-curve section is skipped"));
                (Vec::new(), Some(why))
            }
        }
    };
    let out = prepare_out(&a.out, "paper", a.common.force)?;
    let opts = RunOptions {
        format: a.common.format.into(),
        progress: false,
    };
    let stem_of = |s: &Scenario| {
        s.path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| s.name.clone())
    };
    // Each test twice: the "real" bench and the "simulated" simplified model, same controller.
    // And every controller on the same bench, for a comparison against the oracle.
    let runs: Vec<(Outcome, Outcome, Vec<Summary>)> = scenarios
        .par_iter()
        .map(|s| -> anyhow::Result<_> {
            let test = out.subdir(Path::new(&stem_of(s)))?;
            let sim_dir = test.subdir(Path::new("simulated"))?;
            let others = ControllerKind::ALL
                .iter()
                .map(|&k| simulate(&s.with_controller(k), None, opts).map(|o| o.summary))
                .collect::<anyhow::Result<Vec<_>>>()?;
            let mut simulated = simulate(&s.simplified(), Some(&sim_dir), opts)?;
            simulated.model = "simulated model";
            Ok((simulate(s, Some(&test), opts)?, simulated, others))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let mut tests = Vec::with_capacity(runs.len());
    for (real, sim, controllers) in runs {
        let stem = stem_of(&real.scenario);
        let test = out.subdir(Path::new(&stem))?;
        let plots = figure(&test, "figure", |st| {
            figures::run_figure(st, &real, Some(&sim))
        })?;
        tests.push(report::PaperTest {
            stem,
            real,
            simulated: sim,
            controllers,
            figure_png: plots[0].clone(),
            figure_svg: plots[1].clone(),
        });
    }
    let curves = curve::CurveSection {
        tests: curve::run_tests(&out, &curve_scenarios, opts)?,
        skipped: curve_skipped,
    };
    let rep = report::paper_report(&tests, &curves);
    out.write_atomic(Path::new("report.md"), rep.markdown.as_bytes())?;
    out.write_atomic(Path::new("report.html"), rep.html.as_bytes())?;
    say(&rep.text);
    say(&format!(
        "wrote {} and {}\n",
        a.out.join("report.md").display(),
        a.out.join("report.html").display()
    ));
    let mut all: Vec<&Outcome> = tests.iter().flat_map(|t| [&t.real, &t.simulated]).collect();
    all.extend(curves.tests.iter().map(curve::CurveTest::own_run));
    finish(&all, a.common.strict, &a.out.display().to_string())
}
