//! `absbench rig SCENARIO --bench sim|udp://HOST:PORT --out DIR`: the scenario's test program
//! (controller, driver demand, movements) run in real time against a bench, as the four threads of
//! `absbench_rig` (control, movements, supervisor, acquisition), or tick by tick with `--lockstep`.
//!
//! The output folder is `absbench run`'s: `trace.csv` (the same channels), `summary.json`
//! (`status` running → completed | failed | interrupted | fail-safe, `reason`, `at_s`, metrics,
//! warnings) plus the rig's `timing` and counters, and `rig.csv` (the rig's own channels).
//!
//! Exit codes: 0 completed; 2 bad input or setup (a scenario error, a bench unreachable or busy,
//! a test the supervisor refused: nothing moved); 3 fail-safe (a fault during the test: the
//! valve followed the driver's demand, the actuators held, the data are written); 130 / 143
//! stopped by SIGINT / SIGTERM (the valve released, the data written).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use absbench_link::{BenchLink, LinkError, SimLink, UdpLink};
use absbench_rig::{End, Mode, RIG_CHANNELS, Rig, RigOptions, RigOutcome};
use absbench_sim::metrics;
use absbench_sim::sink::TraceFormat;
use absbench_sim::{RunPlan, Scenario, StopReason, TraceSink};
use anyhow::{Context, bail};
use clap::Args;
use serde_json::{Map, Value, json};

use crate::output::OutputDir;
use crate::signals;
use crate::sim_cmd::{
    FileSink, Outcome, Status, folder_name, prepare_out, run_warnings, summary_table,
    write_summary_with,
};

/// How long the rig waits for a bench to answer the handshake.
pub const CONNECT_TIMEOUT: Duration = Duration::from_millis(1500);

/// Exit code of a test ended fail-safe.
const EXIT_FAIL_SAFE: u8 = 3;

/// `absbench rig`.
#[derive(Debug, Args)]
pub struct RigArgs {
    /// The scenario file (TOML): its controller, driver demand and movements are the test program.
    pub scenario: PathBuf,
    /// The bench: `sim` (simulated in this process) or `udp://HOST:PORT` (`absbench virtual-bench`
    /// or a real bench speaking the same protocol).
    #[arg(long, value_name = "sim|udp://HOST:PORT")]
    pub bench: String,
    /// Output folder (default: out/NAME-rig, NAME being the scenario's name).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Tick by tick with the bench, as fast as both can (give `--lockstep` to the virtual bench
    /// too): reproduces `absbench run` bit for bit.
    #[arg(long)]
    pub lockstep: bool,
    /// Control steps in a row that may overrun their period before the fail-safe.
    #[arg(long, value_name = "N", default_value_t = 3)]
    pub max_overruns: u32,
    /// Write into an output folder that absbench did not write (its files may be overwritten).
    #[arg(long)]
    pub force: bool,
}

pub(crate) fn connect(bench: &str, plan: &RunPlan) -> anyhow::Result<Box<dyn BenchLink>> {
    if bench == "sim" {
        let link = SimLink::new(plan.bench.clone()).context("--bench sim")?;
        return Ok(Box::new(link));
    }
    if !bench.starts_with("udp://") {
        bail!("--bench `{bench}`: expected `sim` or `udp://HOST:PORT`");
    }
    match UdpLink::connect(bench, CONNECT_TIMEOUT) {
        Ok(link) => Ok(Box::new(link)),
        Err(e @ (LinkError::Unreachable { .. } | LinkError::Busy { .. })) => {
            bail!("--bench {bench}: {e}; nothing was started")
        }
        Err(e) => bail!("--bench {bench}: {e}"),
    }
}

/// Runs `absbench rig`.
pub fn run(a: &RigArgs) -> anyhow::Result<ExitCode> {
    if a.max_overruns == 0 {
        bail!("--max-overruns 0: give at least 1");
    }
    let scenario = Scenario::from_path(&a.scenario)?;
    let plan = RunPlan::new(&scenario)
        .with_context(|| format!("{}: building the test", scenario.path.display()))?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(format!("{}-rig", folder_name(&scenario.name))));
    let dir = prepare_out(&out, "rig", a.force)?;
    let link = connect(&a.bench, &plan)?;
    let options = RigOptions {
        mode: if a.lockstep {
            Mode::Lockstep
        } else {
            Mode::RealTime
        },
        max_overruns: a.max_overruns,
        stop: Some(signals::stop_flag()),
        ..RigOptions::default()
    };
    let rig = Rig::new(plan, link, options)
        .with_context(|| format!("{}: the test was not started", scenario.path.display()))?;
    let Recorded { outcome: o, timing } = record(rig, &scenario, &dir, &a.bench, None)?;
    print!("{}", summary_table(&o.summary));
    print!("{timing}");
    for w in &o.warnings {
        eprintln!("warning: {w}");
    }
    println!("wrote {}", out.display());
    Ok(match o.status {
        Status::Completed | Status::Running => ExitCode::SUCCESS,
        Status::FailSafe => {
            eprintln!(
                "fail-safe: {} (at {:.3} s); the data are written to {}",
                o.error.as_deref().unwrap_or(""),
                o.at_s.unwrap_or(0.0),
                out.display()
            );
            ExitCode::from(EXIT_FAIL_SAFE)
        }
        Status::Interrupted => {
            eprintln!(
                "interrupted: the valve was released; the data are written to {}",
                out.display()
            );
            ExitCode::from(signals::exit_code().unwrap_or(130))
        }
        Status::Failed => {
            eprintln!("error: {}", o.error.as_deref().unwrap_or("the test failed"));
            ExitCode::from(2)
        }
    })
}

