//! The native part of the `absbench` Python package: runs scenarios and evaluates fuzzy systems
//! without going through files. The Python layer (`absbench/__init__.py`) turns what these
//! functions return (JSON text, native-endian `f64` column bytes) into dicts, pyarrow tables and
//! NumPy arrays.
//!
//! Errors of bad input raise `absbench.Error` (a `ValueError`) whose message is the one the CLI
//! prints after `error: `: the file, the line and what is wrong.

use std::error::Error as StdError;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use absbench_sim::metrics::{self, Summary};
use absbench_sim::sink::trace_channel_names;
use absbench_sim::{RunPlan, Runner, Scenario, SimError, Trace};
use absbench_sweep::{ColumnKind, Row, Spec, SweepOptions, Value, VecSink};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use serde::Serialize;

pyo3::create_exception!(
    _native,
    Error,
    PyValueError,
    "Bad input: a scenario, a sweep spec or a .fis file that cannot be used. The message names the file, the line and what is wrong, as the CLI's does."
);

/// An error and its sources joined by `: `, as the CLI prints them.
fn message(e: &dyn StdError) -> String {
    let mut out = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        out.push_str(": ");
        out.push_str(&s.to_string());
        source = s.source();
    }
    out
}

fn input_error(e: &dyn StdError) -> PyErr {
    Error::new_err(message(e))
}

/// How a run ended, as `status` in `summary.json`.
#[derive(Serialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
enum Status {
    Completed,
    Failed,
}

/// The same keys as the CLI's `summary.json`: the status, then the metrics.
#[derive(Serialize)]
struct SummaryFile<'a> {
    status: Status,
    #[serde(skip_serializing_if = "Option::is_none")]
    reason: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    at_s: Option<f64>,
    warnings: Vec<String>,
    #[serde(flatten)]
    metrics: &'a Summary,
}

/// Loads a scenario: `kind` is `path` (a file), `toml` (the text of one) or `json` (a dict dumped
/// as JSON, turned into TOML here). `label` is the file name used in messages and, for the two
/// text forms, the base of relative paths inside the scenario.
fn load_scenario(kind: &str, source: &str, label: &str) -> PyResult<Scenario> {
    match kind {
        "path" => Scenario::from_path(Path::new(source)).map_err(|e| input_error(&e)),
        "toml" => Scenario::parse(source, Path::new(label)).map_err(|e| input_error(&e)),
        "json" => {
            let text = json_toml(source, label)?;
            Scenario::parse(&text, Path::new(label)).map_err(|e| input_error(&e))
        }
        other => Err(PyValueError::new_err(format!(
            "unknown scenario kind `{other}`"
        ))),
    }
}

/// The summary of a run that ended with `ended` (`None`: completed), as JSON text.
fn summary_json(
    scenario: &Scenario,
    trace: &Trace,
    ended: Option<&SimError>,
) -> Result<String, String> {
    let summary = metrics::summarize(
        trace,
        &scenario.metrics_config(),
        &scenario.name,
        scenario.controller_kind().name(),
    );
    let (status, reason, at_s) = match ended {
        None => (Status::Completed, None, None),
        Some(e) => (Status::Failed, Some(e.to_string()), e.at_s()),
    };
    let file = SummaryFile {
        status,
        reason,
        at_s,
        warnings: {
            let mut w = scenario.warning_lines();
            w.extend(metrics::warnings::run_warnings(trace, &summary));
            w
        },
        metrics: &summary,
    };
    serde_json::to_string(&file).map_err(|e| e.to_string())
}

/// The largest trace kept for reuse between runs of one thread, rows (beyond it, the memory is
/// given back after the run).
const KEEP_TRACE_ROWS: usize = Trace::RESERVE_CAP_ROWS;

thread_local! {
    /// The trace the runs of this thread record into: its memory is reused from run to run,
    /// which spares the page faults of a fresh reservation (the rows are copied out to Python).
    static TRACE: std::cell::RefCell<Trace> = std::cell::RefCell::new(Trace::default());
}

