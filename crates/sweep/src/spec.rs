//! The sweep spec: a base scenario and the axes to vary (see the crate README for the schema).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use absbench_sim::Scenario;
use rand::RngCore;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;
use toml::Spanned;

use crate::value::{ColumnKind, Value};
use crate::{SpecError, overrides};

/// The largest spec file read, bytes (1 MiB).
pub const MAX_SPEC_BYTES: u64 = 1 << 20;

/// The most values one axis may hold (list, range or draws): 10⁷.
pub const MAX_AXIS_VALUES: u64 = 10_000_000;

/// The most samples a Latin hypercube may draw (10⁷).
pub const MAX_LHS_SAMPLES: u64 = 10_000_000;

/// A sweep of more runs than this is refused unless the caller confirms it (`--yes`).
pub const CONFIRM_RUNS: u64 = 1_000_000;

/// How an axis's values are given.
#[derive(Debug, Clone, PartialEq)]
pub enum AxisForm {
    /// An explicit list.
    List,
    /// `from`, `to`, `step`: both ends included.
    Range,
    /// N seeded random draws.
    Draws {
        /// The distribution drawn from.
        distribution: Distribution,
        /// Lower end.
        low: f64,
        /// Upper end.
        high: f64,
    },
}

/// The distribution of a random-draw axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Distribution {
    /// Uniform on [low, high).
    Uniform,
    /// ln(x) uniform on [ln low, ln high) (low > 0).
    LogUniform,
}

impl Distribution {
    fn at(self, low: f64, high: f64, q: f64) -> f64 {
        match self {
            Distribution::Uniform => low + (high - low) * q,
            Distribution::LogUniform => (low.ln() + (high.ln() - low.ln()) * q).exp(),
        }
    }
}

/// One axis of the sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Dotted scenario path, with 0-based indices (`surface[1].from_s`).
    pub path: String,
    /// How the values were given.
    pub form: AxisForm,
    /// The values, in order (for draws: the draws, used by the full product).
    pub values: Vec<Value>,
    /// The column type of the values.
    pub kind: ColumnKind,
    /// 1-based line of the axis in the spec file.
    pub line: usize,
}

/// How the runs are chosen from the axes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sampling {
    /// Every combination: the product of the axes' sizes.
    Product,
    /// A Latin-hypercube sample of this many runs.
    LatinHypercube(u64),
}

/// A parsed, checked sweep spec.
#[derive(Debug, Clone)]
pub struct Spec {
    /// The spec file (for messages).
    pub path: PathBuf,
    /// The spec's name (default: the file stem).
    pub name: String,
    /// The base scenario's file.
    pub scenario_path: PathBuf,
    /// The base scenario's TOML document.
    base: toml::Table,
    /// The axes, in file order (the first varies slowest in the product).
    pub axes: Vec<Axis>,
    /// Product or Latin hypercube.
    pub sampling: Sampling,
    /// Seed of the random draws and of the Latin hypercube.
    pub seed: u64,
    /// Per controller kind: the `[controller]` keys set when that kind runs (dotted, below
    /// `controller`).
    pub per_kind: BTreeMap<String, Vec<(String, toml::Value)>>,
    /// Index of the `controller.kind` axis, if any.
    kind_axis: Option<usize>,
    /// Latin hypercube: per axis, the stratum permutation and the jitter of each sample.
    lhs: Vec<(Vec<u32>, Vec<f64>)>,
    /// A fingerprint of the spec and base scenario text (a resumed or merged sweep must match).
    pub fingerprint: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    scenario: Spanned<String>,
    name: Option<String>,
    seed: Option<Spanned<i64>>,
    sampling: Option<Spanned<String>>,
    samples: Option<Spanned<i64>>,
    #[serde(default)]
    axis: Vec<Spanned<RawAxis>>,
    #[serde(default)]
    kind: BTreeMap<String, Spanned<toml::Table>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAxis {
    path: Spanned<String>,
    values: Option<Vec<toml::Value>>,
    from: Option<toml::Value>,
    to: Option<toml::Value>,
    step: Option<toml::Value>,
    draws: Option<i64>,
    distribution: Option<String>,
    low: Option<f64>,
    high: Option<f64>,
}

fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

impl Spec {
    /// Reads and checks a spec file.
    ///
    /// # Errors
    /// A [`SpecError`] naming the file and line.
    pub fn from_path(path: &Path) -> Result<Spec, SpecError> {
        let bytes = read_bounded(path, MAX_SPEC_BYTES)
            .map_err(|e| SpecError::at(path, 0, e.to_string()))?;
        let text = String::from_utf8(bytes)
            .map_err(|_| SpecError::at(path, 0, "not valid utf-8 text".into()))?;
        Spec::parse(&text, path)
    }

