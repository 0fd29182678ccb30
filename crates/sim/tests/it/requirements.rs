//! Requirements matrix: every road preset × every controller, from 27.2 m/s.
//!
//! What must hold whatever the tuning: every run stops within 120 s with finite values and no fault,
//! nothing beats the physical limit v0²/(2·µ*·g), and the paper's controller and the oracle stop
//! shorter than a locked wheel wherever the curve has a peak above its locked value (every preset but
//! the monotone ice). All failures are collected and reported together.

use absbench_control::ControllerKind;
use absbench_core::units::G_MPS2;
use absbench_plant::Road;
use absbench_sim::Channel;

use crate::util::{minimal, parse, run};

#[test]
fn every_controller_on_every_road_runs_cleanly_and_abs_beats_a_locked_wheel() {
    let mut failures = Vec::new();
    for road in Road::ALL {
        let base = parse(&minimal(road.name(), "none", 27.2, 120.0)).unwrap();
        let (_, locked) = run(&base);
        let locked_m = locked.stopping_distance_m.expect("a locked wheel stops");
        let (_, mu_star) = road.burckhardt().peak();
        let ideal_m = 27.2 * 27.2 / (2.0 * mu_star * G_MPS2);
        let peaked = road.burckhardt().mu(1.0) < 0.97 * mu_star;
        for kind in ControllerKind::ALL {
            let (trace, summary) = run(&base.with_controller(kind));
            let label = format!("{} on {}", kind.name(), road.name());
            if summary.fault_time_s != 0.0 {
                failures.push(format!("{label}: controller fault"));
            }
            for ch in [
                Channel::BeltSpeed,
                Channel::Slip,
                Channel::PressureCmd,
                Channel::Mu,
            ] {
                if !trace.get(ch).iter().all(|x| x.is_finite()) {
                    failures.push(format!("{label}: non-finite {ch:?}"));
                }
            }
            let Some(d) = summary.stopping_distance_m else {
                failures.push(format!(
                    "{label}: no standstill in 120 s (still at {:.2} m/s)",
                    summary.final_speed_mps
                ));
                continue;
            };
            if d < ideal_m * 0.99 {
                failures.push(format!(
                    "{label}: {d:.2} m beats the physical limit {ideal_m:.2} m"
                ));
            }
            let abs = matches!(kind, ControllerKind::PaperFuzzy | ControllerKind::Oracle);
            if peaked && abs && d >= locked_m {
                failures.push(format!("{label}: {d:.2} m, locked wheel {locked_m:.2} m"));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Regression ("no locked wheel above the cut-out speed"): on the real bench (hydraulic
/// valve, 100-notch sensor, noise) the driver's first 100 bar locked the wheel on ice and snow for
/// 0.1–0.4 s from 5–15 m/s before ABS saw the slip. The slip-rate cap now also bounds the first
/// application (`cap_engage_slip` = 0); with it engaged only at ŝ > 0.08 the same runs lock again,
/// so this test can fail.
#[test]
fn regress_paper_controller_first_application_on_low_mu_does_not_lock() {
    let cases = [("ice", 7.0), ("ice", 15.0), ("snow", 7.0), ("snow", 10.0)];
    let mut failures = Vec::new();
    for (road, v0) in cases {
        let s = parse(&minimal(road, "paper-fuzzy", v0, 60.0)).unwrap();
        let (_, summary) = run(&s);
        if summary.wheel_lock_time_s > 0.0 {
            failures.push(format!(
                "{road} from {v0} m/s: locked {} s",
                summary.wheel_lock_time_s
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // The old setting locks at least one of them.
    let late = minimal("ice", "paper-fuzzy", 7.0, 60.0)
        .replace("[[surface]]", "cap_engage_slip = 0.08\n[[surface]]");
    let (_, summary) = run(&parse(&late).unwrap());
    assert!(
        summary.wheel_lock_time_s > 0.0,
        "engaging the cap late no longer locks on ice?"
    );
}

/// Regression: eq. 6 integrated µ̂ clamped to [0, µ_max]; on ice the clamp rectified the estimate's
/// noise into a bias and v̂ fell 1.2 m/s RMS behind the belt over a stop from 40 m/s. It now
/// integrates the unclamped θ.
#[test]
fn regress_belt_speed_estimate_does_not_drift_on_a_long_ice_stop() {
    let s = parse(&minimal("ice", "paper-fuzzy", 40.0, 100.0)).unwrap();
    let (_, summary) = run(&s);
    let rmse = summary
        .belt_speed_estimate_rmse_mps
        .expect("the paper controller estimates the speed");
    assert!(rmse < 0.5, "v̂ RMS error {rmse} m/s on a long ice stop");
}
