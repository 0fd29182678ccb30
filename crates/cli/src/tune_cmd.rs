//! `absbench tune SPEC.toml --out DIR`: tunes the paper controller's membership functions with
//! CMA-ES over a training set of scenarios, reports a held-out test set separately, and writes the
//! tuned `.fis` pair, the convergence plot (PNG, SVG), a report and `summary.json`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::Ordering;
use std::time::Instant;

use absbench_fuzzy::Fis;
use absbench_tune::{SetReport, TuneResult, TuneSpec};
use anyhow::{Context, bail};
use clap::Args;
use serde_json::json;

use crate::output::OutputDir;
use crate::signals;

mod plot;

/// `absbench tune`.
#[derive(Debug, Args)]
pub struct TuneArgs {
    /// The tune spec (TOML): training and test scenarios, tuned variables, budget, weights.
    pub spec: PathBuf,
    /// Output folder.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Write into a non-empty folder that absbench did not write.
    #[arg(long)]
    pub force: bool,
    /// Override the spec's `optimiser.generations` (1–10000).
    #[arg(long, value_name = "N")]
    pub generations: Option<usize>,
    /// Print nothing per generation.
    #[arg(long)]
    pub quiet: bool,
}

/// File names of the tuned pair in the output folder (the names `fuzzy-tuned` ships them under).
pub const ROAD_FILE: &str = "road_type_tuned.fis";
/// See [`ROAD_FILE`].
pub const PRESSURE_FILE: &str = "pressure_tuned.fis";

/// Runs `absbench tune`.
///
/// # Errors
///
/// A bad spec (file:line), an unusable scenario, or an output error (all exit 2).
pub fn run(a: &TuneArgs) -> anyhow::Result<ExitCode> {
    let mut spec = TuneSpec::from_path(&a.spec)?;
    if let Some(g) = a.generations {
        if !(1..=absbench_tune::spec::MAX_GENERATIONS as usize).contains(&g) {
            bail!(
                "--generations {g}: must be in [1, {}]",
                absbench_tune::spec::MAX_GENERATIONS
            );
        }
        spec.optimiser.generations = g;
    }
    signals::install()?;
    let dir = OutputDir::prepare(&a.out, "tune", a.force)?;
    dir.clear_owned()?;
    write_status(&dir, &spec, "running", None, None)?;
    let started = Instant::now();
    let quiet = a.quiet;
    let result = absbench_tune::tune(&spec, &mut |g| {
        if !quiet {
            eprintln!(
                "generation {:>4}  evaluations {:>5}  best {:+.5}  best so far {:+.5}  sigma {:.4}",
                g.generation, g.evaluations, g.best, g.best_so_far, g.sigma
            );
        }
        !signals::stop_flag().load(Ordering::SeqCst)
    });
    let result = match result {
        Ok(r) => r,
        Err(e) => {
            write_status(&dir, &spec, "failed", Some(&e.to_string()), None)?;
            return Err(e.into());
        }
    };
    let wall_s = started.elapsed().as_secs_f64();
    let road_text = checked_text(&result.road, ROAD_FILE)?;
    let pressure_text = checked_text(&result.pressure, PRESSURE_FILE)?;
    dir.write_atomic(Path::new(ROAD_FILE), road_text.as_bytes())?;
    dir.write_atomic(Path::new(PRESSURE_FILE), pressure_text.as_bytes())?;
    dir.write_atomic(
        Path::new("convergence.csv"),
        convergence_csv(&result).as_bytes(),
    )?;
    let stem = dir.render_stem("convergence");
    plot::convergence(&stem, &spec.name, &result)?;
    for ext in ["png", "svg"] {
        dir.adopt(
            &stem.with_extension(ext),
            Path::new(&format!("convergence.{ext}")),
        )?;
    }
    dir.write_atomic(
        Path::new("report.md"),
        report_md(&spec, &result, wall_s).as_bytes(),
    )?;
    let interrupted = signals::exit_code();
    if let Some(code) = interrupted {
        let reason = format!(
            "stopped by {} after generation {}: the files hold the best systems so far",
            if code == 130 { "SIGINT" } else { "SIGTERM" },
            result.history.len()
        );
        write_status(
            &dir,
            &spec,
            "interrupted",
            Some(&reason),
            Some((&result, wall_s)),
        )?;
        eprintln!("interrupted: {reason}; written to {}", dir.path().display());
        return Ok(ExitCode::from(code));
    }
    write_status(&dir, &spec, "completed", None, Some((&result, wall_s)))?;
    println!(
        "train: cost {:+.4} → {:+.4}, mean ε {:.4} → {:.4} (oracle {:.4})",
        result.train.paper_cost,
        result.train.tuned_cost,
        result.train.paper_epsilon,
        result.train.tuned_epsilon,
        result.train.oracle_epsilon
    );
    println!(
        "test:  cost {:+.4} → {:+.4}, mean ε {:.4} → {:.4} (oracle {:.4}), lock {:.3} s → {:.3} s",
        result.test.paper_cost,
        result.test.tuned_cost,
        result.test.paper_epsilon,
        result.test.tuned_epsilon,
        result.test.oracle_epsilon,
        result.test.paper_lock_s,
        result.test.tuned_lock_s
    );
    println!("wrote {} ({wall_s:.1} s)", dir.path().display());
    Ok(ExitCode::SUCCESS)
}

/// The `.fis` text of `fis`, checked to read back to the same system.
fn checked_text(fis: &Fis, name: &str) -> anyhow::Result<String> {
    let text = fis.to_fis_string();
    let back = Fis::parse(&text)
        .with_context(|| format!("{name}: the written text does not read back"))?;
    if back.parts() != fis.parts() {
        bail!("{name}: the written text reads back to a different system");
    }
    Ok(text)
}

