//! Parameter sweeps over absbench scenarios.
//!
//! A [`Spec`] names a base scenario and the axes to vary (any scenario key by its dotted path,
//! with 0-based indices); [`Spec::runs`] counts the runs and [`Spec::params`] maps a run index to
//! its axis values, a pure function of the spec. [`run_sweep`] runs them on all cores (rayon) in
//! chunks and hands each chunk's [`Row`]s, in run-index order, to a [`RowSink`]: the
//! [`parts::PartWriter`] streams them to Parquet (and CSV) part files, [`VecSink`] keeps them.
//! Rows hold the axis values and every `summary.json` metric; a failed run is a row with its
//! error. The schema is documented in the crate's README.
//!
//! ```no_run
//! use absbench_sweep::{Spec, SweepOptions, VecSink, run_sweep};
//! let spec = Spec::from_path(std::path::Path::new("scenarios/sweeps/speed-road.toml"))?;
//! let mut rows = VecSink::default();
//! let summary = run_sweep(&spec, &SweepOptions::default(), &mut rows)?;
//! assert_eq!(summary.written, spec.runs());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod overrides;
pub mod parts;
mod spec;
mod value;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

use absbench_sim::{RunPlan, Runner, Trace, metrics};
use rayon::prelude::*;

pub use overrides::{Step, parse_path};
pub use spec::{
    Axis, AxisForm, CONFIRM_RUNS, Distribution, MAX_AXIS_VALUES, MAX_LHS_SAMPLES, MAX_SPEC_BYTES,
    Sampling, Spec,
};
pub use value::{Column, ColumnKind, Value};

/// A problem in a sweep spec: the file, the line (0: the whole file) and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}", fmt_at(path, *line, msg))]
pub struct SpecError {
    /// The spec file.
    pub path: PathBuf,
    /// 1-based line (0 when the problem concerns the whole file).
    pub line: usize,
    /// What is wrong.
    pub msg: String,
}

fn fmt_at(path: &Path, line: usize, msg: &str) -> String {
    if line == 0 {
        format!("{}: {msg}", path.display())
    } else {
        format!("{}:{line}: {msg}", path.display())
    }
}

impl SpecError {
    pub(crate) fn at(path: &Path, line: usize, msg: String) -> SpecError {
        SpecError {
            path: path.to_path_buf(),
            line,
            msg,
        }
    }
}

/// Everything that stops a sweep (a failed run does not: it is a row).
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The spec is invalid.
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// More runs than [`CONFIRM_RUNS`] without confirmation.
    #[error(
        "the sweep has {runs} runs, more than {CONFIRM_RUNS}: confirm with --yes (or `confirm_large`)"
    )]
    TooManyRuns {
        /// The number of runs.
        runs: u64,
    },
    /// A bad `--shard I/N`.
    #[error("shard {index}/{count}: expected I/N with 1 ≤ I ≤ N")]
    Shard {
        /// I.
        index: u64,
        /// N.
        count: u64,
    },
    /// The rows could not be written (or read back, for `--resume` and `merge`).
    #[error("{context}: {source}")]
    Io {
        /// What was being done, with the file.
        context: String,
        /// The error.
        #[source]
        source: std::io::Error,
    },
    /// Existing output that does not belong to this sweep, or rows that disagree.
    #[error("{0}")]
    Mismatch(String),
    /// The worker pool could not be built.
    #[error("starting the worker threads: {0}")]
    Threads(String),
}

/// One run of the sweep: its index, its axis values and its outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The run's index in the sweep (0-based).
    pub run_index: u64,
    /// The axis values, in axis order.
    pub params: Vec<Value>,
    /// `completed` or `failed`.
    pub status: String,
    /// Why the run failed (`None` when it completed).
    pub error: Option<String>,
    /// The metrics, in [`metric_columns`] order (`Null` where the run gave none).
    pub metrics: Vec<Value>,
}

impl Row {
    /// Every cell in [`columns`] order.
    #[must_use]
    pub fn cells(&self) -> Vec<Value> {
        let mut out = Vec::with_capacity(3 + self.params.len() + self.metrics.len());
        out.push(Value::Int(
            i64::try_from(self.run_index).unwrap_or(i64::MAX),
        ));
        out.extend(self.params.iter().cloned());
        out.push(Value::Str(self.status.clone()));
        out.push(self.error.clone().map_or(Value::Null, Value::Str));
        out.extend(self.metrics.iter().cloned());
        out
    }
}

