//! The run's own warnings, beside the metrics: no standstill, a poor belt-speed estimate,
//! controller faults. The CLI prints them and puts them into `summary.json`; the Python package
//! and the rig give the same ones.

use absbench_core::fault;

use crate::metrics::Summary;
use crate::trace::{Channel, Trace};

/// The names of the fault kinds in `bits` ([`absbench_core::fault::ALL`]).
pub fn fault_kinds(bits: u32) -> Vec<&'static str> {
    fault::ALL
        .iter()
        .filter(|(bit, _)| bits & bit != 0)
        .map(|(_, name)| *name)
        .collect()
}

/// The run's own warnings: no standstill, a poor speed estimate (over 1 m/s RMS, in the ABS
/// window or over the whole run), controller faults (with the kinds and the first time).
pub fn run_warnings(trace: &Trace, summary: &Summary) -> Vec<String> {
    let mut w = Vec::new();
    if !summary.stopped {
        w.push(format!(
            "no standstill: the run ended at {:.2} s with the belt at {:.2} m/s",
            summary.simulated_time_s, summary.final_speed_mps
        ));
    }
    // The estimate over the whole run, not only the ABS window (which is empty when the driver
    // never brakes, while v̂ can still drift).
    let (mut sq, mut n) = (0.0, 0usize);
    for (est, v) in trace
        .get(Channel::BeltSpeedEst)
        .iter()
        .zip(trace.get(Channel::BeltSpeed))
    {
        if est.is_finite() && v.is_finite() {
            sq += (est - v) * (est - v);
            n += 1;
        }
    }
    let whole_rms = (n > 0).then(|| (sq / n as f64).sqrt());
    let worst = summary
        .belt_speed_estimate_rmse_mps
        .into_iter()
        .chain(whole_rms)
        .fold(f64::NAN, f64::max);
    if worst > 1.0 {
        w.push(format!(
            "the belt-speed estimate is off by {worst:.2} m/s RMS (more than 1 m/s)"
        ));
    }
    if summary.fault_time_s > 0.0 {
        let bits = trace.get(Channel::Fault).iter().fold(0u32, |acc, &f| {
            if f.is_finite() { acc | f as u32 } else { acc }
        });
        let first = trace
            .get(Channel::Fault)
            .iter()
            .zip(trace.get(Channel::Time))
            .find(|(f, _)| **f != 0.0)
            .map_or(0.0, |(_, t)| *t);
        w.push(format!(
            "controller faults for {:.3} s, first at {first:.3} s: {}",
            summary.fault_time_s,
            fault_kinds(bits).join(", ")
        ));
    }
    w
}