/// Plans, runs and summarises a scenario, as `absbench run` does in memory, recording into this
/// thread's reused trace (which keeps the rows until the next run); returns the summary JSON. A
/// run that fails (a non-finite value) is a summary with `status = "failed"`, never an error
/// here.
fn simulate(scenario: &Scenario) -> Result<String, String> {
    TRACE.with(|cell| {
        let mut trace = cell.borrow_mut();
        trace.clear();
        let ended = match RunPlan::new(scenario).and_then(|plan| Runner::new(&plan)) {
            Ok(mut runner) => {
                let rows = runner.trace_capacity().min(Trace::RESERVE_CAP_ROWS);
                if trace.spare_capacity() < rows {
                    *trace = Trace::reserved_for(rows);
                }
                runner.run_into(&mut trace).err()
            }
            Err(e) => Some(e),
        };
        summary_json(scenario, &trace, ended.as_ref())
    })
}

/// The same run the way a Rust caller does it (`absbench_sim::run`: a fresh trace), for
/// [`time_rust_runs`].
fn simulate_plain(scenario: &Scenario) -> Result<(Trace, String), String> {
    let (trace, ended) = match absbench_sim::run(scenario) {
        Ok(out) => (out.trace, None),
        Err(e) => (e.trace, Some(e.error)),
    };
    let json = summary_json(scenario, &trace, ended.as_ref())?;
    Ok((trace, json))
}

/// A column of `f64` as a new Python `bytes` in native byte order (Arrow's and NumPy's `float64`):
/// one `memcpy` into memory Python owns.
fn column_bytes<'py>(py: Python<'py>, col: &[f64]) -> Bound<'py, PyBytes> {
    PyBytes::new(py, bytemuck::cast_slice(col))
}

/// Columns of `f64` one after the other in one new Python `bytes`, native byte order.
fn columns_bytes<'py>(py: Python<'py>, cols: &[&[f64]]) -> PyResult<Bound<'py, PyBytes>> {
    let len = cols.iter().map(|c| c.len() * 8).sum();
    PyBytes::new_with(py, len, |buf| {
        let mut at = 0;
        for c in cols {
            let src: &[u8] = bytemuck::cast_slice(c);
            buf[at..at + src.len()].copy_from_slice(src);
            at += src.len();
        }
        Ok(())
    })
}

/// What `run` hands to Python: summary JSON, column names, the columns' bytes, row count.
type RunResult<'py> = (String, Vec<&'static str>, Bound<'py, PyBytes>, usize);

/// Runs a scenario. Returns `(summary_json, names, columns, rows)`: each column is `rows`
/// native-endian `f64` values. Without `trace`, `columns` is empty (the rows are not copied).
#[pyfunction]
#[pyo3(signature = (kind, source, label, trace = true))]
fn run<'py>(
    py: Python<'py>,
    kind: &str,
    source: &str,
    label: &str,
    trace: bool,
) -> PyResult<RunResult<'py>> {
    let trace_wanted = trace;
    let scenario = load_scenario(kind, source, label)?;
    // The run without the GIL; the copy into Python bytes with it.
    let run_done = py.detach(|| simulate(&scenario));
    let json = run_done.map_err(pyo3::exceptions::PyRuntimeError::new_err)?;
    TRACE.with(|cell| {
        let trace = cell.borrow();
        let (columns, rows) = if trace_wanted {
            (columns_bytes(py, &trace.columns())?, trace.len())
        } else {
            (PyBytes::new(py, &[]), 0)
        };
        let len = trace.len();
        drop(trace);
        if len > KEEP_TRACE_ROWS {
            *cell.borrow_mut() = Trace::default();
        }
        Ok((json, trace_channel_names().to_vec(), columns, rows))
    })
}

/// A document dumped as JSON (a dict), as TOML text: the same conversion scenario dicts get.
/// `label` names the dict in messages.
#[pyfunction]
fn json_to_toml(json: &str, label: &str) -> PyResult<String> {
    json_toml(json, label)
}