/// The `summary.json` keys that become metric columns, with their types, in alphabetical
/// order. `segments` (a list) is one text column holding its JSON.
#[must_use]
pub fn metric_columns() -> Vec<Column> {
    static COLUMNS: std::sync::OnceLock<Vec<Column>> = std::sync::OnceLock::new();
    COLUMNS.get_or_init(metric_columns_uncached).clone()
}

fn metric_columns_uncached() -> Vec<Column> {
    let empty = metrics::summarize(
        &Trace::default(),
        &metrics::MetricsConfig::default(),
        "",
        "",
    );
    let json = serde_json::to_value(&empty).unwrap_or_default();
    let mut out = Vec::new();
    if let serde_json::Value::Object(map) = json {
        for (k, v) in map {
            let kind = match v {
                serde_json::Value::Bool(_) => ColumnKind::Bool,
                serde_json::Value::Number(_) | serde_json::Value::Null => ColumnKind::Float,
                _ => ColumnKind::Str,
            };
            out.push(Column { name: k, kind });
        }
    }
    if !out.iter().any(|c| c.name == "side_force_kept_reason") {
        out.push(Column {
            name: "side_force_kept_reason".into(),
            kind: ColumnKind::Str,
        });
    }
    out
}

/// The runs table's columns: `run_index`, one per axis (named by its path), `status`, `error`,
/// then the metrics. A metric whose name is an axis path is prefixed `summary.`.
#[must_use]
pub fn columns(spec: &Spec) -> Vec<Column> {
    let mut out = vec![Column {
        name: "run_index".into(),
        kind: ColumnKind::Int,
    }];
    for a in &spec.axes {
        out.push(Column {
            name: a.path.clone(),
            kind: a.kind,
        });
    }
    out.push(Column {
        name: "status".into(),
        kind: ColumnKind::Str,
    });
    out.push(Column {
        name: "error".into(),
        kind: ColumnKind::Str,
    });
    for mut c in metric_columns() {
        if spec.axes.iter().any(|a| a.path == c.name) || c.name == "run_index" {
            c.name = format!("summary.{}", c.name);
        }
        out.push(c);
    }
    out
}

fn metrics_row(summary: &metrics::Summary, cols: &[Column]) -> Vec<Value> {
    let json = serde_json::to_value(summary).unwrap_or_default();
    cols.iter()
        .map(|c| {
            let key = c.name.strip_prefix("summary.").unwrap_or(&c.name);
            match json.get(key) {
                None => Value::Null,
                Some(v @ serde_json::Value::Array(_)) => Value::Str(v.to_string()),
                Some(v) => Value::from_json(v),
            }
        })
        .collect()
}

/// Runs one run of the sweep. Never panics on bad values: a scenario that does not validate, a
/// bench that cannot be built or a run that fails is a `failed` row with the message (a run
/// that fails part-way keeps the metrics of what it recorded).
#[must_use]
pub fn run_one(spec: &Spec, run_index: u64, traces: Option<TraceHook<'_>>) -> Row {
    let params = spec.params(run_index);
    let metric_cols = metric_columns();
    let failed = |error: String, metrics: Vec<Value>| Row {
        run_index,
        params: params.clone(),
        status: "failed".into(),
        error: Some(error),
        metrics,
    };
    let nulls = || vec![Value::Null; metric_cols.len()];
    let scenario = match spec.scenario(run_index) {
        Ok(s) => s,
        Err(e) => return failed(format!("invalid scenario: {e}"), nulls()),
    };
    let runner = RunPlan::new(&scenario).and_then(|plan| Runner::new(&plan));
    let mut runner = match runner {
        Ok(r) => r,
        Err(e) => return failed(e.to_string(), nulls()),
    };
    let mut trace = Trace::reserved_for(runner.trace_capacity());
    let result = runner.run_into(&mut trace);
    let summary = metrics::summarize(
        &trace,
        &scenario.metrics_config(),
        &scenario.name,
        scenario.controller_kind().name(),
    );
    let m = metrics_row(&summary, &metric_cols);
    let mut row = match result {
        Ok(_) => Row {
            run_index,
            params: params.clone(),
            status: "completed".into(),
            error: None,
            metrics: m,
        },
        Err(e) => failed(e.to_string(), m),
    };
    if let Some(hook) = traces
        && let Err(e) = hook(run_index, &trace)
        && row.error.is_none()
    {
        row.status = "failed".into();
        row.error = Some(format!("writing the trace: {e}"));
    }
    row
}

