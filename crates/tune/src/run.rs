//! Evaluating candidates on a set of scenarios, and the CMA-ES loop.

use absbench_control::{ControllerKind, PaperFuzzy};
use absbench_fuzzy::Fis;
use absbench_sim::{RunPlan, Runner, Scenario, metrics};
use cmaes::{CMAESOptions, DVector};
use rayon::prelude::*;
use serde::Serialize;

use crate::error::TuneError;
use crate::objective::{RunMetrics, Weights, run_cost};
use crate::param::Parameterisation;
use crate::spec::{SetEntry, TuneSpec};

/// One scenario of a set, ready to run many times.
#[derive(Debug, Clone)]
pub struct Case {
    entry: SetEntry,
    plan: RunPlan,
    /// The oracle's metrics on this scenario.
    pub oracle: RunMetrics,
}

fn metrics_of(
    scenario: &Scenario,
    plan: &RunPlan,
    controller: Option<Box<dyn absbench_core::Controller>>,
) -> RunMetrics {
    let runner = match controller {
        Some(c) => Runner::with_controller(plan, c),
        None => Runner::new(plan),
    };
    let Ok(runner) = runner else {
        return RunMetrics {
            failed: true,
            ..RunMetrics::default()
        };
    };
    match runner.run() {
        Ok(out) => {
            let s = metrics::summarize(&out.trace, &scenario.metrics_config(), &scenario.name, "");
            RunMetrics {
                epsilon: s.adhesion_utilization,
                wheel_lock_time_s: s.wheel_lock_time_s,
                stopping_distance_m: s.stopping_distance_m,
                pressure_cycles_per_s: s.pressure_cycles_per_s,
                failed: false,
            }
        }
        Err(_) => RunMetrics {
            failed: true,
            ..RunMetrics::default()
        },
    }
}

impl Case {
    /// Plans the scenario and runs the oracle on it.
    ///
    /// # Errors
    ///
    /// A message if the scenario cannot be planned.
    pub fn new(entry: &SetEntry) -> Result<Case, String> {
        let plan = RunPlan::new(&entry.scenario).map_err(|e| e.to_string())?;
        let oracle_scenario = entry.scenario.with_controller(ControllerKind::Oracle);
        let oracle_plan = RunPlan::new(&oracle_scenario).map_err(|e| e.to_string())?;
        let oracle = metrics_of(&oracle_scenario, &oracle_plan, None);
        Ok(Case {
            entry: entry.clone(),
            plan,
            oracle,
        })
    }

    /// The scenario's name.
    #[must_use]
    pub fn name(&self) -> &str {
        &self.entry.scenario.name
    }

    /// Runs the paper controller with `road` and `pressure` on this scenario.
    #[must_use]
    pub fn run_with(&self, road: &Fis, pressure: &Fis) -> RunMetrics {
        match PaperFuzzy::from_fis(&self.entry.params, road.clone(), pressure.clone()) {
            Ok(c) => metrics_of(&self.entry.scenario, &self.plan, Some(Box::new(c))),
            Err(_) => RunMetrics {
                failed: true,
                ..RunMetrics::default()
            },
        }
    }
}

/// The mean cost of `road`, `pressure` over `cases` (in parallel).
#[must_use]
pub fn cost_on(cases: &[Case], road: &Fis, pressure: &Fis, w: &Weights) -> f64 {
    if cases.is_empty() {
        return 0.0;
    }
    let total: f64 = cases
        .par_iter()
        .map(|c| run_cost(&c.run_with(road, pressure), c.oracle.stopping_distance_m, w))
        .collect::<Vec<f64>>()
        .iter()
        .sum();
    total / cases.len() as f64
}

/// One generation of the optimisation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Generation {
    /// 1-based generation number.
    pub generation: usize,
    /// Objective evaluations so far (each one run of every training scenario).
    pub evaluations: usize,
    /// The best training cost of this generation.
    pub best: f64,
    /// The best training cost so far (the paper's systems' cost included).
    pub best_so_far: f64,
    /// The step size σ after the generation.
    pub sigma: f64,
}

