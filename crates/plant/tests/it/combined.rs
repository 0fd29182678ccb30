//! The combined-slip tyre model: friction circle, pure lateral curve, locked-wheel sliding, NaN
//! inputs, bounded forces (proptest), and the bench with a slip angle (induced drag, integrators).

use crate::straight::table;
use absbench_core::nominal::NORMAL_LOAD_N;
use absbench_plant::{
    Bench, BenchConfig, BrakeModel, FrictionCurve, Integrator, Road, SensorParams, Setpoints,
    StepOutcome, SurfaceSchedule, TYRE, TyreInputs,
};
use proptest::prelude::*;

fn curves() -> Vec<FrictionCurve> {
    let mut v: Vec<FrictionCurve> = Road::ALL.iter().map(|r| r.burckhardt()).collect();
    v.extend(Road::ALL.iter().filter_map(|r| r.pacejka()));
    v.push(table());
    v
}

fn resultant(c: &FrictionCurve) -> bool {
    !matches!(c, FrictionCurve::Pacejka { .. })
}

fn inputs(slip: f64, alpha_deg: f64, gamma_deg: f64, fz: f64) -> TyreInputs {
    TyreInputs {
        slip,
        slip_angle_rad: alpha_deg.to_radians(),
        camber_rad: gamma_deg.to_radians(),
        normal_load_n: fz,
    }
}