/// [`run_one`], with a panic in the run (a bug) caught and turned into a `failed` row, so that
/// one run never ends the sweep.
fn run_guarded(spec: &Spec, run_index: u64, traces: Option<TraceHook<'_>>) -> Row {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        run_one(spec, run_index, traces)
    }))
    .unwrap_or_else(|payload| {
        let what = payload
            .downcast_ref::<&str>()
            .map(|s| (*s).to_owned())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        Row {
            run_index,
            params: spec.params(run_index),
            status: "failed".into(),
            error: Some(format!("the run panicked (a bug): {what}")),
            metrics: vec![Value::Null; metric_columns().len()],
        }
    })
}

/// Called with each run's trace (for `--traces`), from the worker threads.
pub type TraceHook<'a> = &'a (dyn Fn(u64, &Trace) -> std::io::Result<()> + Sync);

/// Where the rows go: one call per chunk, rows in run-index order.
pub trait RowSink {
    /// Takes a chunk of rows.
    ///
    /// # Errors
    /// Any error of the output; the sweep stops with it.
    fn write_chunk(&mut self, rows: &[Row]) -> std::io::Result<()>;
}

/// Keeps every row in memory (for small sweeps and the Python binding).
#[derive(Debug, Default, Clone)]
pub struct VecSink {
    /// The rows received, in order.
    pub rows: Vec<Row>,
}

impl RowSink for VecSink {
    fn write_chunk(&mut self, rows: &[Row]) -> std::io::Result<()> {
        self.rows.extend_from_slice(rows);
        Ok(())
    }
}

/// How to run a sweep.
#[derive(Clone, Copy)]
pub struct SweepOptions<'a> {
    /// Run only shard I of N (1-based): the run indices `r` with `r mod N = I − 1`.
    pub shard: Option<(u64, u64)>,
    /// Run indices already written (`--resume`): skipped.
    pub skip: Option<&'a BTreeSet<u64>>,
    /// Worker threads (`None`: rayon's default, one per core).
    pub threads: Option<usize>,
    /// Runs per chunk handed to the sink (default 1024).
    pub chunk_runs: usize,
    /// Allow more than [`CONFIRM_RUNS`] runs.
    pub confirm_large: bool,
    /// Set to stop: the runs under way finish, their chunk is written, the rest are not started.
    pub stop: Option<&'a AtomicBool>,
    /// Called after each run with the number of runs done so far (from the worker threads).
    pub progress: Option<&'a (dyn Fn(u64) + Sync)>,
    /// Called with each run's trace.
    pub traces: Option<TraceHook<'a>>,
}

impl Default for SweepOptions<'_> {
    fn default() -> Self {
        Self {
            shard: None,
            skip: None,
            threads: None,
            chunk_runs: 1024,
            confirm_large: false,
            stop: None,
            progress: None,
            traces: None,
        }
    }
}

impl std::fmt::Debug for SweepOptions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SweepOptions")
            .field("shard", &self.shard)
            .field("threads", &self.threads)
            .field("chunk_runs", &self.chunk_runs)
            .field("confirm_large", &self.confirm_large)
            .finish_non_exhaustive()
    }
}

/// What a sweep did.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSummary {
    /// Runs of the whole sweep.
    pub total_runs: u64,
    /// Runs of this shard (all of them without `shard`).
    pub shard_runs: u64,
    /// Runs skipped as already written.
    pub skipped: u64,
    /// Rows written now.
    pub written: u64,
    /// Of those, failed runs.
    pub failed: u64,
    /// Whether the stop flag ended the sweep early.
    pub interrupted: bool,
    /// Wall time, s.
    pub elapsed_s: f64,
}