    /// Parses and checks spec text. `path` names the file in messages; the base scenario's path
    /// is relative to its folder. Every axis value is applied alone to the base scenario and
    /// checked by the scenario's own validation, so an unknown key or a value of the wrong type
    /// is an error here, before any run, naming the axis and the key.
    ///
    /// # Errors
    /// A [`SpecError`] naming the file, the line and what is wrong.
    pub fn parse(text: &str, path: &Path) -> Result<Spec, SpecError> {
        let err = |off: usize, msg: String| SpecError::at(path, line_of(text, off), msg);
        let raw: RawSpec = toml::from_str(text).map_err(|e| {
            let off = e.span().map_or(0, |s| s.start);
            err(off, e.message().to_owned())
        })?;
        let base_dir = path.parent().unwrap_or(Path::new("")).to_path_buf();
        let scenario_path = base_dir.join(raw.scenario.get_ref());
        let s_off = raw.scenario.span().start;
        let base_text = read_bounded(
            &scenario_path,
            absbench_sim::scenario::MAX_SCENARIO_BYTES as u64,
        )
        .map_err(|e| {
            err(
                s_off,
                format!("scenario `{}`: {e}", scenario_path.display()),
            )
        })
        .and_then(|b| {
            String::from_utf8(b).map_err(|_| {
                err(
                    s_off,
                    format!("scenario `{}`: not valid utf-8", scenario_path.display()),
                )
            })
        })?;
        // The base must be a valid scenario on its own.
        Scenario::parse(&base_text, &scenario_path)
            .map_err(|e| err(s_off, format!("base scenario is invalid:\n{e}")))?;
        let base: toml::Table = toml::from_str(&base_text)
            .map_err(|e| err(s_off, format!("base scenario: {}", e.message())))?;
        let seed = match &raw.seed {
            None => 0,
            Some(s) => u64::try_from(*s.get_ref())
                .map_err(|_| err(s.span().start, "`seed` must be ≥ 0".into()))?,
        };
        if raw.axis.is_empty() {
            return Err(err(
                0,
                "the spec has no `[[axis]]`: give at least one".into(),
            ));
        }
        let mut axes = Vec::with_capacity(raw.axis.len());
        for (i, a) in raw.axis.iter().enumerate() {
            let line = line_of(text, a.span().start);
            let axis = build_axis(a.get_ref(), i, seed, line).map_err(|m| {
                SpecError::at(
                    path,
                    line,
                    format!("axis {i} `{}`: {m}", a.get_ref().path.get_ref()),
                )
            })?;
            if let Some(p) = axes.iter().position(|b: &Axis| b.path == axis.path) {
                return Err(SpecError::at(
                    path,
                    line,
                    format!("axis {i} `{}`: the same path as axis {p}", axis.path),
                ));
            }
            axes.push(axis);
        }
        let kind_axis = axes.iter().position(|a| a.path == "controller.kind");
        let mut per_kind = BTreeMap::new();
        for (kind, table) in &raw.kind {
            let l = line_of(text, table.span().start);
            let Some(k) = kind_axis else {
                return Err(SpecError::at(
                    path,
                    l,
                    format!("`[kind.{kind}]` needs a `controller.kind` axis"),
                ));
            };
            if !axes[k]
                .values
                .iter()
                .any(|v| v == &Value::Str(kind.clone()))
            {
                return Err(SpecError::at(
                    path,
                    l,
                    format!(
                        "`[kind.{kind}]`: `{kind}` is not a value of the `controller.kind` axis"
                    ),
                ));
            }
            let mut keys = Vec::new();
            flatten_table("", table.get_ref(), &mut keys);
            per_kind.insert(kind.clone(), keys);
        }
        let sampling = match raw.sampling.as_ref().map(|s| s.get_ref().as_str()) {
            None | Some("product") => {
                if let Some(s) = &raw.samples {
                    return Err(err(
                        s.span().start,
                        "`samples` is for `sampling = \"latin-hypercube\"`".into(),
                    ));
                }
                Sampling::Product
            }
            Some("latin-hypercube") => {
                let Some(s) = &raw.samples else {
                    return Err(err(
                        raw.sampling.as_ref().map_or(0, |s| s.span().start),
                        "`sampling = \"latin-hypercube\"` needs `samples` (the number of runs)"
                            .into(),
                    ));
                };
                let n = *s.get_ref();
                if n < 1 || n as u64 > MAX_LHS_SAMPLES {
                    return Err(err(
                        s.span().start,
                        format!("`samples` = {n}: must be in 1..={MAX_LHS_SAMPLES}"),
                    ));
                }
                Sampling::LatinHypercube(n as u64)
            }
            Some(other) => {
                return Err(err(
                    raw.sampling.as_ref().map_or(0, |s| s.span().start),
                    format!(
                        "`sampling` = \"{other}\": expected \"product\" or \"latin-hypercube\""
                    ),
                ));
            }
        };
        let lhs = match sampling {
            Sampling::Product => Vec::new(),
            Sampling::LatinHypercube(n) => latin_hypercube(axes.len(), n, seed),
        };
        let fingerprint = format!(
            "{:016x}",
            fnv1a(text.as_bytes()) ^ fnv1a(base_text.as_bytes()).rotate_left(1)
        );
        let spec = Spec {
            path: path.to_path_buf(),
            name: raw.name.clone().unwrap_or_else(|| {
                path.file_stem()
                    .map_or_else(|| "sweep".into(), |s| s.to_string_lossy().into_owned())
            }),
            scenario_path,
            base,
            axes,
            sampling,
            seed,
            per_kind,
            kind_axis,
            lhs,
            fingerprint,
        };
        spec.check_kind_tables(text, &raw)?;
        spec.check_axes()?;
        Ok(spec)
    }

