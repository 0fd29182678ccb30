//! `absbench run | compare | paper`: closed-loop runs of scenario files, their traces, metrics, plots
//! and the paper's tests.

mod figures;
mod plot;
mod report;

use std::fs;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use absbench_control::ControllerKind;
use absbench_sim::metrics::{self, Summary};
use absbench_sim::{RunError, Scenario, Trace};
use anyhow::{Context, bail};
use clap::{Args, Subcommand};
use rayon::prelude::*;

/// Simulation subcommands.
#[derive(Debug, Subcommand)]
pub enum SimCommand {
    /// Runs the paper's tests (Figs. 13–16) and writes their figures and a report (start here).
    Paper(PaperArgs),
    /// Runs one scenario: writes trace.csv, summary.json and plots (PNG, SVG), prints a summary table.
    Run(RunArgs),
    /// Runs several controllers on the same scenario: one table and overlay plots.
    Compare(CompareArgs),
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
}

/// Runs one simulation subcommand.
pub fn run(cmd: SimCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        SimCommand::Run(a) => cmd_run(&a),
        SimCommand::Compare(a) => cmd_compare(&a),
        SimCommand::Paper(a) => cmd_paper(&a),
    }
}

/// Writes to stdout, ignoring a closed pipe (`absbench paper | head` must not panic).
fn say(text: &str) {
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    let _ = out.write_all(text.as_bytes());
    let _ = out.flush();
}

/// Writes a warning line to stderr, ignoring write errors.
fn warn(text: &str) {
    use std::io::Write as _;
    let _ = writeln!(std::io::stderr().lock(), "warning: {text}");
}

fn parse_kind(name: &str) -> anyhow::Result<ControllerKind> {
    ControllerKind::from_name(name.trim()).ok_or_else(|| {
        let names: Vec<&str> = ControllerKind::ALL.iter().map(|k| k.name()).collect();
        anyhow::anyhow!(
            "unknown controller `{name}` (expected one of {})",
            names.join(", ")
        )
    })
}