#[test]
fn the_friction_circle_holds_at_every_combined_slip_point() {
    for c in curves() {
        let mu_star = c.peak().1;
        for fz in [0.0, 1000.0, NORMAL_LOAD_N, 6000.0, 10_000.0] {
            let lf = TYRE.load_factor(fz);
            for i in 0..=34 {
                let slip = -0.5 + i as f64 * 0.05;
                for a in -15..=15 {
                    for g in [-8.0, -1.0, 0.0, 3.0, 8.0] {
                        let f = c.combined(&inputs(slip, f64::from(a), g, fz)).unwrap();
                        let r = f.fx_n.hypot(f.fy_n);
                        let bound = lf * mu_star * fz;
                        assert_eq!(f.peak_force_n, bound);
                        assert!(
                            r <= bound * (1.0 + 1e-12) + 1e-12,
                            "{c:?} {slip} {a} {g} {fz}: {r} > {bound}"
                        );
                        // The resultant form without camber is on the circle µ(s)·Fz itself.
                        if resultant(&c) && g == 0.0 {
                            let sy = f64::from(a).to_radians().tan();
                            let s = slip.hypot(sy);
                            let expect = lf * c.mu(s) * fz;
                            assert!(
                                (r - expect).abs() <= 1e-9 * (1.0 + expect),
                                "{c:?} {slip} {a}: {r} vs {expect}"
                            );
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn at_zero_slip_angle_and_camber_fx_is_the_longitudinal_curve() {
    for c in curves() {
        for i in 0..=60 {
            let slip = -0.2 + i as f64 * 0.02;
            let f = c.combined(&inputs(slip, 0.0, 0.0, NORMAL_LOAD_N)).unwrap();
            let fx = c.mu(slip) * NORMAL_LOAD_N;
            assert!(
                (f.fx_n - fx).abs() <= 1e-12 * fx.abs().max(1.0),
                "{c:?} {slip}: {} vs {fx}",
                f.fx_n
            );
            assert_eq!(f.fy_n, 0.0);
            assert_eq!(f.mz_nm, 0.0);
        }
    }
}

#[test]
fn fy_at_zero_longitudinal_slip_follows_the_pure_lateral_curve() {
    for c in curves() {
        for a in -15..=15 {
            let alpha = f64::from(a).to_radians();
            let sy = alpha.tan();
            let f = c
                .combined(&inputs(0.0, f64::from(a), 0.0, NORMAL_LOAD_N))
                .unwrap();
            let pure = match c {
                // µy0(sy) = D·sin(Cy·atan(B·sy − E·(B·sy − atan(B·sy)))), Cy = 1.3.
                FrictionCurve::Pacejka { b, d, e, .. } => {
                    let x = b * sy;
                    d * (TYRE.pacejka_cy * (x - e * (x - x.atan())).atan()).sin()
                }
                // The resultant form: µ(|sy|) in the direction of sy.
                _ => c.mu(sy.abs()) * sy.signum(),
            } * NORMAL_LOAD_N;
            assert!(
                (f.fy_n - pure).abs() <= 1e-9 * (1.0 + pure.abs()),
                "{c:?} {a}: {} vs {pure}",
                f.fy_n
            );
            assert!(f.fx_n.abs() < 1e-12, "{c:?} {a}: {}", f.fx_n);
            // A positive slip angle gives a positive side force.
            assert!(f.fy_n * alpha >= 0.0);
        }
    }
}

#[test]
fn a_locked_wheel_slides_with_the_sliding_force_in_the_direction_of_sliding() {
    for c in curves() {
        let mu_slide = c.mu(1.0);
        for a in [15.0, 12.0, 8.0, 4.0, 2.0, 1.0, -4.0, -12.0] {
            let alpha = f64::to_radians(a);
            let locked = c.combined(&inputs(1.0, a, 0.0, NORMAL_LOAD_N)).unwrap();
            let free = c.combined(&inputs(0.0, a, 0.0, NORMAL_LOAD_N)).unwrap();
            let dir = locked.fy_n.atan2(locked.fx_n);
            if resultant(&c) {
                // Exactly the sliding value, along (cos α, sin α).
                let fz = NORMAL_LOAD_N;
                assert!(
                    (locked.fx_n - mu_slide * fz * alpha.cos()).abs() < 1e-9 * fz,
                    "{c:?} {a}"
                );
                assert!(
                    (locked.fy_n - mu_slide * fz * alpha.sin()).abs() < 1e-9 * fz,
                    "{c:?} {a}"
                );
                assert!((dir - alpha).abs() < 1e-12, "{c:?} {a}: {dir}");
            } else {
                // The Magic Formula's weighting functions are not isotropic: the side force falls to
                // a small fraction of its free-rolling value (0.06 at 4°, 0.17 at 15°), and the force
                // points within 1° (dry) to 6° (wet, snow, ice) of the sliding direction.
                let ratio = locked.fy_n / free.fy_n;
                assert!(ratio > 0.0 && ratio < 0.18, "{c:?} {a}: {ratio}");
                let off = (dir - alpha).abs().to_degrees();
                assert!(
                    off < if a > 0.0 && c == Road::DryAsphalt.pacejka().unwrap() {
                        1.0
                    } else {
                        6.0
                    },
                    "{c:?} {a}: {off} deg"
                );
                assert!(locked.fx_n.hypot(locked.fy_n) <= locked.peak_force_n);
            }
        }
    }
}

#[test]
fn load_sensitivity_and_camber_thrust() {
    let c = Road::DryAsphalt.burckhardt();
    assert_eq!(TYRE.load_factor(NORMAL_LOAD_N), 1.0);
    assert!((TYRE.load_factor(2.0 * NORMAL_LOAD_N) - 0.9).abs() < 1e-15);
    // Peak µ falls with load.
    let at = |fz| c.combined(&inputs(0.17, 0.0, 0.0, fz)).unwrap().mu_x;
    assert!(at(6400.0) < at(3200.0) && at(3200.0) < at(1600.0));
    // Camber thrust at free rolling: Cγ·γ·Fz.
    let g = c.combined(&inputs(0.0, 0.0, 1.0, NORMAL_LOAD_N)).unwrap();
    let expect = TYRE.camber_stiffness_per_rad * 1.0_f64.to_radians() * NORMAL_LOAD_N;
    assert!((g.fy_n - expect).abs() < 1e-9, "{} vs {expect}", g.fy_n);
    // A locked, cambered wheel stays inside the circle: the camber thrust is trimmed.
    let l = c.combined(&inputs(1.0, 0.0, 8.0, NORMAL_LOAD_N)).unwrap();
    assert!(l.fx_n.hypot(l.fy_n) <= l.peak_force_n * (1.0 + 1e-12));
}

#[test]
fn nan_and_out_of_range_inputs_are_errors() {
    let c = Road::DryAsphalt.pacejka().unwrap();
    let ok = inputs(0.1, 2.0, 1.0, NORMAL_LOAD_N);
    for (name, bad) in [
        (
            "slip",
            TyreInputs {
                slip: f64::NAN,
                ..ok
            },
        ),
        (
            "slip_angle_rad",
            TyreInputs {
                slip_angle_rad: f64::NAN,
                ..ok
            },
        ),
        (
            "camber_rad",
            TyreInputs {
                camber_rad: f64::INFINITY,
                ..ok
            },
        ),
        (
            "normal_load_n",
            TyreInputs {
                normal_load_n: f64::NAN,
                ..ok
            },
        ),
        (
            "normal_load_n",
            TyreInputs {
                normal_load_n: -1.0,
                ..ok
            },
        ),
        (
            "slip_angle_rad",
            TyreInputs {
                slip_angle_rad: 1.6,
                ..ok
            },
        ),
    ] {
        let e = c.combined(&bad).unwrap_err();
        assert_eq!(e.input, name);
        assert!(e.to_string().contains(name), "{e}");
        let s = SurfaceSchedule::constant(c.clone());
        let at = absbench_plant::SurfacePoint {
            index: 0,
            weight: 1.0,
        };
        assert_eq!(s.combined(at, &bad).unwrap_err().input, name);
    }
    assert!(c.combined(&ok).is_ok());
    let e = c
        .combined(&TyreInputs {
            slip: f64::NAN,
            ..ok
        })
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "tyre input `slip` = NaN must be finite and in [-1e6, 1e6]"
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn forces_are_finite_and_inside_the_peak_force_bound(
        which in 0usize..12,
        slip in -3.0f64..3.0,
        alpha in -1.55f64..1.55,
        gamma in -1.57f64..1.57,
        fz in 0.0f64..1e5,
    ) {
        let c = &curves()[which];
        let f = c.combined(&TyreInputs { slip, slip_angle_rad: alpha, camber_rad: gamma, normal_load_n: fz }).unwrap();
        for x in [f.fx_n, f.fy_n, f.mz_nm, f.mu_x, f.mu_y, f.dmu_x_dslip, f.peak_force_n] {
            prop_assert!(x.is_finite(), "{f:?}");
        }
        prop_assert!(f.fx_n.hypot(f.fy_n) <= f.peak_force_n * (1.0 + 1e-12) + 1e-9, "{f:?}");
        prop_assert!(f.peak_force_n <= 3.0 * 1.1 * fz + 1e-9);
    }

    #[test]
    fn a_nan_input_is_an_error_never_a_nan_force(
        which in 0usize..12,
        slot in 0usize..4,
        slip in -1.0f64..1.0,
        alpha in -0.3f64..0.3,
    ) {
        let c = &curves()[which];
        let mut i = TyreInputs { slip, slip_angle_rad: alpha, camber_rad: 0.01, normal_load_n: 3000.0 };
        match slot {
            0 => i.slip = f64::NAN,
            1 => i.slip_angle_rad = f64::NAN,
            2 => i.camber_rad = f64::NAN,
            _ => i.normal_load_n = f64::NAN,
        }
        prop_assert!(c.combined(&i).is_err());
    }
}

fn cornering(
    curve: FrictionCurve,
    integrator: Integrator,
    alpha_deg: f64,
    gamma_deg: f64,
) -> Bench {
    let mut c = BenchConfig {
        surface: SurfaceSchedule::constant(curve),
        brake: BrakeModel::Ideal,
        sensors: SensorParams::ideal(),
        initial_setpoints: Setpoints {
            slip_angle_rad: alpha_deg.to_radians(),
            camber_rad: gamma_deg.to_radians(),
            ..Setpoints::straight(NORMAL_LOAD_N)
        },
        ..BenchConfig::default()
    };
    c.params.integrator = integrator;
    Bench::new(c).unwrap()
}

#[test]
fn a_cornering_tyre_without_braking_drags_the_belt() {
    for integrator in [Integrator::SemiImplicitEuler, Integrator::Rk4] {
        let mut b = cornering(Road::DryAsphalt.burckhardt(), integrator, 4.0, 0.0);
        let v0 = b.state().belt_speed_mps;
        for _ in 0..5000 {
            b.step(0.0);
        }
        let s = *b.state();
        // The free wheel settles at κ ≈ 0 (no braking force), the side force stays, and its
        // component along the belt (Fy·sin α) slows the belt: induced drag.
        // (Slightly negative: the wheel slows with the belt, so it needs a small driving force.)
        assert!(s.slip.abs() < 1e-3, "{integrator:?}: {}", s.slip);
        assert!(
            s.tire_force_n.abs() < 0.01 * s.lateral_force_n,
            "{integrator:?}: {}",
            s.tire_force_n
        );
        assert!(
            s.lateral_force_n > 1000.0,
            "{integrator:?}: {}",
            s.lateral_force_n
        );
        let alpha = 4.0_f64.to_radians();
        let drag = s.tire_force_n * alpha.cos() + s.lateral_force_n * alpha.sin();
        assert!(drag > 0.0);
        let gain = s.belt_decel_mps2 / drag;
        assert!(
            (gain - absbench_core::units::G_MPS2 / NORMAL_LOAD_N).abs() < 1e-9,
            "{gain}"
        );
        assert!(s.belt_speed_mps < v0 - 0.2, "{}", s.belt_speed_mps);
        assert_eq!(s.mu_y, s.lateral_force_n / NORMAL_LOAD_N);
        assert!((b.free_rolling_lateral_force_n() - s.lateral_force_n).abs() < 1.0);
    }
}

#[test]
fn free_rolling_lateral_force_is_the_combined_model_at_zero_slip() {
    for curve in [
        Road::WetAsphalt.burckhardt(),
        Road::DryAsphalt.pacejka().unwrap(),
        table(),
    ] {
        let b = cornering(curve.clone(), Integrator::SemiImplicitEuler, 3.0, -2.0);
        let f = curve
            .combined(&inputs(0.0, 3.0, -2.0, NORMAL_LOAD_N))
            .unwrap();
        assert!(
            (b.free_rolling_lateral_force_n() - f.fy_n).abs() < 1e-9,
            "{curve:?}"
        );
        let straight = cornering(curve, Integrator::SemiImplicitEuler, 0.0, 0.0);
        assert_eq!(straight.free_rolling_lateral_force_n(), 0.0);
    }
}

#[test]
fn braking_while_cornering_agrees_between_the_integrators_and_keeps_side_force_until_lock() {
    for curve in [
        Road::DryAsphalt.burckhardt(),
        Road::WetAsphalt.pacejka().unwrap(),
        table(),
    ] {
        let mut d = Vec::new();
        for integrator in [Integrator::SemiImplicitEuler, Integrator::Rk4] {
            let mut b = cornering(curve.clone(), integrator, 4.0, 1.0);
            let mut locked_fy = None;
            let mut out = StepOutcome::Running;
            let mut n = 0;
            while out == StepOutcome::Running && n < 200_000 {
                // 100 bar: locks the wheel on every surface here.
                out = b.step(1.0e7);
                n += 1;
                let s = b.state();
                assert!(s.tire_force_n.hypot(s.lateral_force_n).is_finite());
                if s.wheel_locked && locked_fy.is_none() {
                    locked_fy = Some((s.tire_force_n, s.lateral_force_n));
                }
            }
            assert_eq!(out, StepOutcome::Stopped, "{curve:?} {integrator:?}");
            let (fx, fy) = locked_fy.expect("locks");
            assert!(fy.abs() < 0.2 * fx, "{curve:?} {integrator:?}: {fx} {fy}");
            d.push(b.state().belt_distance_m);
        }
        assert!((d[0] - d[1]).abs() < 1e-3 * d[1], "{curve:?}: {d:?}");
    }
}
