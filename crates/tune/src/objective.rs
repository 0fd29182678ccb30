//! The objective: a weighted sum over the runs of a set, lower is better.
//!
//! For one run, with the oracle's stopping distance `d_o` on the same scenario:
//!
//! ```text
//! J = − w_ε · ε
//!     + w_lock · wheel_lock_time_s
//!     + w_stop · max(0, d / d_o − 1)
//!     + w_cyc · pressure_cycles_per_s
//! ```
//!
//! ε is `adhesion_utilization` (0 when the run has no ABS window); a run that did not stop counts
//! `max(0, d/d_o − 1)` as 1 (twice the oracle's distance); a run that failed (the controller or the
//! bench reported an error) costs `w_fail`. The set's cost is the mean of its runs' costs.

use serde::{Deserialize, Serialize};

/// The weights of the objective (`[weights]` in a tune spec).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Weights {
    /// w_ε, per unit of ε. Default 1.
    pub epsilon: f64,
    /// w_lock, per second of wheel lock (`wheel_lock_time_s`). Default 2 /s.
    pub lock_time_per_s: f64,
    /// w_stop, per unit of relative stopping distance beyond the oracle's. Default 0.5.
    pub stopping_excess: f64,
    /// w_cyc, per pressure cycle per second. Default 0.001 s.
    pub pressure_cycles: f64,
    /// w_fail, the cost of a failed run. Default 5.
    pub failed_run: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Self {
            epsilon: 1.0,
            lock_time_per_s: 2.0,
            stopping_excess: 0.5,
            pressure_cycles: 0.001,
            failed_run: 5.0,
        }
    }
}

/// The metrics of one run the objective uses (from its `summary.json`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct RunMetrics {
    /// `adhesion_utilization` ε.
    pub epsilon: Option<f64>,
    /// `wheel_lock_time_s`, s.
    pub wheel_lock_time_s: f64,
    /// `stopping_distance_m` (`None`: did not stop), m.
    pub stopping_distance_m: Option<f64>,
    /// `pressure_cycles_per_s`, 1/s.
    pub pressure_cycles_per_s: Option<f64>,
    /// Whether the run failed.
    pub failed: bool,
}

/// The relative stopping distance beyond the oracle's: `max(0, d/d_o − 1)`; 1 when the run did
/// not stop; 0 when the oracle did not stop.
#[must_use]
pub fn stopping_excess(distance_m: Option<f64>, oracle_m: Option<f64>) -> f64 {
    match (distance_m, oracle_m) {
        (None, _) => 1.0,
        (Some(d), Some(o)) if o > 0.0 && d.is_finite() => (d / o - 1.0).max(0.0),
        (Some(_), _) => 0.0,
    }
}

/// The cost J of one run (module docs).
#[must_use]
pub fn run_cost(m: &RunMetrics, oracle_stopping_m: Option<f64>, w: &Weights) -> f64 {
    if m.failed {
        return w.failed_run;
    }
    let eps = m.epsilon.filter(|e| e.is_finite()).unwrap_or(0.0);
    let cycles = m
        .pressure_cycles_per_s
        .filter(|c| c.is_finite())
        .unwrap_or(0.0);
    -w.epsilon * eps
        + w.lock_time_per_s * m.wheel_lock_time_s
        + w.stopping_excess * stopping_excess(m.stopping_distance_m, oracle_stopping_m)
        + w.pressure_cycles * cycles
}

/// The mean cost of a set of runs, each with its oracle's stopping distance (0 for an empty set).
#[must_use]
pub fn set_cost(runs: &[(RunMetrics, Option<f64>)], w: &Weights) -> f64 {
    if runs.is_empty() {
        return 0.0;
    }
    runs.iter().map(|(m, o)| run_cost(m, *o, w)).sum::<f64>() / runs.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cost_from_known_metrics() {
        let w = Weights::default();
        let m = RunMetrics {
            epsilon: Some(0.9),
            wheel_lock_time_s: 0.1,
            stopping_distance_m: Some(44.0),
            pressure_cycles_per_s: Some(10.0),
            failed: false,
        };
        // −0.9 + 2·0.1 + 0.5·(44/40 − 1) + 0.001·10 = −0.9 + 0.2 + 0.05 + 0.01
        let j = run_cost(&m, Some(40.0), &w);
        assert!((j - (-0.64)).abs() < 1e-12, "{j}");
        // Shorter than the oracle: no stopping penalty.
        let j = run_cost(&m, Some(50.0), &w);
        assert!((j - (-0.69)).abs() < 1e-12, "{j}");
        // Did not stop: counted as twice the oracle's distance.
        let no_stop = RunMetrics {
            stopping_distance_m: None,
            ..m
        };
        assert!((run_cost(&no_stop, Some(40.0), &w) - (-0.9 + 0.2 + 0.5 + 0.01)).abs() < 1e-12);
        let failed = RunMetrics { failed: true, ..m };
        assert_eq!(run_cost(&failed, Some(40.0), &w), 5.0);
        let set = set_cost(&[(m, Some(40.0)), (failed, None)], &w);
        assert!((set - (-0.64 + 5.0) / 2.0).abs() < 1e-12);
        assert_eq!(set_cost(&[], &w), 0.0);
    }

    #[test]
    fn each_weight_counts() {
        let m = RunMetrics {
            epsilon: Some(0.5),
            wheel_lock_time_s: 1.0,
            stopping_distance_m: Some(60.0),
            pressure_cycles_per_s: Some(4.0),
            failed: false,
        };
        let zero = Weights {
            epsilon: 0.0,
            lock_time_per_s: 0.0,
            stopping_excess: 0.0,
            pressure_cycles: 0.0,
            failed_run: 0.0,
        };
        assert_eq!(run_cost(&m, Some(40.0), &zero), 0.0);
        let eps = Weights {
            epsilon: 1.0,
            ..zero
        };
        assert_eq!(run_cost(&m, Some(40.0), &eps), -0.5);
        let lock = Weights {
            lock_time_per_s: 3.0,
            ..zero
        };
        assert_eq!(run_cost(&m, Some(40.0), &lock), 3.0);
        let stop = Weights {
            stopping_excess: 2.0,
            ..zero
        };
        assert_eq!(run_cost(&m, Some(40.0), &stop), 1.0);
        let cyc = Weights {
            pressure_cycles: 0.25,
            ..zero
        };
        assert_eq!(run_cost(&m, Some(40.0), &cyc), 1.0);
    }
}