fn json_toml(json: &str, label: &str) -> PyResult<String> {
    let value: toml::Value = serde_json::from_str(json).map_err(|e| {
        Error::new_err(format!(
            "{label}: the dict cannot be written as TOML: {e} (TOML has no null)"
        ))
    })?;
    toml::to_string(&value)
        .map_err(|e| Error::new_err(format!("{label}: the dict cannot be written as TOML: {e}")))
}

/// The trace's column names, in order.
#[pyfunction]
fn trace_columns() -> Vec<&'static str> {
    trace_channel_names().to_vec()
}

/// Times `n` runs of a scenario entirely in Rust (load, plan, run, summarise; no Python objects),
/// in seconds: the reference that `absbench.run`'s overhead is measured against.
#[pyfunction]
#[pyo3(signature = (kind, source, label, n))]
fn time_rust_runs(
    py: Python<'_>,
    kind: &str,
    source: &str,
    label: &str,
    n: usize,
) -> PyResult<f64> {
    let owned = (kind.to_owned(), source.to_owned(), label.to_owned());
    py.detach(|| {
        let start = Instant::now();
        for _ in 0..n {
            let scenario = load_scenario(&owned.0, &owned.1, &owned.2)?;
            let done =
                simulate_plain(&scenario).map_err(pyo3::exceptions::PyRuntimeError::new_err)?;
            std::hint::black_box(&done);
        }
        Ok(start.elapsed().as_secs_f64())
    })
}

/// A fuzzy inference system read from a MATLAB `.fis` file.
#[pyclass(frozen, module = "absbench._native")]
struct Fis {
    fis: absbench_fuzzy::Fis,
    path: PathBuf,
}

#[pymethods]
impl Fis {
    /// Reads `path` (with `points` output samples for Mamdani defuzzification when given).
    #[new]
    #[pyo3(signature = (path, points = None))]
    fn new(path: PathBuf, points: Option<usize>) -> PyResult<Self> {
        let fis = absbench_fuzzy::Fis::from_path(&path).map_err(|e| input_error(&e))?;
        let fis = match points {
            Some(n) => fis
                .try_with_points(n)
                .map_err(|e| Error::new_err(format!("points {n}: {}", message(&e))))?,
            None => fis,
        };
        Ok(Self { fis, path })
    }

    /// The system's name.
    #[getter]
    fn name(&self) -> &str {
        self.fis.name()
    }

    /// The file it was read from.
    #[getter]
    fn path(&self) -> PathBuf {
        self.path.clone()
    }

    /// The input variables' names.
    #[getter]
    fn inputs(&self) -> Vec<String> {
        self.fis.inputs().iter().map(|v| v.name.clone()).collect()
    }

    /// The output variables' names.
    #[getter]
    fn outputs(&self) -> Vec<String> {
        self.fis.outputs().iter().map(|v| v.name.clone()).collect()
    }

    /// The input variables' ranges, `[(min, max), ...]`.
    #[getter]
    fn input_ranges(&self) -> Vec<(f64, f64)> {
        self.fis
            .inputs()
            .iter()
            .map(|v| (v.range[0], v.range[1]))
            .collect()
    }

    /// The output variables' ranges, `[(min, max), ...]`.
    #[getter]
    fn output_ranges(&self) -> Vec<(f64, f64)> {
        self.fis
            .outputs()
            .iter()
            .map(|v| (v.range[0], v.range[1]))
            .collect()
    }

    /// The number of output samples of Mamdani defuzzification.
    #[getter]
    fn points(&self) -> usize {
        self.fis.points()
    }