fn convergence_csv(r: &TuneResult) -> String {
    let mut s = String::from("generation,evaluations,best,best_so_far,sigma\n");
    for g in &r.history {
        let _ = writeln!(
            s,
            "{},{},{},{},{}",
            g.generation,
            g.evaluations,
            ryu_f(g.best),
            ryu_f(g.best_so_far),
            ryu_f(g.sigma)
        );
    }
    s
}

fn ryu_f(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

fn write_status(
    dir: &OutputDir,
    spec: &TuneSpec,
    status: &str,
    reason: Option<&str>,
    result: Option<(&TuneResult, f64)>,
) -> anyhow::Result<()> {
    let mut v = json!({
        "status": status,
        "spec": spec.path.display().to_string(),
        "name": spec.name,
        "seed": spec.seed,
        "tuned_variables": spec.var_names,
        "tuned_rules": spec.rules.iter().map(|s| s.name()).collect::<Vec<_>>(),
        "generations": spec.optimiser.generations,
    });
    if let Some(reason) = reason {
        v["reason"] = json!(reason);
        // For a tuning run, `at_s` is the wall-clock time since the optimisation started.
        v["at_s"] = json!(result.map_or(0.0, |(_, w)| w));
    }
    if let Some((r, wall_s)) = result {
        v["dimension"] = json!(r.dim);
        v["population"] = json!(r.population);
        v["generations_run"] = json!(r.history.len());
        v["termination"] = json!(r.termination);
        v["start_cost"] = json!(r.start_cost);
        v["best_cost"] = json!(r.best_cost);
        v["train"] = serde_json::to_value(&r.train)?;
        v["test"] = serde_json::to_value(&r.test)?;
        v["wall_time_s"] = json!(wall_s);
    }
    let text = serde_json::to_string_pretty(&v)? + "\n";
    dir.write_atomic(Path::new("summary.json"), text.as_bytes())?;
    Ok(())
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "–".to_owned(), |x| format!("{x:.digits$}"))
}

fn set_table(s: &mut String, title: &str, set: &SetReport) {
    let _ = writeln!(s, "## {title}\n");
    let _ = writeln!(
        s,
        "| scenario | ε paper-fuzzy | ε tuned | ε oracle | lock paper, s | lock tuned, s | stop paper, m | stop tuned, m | stop oracle, m | cycles/s paper | cycles/s tuned | cost paper | cost tuned |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for c in &set.cases {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.3} | {:.3} | {} | {} | {} | {} | {} | {:+.4} | {:+.4} |",
            c.scenario,
            opt(c.paper.epsilon, 4),
            opt(c.tuned.epsilon, 4),
            opt(c.oracle.epsilon, 4),
            c.paper.wheel_lock_time_s,
            c.tuned.wheel_lock_time_s,
            opt(c.paper.stopping_distance_m, 1),
            opt(c.tuned.stopping_distance_m, 1),
            opt(c.oracle.stopping_distance_m, 1),
            opt(c.paper.pressure_cycles_per_s, 1),
            opt(c.tuned.pressure_cycles_per_s, 1),
            c.paper_cost,
            c.tuned_cost
        );
    }
    let _ = writeln!(
        s,
        "| **mean** | **{:.4}** | **{:.4}** | **{:.4}** | {:.3} (total) | {:.3} (total) | | | | | | **{:+.4}** | **{:+.4}** |\n",
        set.paper_epsilon,
        set.tuned_epsilon,
        set.oracle_epsilon,
        set.paper_lock_s,
        set.tuned_lock_s,
        set.paper_cost,
        set.tuned_cost
    );
}

fn report_md(spec: &TuneSpec, r: &TuneResult, wall_s: f64) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Tuning report: {}\n", spec.name);
    let rules = if spec.rules.is_empty() {
        String::new()
    } else {
        format!(
            " and the rule consequents of {}",
            spec.rules
                .iter()
                .map(|s| s.name())
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    let _ = writeln!(
        s,
        "CMA-ES over {} parameters (the membership functions of {}{rules}), population {}, {} generations run \
         (at most {}; stopped by {}), seed {}, spread {} of each variable's range. Wall time {:.1} s.\n",
        r.dim,
        spec.var_names.join(", "),
        r.population,
        r.history.len(),
        spec.optimiser.generations,
        r.termination,
        spec.seed,
        spec.spread,
        wall_s
    );
    let w = &spec.weights;
    let _ = writeln!(
        s,
        "Objective per run (lower is better): J = −{}·ε + {}·lock time (s) + {}·max(0, d/d_oracle − 1) \
         + {}·pressure cycles per s; a failed run costs {}; a set's cost is the mean.\n",
        w.epsilon, w.lock_time_per_s, w.stopping_excess, w.pressure_cycles, w.failed_run
    );
    let _ = writeln!(
        s,
        "Training cost: paper-fuzzy {:+.4}, tuned {:+.4}. Held-out test: mean ε {:.4} → {:.4} \
         ({:+.4}; oracle {:.4}), wheel lock {:.3} s → {:.3} s.\n",
        r.start_cost,
        r.best_cost,
        r.test.paper_epsilon,
        r.test.tuned_epsilon,
        r.test.tuned_epsilon - r.test.paper_epsilon,
        r.test.oracle_epsilon,
        r.test.paper_lock_s,
        r.test.tuned_lock_s
    );
    set_table(&mut s, "Training set", &r.train);
    set_table(&mut s, "Held-out test set", &r.test);
    let _ = writeln!(
        s,
        "Files: `{ROAD_FILE}`, `{PRESSURE_FILE}` (MATLAB `.fis`, read back and checked), \
         `convergence.png` / `.svg` / `.csv`, `summary.json`.\n\n![convergence](convergence.png)"
    );
    s
}