    /// The number of runs of the sweep (product of the axis sizes, or the hypercube's samples);
    /// saturates at `u64::MAX`.
    #[must_use]
    pub fn runs(&self) -> u64 {
        match self.sampling {
            Sampling::LatinHypercube(n) => n,
            Sampling::Product => self
                .axes
                .iter()
                .fold(1u64, |acc, a| acc.saturating_mul(a.values.len() as u64)),
        }
    }

    /// The axis values of run `run_index` (one per axis, in axis order): a pure function of the
    /// spec and the index.
    ///
    /// # Panics
    /// Never for `run_index < self.runs()`; out of range indices wrap around.
    #[must_use]
    pub fn params(&self, run_index: u64) -> Vec<Value> {
        match self.sampling {
            Sampling::Product => {
                let mut rest = run_index;
                let mut out = vec![Value::Null; self.axes.len()];
                for (slot, a) in out.iter_mut().zip(&self.axes).rev() {
                    let k = a.values.len() as u64;
                    *slot = a.values[(rest % k) as usize].clone();
                    rest /= k;
                }
                out
            }
            Sampling::LatinHypercube(n) => {
                let j = (run_index % n) as usize;
                self.axes
                    .iter()
                    .zip(&self.lhs)
                    .map(|(a, (perm, jitter))| {
                        let q = (f64::from(perm[j]) + jitter[j]) / n as f64;
                        match &a.form {
                            AxisForm::Draws {
                                distribution,
                                low,
                                high,
                            } => Value::Float(distribution.at(*low, *high, q)),
                            _ => {
                                let k = a.values.len();
                                let i = ((q * k as f64) as usize).min(k - 1);
                                a.values[i].clone()
                            }
                        }
                    })
                    .collect()
            }
        }
    }

    /// The scenario TOML text of run `run_index` (the base with the run's values set).
    ///
    /// # Errors
    /// The override's message (an index out of range, a path through a non-table).
    pub fn scenario_text(&self, run_index: u64) -> Result<String, String> {
        let params = self.params(run_index);
        self.text_with(&params)
    }

    /// The scenario of run `run_index`, validated.
    ///
    /// # Errors
    /// The scenario's own messages, prefixed with nothing (the run's row carries them).
    pub fn scenario(&self, run_index: u64) -> Result<Scenario, String> {
        let text = self.scenario_text(run_index)?;
        Scenario::parse(&text, &self.scenario_path).map_err(|e| problems_text(&e))
    }

    /// The base document with `params` (one per axis, or `Value::Null` to keep the base) applied.
    fn text_with(&self, params: &[Value]) -> Result<String, String> {
        let mut doc = self.base.clone();
        if let Some(k) = self.kind_axis
            && let Value::Str(kind) = &params[k]
        {
            // A kind axis replaces the base controller table: only the kind's own keys apply.
            let mut ctl = toml::Table::new();
            ctl.insert("kind".into(), toml::Value::String(kind.clone()));
            doc.insert("controller".into(), toml::Value::Table(ctl));
            for (key, v) in self.per_kind.get(kind).into_iter().flatten() {
                overrides::set(&mut doc, &format!("controller.{key}"), v.clone())
                    .map_err(|m| format!("[kind.{kind}] `{key}`: {m}"))?;
            }
        }
        for (a, v) in self.axes.iter().zip(params) {
            if matches!(v, Value::Null) {
                continue;
            }
            overrides::set(&mut doc, &a.path, v.to_toml())
                .map_err(|m| format!("axis `{}`: {m}", a.path))?;
        }
        toml::to_string(&doc).map_err(|e| e.to_string())
    }