    /// Evaluates `rows` points given as little-endian `f64` bytes, row-major (`rows × inputs`);
    /// returns `rows × outputs` values the same way.
    fn eval_bytes<'py>(
        &self,
        py: Python<'py>,
        data: &[u8],
        rows: usize,
    ) -> PyResult<Bound<'py, PyBytes>> {
        let n_in = self.fis.inputs().len();
        let n_out = self.fis.outputs().len();
        if data.len() != rows * n_in * 8 {
            return Err(PyValueError::new_err(format!(
                "eval_bytes: {} bytes for {rows} rows of {n_in} inputs",
                data.len()
            )));
        }
        let out = py.detach(|| {
            let mut scratch = self.fis.scratch();
            let mut inputs = vec![0.0; n_in];
            let mut out = vec![0.0; rows * n_out];
            for (row, dst) in data.chunks_exact(n_in * 8).zip(out.chunks_exact_mut(n_out)) {
                for (x, b) in inputs.iter_mut().zip(row.chunks_exact(8)) {
                    let mut ne = [0u8; 8];
                    ne.copy_from_slice(b);
                    *x = f64::from_ne_bytes(ne);
                }
                self.fis.eval_into(&inputs, &mut scratch, dst);
            }
            out
        });
        Ok(column_bytes(py, &out))
    }

    fn __repr__(&self) -> String {
        format!(
            "Fis(name={:?}, inputs={:?}, outputs={:?}, path={:?})",
            self.fis.name(),
            self.inputs(),
            self.outputs(),
            self.path.display().to_string()
        )
    }
}

/// A cell of the runs table as a Python object.
fn cell_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Int(i) => i.into_pyobject(py)?.into_any(),
        Value::Float(f) => f.into_pyobject(py)?.into_any(),
        Value::Str(t) => t.into_pyobject(py)?.into_any(),
    })
}

/// A JSON-like Python object (from `json.loads`) as a `serde_json` value, numbers exactly.
fn py_json(v: &Bound<'_, PyAny>) -> PyResult<serde_json::Value> {
    use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
    Ok(if v.is_none() {
        serde_json::Value::Null
    } else if let Ok(b) = v.cast::<PyBool>() {
        serde_json::Value::Bool(b.is_true())
    } else if v.is_instance_of::<PyInt>() {
        match v.extract::<i64>() {
            Ok(i) => serde_json::Value::from(i),
            Err(_) => serde_json::Value::from(v.extract::<u64>()?),
        }
    } else if let Ok(f) = v.cast::<PyFloat>() {
        serde_json::Number::from_f64(f.value()).map_or(serde_json::Value::Null, Into::into)
    } else if v.is_instance_of::<PyString>() {
        serde_json::Value::String(v.extract::<String>()?)
    } else if let Ok(d) = v.cast::<PyDict>() {
        let mut map = serde_json::Map::new();
        for (k, x) in d.iter() {
            map.insert(k.extract::<String>()?, py_json(&x)?);
        }
        serde_json::Value::Object(map)
    } else if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        serde_json::Value::Array(
            v.try_iter()?
                .map(|x| py_json(&x?))
                .collect::<PyResult<Vec<_>>>()?,
        )
    } else {
        return Err(pyo3::exceptions::PyTypeError::new_err(format!(
            "not a summary value: {}",
            v.get_type().name()?
        )));
    })
}

/// Rows as columns of Python objects, in `columns` order (`None` for missing).
fn rows_columns<'py>(
    py: Python<'py>,
    ncols: usize,
    rows: &[Row],
) -> PyResult<Vec<Vec<Bound<'py, PyAny>>>> {
    let mut cols: Vec<Vec<Bound<'py, PyAny>>> =
        (0..ncols).map(|_| Vec::with_capacity(rows.len())).collect();
    for row in rows {
        for (col, cell) in cols.iter_mut().zip(row.cells()) {
            col.push(cell_py(py, &cell)?);
        }
    }
    Ok(cols)
}

/// A sweep spec: the base scenario, the axes and how runs are chosen from them.
#[pyclass(frozen, module = "absbench._native")]
struct Sweep {
    spec: Spec,
}