impl SweepSummary {
    /// Rows written per second of wall time.
    #[must_use]
    pub fn runs_per_s(&self) -> f64 {
        if self.elapsed_s > 0.0 {
            self.written as f64 / self.elapsed_s
        } else {
            0.0
        }
    }
}

/// Checks the run count and the shard.
///
/// # Errors
/// [`SweepError::TooManyRuns`] or [`SweepError::Shard`].
pub fn check_size(spec: &Spec, opts: &SweepOptions<'_>) -> Result<(), SweepError> {
    let runs = spec.runs();
    if runs > CONFIRM_RUNS && !opts.confirm_large {
        return Err(SweepError::TooManyRuns { runs });
    }
    if let Some((index, count)) = opts.shard
        && (count == 0 || index == 0 || index > count)
    {
        return Err(SweepError::Shard { index, count });
    }
    Ok(())
}

/// The run indices of this shard that are not skipped, in order.
fn todo<'a>(spec: &Spec, opts: &SweepOptions<'a>) -> impl Iterator<Item = u64> + 'a {
    let (i, n) = opts.shard.unwrap_or((1, 1));
    let skip = opts.skip;
    (i - 1..spec.runs())
        .step_by(usize::try_from(n).unwrap_or(usize::MAX))
        .filter(move |r| skip.is_none_or(|s| !s.contains(r)))
}

/// Runs the sweep (or its shard), handing the rows to `sink` chunk by chunk in run-index order.
/// The rows are a pure function of the spec and the run index: a shard's rows are the same rows
/// of the unsharded sweep, and a resumed sweep writes the rows the interrupted one did not.
///
/// # Errors
/// A [`SweepError`] for a sweep too large or a bad shard (before any run), the sink's error, or
/// a worker pool that cannot start.
pub fn run_sweep(
    spec: &Spec,
    opts: &SweepOptions<'_>,
    sink: &mut dyn RowSink,
) -> Result<SweepSummary, SweepError> {
    check_size(spec, opts)?;
    let start = Instant::now();
    let (si, sn) = opts.shard.unwrap_or((1, 1));
    let shard_runs = spec.runs().saturating_sub(si - 1).div_ceil(sn);
    let mut summary = SweepSummary {
        total_runs: spec.runs(),
        shard_runs,
        skipped: 0,
        written: 0,
        failed: 0,
        interrupted: false,
        elapsed_s: 0.0,
    };
    let pool = {
        let mut b = rayon::ThreadPoolBuilder::new();
        if let Some(t) = opts.threads {
            b = b.num_threads(t);
        }
        b.build().map_err(|e| SweepError::Threads(e.to_string()))?
    };
    let done = AtomicU64::new(0);
    let chunk = opts.chunk_runs.max(1);
    let mut indices = todo(spec, opts);
    let mut batch: Vec<u64> = Vec::with_capacity(chunk);
    loop {
        batch.clear();
        batch.extend(indices.by_ref().take(chunk));
        if batch.is_empty() {
            break;
        }
        let stopped = || opts.stop.is_some_and(|s| s.load(Ordering::Relaxed));
        if stopped() {
            summary.interrupted = true;
            break;
        }
        let rows: Vec<Row> = pool.install(|| {
            batch
                .par_iter()
                .filter_map(|&r| {
                    if stopped() {
                        return None;
                    }
                    let row = run_guarded(spec, r, opts.traces);
                    let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                    if let Some(p) = opts.progress {
                        p(n);
                    }
                    Some(row)
                })
                .collect()
        });
        summary.written += rows.len() as u64;
        summary.failed += rows.iter().filter(|r| r.error.is_some()).count() as u64;
        if !rows.is_empty() {
            sink.write_chunk(&rows).map_err(|source| SweepError::Io {
                context: "writing the rows".into(),
                source,
            })?;
        }
        if rows.len() < batch.len() {
            summary.interrupted = true;
            break;
        }
    }
    summary.skipped = opts.skip.map_or(0, |s| {
        s.iter()
            .filter(|&&r| r < summary.total_runs && r % sn == si - 1)
            .count() as u64
    });
    summary.elapsed_s = start.elapsed().as_secs_f64();
    Ok(summary)
}
