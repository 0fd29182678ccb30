//! The tune spec (TOML): what to tune, on which scenarios, with which budget and weights.
//!
//! ```toml
//! name = "paper-fuzzy"
//! seed = 7                                   # the optimiser's seed
//! train = ["train/dry-30.toml", "train/wet-20.toml"]   # relative to this file
//! test = ["../paper/fig14-dry-wet.toml"]
//! # road_fis = "my-road.fis"                 # starting systems (default: the paper's)
//! # pressure_fis = "my-pressure.fis"
//! tune = ["road.road", "pressure.error", "pressure.pressure"]   # system.variable
//! spread = 0.3            # each parameter moves by at most spread × its variable's range
//! # rules = ["pressure"]  # also tune these systems' rule consequents (default: none)
//!
//! [optimiser]
//! generations = 40
//! population = 0          # 0: CMA-ES's default 4 + ⌊3 ln n⌋
//! initial_step = 0.3      # σ₀, in units of spread × range
//!
//! [weights]               # see `objective`
//! epsilon = 1.0
//! lock_time_per_s = 2.0
//! stopping_excess = 0.5
//! pressure_cycles = 0.001
//! failed_run = 5.0
//! ```
//!
//! Every problem is reported as `FILE:LINE:COLUMN: message`; the scenarios of both sets are read
//! (and checked) when the spec is read, and must use the `paper-fuzzy` or `fuzzy-tuned` kind.

use std::ops::Range;
use std::path::{Path, PathBuf};

use absbench_control::{ControllerConfig, PaperFuzzyParams, shipped};
use absbench_fuzzy::Fis;
use absbench_sim::Scenario;
use serde::Deserialize;
use toml::Spanned;

use crate::error::TuneError;
use crate::objective::Weights;
use crate::param::{System, VarRef, find_var, var_names};

/// The largest spec file read, bytes.
const MAX_SPEC_BYTES: u64 = 1 << 20;
/// The most generations a spec may ask for.
pub const MAX_GENERATIONS: i64 = 10_000;
/// The largest population a spec may ask for.
pub const MAX_POPULATION: i64 = 1_000;
/// The most scenarios in one set.
pub const MAX_SET: usize = 1_000;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    name: Option<String>,
    seed: Option<Spanned<i64>>,
    train: Option<Spanned<Vec<Spanned<String>>>>,
    test: Option<Spanned<Vec<Spanned<String>>>>,
    road_fis: Option<Spanned<String>>,
    pressure_fis: Option<Spanned<String>>,
    tune: Option<Spanned<Vec<Spanned<String>>>>,
    spread: Option<Spanned<f64>>,
    rules: Option<Spanned<Vec<Spanned<String>>>>,
    optimiser: Option<RawOptimiser>,
    weights: Option<Spanned<Weights>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOptimiser {
    generations: Option<Spanned<i64>>,
    population: Option<Spanned<i64>>,
    initial_step: Option<Spanned<f64>>,
}

/// The optimiser's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OptimiserSpec {
    /// Generations at most (CMA-ES may stop earlier on its own tolerances).
    pub generations: usize,
    /// Candidates per generation; 0 = CMA-ES's default.
    pub population: usize,
    /// Initial step size σ₀ in the normalised coordinates.
    pub initial_step: f64,
}

/// One scenario of a set.
#[derive(Debug, Clone)]
pub struct SetEntry {
    /// The scenario as read.
    pub scenario: Scenario,
    /// The paper controller's parameters from its `[controller]` (the `.fis` paths ignored).
    pub params: PaperFuzzyParams,
}

/// A read and checked tune spec.
#[derive(Debug, Clone)]
pub struct TuneSpec {
    /// The spec file.
    pub path: PathBuf,
    /// Its name (default: the file stem).
    pub name: String,
    /// The optimiser's seed.
    pub seed: u64,
    /// The training set.
    pub train: Vec<SetEntry>,
    /// The held-out test set.
    pub test: Vec<SetEntry>,
    /// The starting road-type system.
    pub road: Fis,
    /// The starting pressure system.
    pub pressure: Fis,
    /// The tuned variables.
    pub vars: Vec<VarRef>,
    /// Their names, as in the spec.
    pub var_names: Vec<String>,
    /// The largest move of a parameter, in units of its variable's range.
    pub spread: f64,
    /// The systems whose rule consequents are tuned too.
    pub rules: Vec<System>,
    /// The optimiser.
    pub optimiser: OptimiserSpec,
    /// The objective's weights.
    pub weights: Weights,
}

/// 1-based line and column of byte `offset` in `text`.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before.rfind('\n').map_or(offset, |i| offset - i - 1) + 1;
    (line, col)
}

struct Ctx<'a> {
    path: &'a Path,
    text: &'a str,
}