#[pymethods]
impl Sweep {
    /// Parses a spec: `kind` is `path` or `toml` (text, then `label` names it in messages and
    /// its folder is the base of the scenario's path).
    #[new]
    #[pyo3(signature = (kind, source, label))]
    fn new(kind: &str, source: &str, label: &str) -> PyResult<Self> {
        let spec = match kind {
            "path" => Spec::from_path(Path::new(source)),
            "toml" => Spec::parse(source, Path::new(label)),
            other => {
                return Err(PyValueError::new_err(format!(
                    "unknown spec kind `{other}`"
                )));
            }
        }
        .map_err(|e| input_error(&e))?;
        Ok(Self { spec })
    }

    /// The spec's name.
    #[getter]
    fn name(&self) -> &str {
        &self.spec.name
    }

    /// The base scenario's file.
    #[getter]
    fn scenario_path(&self) -> PathBuf {
        self.spec.scenario_path.clone()
    }

    /// The number of runs of the whole sweep.
    #[getter]
    fn runs(&self) -> u64 {
        self.spec.runs()
    }

    /// The axes' dotted paths, in order.
    #[getter]
    fn axes(&self) -> Vec<String> {
        self.spec.axes.iter().map(|a| a.path.clone()).collect()
    }

    /// The runs table's columns: `[(name, kind)]`, kind one of `bool`, `int`, `float`, `str`.
    #[getter]
    fn columns(&self) -> Vec<(String, &'static str)> {
        absbench_sweep::columns(&self.spec)
            .into_iter()
            .map(|c| {
                let kind = match c.kind {
                    ColumnKind::Bool => "bool",
                    ColumnKind::Int => "int",
                    ColumnKind::Float => "float",
                    ColumnKind::Str => "str",
                };
                (c.name, kind)
            })
            .collect()
    }

