//! Eq. 2–3 against analytic solutions, convergence order, lock and low-speed behaviour.

use crate::util::{check_invariants, ideal_config, run_to_stop};
use absbench_core::units::{G_MPS2, bar_to_pa};
use absbench_plant::{Bench, FrictionCurve, Integrator, Road, Schedule, TabulatedCurve};
use approx::assert_relative_eq;
use std::sync::Arc;

const BOTH: [Integrator; 2] = [Integrator::SemiImplicitEuler, Integrator::Rk4];

#[test]
fn constant_brake_torque_without_tire_force_decelerates_the_wheel_linearly() {
    for integrator in BOTH {
        let mut c = ideal_config(Road::DryAsphalt.burckhardt(), 27.2, integrator);
        c.initial_setpoints.normal_load_n = 0.0;
        let p = c.params;
        let omega0 = 27.2 / p.rolling_radius_m;
        let pressure = bar_to_pa(20.0);
        let alpha = p.brake_gain_nm_per_pa * pressure / p.wheel_inertia_kg_m2;
        let mut b = Bench::new(c).unwrap();
        for k in 1..=5000u64 {
            b.step(pressure);
            let t = k as f64 * p.dt_s;
            let expected = (omega0 - alpha * t).max(0.0);
            assert_relative_eq!(b.state().wheel_omega_rad_s, expected, epsilon = 1e-9);
            // No tire force: the belt keeps its speed.
            assert_eq!(b.state().belt_speed_mps, 27.2);
        }
        assert_eq!(b.state().wheel_omega_rad_s, 0.0, "{integrator:?}");
    }
}

#[test]
fn constant_mu_decelerates_the_belt_linearly_at_mu_g() {
    let flat = TabulatedCurve::from_points(vec![0.0, 1.0], vec![0.6, 0.6]).unwrap();
    for integrator in BOTH {
        let c = ideal_config(
            FrictionCurve::Table(Arc::new(flat.clone())),
            20.0,
            integrator,
        );
        let max = c.params.max_pressure_pa;
        let dt = c.params.dt_s;
        let mut b = Bench::new(c).unwrap();
        for k in 1..=30_000u64 {
            b.step(max);
            let t = k as f64 * dt;
            let expected = 20.0 - 0.6 * G_MPS2 * t;
            if expected < 0.2 {
                break;
            }
            assert_relative_eq!(b.state().belt_speed_mps, expected, epsilon = 1e-9);
            assert_relative_eq!(b.state().belt_decel_mps2, 0.6 * G_MPS2, epsilon = 1e-12);
        }
    }
}

/// ω and v at t = 0.1 s under 100 bar on dry asphalt: the wheel is on its way to lock (it locks at
/// ≈ 0.19 s), past the peak of the curve, a smooth transient.
fn transient(integrator: Integrator, dt_s: f64) -> (f64, f64) {
    let mut c = ideal_config(Road::DryAsphalt.burckhardt(), 27.2, integrator);
    c.params.dt_s = dt_s;
    let n = (0.1 / dt_s).round() as u64;
    let mut b = Bench::new(c).unwrap();
    for _ in 0..n {
        b.step(bar_to_pa(100.0));
    }
    assert_relative_eq!(b.t_s(), 0.1, epsilon = 1e-12);
    assert!(b.state().slip > 0.2 && b.state().wheel_omega_rad_s > 0.0);
    (b.state().wheel_omega_rad_s, b.state().belt_speed_mps)
}

#[test]
fn halving_the_step_cuts_the_error_by_the_method_order() {
    let (w_ref, v_ref) = transient(Integrator::Rk4, 1e-6);
    let err = |integrator, dt| {
        let (w, v) = transient(integrator, dt);
        ((w - w_ref).abs(), (v - v_ref).abs())
    };
    // Semi-implicit Euler: first order, ratio ≈ 2.
    let (w1, v1) = err(Integrator::SemiImplicitEuler, 4e-4);
    let (w2, v2) = err(Integrator::SemiImplicitEuler, 2e-4);
    let (w3, _) = err(Integrator::SemiImplicitEuler, 1e-4);
    for ratio in [w1 / w2, w2 / w3, v1 / v2] {
        assert!((1.8..2.2).contains(&ratio), "euler ratio {ratio}");
    }
    // RK4: fourth order, ratio ≈ 16.
    let (w1, v1) = err(Integrator::Rk4, 1e-3);
    let (w2, v2) = err(Integrator::Rk4, 5e-4);
    let (w3, _) = err(Integrator::Rk4, 2.5e-4);
    for ratio in [w1 / w2, w2 / w3, v1 / v2] {
        assert!((13.0..20.0).contains(&ratio), "rk4 ratio {ratio}");
    }
    assert!(w3 < 1e-7, "rk4 error {w3}");
}

