//! One run on disk: `summary.json` written as `running` first, the trace streamed to
//! `trace.csv.partial` (or `.parquet`) as the run goes and renamed when it ends, then the final
//! summary with its `status`. Every way a run can end leaves a readable trace and a summary that
//! says how it ended, except a kill that gives no chance to write (`SIGKILL`, a power cut): then
//! `summary.json` still says `running` and the `.partial` file holds every flushed row (CSV).

use std::path::Path;

use absbench_sim::metrics::{self, Summary};
use absbench_sim::sink::{
    CsvSink, NullSink, ParquetSink, ThreadedSink, TraceFormat, trace_channel_names,
};
use absbench_sim::{Channel, RunControl, RunPlan, Runner, Scenario, SimError, Trace, TraceSink};
use serde::Serialize;

use crate::output::{OutputDir, StreamingFile};
use crate::signals;

/// How a run ended (`status` in `summary.json`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub(crate) enum Status {
    /// Still going (written first, so that an abort shows).
    Running,
    /// Ran to its end time or standstill.
    Completed,
    /// Stopped by an error (a non-finite value, the disk); `reason` says which.
    Failed,
    /// Stopped by SIGINT or SIGTERM.
    Interrupted,
    /// A fault during a real-time test: the valve followed the driver, the actuators held.
    FailSafe,
}

/// A finished (or partial) run with its metrics.
pub(crate) struct Outcome {
    pub scenario: Scenario,
    pub trace: Trace,
    pub summary: Summary,
    /// Why the run did not complete, if it did not.
    pub error: Option<String>,
    pub status: Status,
    /// Simulated time the run ended at when it did not complete, s.
    pub at_s: Option<f64>,
    /// The scenario's warnings and the run's own (no standstill, a poor estimate, faults).
    pub warnings: Vec<String>,
    /// Which model of the bench ran: empty for the bench itself, `simulated model` for the
    /// simplified one the paper's figures set beside it (for messages).
    pub model: &'static str,
}

impl Outcome {
    /// A run of `scenario` that has not recorded anything yet: status `running`, the metrics of
    /// no rows, the scenario's warnings.
    pub(crate) fn running(scenario: &Scenario) -> Outcome {
        Outcome {
            scenario: scenario.clone(),
            trace: Trace::default(),
            summary: metrics::summarize(
                &Trace::default(),
                &scenario.metrics_config(),
                &scenario.name,
                scenario.controller_kind().name(),
            ),
            error: None,
            status: Status::Running,
            at_s: None,
            warnings: scenario.warning_lines(),
            model: "",
        }
    }
}

/// What goes into `summary.json`: the status, then the metrics.
#[derive(Serialize)]
struct SummaryFile<'a> {
    status: Status,
    #[serde(skip_serializing_if = "Option::is_none")]
    reason: Option<&'a str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    at_s: Option<f64>,
    warnings: &'a [String],
    /// The metrics (of the rows so far; of no rows while `running`).
    #[serde(flatten)]
    metrics: &'a Summary,
    /// What a command adds (the rig's timing and counters), after the metrics.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    extra: Option<&'a serde_json::Map<String, serde_json::Value>>,
}

/// Options of a run on disk.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RunOptions {
    pub format: TraceFormat,
    /// Show a progress bar on the terminal (single runs only).
    pub progress: bool,
}

/// A trace file being streamed, in either format.
pub(crate) enum FileSink {
    Csv(CsvSink<StreamingFile>),
    Parquet(Box<ParquetSink<StreamingFile>>),
}

impl TraceSink for FileSink {
    fn write_rows(&mut self, columns: &[&[f64]]) -> std::io::Result<()> {
        match self {
            Self::Csv(s) => s.write_rows(columns),
            Self::Parquet(s) => s.write_rows(columns),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        match self {
            Self::Csv(s) => s.flush(),
            Self::Parquet(s) => s.flush(),
        }
    }

    fn finish(&mut self) -> std::io::Result<()> {
        match self {
            Self::Csv(s) => s.finish(),
            Self::Parquet(s) => s.finish(),
        }
    }
}

impl FileSink {
    fn open(dir: &OutputDir, format: TraceFormat) -> anyhow::Result<FileSink> {
        Self::open_named(dir, "trace", format, &trace_channel_names())
    }