/// A test recorded in its folder.
pub(crate) struct Recorded {
    /// The run: status, reason, metrics, warnings, the trace in memory.
    pub outcome: Outcome,
    /// The timing report as text.
    pub timing: String,
}

/// Runs `rig` and writes its folder as `absbench rig` does: `summary.json` (`running` first),
/// `trace.csv` and `rig.csv` streamed while it goes, then the final summary with its status,
/// the metrics, the warnings and the rig's timing and counters. The trace's rows are also handed
/// to `tee` when given (a console's live view: its errors are ignored).
///
/// # Errors
/// Only when the folder cannot be written at all (the summary itself); a test that ends early
/// is an [`Outcome`] whose status says how.
pub(crate) fn record(
    rig: Rig,
    scenario: &Scenario,
    dir: &OutputDir,
    bench: &str,
    tee: Option<&mut (dyn TraceSink + Send)>,
) -> anyhow::Result<Recorded> {
    let max_overruns = rig.options().max_overruns;
    let mut o = Outcome::running(scenario);
    write_summary_with(dir, &o, None)?;
    let mut trace_file = FileSink::open_named(
        dir,
        "trace",
        TraceFormat::Csv,
        &absbench_sim::sink::trace_channel_names(),
    )?;
    let mut rig_file = FileSink::open_named(dir, "rig", TraceFormat::Csv, &RIG_CHANNELS)?;
    let result = match tee {
        Some(t) => {
            let mut both = Tee {
                file: &mut trace_file,
                tee: t,
            };
            rig.run(&mut both, &mut rig_file)
        }
        None => rig.run(&mut trace_file, &mut rig_file),
    };
    let sink_failed = result.sink_error.is_some();
    let mut close_error = None;
    if !sink_failed {
        for f in [trace_file, rig_file] {
            if let Err(e) = f.close() {
                close_error.get_or_insert(format!("{e:#}"));
            }
        }
    }
    let (status, reason) = ended(&result, &o, max_overruns);
    o.status = status;
    o.error = reason;
    o.at_s = result.at_s();
    // A trace that could not be written (a full disk) stays under its `.partial` name.
    let write_error = result
        .sink_error
        .as_ref()
        .map(|e| format!("writing the trace: {e}"))
        .or(close_error);
    if let (Some(e), Status::Completed) = (write_error, o.status) {
        o.status = Status::Failed;
        o.error = Some(e);
    }
    o.summary = metrics::summarize(
        &result.trace,
        &scenario.metrics_config(),
        &scenario.name,
        scenario.controller_kind().name(),
    );
    o.warnings.extend(result.warnings.iter().cloned());
    if !result.trace.is_empty() {
        o.warnings.extend(run_warnings(&result.trace, &o.summary));
    }
    let extra = extra_keys(bench, max_overruns, &result);
    let timing = result.timing.text();
    o.trace = result.trace;
    write_summary_with(dir, &o, Some(&extra))?;
    Ok(Recorded { outcome: o, timing })
}

/// The trace file, and a second sink that gets the same rows (its errors ignored).
struct Tee<'a> {
    file: &'a mut FileSink,
    tee: &'a mut (dyn TraceSink + Send),
}

impl TraceSink for Tee<'_> {
    fn write_rows(&mut self, columns: &[&[f64]]) -> std::io::Result<()> {
        let r = self.file.write_rows(columns);
        let _ = self.tee.write_rows(columns);
        r
    }

    fn flush(&mut self) -> std::io::Result<()> {
        let _ = self.tee.flush();
        self.file.flush()
    }

    fn finish(&mut self) -> std::io::Result<()> {
        self.file.finish()
    }
}

fn ended(r: &RigOutcome, o: &Outcome, max_overruns: u32) -> (Status, Option<String>) {
    let scenario = &o.scenario;
    let plan_period = scenario.control_period_s;
    match &r.end {
        End::Completed(StopReason::EndTime | StopReason::Standstill) => (Status::Completed, None),
        End::FailSafe(f) => (Status::FailSafe, Some(f.reason(plan_period, max_overruns))),
        End::Interrupted { .. } => (
            Status::Interrupted,
            Some("stopped by the operator (SIGINT/SIGTERM): the valve was released".to_owned()),
        ),
        End::Failed { reason, .. } => (Status::Failed, Some(reason.clone())),
    }
}

fn extra_keys(bench: &str, max_overruns: u32, r: &RigOutcome) -> Map<String, Value> {
    let mut m = Map::new();
    m.insert(
        "timing".to_owned(),
        serde_json::to_value(&r.timing).unwrap_or(Value::Null),
    );
    let fault = match &r.end {
        End::FailSafe(f) => {
            json!({ "kind": format!("{:?}", f.kind), "value": f.value, "at_s": f.at_s })
        }
        _ => Value::Null,
    };
    m.insert(
        "rig".to_owned(),
        json!({
            "bench": bench,
            "mode": r.timing.mode,
            "max_overruns": max_overruns,
            "rows": r.trace.len(),
            "channels_file": "rig.csv",
            "fault": fault,
            "frames_received": r.link.frames_received,
            "frames_lost": r.link.frames_lost,
            "frames_late": r.link.frames_late,
            "frames_duplicated": r.link.frames_duplicated,
            "datagrams_malformed": r.link.datagrams_malformed,
            "commands_sent": r.link.commands_sent,
        }),
    );
    m
}