impl Ctx<'_> {
    fn err(&self, span: Option<Range<usize>>, message: impl Into<String>) -> TuneError {
        let (line, column) = span.map_or((1, 1), |s| line_col(self.text, s.start));
        TuneError::Spec {
            path: self.path.to_path_buf(),
            line,
            column,
            message: message.into(),
        }
    }

    fn base_dir(&self) -> &Path {
        self.path.parent().unwrap_or(Path::new("."))
    }
}

impl TuneSpec {
    /// Reads and checks the spec at `path` (and every scenario and `.fis` file it names).
    ///
    /// # Errors
    ///
    /// [`TuneError::Read`] if the file cannot be read; [`TuneError::Spec`] or
    /// [`TuneError::Scenario`] naming the line of the first problem.
    pub fn from_path(path: &Path) -> Result<TuneSpec, TuneError> {
        let read = |source| TuneError::Read {
            path: path.to_path_buf(),
            source,
        };
        let bytes = absbench_core::io::read_bounded(path, MAX_SPEC_BYTES).map_err(read)?;
        let text = String::from_utf8(bytes).map_err(|e| TuneError::Spec {
            path: path.to_path_buf(),
            line: 1,
            column: 1,
            message: format!(
                "not valid utf-8 text (byte {})",
                e.utf8_error().valid_up_to()
            ),
        })?;
        Self::parse(&text, path)
    }

    /// Reads a spec from `text`; relative paths start from `path`'s folder.
    ///
    /// # Errors
    ///
    /// As [`TuneSpec::from_path`].
    pub fn parse(text: &str, path: &Path) -> Result<TuneSpec, TuneError> {
        let cx = Ctx { path, text };
        let raw: Raw = toml::from_str(text)
            .map_err(|e| cx.err(e.span(), e.message().trim().replace('\n', " ")))?;
        let name = raw.name.clone().unwrap_or_else(|| {
            path.file_stem()
                .map_or_else(|| "tune".to_owned(), |s| s.to_string_lossy().into_owned())
        });
        let seed = match &raw.seed {
            None => 0,
            Some(s) => u64::try_from(*s.get_ref()).map_err(|_| {
                cx.err(
                    Some(s.span()),
                    format!("`seed` = {} must be ≥ 0", s.get_ref()),
                )
            })?,
        };
        let (road, pressure) = (
            load_fis(
                &cx,
                raw.road_fis.as_ref(),
                "road_fis",
                shipped::ROAD_TYPE_FIS,
            )?,
            load_fis(
                &cx,
                raw.pressure_fis.as_ref(),
                "pressure_fis",
                shipped::PRESSURE_FIS,
            )?,
        );
        let train = read_set(&cx, raw.train.as_ref(), "train")?;
        let test = read_set(&cx, raw.test.as_ref(), "test")?;
        let default_vars = ["road.road", "pressure.error", "pressure.pressure"];
        let mut vars = Vec::new();
        let mut names = Vec::new();
        match &raw.tune {
            None => {
                for n in default_vars {
                    if let Some(v) = find_var(&road, &pressure, n) {
                        vars.push(v);
                        names.push(n.to_owned());
                    }
                }
            }
            Some(list) => {
                if list.get_ref().is_empty() {
                    return Err(cx.err(
                        Some(list.span()),
                        "`tune` is empty: name at least one variable",
                    ));
                }
                for n in list.get_ref() {
                    let Some(v) = find_var(&road, &pressure, n.get_ref()) else {
                        return Err(cx.err(
                            Some(n.span()),
                            format!(
                                "`tune`: no variable `{}` (expected one of {})",
                                n.get_ref(),
                                var_names(&road, &pressure).join(", ")
                            ),
                        ));
                    };
                    if vars.contains(&v) {
                        return Err(cx.err(
                            Some(n.span()),
                            format!("`tune`: `{}` is given twice", n.get_ref()),
                        ));
                    }
                    vars.push(v);
                    names.push(n.get_ref().clone());
                }
            }
        }
        let spread = match &raw.spread {
            None => 0.3,
            Some(s) => {
                let v = *s.get_ref();
                if !(v.is_finite() && v > 0.0 && v <= 1.0) {
                    return Err(cx.err(
                        Some(s.span()),
                        format!(
                            "`spread` = {v} must be in (0, 1] (a fraction of each variable's range)"
                        ),
                    ));
                }
                v
            }
        };
        let mut rules = Vec::new();
        for r in raw
            .rules
            .as_ref()
            .map_or(&[][..], |r| r.get_ref().as_slice())
        {
            let system = match r.get_ref().as_str() {
                "road" => System::Road,
                "pressure" => System::Pressure,
                other => {
                    return Err(cx.err(
                        Some(r.span()),
                        format!("`rules`: no system `{other}` (expected road, pressure)"),
                    ));
                }
            };
            if rules.contains(&system) {
                return Err(cx.err(
                    Some(r.span()),
                    format!("`rules`: `{}` is given twice", r.get_ref()),
                ));
            }
            rules.push(system);
        }
        let optimiser = optimiser(&cx, raw.optimiser.as_ref())?;
        let weights = match &raw.weights {
            None => Weights::default(),
            Some(w) => {
                let x = *w.get_ref();
                for (k, v) in [
                    ("epsilon", x.epsilon),
                    ("lock_time_per_s", x.lock_time_per_s),
                    ("stopping_excess", x.stopping_excess),
                    ("pressure_cycles", x.pressure_cycles),
                    ("failed_run", x.failed_run),
                ] {
                    if !(v.is_finite() && (0.0..=1e6).contains(&v)) {
                        return Err(cx.err(
                            Some(w.span()),
                            format!("`weights.{k}` = {v} must be in [0, 1e6]"),
                        ));
                    }
                }
                x
            }
        };
        Ok(TuneSpec {
            path: path.to_path_buf(),
            name,
            seed,
            train,
            test,
            road,
            pressure,
            vars,
            var_names: names,
            spread,
            rules,
            optimiser,
            weights,
        })
    }
}

