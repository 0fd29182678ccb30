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