/// One scenario's result for the paper's systems, the tuned ones and the oracle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseReport {
    /// The scenario's name.
    pub scenario: String,
    /// Paper-fuzzy's metrics.
    pub paper: RunMetrics,
    /// The tuned systems' metrics.
    pub tuned: RunMetrics,
    /// The oracle's.
    pub oracle: RunMetrics,
    /// Paper-fuzzy's cost.
    pub paper_cost: f64,
    /// The tuned systems' cost.
    pub tuned_cost: f64,
}

/// A set's results.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SetReport {
    /// Per scenario.
    pub cases: Vec<CaseReport>,
    /// Mean cost, paper-fuzzy.
    pub paper_cost: f64,
    /// Mean cost, tuned.
    pub tuned_cost: f64,
    /// Mean ε, paper-fuzzy (a run without ε counts 0).
    pub paper_epsilon: f64,
    /// Mean ε, tuned.
    pub tuned_epsilon: f64,
    /// Mean ε, oracle.
    pub oracle_epsilon: f64,
    /// Total wheel-lock time, paper-fuzzy, s.
    pub paper_lock_s: f64,
    /// Total wheel-lock time, tuned, s.
    pub tuned_lock_s: f64,
    /// Total wheel-lock time, oracle, s.
    pub oracle_lock_s: f64,
}

fn mean_eps(ms: &[&RunMetrics]) -> f64 {
    if ms.is_empty() {
        return 0.0;
    }
    ms.iter().map(|m| m.epsilon.unwrap_or(0.0)).sum::<f64>() / ms.len() as f64
}

/// Reports `tuned` against the paper's systems on `cases`.
#[must_use]
pub fn report_set(
    cases: &[Case],
    paper: (&Fis, &Fis),
    tuned: (&Fis, &Fis),
    w: &Weights,
) -> SetReport {
    let rows: Vec<CaseReport> = cases
        .par_iter()
        .map(|c| {
            let p = c.run_with(paper.0, paper.1);
            let t = c.run_with(tuned.0, tuned.1);
            let o = c.oracle.stopping_distance_m;
            CaseReport {
                scenario: c.name().to_owned(),
                paper_cost: run_cost(&p, o, w),
                tuned_cost: run_cost(&t, o, w),
                paper: p,
                tuned: t,
                oracle: c.oracle,
            }
        })
        .collect();
    let n = rows.len().max(1) as f64;
    SetReport {
        paper_cost: rows.iter().map(|r| r.paper_cost).sum::<f64>() / n,
        tuned_cost: rows.iter().map(|r| r.tuned_cost).sum::<f64>() / n,
        paper_epsilon: mean_eps(&rows.iter().map(|r| &r.paper).collect::<Vec<_>>()),
        tuned_epsilon: mean_eps(&rows.iter().map(|r| &r.tuned).collect::<Vec<_>>()),
        oracle_epsilon: mean_eps(&rows.iter().map(|r| &r.oracle).collect::<Vec<_>>()),
        paper_lock_s: rows.iter().map(|r| r.paper.wheel_lock_time_s).sum(),
        tuned_lock_s: rows.iter().map(|r| r.tuned.wheel_lock_time_s).sum(),
        oracle_lock_s: rows.iter().map(|r| r.oracle.wheel_lock_time_s).sum(),
        cases: rows,
    }
}

/// The outcome of a tuning run.
#[derive(Debug, Clone)]
pub struct TuneResult {
    /// One entry per generation.
    pub history: Vec<Generation>,
    /// The training cost of the paper's (starting) systems.
    pub start_cost: f64,
    /// The best point found (normalised coordinates; all zero when nothing beat the start).
    pub best_point: Vec<f64>,
    /// The best training cost.
    pub best_cost: f64,
    /// The tuned road-type system.
    pub road: Fis,
    /// The tuned pressure system.
    pub pressure: Fis,
    /// The training set's report.
    pub train: SetReport,
    /// The held-out test set's report.
    pub test: SetReport,
    /// Why CMA-ES stopped.
    pub termination: String,
    /// The search space's dimension.
    pub dim: usize,
    /// The population used.
    pub population: usize,
}