    /// Applies each value of each axis alone to the base (a `controller.kind` axis at its first
    /// kind, the other axes as in the base) and validates the scenario: the errors of the spec's
    /// own values, each blamed on its axis.
    fn check_axes(&self) -> Result<(), SpecError> {
        let mut alone: Vec<Value> = vec![Value::Null; self.axes.len()];
        if let Some(k) = self.kind_axis {
            alone[k] = self.axes[k].values[0].clone();
        }
        for (i, a) in self.axes.iter().enumerate() {
            let mut params: Vec<Value> = alone.clone();
            // Distinct values only (a seed axis of 10⁴ seeds checks quickly enough: ~50 µs each).
            let checked: Vec<Value> = match &a.form {
                AxisForm::Draws { low, high, .. } => {
                    vec![Value::Float(*low), Value::Float(*high)]
                }
                _ => a.values.clone(),
            };
            for v in checked {
                params[i] = v.clone();
                let text = self.text_with(&params).map_err(|m| {
                    // `m` starts with "axis `path`: …" for the axis's own override.
                    let m = m.strip_prefix("axis ").unwrap_or(&m);
                    SpecError::at(&self.path, a.line, format!("axis {i} {m}"))
                })?;
                if let Err(e) = Scenario::parse(&text, &self.scenario_path) {
                    return Err(SpecError::at(
                        &self.path,
                        a.line,
                        format!(
                            "axis {i} `{}` = {}: {}",
                            a.path,
                            v.display(),
                            problems_text(&e)
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Each `[kind.K]` table applied with its kind to the base.
    fn check_kind_tables(&self, text: &str, raw: &RawSpec) -> Result<(), SpecError> {
        let Some(k) = self.kind_axis else {
            return Ok(());
        };
        for kind in self.per_kind.keys() {
            // The kind's table alone on the base: other axes' errors are theirs.
            let mut params: Vec<Value> = vec![Value::Null; self.axes.len()];
            params[k] = Value::Str(kind.clone());
            let line = raw
                .kind
                .get(kind)
                .map_or(0, |t| line_of(text, t.span().start));
            let text = self
                .text_with(&params)
                .map_err(|m| SpecError::at(&self.path, line, m))?;
            if let Err(e) = Scenario::parse(&text, &self.scenario_path) {
                return Err(SpecError::at(
                    &self.path,
                    line,
                    format!("[kind.{kind}]: {}", problems_text(&e)),
                ));
            }
        }
        Ok(())
    }

    /// The axis columns' names (the axis paths).
    #[must_use]
    pub fn axis_names(&self) -> Vec<String> {
        self.axes.iter().map(|a| a.path.clone()).collect()
    }
}

/// The problems of a scenario error, without the file and the lines (they refer to the generated
/// text): `; `-separated.
fn problems_text(e: &absbench_sim::ScenarioError) -> String {
    let p = e.problems();
    if p.is_empty() {
        return e.to_string();
    }
    p.iter()
        .map(|p| p.msg.as_str())
        .collect::<Vec<_>>()
        .join("; ")
}

fn flatten_table(prefix: &str, t: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(inner) => flatten_table(&key, inner, out),
            other => out.push((key, other.clone())),
        }
    }
}

fn read_bounded(path: &Path, max: u64) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    let f = std::fs::File::open(path)?;
    let mut buf = Vec::new();
    f.take(max + 1).read_to_end(&mut buf)?;
    if buf.len() as u64 > max {
        return Err(std::io::Error::other(format!("larger than {max} bytes")));
    }
    Ok(buf)
}

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// A uniform draw in [0, 1) with 53 random bits.
fn unit(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

fn latin_hypercube(dims: usize, n: u64, seed: u64) -> Vec<(Vec<u32>, Vec<f64>)> {
    (0..dims)
        .map(|d| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed ^ (0x4c48_5300_0000_0000 + d as u64));
            let mut perm: Vec<u32> = (0..n as u32).collect();
            // Fisher–Yates.
            for i in (1..perm.len()).rev() {
                let j = (rng.next_u64() % (i as u64 + 1)) as usize;
                perm.swap(i, j);
            }
            let jitter = (0..n).map(|_| unit(&mut rng)).collect();
            (perm, jitter)
        })
        .collect()
}

fn num(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Integer(i) => Some(*i as f64),
        toml::Value::Float(f) => Some(*f),
        _ => None,
    }
}

fn build_axis(a: &RawAxis, index: usize, seed: u64, line: usize) -> Result<Axis, String> {
    let path = a.path.get_ref().clone();
    overrides::parse_path(&path)?;
    let range = a.from.is_some() || a.to.is_some() || a.step.is_some();
    let draws =
        a.draws.is_some() || a.low.is_some() || a.high.is_some() || a.distribution.is_some();
    let forms = usize::from(a.values.is_some()) + usize::from(range) + usize::from(draws);
    if forms != 1 {
        return Err(
            "give exactly one of `values = [...]`, `from`/`to`/`step`, or `draws`/`low`/`high`"
                .into(),
        );
    }
    let (form, values) = if let Some(list) = &a.values {
        if list.is_empty() {
            return Err("`values` is empty".into());
        }
        let vals = list
            .iter()
            .map(|v| {
                Value::from_toml(v)
                    .ok_or_else(|| format!("value {v} is not a number, string or bool"))
            })
            .collect::<Result<Vec<_>, _>>()?;
        (AxisForm::List, vals)
    } else if range {
        let (Some(from), Some(to), Some(step)) = (&a.from, &a.to, &a.step) else {
            return Err("a range needs `from`, `to` and `step`".into());
        };
        let (Some(f), Some(t), Some(s)) = (num(from), num(to), num(step)) else {
            return Err("`from`, `to` and `step` must be numbers".into());
        };
        let ints = [from, to, step]
            .iter()
            .all(|v| matches!(v, toml::Value::Integer(_)));
        if !(s.is_finite() && s > 0.0 && f.is_finite() && t.is_finite()) {
            return Err(format!("`step` = {s} must be > 0 and the ends finite"));
        }
        if t < f {
            return Err(format!("`to` = {t} is below `from` = {f}"));
        }
        let steps = ((t - f) / s).round();
        if (f + steps * s - t).abs() > 1e-9 * s.max(t.abs()) {
            return Err(format!(
                "`to` = {t} is not `from` = {f} plus a whole number of steps of {s}"
            ));
        }
        let n = steps as u64 + 1;
        if n > MAX_AXIS_VALUES {
            return Err(format!("{n} values: at most {MAX_AXIS_VALUES} per axis"));
        }
        let vals = (0..n)
            .map(|i| {
                if ints {
                    let (f, s) = (f as i64, s as i64);
                    Value::Int(f + i as i64 * s)
                } else if i + 1 == n {
                    Value::Float(t)
                } else {
                    Value::Float(f + i as f64 * s)
                }
            })
            .collect();
        (AxisForm::Range, vals)
    } else {
        let (Some(n), Some(low), Some(high)) = (a.draws, a.low, a.high) else {
            return Err("random draws need `draws`, `low` and `high`".into());
        };
        if n < 1 || n as u64 > MAX_AXIS_VALUES {
            return Err(format!("`draws` = {n}: must be in 1..={MAX_AXIS_VALUES}"));
        }
        let distribution = match a.distribution.as_deref() {
            None | Some("uniform") => Distribution::Uniform,
            Some("log-uniform") => Distribution::LogUniform,
            Some(o) => {
                return Err(format!(
                    "`distribution` = \"{o}\": expected \"uniform\" or \"log-uniform\""
                ));
            }
        };
        if !(low.is_finite() && high.is_finite() && low < high) {
            return Err(format!(
                "`low` = {low} must be below `high` = {high}, both finite"
            ));
        }
        if distribution == Distribution::LogUniform && low <= 0.0 {
            return Err(format!("log-uniform draws need `low` > 0 (got {low})"));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ (0x4158_4953_0000_0000 + index as u64));
        let vals = (0..n)
            .map(|_| Value::Float(distribution.at(low, high, unit(&mut rng))))
            .collect();
        (
            AxisForm::Draws {
                distribution,
                low,
                high,
            },
            vals,
        )
    };
    let kind = ColumnKind::of_values(&values)?;
    // Integers in a float axis are floats.
    let values = if kind == ColumnKind::Float {
        values
            .into_iter()
            .map(|v| match v {
                Value::Int(i) => Value::Float(i as f64),
                o => o,
            })
            .collect()
    } else {
        values
    };
    Ok(Axis {
        path,
        form,
        values,
        kind,
        line,
    })
}
