//! Braking in a curve (`scenarios/curve/`): the movement tables reach the bench (the slip-angle
//! actuator holds its setpoint), and the lock and side-force results of every controller.

use absbench_control::ControllerKind;
use absbench_sim::{Channel, Scenario};

use crate::util::{repo_root, run};

fn curve(stem: &str) -> Scenario {
    Scenario::from_path(&repo_root().join(format!("scenarios/curve/{stem}.toml"))).unwrap()
}

const CURVES: [(&str, f64); 4] = [
    ("curve-dry-4deg", 4.0),
    ("curve-dry-8deg", 8.0),
    ("curve-wet-4deg", 4.0),
    ("curve-wet-8deg", 8.0),
];

#[test]
fn the_slip_angle_is_held_at_its_setpoint_through_the_stop() {
    for (stem, deg) in CURVES {
        let mut s = curve(stem);
        s.duration_s = 0.5;
        let (trace, _) = run(&s);
        let alpha = deg.to_radians();
        assert!(
            trace.get(Channel::SlipAngle).iter().all(|&a| a == alpha),
            "{stem}"
        );
        assert!(
            trace.get(Channel::SlipAngleCmd).iter().all(|&a| a == alpha),
            "{stem}"
        );
        assert!(
            trace.get(Channel::Camber).iter().all(|&a| a == 0.0),
            "{stem}"
        );
    }
}

#[test]
fn a_movement_schedule_moves_its_actuator_at_the_bench_rate() {
    // The shipped example ramps 0 → 6° over 0.5 s (12°/s, within 40°/s): the actuator lags its
    // setpoint by about the time constant and settles at 6°.
    let s = Scenario::from_path(&repo_root().join("scenarios/examples/movement-slip-angle.toml"))
        .unwrap();
    let (trace, _) = run(&s);
    let t = trace.get(Channel::Time);
    let alpha = trace.get(Channel::SlipAngle);
    let cmd = trace.get(Channel::SlipAngleCmd);
    let at = |x: f64| t.iter().position(|&ti| ti >= x).unwrap();
    let k = at(0.25);
    assert!(
        (cmd[k] - 3.0_f64.to_radians()).abs() < 0.03_f64.to_radians(),
        "{}",
        cmd[k]
    );
    assert!(
        alpha[k] < cmd[k] && alpha[k] > 2.0_f64.to_radians(),
        "{}",
        alpha[k]
    );
    let settled = alpha[at(1.5)];
    assert!((settled - 6.0_f64.to_radians()).abs() < 1e-6, "{settled}");
    // Per row the position never moves faster than the bench's rate.
    let rate = s.bench.limits.slip_angle_rate_rad_per_s;
    for k in 1..t.len() {
        let dt = t[k] - t[k - 1];
        assert!((alpha[k] - alpha[k - 1]).abs() <= rate * dt * (1.0 + 1e-9) + 1e-15);
    }
}

/// The ABS controllers that lock the wheel above the cut-out speed in a curve test, as measured
/// (`wheel_locked_above_cutout`): (test, controller). Empty: none of them locks. The `none`
/// controller, which passes the full demand through, locks in every test (checked apart).
const ABS_LOCKS: &[(&str, &str)] = &[];

#[test]
fn no_abs_controller_locks_the_wheel_above_the_cutout_in_a_curve() {
    let mut table = String::from(
        "test            controller   ε      side force kept  lock (s)  v̂ RMSE (m/s)\n",
    );
    let mut locks = Vec::new();
    let mut side = Vec::new();
    for (stem, deg) in CURVES {
        let s = curve(stem);
        let mut locked_keeps = f64::NAN;
        for kind in ControllerKind::ALL {
            let (_, m) = run(&s.with_controller(kind));
            // At a slip angle there is a side force to keep, for every controller.
            let kept = m
                .side_force_kept
                .unwrap_or_else(|| panic!("{stem} {kind}: {:?}", m.side_force_kept_reason));
            assert!(kept > 0.0 && kept <= 1.05, "{stem} {kind}: {kept}");
            if kind == ControllerKind::None {
                locked_keeps = kept;
            } else {
                side.push((stem, kind.name(), kept, locked_keeps));
            }
            // What is true today (README, "Braking in a curve"): at 8° the eq.-6 belt-speed
            // estimate, whose belt model knows only the brake force, stays above the belt that
            // the cornering tyre's drag also slows; the estimator-based controllers then read a
            // growing slip and release the brake (ε < 0.35); the oracle, on the true speed,
            // keeps ε > 0.7.
            let estimated = !matches!(kind, ControllerKind::None | ControllerKind::Oracle);
            if deg == 8.0 && estimated {
                let rmse = m.belt_speed_estimate_rmse_mps.unwrap_or(0.0);
                let eps = m.adhesion_utilization.unwrap_or(1.0);
                assert!(rmse > 3.0 && eps < 0.35, "{stem} {kind}: v̂ {rmse}, ε {eps}");
            }
            if kind == ControllerKind::Oracle {
                let eps = m.adhesion_utilization.unwrap_or(0.0);
                assert!(eps > 0.7, "{stem} oracle: ε {eps}");
            }
            table += &format!(
                "{stem:<15} {:<12} {:<6} {:<16} {:<9.3} {}\n",
                kind.name(),
                m.adhesion_utilization
                    .map_or("-".into(), |e| format!("{e:.3}")),
                m.side_force_kept.map_or("-".into(), |k| format!("{k:.3}")),
                m.wheel_lock_time_s,
                m.belt_speed_estimate_rmse_mps
                    .map_or("-".into(), |e| format!("{e:.2}"))
            );
            if kind == ControllerKind::None {
                assert!(
                    m.wheel_locked_above_cutout,
                    "{stem}: the pass-through must lock"
                );
            } else if m.wheel_locked_above_cutout {
                locks.push((stem, kind.name()));
            }
        }
    }
    println!("{table}");
    assert_eq!(
        locks, ABS_LOCKS,
        "controllers that lock in a curve:\n{table}"
    );
    // A locked wheel slides: every ABS controller keeps more side force than the pass-through.
    for (stem, kind, kept, locked) in side {
        assert!(
            kept > locked,
            "{stem} {kind}: {kept} <= locked wheel {locked}\n{table}"
        );
    }
}