    /// Opens `STEM.csv` (or `.parquet`) in `dir` with the given columns, streaming to its
    /// `.partial` name until [`FileSink::close`].
    pub(crate) fn open_named(
        dir: &OutputDir,
        stem: &str,
        format: TraceFormat,
        names: &[&str],
    ) -> anyhow::Result<FileSink> {
        let rel = format!("{stem}.{}", format.extension());
        let file = dir.create_streaming(Path::new(&rel))?;
        let path = file.partial_path().to_path_buf();
        let ctx = |e: std::io::Error| anyhow::anyhow!("writing {}: {e}", path.display());
        Ok(match format {
            TraceFormat::Csv => FileSink::Csv(CsvSink::new(file, names).map_err(ctx)?),
            TraceFormat::Parquet => {
                FileSink::Parquet(Box::new(ParquetSink::new(file, names).map_err(ctx)?))
            }
        })
    }

    /// Ends the file and renames it into place.
    pub(crate) fn close(mut self) -> anyhow::Result<()> {
        self.finish()?;
        let file = match self {
            Self::Csv(s) => s.into_inner()?,
            Self::Parquet(s) => (*s).into_inner()?,
        };
        file.commit()?;
        Ok(())
    }
}

fn write_summary(dir: &OutputDir, o: &Outcome) -> anyhow::Result<()> {
    write_summary_with(dir, o, None)
}

/// Writes `summary.json` of `o`, with a command's own keys after the metrics.
pub(crate) fn write_summary_with(
    dir: &OutputDir,
    o: &Outcome,
    extra: Option<&serde_json::Map<String, serde_json::Value>>,
) -> anyhow::Result<()> {
    let file = SummaryFile {
        status: o.status,
        reason: o.error.as_deref(),
        at_s: o.at_s,
        warnings: &o.warnings,
        metrics: &o.summary,
        extra,
    };
    let text = serde_json::to_string_pretty(&file)? + "\n";
    dir.write_atomic(Path::new("summary.json"), text.as_bytes())?;
    Ok(())
}

pub(crate) use absbench_sim::metrics::warnings::run_warnings;

/// Runs `scenario`, streaming its trace and summary into `dir` when given (else in memory only).
///
/// # Errors
///
/// Only when nothing can be written into `dir` at all (the summary itself); a run that fails or
/// is interrupted is an [`Outcome`] whose status says so.
pub(crate) fn simulate(
    scenario: &Scenario,
    dir: Option<&OutputDir>,
    opts: RunOptions,
) -> anyhow::Result<Outcome> {
    simulate_with(scenario, dir, opts, None)
}

/// [`simulate`] with a given controller in place of the scenario's (`None`: the scenario's).
fn simulate_with(
    scenario: &Scenario,
    dir: Option<&OutputDir>,
    opts: RunOptions,
    controller: Option<Box<dyn absbench_core::Controller>>,
) -> anyhow::Result<Outcome> {
    let mut o = Outcome::running(scenario);
    if let Some(dir) = dir {
        write_summary(dir, &o)?;
    }
    let opened = dir.map(|d| {
        FileSink::open(d, opts.format)
            .and_then(|f| ThreadedSink::new(f).map_err(anyhow::Error::from))
    });
    let mut file = match opened.transpose() {
        Ok(f) => f,
        Err(e) => {
            o.status = Status::Failed;
            o.error = Some(format!("{e:#}"));
            if let Some(dir) = dir {
                write_summary(dir, &o)?;
            }
            return Ok(o);
        }
    };
    let result = run_into(scenario, &mut o.trace, file.as_mut(), opts, controller);
    // A trace that could not be written (a full disk) stays under its `.partial` name: its last
    // row may be torn. Otherwise the file is finished (a Parquet footer even after an
    // interruption) and renamed into place.
    let sink_failed = matches!(result, Err(SimError::Sink { .. }));
    let mut ended = match result {
        Ok(()) => (Status::Completed, None, None),
        Err(e) => {
            let status = if matches!(e, SimError::Interrupted { .. }) {
                Status::Interrupted
            } else {
                Status::Failed
            };
            (status, Some(e.to_string()), e.at_s())
        }
    };
    if let Some(f) = file.take()
        && !sink_failed
        && let Err(e) = f
            .into_inner()
            .map_err(anyhow::Error::from)
            .and_then(FileSink::close)
        && ended.0 != Status::Failed
    {
        ended = (
            Status::Failed,
            Some(format!("{e:#}")),
            Some(scenario_time(&o.trace)),
        );
    }
    (o.status, o.error, o.at_s) = ended;
    o.summary = metrics::summarize(
        &o.trace,
        &scenario.metrics_config(),
        &scenario.name,
        scenario.controller_kind().name(),
    );
    if !o.trace.is_empty() {
        o.warnings.extend(run_warnings(&o.trace, &o.summary));
    }
    if let Some(dir) = dir
        && let Err(e) = write_summary(dir, &o)
    {
        // The disk is full, most likely: say what happened to the run too.
        return Err(match &o.error {
            Some(reason) => e.context(format!("the run failed first: {reason}")),
            None => e,
        });
    }
    Ok(o)
}

fn scenario_time(trace: &Trace) -> f64 {
    trace.get(Channel::Time).last().copied().unwrap_or(0.0)
}

/// Builds and runs, handing the rows to the in-memory trace and, when given, the file.
fn run_into(
    scenario: &Scenario,
    trace: &mut Trace,
    file: Option<&mut ThreadedSink<FileSink>>,
    opts: RunOptions,
    controller: Option<Box<dyn absbench_core::Controller>>,
) -> Result<(), SimError> {
    let plan = RunPlan::new(scenario)?;
    let mut runner = match controller {
        Some(c) => Runner::with_controller(&plan, c)?,
        None => Runner::new(&plan)?,
    };
    *trace = Trace::reserved_for(plan.max_rows());
    let bar = progress_bar(scenario, opts.progress);
    let mut progress = |t_s: f64| bar.set_position((t_s * 1000.0) as u64);
    let mut control = RunControl {
        stop: Some(signals::stop_flag()),
        progress: Some(&mut progress),
    };
    let result = match file {
        Some(f) => runner.run_recording(trace, f, &mut control),
        None => runner.run_recording(trace, &mut NullSink, &mut control),
    };
    bar.finish_and_clear();
    result.map(|_| ())
}

fn progress_bar(scenario: &Scenario, show: bool) -> indicatif::ProgressBar {
    if !show {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::with_draw_target(
        Some((scenario.duration_s * 1000.0) as u64),
        indicatif::ProgressDrawTarget::stderr_with_hz(4),
    );
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{spinner} {msg} [{bar:30}] {pos}/{len} ms simulated, {elapsed} ({eta} left at most)",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(scenario.name.clone());
    bar
}

#[cfg(test)]
mod tests {
    use super::*;
    use absbench_core::{BrakeCommand, Controller, Measurement, Signals};

    /// A controller that commands NaN from t = 0.5 s (no shipped controller does: they fall back
    /// to a finite command and flag a fault).
    struct NanAfterHalfSecond;

    impl Controller for NanAfterHalfSecond {
        fn name(&self) -> &'static str {
            "nan-after-half-second"
        }
        fn reset(&mut self) {}
        fn step(&mut self, m: &Measurement, _dt_s: f64, _s: &mut Signals) -> BrakeCommand {
            BrakeCommand {
                pressure_pa: if m.t_s < 0.5 { 2.0e6 } else { f64::NAN },
            }
        }
    }

    #[test]
    fn a_non_finite_run_ends_failed_with_its_trace_and_summary_on_disk() {
        let tmp = tempfile::tempdir().unwrap();
        let text = "schema_version = 2\nname = \"nan\"\ninitial_speed_mps = 20.0\nduration_s = 3.0\n\
                    [[surface]]\nfrom_s = 0.0\nroad = \"dry-asphalt\"\n";
        let scenario = Scenario::parse(text, &tmp.path().join("nan.toml")).unwrap();
        let dir = OutputDir::prepare(&tmp.path().join("out"), "run", false).unwrap();
        let opts = RunOptions {
            format: TraceFormat::Csv,
            progress: false,
        };
        let o = simulate_with(
            &scenario,
            Some(&dir),
            opts,
            Some(Box::new(NanAfterHalfSecond)),
        )
        .unwrap();
        assert_eq!(o.status, Status::Failed);
        let reason = o.error.clone().unwrap();
        assert!(
            reason.contains("non-finite") && reason.contains("pressure_cmd_pa"),
            "{reason}"
        );
        let at_s = o.at_s.unwrap();
        assert!((at_s - 0.5).abs() < 0.011, "{at_s}");
        let json: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(tmp.path().join("out/summary.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(json["status"], "failed");
        assert_eq!(json["at_s"].as_f64(), Some(at_s));
        // The rows up to the failure are on disk, under the final name (the file itself is fine).
        let csv = std::fs::read_to_string(tmp.path().join("out/trace.csv")).unwrap();
        assert!(csv.lines().count() > 400, "{}", csv.lines().count());
        // The command reports it as a failed run: exit code 2 through `finish`.
        let err = super::super::finish(&[&o], false, "out")
            .unwrap_err()
            .to_string();
        assert!(err.contains("run failed"), "{err}");
    }
}