/// A scenario name made safe as one folder name.
fn folder_name(name: &str) -> String {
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

fn create_dir(dir: &Path) -> anyhow::Result<()> {
    fs::create_dir_all(dir).with_context(|| format!("creating output folder {}", dir.display()))
}

/// A finished (or partial) run with its metrics.
pub(crate) struct Outcome {
    pub scenario: Scenario,
    pub trace: Trace,
    pub summary: Summary,
    pub error: Option<String>,
}

/// Runs a scenario and computes its metrics; a failed run keeps its partial trace.
pub(crate) fn simulate(scenario: &Scenario) -> Outcome {
    let (trace, error) = match absbench_sim::run(scenario) {
        Ok(r) => (r.trace, None),
        Err(RunError { trace, error }) => (trace, Some(error.to_string())),
    };
    let summary = metrics::summarize(
        &trace,
        &scenario.metrics_config(),
        &scenario.name,
        scenario.controller_kind().name(),
    );
    Outcome {
        scenario: scenario.clone(),
        trace,
        summary,
        error,
    }
}

/// Writes trace.csv and summary.json into `dir`.
pub(crate) fn write_outputs(dir: &Path, o: &Outcome) -> anyhow::Result<()> {
    create_dir(dir)?;
    let csv = dir.join("trace.csv");
    let f = fs::File::create(&csv).with_context(|| format!("creating {}", csv.display()))?;
    o.trace
        .write_csv(f)
        .with_context(|| format!("writing {}", csv.display()))?;
    let json = dir.join("summary.json");
    let text = serde_json::to_string_pretty(&o.summary).context("serialising the summary")?;
    fs::write(&json, text + "\n").with_context(|| format!("writing {}", json.display()))?;
    Ok(())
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
        "  wheel lock time {:.3} s, max slip above cut-out {}\n",
        s.wheel_lock_time_s,
        opt(s.max_slip_above_cutout, 3)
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
    let o = simulate(&scenario);
    write_outputs(&out, &o)?;
    if let Some(e) = &o.error {
        bail!(
            "{}: run failed: {e} (partial results written to {})",
            scenario.path.display(),
            out.display()
        );
    }
    if !a.no_plots {
        // The paper's figures set the bench ("real") beside the simplified model ("simulated": ideal
        // brake and sensors) run with the same controller.
        let sim = simulate(&scenario.simplified());
        write_outputs(&out.join("simulated"), &sim)?;
        figures::run_figure(&out.join("figure"), &o, Some(&sim))?;
    }
    say(&summary_table(&o.summary));
    say(&format!("wrote {}\n", out.display()));
    Ok(ExitCode::SUCCESS)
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
    create_dir(&out)?;
    let outcomes: Vec<Outcome> = kinds
        .par_iter()
        .map(|&k| simulate(&scenario.with_controller(k)))
        .collect();
    for o in &outcomes {
        write_outputs(&out.join(o.scenario.controller_kind().name()), o)?;
    }
    let table = report::comparison(&outcomes);
    fs::write(out.join("comparison.md"), &table.markdown)
        .with_context(|| format!("writing {}", out.join("comparison.md").display()))?;
    fs::write(out.join("comparison.csv"), &table.csv)
        .with_context(|| format!("writing {}", out.join("comparison.csv").display()))?;
    let summaries: Vec<&Summary> = outcomes.iter().map(|o| &o.summary).collect();
    fs::write(
        out.join("comparison.json"),
        serde_json::to_string_pretty(&summaries)? + "\n",
    )
    .with_context(|| format!("writing {}", out.join("comparison.json").display()))?;
    figures::overlay_figure(&out.join("overlay"), &outcomes)?;
    say(&table.text);
    for o in &outcomes {
        if let Some(e) = &o.error {
            warn(&format!(
                "{} failed: {e} (partial results kept)",
                o.summary.controller
            ));
        }
    }
    say(&format!("wrote {}\n", out.display()));
    if outcomes.iter().any(|o| o.error.is_some()) {
        bail!("{}: at least one run failed", scenario.path.display());
    }
    Ok(ExitCode::SUCCESS)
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
    create_dir(&a.out)?;
    // Each test twice: the "real" bench and the "simulated" simplified model, same controller.
    // And every controller on the same bench, for a comparison against the oracle.
    let runs: Vec<(Outcome, Outcome, Vec<Summary>)> = scenarios
        .par_iter()
        .map(|s| {
            let others = ControllerKind::ALL
                .iter()
                .map(|&k| simulate(&s.with_controller(k)).summary)
                .collect();
            (simulate(s), simulate(&s.simplified()), others)
        })
        .collect();
    let mut tests = Vec::with_capacity(runs.len());
    for (real, sim, controllers) in runs {
        let stem = real
            .scenario
            .path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| real.scenario.name.clone());
        let dir = a.out.join(&stem);
        write_outputs(&dir, &real)?;
        write_outputs(&dir.join("simulated"), &sim)?;
        let plots = figures::run_figure(&dir.join("figure"), &real, Some(&sim))?;
        tests.push(report::PaperTest {
            stem,
            real,
            simulated: sim,
            controllers,
            figure_png: plots[0].clone(),
            figure_svg: plots[1].clone(),
        });
    }
    let rep = report::paper_report(&tests);
    let md = a.out.join("report.md");
    fs::write(&md, &rep.markdown).with_context(|| format!("writing {}", md.display()))?;
    let html = a.out.join("report.html");
    fs::write(&html, &rep.html).with_context(|| format!("writing {}", html.display()))?;
    say(&rep.text);
    for t in &tests {
        if let Some(e) = &t.real.error {
            warn(&format!(
                "{}: run failed: {e} (partial results kept)",
                t.stem
            ));
        }
    }
    say(&format!("wrote {} and {}\n", md.display(), html.display()));
    if tests.iter().any(|t| t.real.error.is_some()) {
        bail!("at least one of the paper's runs failed");
    }
    Ok(ExitCode::SUCCESS)
}