    /// Run `run_index`'s axis values, in axis order.
    fn params<'py>(&self, py: Python<'py>, run_index: u64) -> PyResult<Vec<Bound<'py, PyAny>>> {
        self.check_index(run_index)?;
        self.spec
            .params(run_index)
            .iter()
            .map(|v| cell_py(py, v))
            .collect()
    }

    /// The scenario TOML of run `run_index`; raises `Error` when it is not a valid scenario (its
    /// row is then `row(run_index)`).
    fn scenario(&self, run_index: u64) -> PyResult<String> {
        self.check_index(run_index)?;
        self.spec
            .scenario(run_index)
            .and_then(|_| self.spec.scenario_text(run_index))
            .map_err(|e| Error::new_err(format!("run {run_index}: invalid scenario: {e}")))
    }

    /// The row of run `run_index` from the summary that `absbench.run` gave for its scenario
    /// (`None`: the scenario was invalid), as a list of cells in `columns` order: the same row
    /// as `absbench sweep run` writes.
    #[pyo3(signature = (run_index, summary = None))]
    fn row<'py>(
        &self,
        py: Python<'py>,
        run_index: u64,
        summary: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Vec<Bound<'py, PyAny>>> {
        self.check_index(run_index)?;
        let metric_cols = absbench_sweep::metric_columns();
        let nulls = || vec![Value::Null; metric_cols.len()];
        let params = self.spec.params(run_index);
        let row = match summary {
            None => Row {
                run_index,
                params,
                status: "failed".into(),
                error: Some(match self.spec.scenario(run_index) {
                    Err(e) => format!("invalid scenario: {e}"),
                    Ok(_) => "invalid scenario".into(),
                }),
                metrics: nulls(),
            },
            Some(summary) => {
                let json = py_json(summary)?;
                let status = json
                    .get("status")
                    .and_then(|v| v.as_str())
                    .unwrap_or("failed")
                    .to_owned();
                let error = json
                    .get("reason")
                    .and_then(|v| v.as_str())
                    .map(str::to_owned);
                // A bench or controller that could not be built has no time (`at_s`) and no
                // metrics; a run that failed part-way keeps the metrics of what it recorded.
                let built = status == "completed" || json.get("at_s").is_some();
                let metrics = if built {
                    metric_cols
                        .iter()
                        .map(|c| match json.get(&c.name) {
                            None => Value::Null,
                            Some(v @ serde_json::Value::Array(_)) => Value::Str(v.to_string()),
                            Some(v) => Value::from_json(v),
                        })
                        .collect()
                } else {
                    nulls()
                };
                Row {
                    run_index,
                    params,
                    status,
                    error,
                    metrics,
                }
            }
        };
        row.cells().iter().map(|v| cell_py(py, v)).collect()
    }

    /// Runs the given runs one after the other in this thread (without the GIL) and returns
    /// their rows as columns (`columns` order).
    fn run_rows<'py>(
        &self,
        py: Python<'py>,
        run_indices: Vec<u64>,
    ) -> PyResult<Vec<Vec<Bound<'py, PyAny>>>> {
        for &r in &run_indices {
            self.check_index(r)?;
        }
        let rows: Vec<Row> = py.detach(|| {
            run_indices
                .iter()
                .map(|&r| absbench_sweep::run_one(&self.spec, r, None))
                .collect()
        });
        rows_columns(py, absbench_sweep::columns(&self.spec).len(), &rows)
    }

    /// Runs the sweep (or shard `I/N`) on `threads` threads (default: one per core) and returns
    /// every row as columns (`columns` order), in run-index order. Ctrl-C (`KeyboardInterrupt`)
    /// stops it within a run's time: the sweep runs on its own threads while this one watches
    /// for Python's signals.
    #[pyo3(signature = (shard = None, threads = None, confirm_large = false))]
    fn run<'py>(
        &self,
        py: Python<'py>,
        shard: Option<(u64, u64)>,
        threads: Option<usize>,
        confirm_large: bool,
    ) -> PyResult<Vec<Vec<Bound<'py, PyAny>>>> {
        let opts = SweepOptions {
            shard,
            threads,
            confirm_large,
            ..SweepOptions::default()
        };
        absbench_sweep::check_size(&self.spec, &opts).map_err(|e| input_error(&e))?;
        let stop = AtomicBool::new(false);
        let opts = SweepOptions {
            stop: Some(&stop),
            ..opts
        };
        let mut sink = VecSink::default();
        let spec = &self.spec;
        let outcome = std::thread::scope(|scope| {
            let sink = &mut sink;
            let worker = scope.spawn(move || absbench_sweep::run_sweep(spec, &opts, sink));
            let mut interrupted = None;
            while !worker.is_finished() {
                py.detach(|| std::thread::sleep(Duration::from_millis(20)));
                if interrupted.is_none()
                    && let Err(e) = py.check_signals()
                {
                    stop.store(true, Ordering::Relaxed);
                    interrupted = Some(e);
                }
            }
            let result = py.detach(|| worker.join());
            (result, interrupted)
        });
        match outcome {
            (_, Some(signal)) => return Err(signal),
            (Err(_), None) => {
                return Err(pyo3::exceptions::PyRuntimeError::new_err(
                    "the sweep's thread panicked",
                ));
            }
            (Ok(Err(e)), None) => {
                return Err(pyo3::exceptions::PyRuntimeError::new_err(message(&e)));
            }
            (Ok(Ok(_)), None) => {}
        }
        rows_columns(py, absbench_sweep::columns(&self.spec).len(), &sink.rows)
    }

    fn __repr__(&self) -> String {
        format!(
            "Sweep(name={:?}, runs={}, axes={:?})",
            self.spec.name,
            self.spec.runs(),
            self.axes()
        )
    }
}

impl Sweep {
    fn check_index(&self, run_index: u64) -> PyResult<()> {
        if run_index < self.spec.runs() {
            Ok(())
        } else {
            Err(pyo3::exceptions::PyIndexError::new_err(format!(
                "run {run_index}: the sweep has {} runs (0..{})",
                self.spec.runs(),
                self.spec.runs()
            )))
        }
    }
}

/// The native module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("Error", m.py().get_type::<Error>())?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(trace_columns, m)?)?;
    m.add_function(wrap_pyfunction!(json_to_toml, m)?)?;
    m.add_function(wrap_pyfunction!(time_rust_runs, m)?)?;
    m.add_class::<Fis>()?;
    m.add_class::<Sweep>()?;
    Ok(())
}
