//! Braking in a curve (`scenarios/curve/`), a section of `absbench paper` that is not in the
//! paper's figures: each test with every controller kind on the same bench, the scenario's own
//! controller's run written out with its figure (the paper's panels plus Fy and µy), an overlay of
//! every controller, and one table of adhesion utilisation ε, side force kept and wheel lock.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use absbench_control::ControllerKind;
use absbench_sim::Scenario;
use rayon::prelude::*;

use super::{Outcome, RunOptions, figure, figures, simulate};
use crate::output::OutputDir;

/// One curve test: every controller on it.
pub(crate) struct CurveTest {
    /// File stem (`curve-dry-4deg`).
    pub stem: String,
    /// Every controller kind, in [`ControllerKind::ALL`] order.
    pub runs: Vec<Outcome>,
    /// Which of `runs` is the scenario's own controller (written to disk, drawn in `figure`).
    pub own: usize,
    /// The own controller's figure (PNG, SVG).
    pub figure: [PathBuf; 2],
    /// The overlay of every controller (PNG, SVG).
    pub overlay: [PathBuf; 2],
}

impl CurveTest {
    /// The scenario's own controller's run.
    pub fn own_run(&self) -> &Outcome {
        &self.runs[self.own]
    }
}

/// The curve section: its tests, or why there are none.
pub(crate) struct CurveSection {
    /// The tests, in file order.
    pub tests: Vec<CurveTest>,
    /// Why the section is empty (no folder of curve scenarios).
    pub skipped: Option<String>,
}

/// The curve scenarios in `dir` (`*.toml`, sorted by name), read and validated.
///
/// # Errors
/// If the folder cannot be read, holds no scenario, or a scenario is invalid.
pub(crate) fn read_scenarios(dir: &Path) -> anyhow::Result<Vec<Scenario>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| anyhow::anyhow!("reading the curve scenarios in {}: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    if files.is_empty() {
        anyhow::bail!("{}: no .toml curve scenarios found", dir.display());
    }
    files
        .iter()
        .map(|f| Scenario::from_path(f).map_err(anyhow::Error::from))
        .collect()
}

fn stem_of(s: &Scenario) -> String {
    s.path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| s.name.clone())
}

/// Runs every curve scenario with every controller kind; writes the own controller's run into
/// `curve/STEM/` (trace, summary, `figure.png|svg`) and `curve/STEM/controllers.png|svg`, and
/// `curve/summary.csv` with one row per test and controller.
///
/// # Errors
/// If an output file cannot be written or a bench cannot be built.
pub(crate) fn run_tests(
    out: &OutputDir,
    scenarios: &[Scenario],
    opts: RunOptions,
) -> anyhow::Result<Vec<CurveTest>> {
    let runs: Vec<(Vec<Outcome>, usize)> = scenarios
        .par_iter()
        .map(|s| -> anyhow::Result<_> {
            let dir = out.subdir(&Path::new("curve").join(stem_of(s)))?;
            let own_kind = s.controller_kind();
            let own = ControllerKind::ALL
                .iter()
                .position(|&k| k == own_kind)
                .unwrap_or(0);
            let outcomes = ControllerKind::ALL
                .iter()
                .map(|&k| {
                    let target = (k == own_kind).then_some(&dir);
                    simulate(&s.with_controller(k), target, opts)
                })
                .collect::<anyhow::Result<Vec<_>>>()?;
            Ok((outcomes, own))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let mut tests = Vec::with_capacity(runs.len());
    let mut csv = String::from(
        "test,controller,status,stopping_distance_m,adhesion_utilization,side_force_kept,\
         wheel_lock_time_s,longest_lock_s,wheel_locked_above_cutout\n",
    );
    for (runs, own) in runs {
        let stem = stem_of(&runs[own].scenario);
        let dir = out.subdir(&Path::new("curve").join(&stem))?;
        let fig = figure(&dir, "figure", |st| figures::curve_figure(st, &runs[own]))?;
        let overlay = figure(&dir, "controllers", |st| {
            figures::curve_overlay_figure(st, &runs)
        })?;
        for o in &runs {
            let s = &o.summary;
            let _ = writeln!(
                csv,
                "{stem},{},{},{},{},{},{},{},{}",
                s.controller,
                if o.error.is_some() {
                    "failed"
                } else {
                    "completed"
                },
                num(s.stopping_distance_m),
                num(s.adhesion_utilization),
                num(s.side_force_kept),
                s.wheel_lock_time_s,
                s.longest_lock_s,
                s.wheel_locked_above_cutout
            );
        }
        tests.push(CurveTest {
            stem,
            runs,
            own,
            figure: fig,
            overlay,
        });
    }
    out.write_atomic(Path::new("curve/summary.csv"), csv.as_bytes())?;
    Ok(tests)
}

fn num(v: Option<f64>) -> String {
    v.map_or_else(String::new, |x| x.to_string())
}