/// Tunes the systems of `spec` (module docs); `progress` is called after each generation and
/// returns whether to go on (`false` stops after that generation, with the best so far).
///
/// # Errors
///
/// [`TuneError::Optimiser`] if CMA-ES cannot be set up or a candidate cannot be decoded;
/// [`TuneError::Scenario`]-like messages when a scenario cannot be planned.
pub fn tune(
    spec: &TuneSpec,
    progress: &mut dyn FnMut(&Generation) -> bool,
) -> Result<TuneResult, TuneError> {
    let space = Parameterisation::new(
        spec.road.clone(),
        spec.pressure.clone(),
        &spec.vars,
        spec.spread,
    )
    .with_rules(&spec.rules);
    if space.dim() < 2 {
        return Err(TuneError::Optimiser(format!(
            "the tuned variables ({}) have {} trimf/trapmf parameters; CMA-ES needs at least 2",
            spec.var_names.join(", "),
            space.dim()
        )));
    }
    let plan_all = |set: &[SetEntry]| -> Result<Vec<Case>, TuneError> {
        set.par_iter()
            .map(|e| {
                Case::new(e).map_err(|m| {
                    TuneError::Optimiser(format!("scenario {}: {m}", e.scenario.path.display()))
                })
            })
            .collect()
    };
    let train = plan_all(&spec.train)?;
    let test = plan_all(&spec.test)?;
    let w = spec.weights;
    let (road0, pressure0) = space.base();
    let start_cost = cost_on(&train, road0, pressure0, &w);

    let objective = |x: &DVector<f64>| -> f64 {
        match space.decode(x.as_slice()) {
            Ok((r, p)) => cost_on(&train, &r, &p, &w),
            Err(_) => w.failed_run,
        }
    };
    let mut options = CMAESOptions::new(vec![0.0; space.dim()], spec.optimiser.initial_step)
        .seed(spec.seed)
        .max_generations(spec.optimiser.generations);
    if spec.optimiser.population > 0 {
        options = options.population_size(spec.optimiser.population);
    }
    let population = options.population_size;
    let mut cma = options
        .build(objective)
        .map_err(|e| TuneError::Optimiser(format!("{e:?}")))?;
    let mut history = Vec::new();
    let mut best_so_far = start_cost;
    let termination = loop {
        let done = cma.next_parallel();
        let best = cma
            .current_best_individual()
            .map_or(f64::INFINITY, |i| i.value);
        best_so_far = best_so_far.min(best);
        let g = Generation {
            generation: cma.generation(),
            evaluations: cma.function_evals(),
            best,
            best_so_far,
            sigma: cma.sigma(),
        };
        let go_on = progress(&g);
        history.push(g);
        if let Some(data) = done {
            break format!("{:?}", data.reasons);
        }
        if !go_on {
            break "stopped by the caller".to_owned();
        }
    };
    let (best_point, best_cost) = match cma.overall_best_individual() {
        Some(i) if i.value < start_cost => (i.point.as_slice().to_vec(), i.value),
        _ => (vec![0.0; space.dim()], start_cost),
    };
    let (road, pressure) = space.decode(&best_point).map_err(TuneError::Optimiser)?;
    let train_report = report_set(&train, (road0, pressure0), (&road, &pressure), &w);
    let test_report = report_set(&test, (road0, pressure0), (&road, &pressure), &w);
    Ok(TuneResult {
        history,
        start_cost,
        best_point,
        best_cost,
        road,
        pressure,
        train: train_report,
        test: test_report,
        termination,
        dim: space.dim(),
        population,
    })
}