fn load_fis(
    cx: &Ctx<'_>,
    raw: Option<&Spanned<String>>,
    key: &str,
    shipped_text: &str,
) -> Result<Fis, TuneError> {
    match raw {
        None => Fis::parse(shipped_text).map_err(|e| cx.err(None, format!("shipped {key}: {e}"))),
        Some(p) => {
            let file = cx.base_dir().join(p.get_ref());
            Fis::from_path(&file)
                .map_err(|e| cx.err(Some(p.span()), format!("`{key}` {}: {e}", file.display())))
        }
    }
}

fn read_set(
    cx: &Ctx<'_>,
    raw: Option<&Spanned<Vec<Spanned<String>>>>,
    key: &str,
) -> Result<Vec<SetEntry>, TuneError> {
    let Some(list) = raw else {
        return Err(cx.err(
            None,
            format!("missing `{key}`: a list of scenario files (relative to this file)"),
        ));
    };
    if list.get_ref().is_empty() {
        return Err(cx.err(
            Some(list.span()),
            format!("`{key}` is empty: give at least one scenario"),
        ));
    }
    if list.get_ref().len() > MAX_SET {
        return Err(cx.err(
            Some(list.span()),
            format!(
                "`{key}` has {} scenarios, more than {MAX_SET}",
                list.get_ref().len()
            ),
        ));
    }
    let mut out = Vec::new();
    for entry in list.get_ref() {
        let file = cx.base_dir().join(entry.get_ref());
        let (line, column) = line_col(cx.text, entry.span().start);
        let bad = |message: String| TuneError::Scenario {
            spec: cx.path.to_path_buf(),
            line,
            column,
            scenario: file.clone(),
            message,
        };
        let scenario = Scenario::from_path(&file).map_err(|e| bad(e.to_string()))?;
        let params = match scenario.controller.config() {
            ControllerConfig::PaperFuzzy(p) | ControllerConfig::FuzzyTuned(p) => p.clone(),
            other => {
                return Err(bad(format!(
                    "controller kind `{}`: the tuner tunes the paper controller's systems, so \
                     each scenario must use `paper-fuzzy` (or `fuzzy-tuned`)",
                    other.kind().name()
                )));
            }
        };
        out.push(SetEntry { scenario, params });
    }
    Ok(out)
}

fn optimiser(cx: &Ctx<'_>, raw: Option<&RawOptimiser>) -> Result<OptimiserSpec, TuneError> {
    let mut o = OptimiserSpec {
        generations: 40,
        population: 0,
        initial_step: 0.3,
    };
    let Some(raw) = raw else { return Ok(o) };
    if let Some(g) = &raw.generations {
        let v = *g.get_ref();
        if !(1..=MAX_GENERATIONS).contains(&v) {
            return Err(cx.err(
                Some(g.span()),
                format!("`optimiser.generations` = {v} must be in [1, {MAX_GENERATIONS}]"),
            ));
        }
        o.generations = v as usize;
    }
    if let Some(p) = &raw.population {
        let v = *p.get_ref();
        if !(v == 0 || (4..=MAX_POPULATION).contains(&v)) {
            return Err(cx.err(
                Some(p.span()),
                format!(
                    "`optimiser.population` = {v} must be 0 (the default) or in [4, {MAX_POPULATION}]"
                ),
            ));
        }
        o.population = v as usize;
    }
    if let Some(s) = &raw.initial_step {
        let v = *s.get_ref();
        if !(v.is_finite() && v > 0.0 && v <= 10.0) {
            return Err(cx.err(
                Some(s.span()),
                format!("`optimiser.initial_step` = {v} must be in (0, 10]"),
            ));
        }
        o.initial_step = v;
    }
    Ok(o)
}

#[cfg(test)]
mod tests {
    use super::line_col;

    #[test]
    fn line_and_column() {
        let t = "a = 1\nbb = 2\n";
        assert_eq!(line_col(t, 0), (1, 1));
        assert_eq!(line_col(t, 6), (2, 1));
        assert_eq!(line_col(t, 11), (2, 6));
    }
}