#[test]
fn a_locked_wheel_stays_locked_without_oscillation() {
    for integrator in BOTH {
        let c = ideal_config(Road::DryAsphalt.burckhardt(), 27.2, integrator);
        let max = c.params.max_pressure_pa;
        let mut b = Bench::new(c).unwrap();
        let mut locked_at = None;
        loop {
            let out = b.step(max);
            let s = *b.state();
            check_invariants(&s);
            if let Some(k) = locked_at {
                assert_eq!(s.wheel_omega_rad_s, 0.0, "unlocked after step {k}");
                assert!(s.wheel_locked);
                if s.belt_speed_mps > 0.1 {
                    assert_eq!(s.slip, 1.0);
                }
            } else if s.wheel_omega_rad_s == 0.0 {
                locked_at = Some(b.tick());
            }
            if out == absbench_plant::StepOutcome::Stopped {
                break;
            }
        }
        // With an ideal brake at 100 bar (1500 N·m against a peak tire torque of ≈ 1050 N·m) the
        // dry wheel locks after ≈ 0.19 s.
        let k = locked_at.expect("the wheel locked");
        assert!(
            (1700..2200).contains(&k),
            "{integrator:?} locked at tick {k}"
        );
    }
}

#[test]
fn released_at_low_speed_the_wheel_spins_up_without_overshoot() {
    for integrator in BOTH {
        let c = ideal_config(Road::DryAsphalt.burckhardt(), 1.0, integrator);
        let max = c.params.max_pressure_pa;
        let re = c.params.rolling_radius_m;
        let mut b = Bench::new(c).unwrap();
        for _ in 0..200 {
            b.step(max);
        }
        assert_eq!(b.state().wheel_omega_rad_s, 0.0);
        for _ in 0..2000 {
            b.step(0.0);
            let s = *b.state();
            check_invariants(&s);
            // Never spins faster than the belt by more than round-off.
            assert!(
                s.wheel_omega_rad_s * re <= s.belt_speed_mps * (1.0 + 1e-6) + 1e-9,
                "{s:?}"
            );
        }
        let s = b.state();
        assert!(s.slip.abs() < 1e-3, "{integrator:?}: slip {}", s.slip);
    }
}

#[test]
fn a_run_ends_cleanly_at_the_stop_speed_or_at_standstill() {
    for integrator in BOTH {
        // Moderate pressure: the wheel does not lock, the stop goes down to low speed.
        let mut c = ideal_config(Road::WetAsphalt.burckhardt(), 10.0, integrator);
        c.params.stop_speed_mps = 0.0;
        let mut b = Bench::new(c.clone()).unwrap();
        let end = run_to_stop(&mut b, bar_to_pa(20.0), 400_000);
        assert!(end.belt_speed_mps <= absbench_plant::STANDSTILL_MPS);
        // It keeps stepping at rest without trouble.
        for _ in 0..1000 {
            assert_eq!(
                b.step(bar_to_pa(20.0)),
                absbench_plant::StepOutcome::Stopped
            );
            check_invariants(b.state());
        }
        c.params.stop_speed_mps = 2.0;
        let mut b = Bench::new(c).unwrap();
        let end = run_to_stop(&mut b, bar_to_pa(20.0), 400_000);
        assert!(
            end.belt_speed_mps <= 2.0 && end.belt_speed_mps > 1.99,
            "{end:?}"
        );
    }
}

#[test]
fn brake_torque_follows_pad_friction_and_pressure() {
    let mut c = ideal_config(
        Road::DryAsphalt.burckhardt(),
        27.2,
        Integrator::SemiImplicitEuler,
    );
    c.pad_friction = Schedule::steps(vec![(0.0, 1.0), (0.05, 0.5)]).unwrap();
    let kb = c.params.brake_gain_nm_per_pa;
    let mut b = Bench::new(c).unwrap();
    let p = bar_to_pa(10.0);
    for _ in 0..400 {
        b.step(p);
    }
    assert_relative_eq!(b.state().brake_torque_nm, kb * p, max_relative = 1e-12);
    for _ in 0..200 {
        b.step(p);
    }
    assert_eq!(b.state().pad_friction, 0.5);
    assert_relative_eq!(
        b.state().brake_torque_nm,
        0.5 * kb * p,
        max_relative = 1e-12
    );
}

#[test]
fn varying_load_scales_the_tire_force() {
    let mut c = ideal_config(
        Road::DryAsphalt.burckhardt(),
        27.2,
        Integrator::SemiImplicitEuler,
    );
    c.movement.normal_load_time_constant_s = 0.0;
    let max = c.params.max_pressure_pa;
    let mut b = Bench::new(c).unwrap();
    // The vertical actuator moves at its rate limit (50 kN/s): 500 N in 10 ms.
    b.set_setpoints(&absbench_plant::Setpoints::straight(3700.0));
    b.step(max);
    assert_relative_eq!(b.state().normal_load_n, 3205.0, max_relative = 1e-12);
    for _ in 0..5000 {
        b.step(max);
    }
    let s = b.state();
    assert_relative_eq!(s.normal_load_n, 3700.0, max_relative = 1e-9);
    assert_relative_eq!(s.tire_force_n, s.mu * 3700.0, max_relative = 1e-12);
}

#[test]
fn same_config_same_bits() {
    let run = || {
        let mut c = absbench_plant::BenchConfig::default();
        c.sensors.seed = 42;
        let mut b = Bench::new(c).unwrap();
        let mut out = Vec::new();
        for k in 0..20_000u64 {
            let cmd = if (k / 700).is_multiple_of(2) {
                8.0e6
            } else {
                1.0e6
            };
            b.step(cmd);
            if k.is_multiple_of(100) {
                let m = b.measure(cmd);
                let s = b.state();
                out.extend([
                    m.wheel_omega_rad_s.to_bits(),
                    m.brake_pressure_pa.to_bits(),
                    m.belt_speed_mps.to_bits(),
                    s.belt_speed_mps.to_bits(),
                    s.wheel_omega_rad_s.to_bits(),
                ]);
            }
        }
        out
    };
    assert_eq!(run(), run());
}

#[test]
fn reset_replays_the_same_run() {
    let mut b = Bench::new(absbench_plant::BenchConfig::default()).unwrap();
    let trace = |b: &mut Bench| {
        (0..3000u64)
            .map(|k| {
                b.step(if k < 1500 { 9.0e6 } else { 2.0e6 });
                let m = b.measure(0.0);
                (m.wheel_omega_rad_s.to_bits(), m.brake_pressure_pa.to_bits())
            })
            .collect::<Vec<_>>()
    };
    let first = trace(&mut b);
    b.reset();
    assert_eq!(b.tick(), 0);
    assert_eq!(b.state().belt_speed_mps, 27.2);
    assert_eq!(trace(&mut b), first);
}

#[test]
fn bench_new_rejects_bad_values_naming_field_and_value() {
    let check = |c: absbench_plant::BenchConfig, what: &[&str]| {
        let msg = Bench::new(c).unwrap_err().to_string();
        for w in what {
            assert!(msg.contains(w), "{msg} lacks {w}");
        }
    };
    let d = absbench_plant::BenchConfig::default;
    let mut c = d();
    c.params.wheel_inertia_kg_m2 = -1.0;
    check(c, &["wheel_inertia_kg_m2", "-1"]);
    let mut c = d();
    c.surface = absbench_plant::SurfaceSchedule::constant(FrictionCurve::Pacejka {
        b: -2.0,
        c: 1.9,
        d: 1.0,
        e: 0.5,
    });
    check(c, &["surface[0].curve.b", "-2"]);
    let mut c = d();
    c.initial_setpoints.normal_load_n = -5.0;
    check(c, &["initial_setpoints.normal_load_n", "-5"]);
    let mut c = d();
    c.pad_friction = Schedule::steps(vec![(0.0, 1.0), (1.0, -0.5)]).unwrap();
    check(c, &["pad_friction (at t = 1 s)", "-0.5"]);
    let mut c = d();
    c.initial_speed_mps = f64::INFINITY;
    check(c, &["initial_speed_mps", "inf"]);
    let mut c = d();
    c.brake = absbench_plant::BrakeModel::Hydraulic(absbench_plant::HydraulicParams {
        dead_time_s: -0.01,
        ..Default::default()
    });
    check(c, &["hydraulic.dead_time_s", "-0.01"]);
    let mut c = d();
    c.sensors.pressure_offset_pa = f64::NAN;
    check(c, &["sensors.pressure_offset_pa", "NaN"]);
}

/// Stopping distance under an ABS-like pressure cycle (80 ↔ 20 bar every 50 ms, the wheel locks and
/// recovers repeatedly) with ideal sensors and the default hydraulics.
fn cycling_stop(integrator: Integrator, dt_s: f64) -> f64 {
    let mut c = absbench_plant::BenchConfig {
        sensors: absbench_plant::SensorParams::ideal(),
        ..absbench_plant::BenchConfig::default()
    };
    c.params.integrator = integrator;
    c.params.dt_s = dt_s;
    let period = (0.05 / dt_s).round() as u64;
    let mut b = Bench::new(c).unwrap();
    let mut k = 0u64;
    loop {
        let cmd = if (k / period).is_multiple_of(2) {
            bar_to_pa(80.0)
        } else {
            bar_to_pa(20.0)
        };
        k += 1;
        if b.step(cmd) == absbench_plant::StepOutcome::Stopped {
            return b.state().belt_distance_m;
        }
    }
}

#[test]
fn the_default_step_is_accurate_in_the_abs_cycling_regime() {
    let reference = cycling_stop(Integrator::Rk4, 1e-5);
    let euler = cycling_stop(Integrator::SemiImplicitEuler, 1e-4);
    let rk4 = cycling_stop(Integrator::Rk4, 1e-4);
    // Measured: +0.057 % and −0.003 % against RK4 at 1e-6 s.
    assert!(
        ((euler - reference) / reference).abs() < 2e-3,
        "{euler} vs {reference}"
    );
    assert!(
        ((rk4 - reference) / reference).abs() < 2e-4,
        "{rk4} vs {reference}"
    );
}
