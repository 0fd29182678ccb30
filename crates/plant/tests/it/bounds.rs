//! Physical bounds: parameters, curves and schedules outside them are refused with an error that
//! names the field, the value (exponent form when extreme) and the range.

use absbench_plant::limits::bounds;
use absbench_plant::{
    Bench, BenchConfig, BenchLimits, BenchParams, BrakeModel, FrictionCurve, HydraulicParams,
    MAX_SCHEDULE_POINTS, PlantError, Range, Road, Schedule, SurfaceSchedule,
};

fn refused(c: BenchConfig) -> String {
    Bench::new(c).unwrap_err().to_string()
}

fn with_curve(curve: FrictionCurve) -> BenchConfig {
    BenchConfig {
        surface: SurfaceSchedule::constant(curve),
        ..BenchConfig::default()
    }
}

#[test]
fn burckhardt_curves_beyond_mu_3_are_refused() {
    let e = refused(with_curve(FrictionCurve::Burckhardt {
        c1: 1e300,
        c2: 23.99,
        c3: 0.52,
    }));
    assert_eq!(
        e,
        "invalid parameter `surface[0].curve.c1` = 1e300: must lie in [0.001, 100]"
    );
    // Coefficients in range, but µ reaches 5 on the curve.
    let e = refused(with_curve(FrictionCurve::Burckhardt {
        c1: 5.0,
        c2: 30.0,
        c3: 0.0,
    }));
    assert!(
        e.starts_with("invalid parameter `surface[0].curve.mu(0.")
            && e.ends_with("must lie in [0, 3]"),
        "{e}"
    );
    // µ(1) < 0: the force would push the belt forward.
    let e = refused(with_curve(FrictionCurve::Burckhardt {
        c1: 0.4,
        c2: 5.0,
        c3: 0.4,
    }));
    assert!(e.contains("curve.mu(0.994)` = -0.000377"), "{e}");
    let e = refused(with_curve(FrictionCurve::Burckhardt {
        c1: 1.0,
        c2: 20.0,
        c3: -1e-12,
    }));
    assert!(e.contains("curve.c3` = -1e-12"), "{e}");
    // Every preset passes.
    for road in Road::ALL {
        Bench::new(with_curve(road.burckhardt())).unwrap();
        if let Some(p) = road.pacejka() {
            Bench::new(with_curve(p)).unwrap();
        }
    }
}

#[test]
fn pacejka_curves_are_bounded() {
    let p =
        |b: f64, c: f64, d: f64, e: f64| refused(with_curve(FrictionCurve::Pacejka { b, c, d, e }));
    assert!(p(11.7, 1.69, 50.0, 0.377).contains("curve.d` = 50: must lie in"));
    assert!(p(1e300, 1.69, 1.2, 0.377).contains("curve.b` = 1e300"));
    assert!(p(11.7, 1.69, 1.2, -1e9).contains("curve.e` = -1e9: must lie in [-10, 1]"));
    // C > 2 makes µ negative at large slip.
    let e = p(11.7, 3.0, 1.2, 0.0);
    assert!(
        e.contains("curve.mu(") && e.contains("must lie in [0, 3]"),
        "{e}"
    );
}

#[test]
fn bench_parameters_outside_their_physical_ranges_are_refused() {
    let with = |f: &dyn Fn(&mut BenchParams)| {
        let mut c = BenchConfig::default();
        f(&mut c.params);
        refused(c)
    };
    assert_eq!(
        with(&|p| p.belt_inertia_kg_m2 = 1e-9),
        "invalid parameter `belt_inertia_kg_m2` = 1e-9 kg·m²: must lie in [0.1, 10000] kg·m²"
    );
    assert!(with(&|p| p.wheel_inertia_kg_m2 = 1e6).contains("`wheel_inertia_kg_m2` = 1e6 kg·m²"));
    assert!(with(&|p| p.rolling_radius_m = 30.0).contains("[0.1, 1] m"));
    assert!(with(&|p| p.drum_radius_m = 0.0).contains("`drum_radius_m` = 0 m"));
    assert!(
        with(&|p| p.normal_load_n = 1e300)
            .contains("`normal_load_n` = 1e300 N: must lie in [0, 10000] N")
    );
    assert!(
        with(&|p| p.normal_load_n = 0.0).contains("`normal_load_n` = 0: must be finite and > 0")
    );
    assert!(with(&|p| p.brake_gain_nm_per_pa = 1.0).contains("`brake_gain_nm_per_pa` = 1 N·m/Pa"));
    assert!(
        with(&|p| p.max_pressure_pa = 5e7)
            .contains("`max_pressure_pa` = 5e7 Pa: must lie in [0, 2e7] Pa")
    );
    assert!(with(&|p| p.dt_s = 1e-12).contains("`dt_s` = 1e-12 s: must lie in [1e-6, 0.01] s"));
    assert!(with(&|p| p.stop_speed_mps = 50.0).contains("`stop_speed_mps` = 50 m/s"));
    // The defaults and the ends of the ranges pass.
    let mut c = BenchConfig::default();
    c.params.dt_s = 1e-6;
    c.params.belt_inertia_kg_m2 = bounds::BELT_INERTIA_KG_M2.min;
    Bench::new(c).unwrap();
}

#[test]
fn hydraulic_parameters_are_bounded() {
    let with = |h: HydraulicParams| {
        refused(BenchConfig {
            brake: BrakeModel::Hydraulic(h),
            ..BenchConfig::default()
        })
    };
    let d = HydraulicParams::default();
    assert!(
        with(HydraulicParams {
            dead_time_s: 2.0,
            ..d
        })
        .contains("`hydraulic.dead_time_s` = 2 s: must lie in [0, 1] s")
    );
    assert!(
        with(HydraulicParams {
            time_constant_s: 1e9,
            ..d
        })
        .contains("`hydraulic.time_constant_s` = 1e9 s")
    );
    assert!(
        with(HydraulicParams {
            rise_rate_pa_per_s: 1e-3,
            ..d
        })
        .contains("rise_rate_pa_per_s` = 0.001 Pa/s: must lie in [10000, 1e12] Pa/s")
    );
    assert!(
        with(HydraulicParams {
            fall_rate_pa_per_s: f64::INFINITY,
            ..d
        })
        .contains("fall_rate_pa_per_s` = inf")
    );
}

#[test]
fn a_dead_time_buffer_beyond_1e6_steps_is_refused_before_allocating() {
    // With the default limits a 1e-12-s step is refused on its own.
    let mut c = BenchConfig::default();
    c.params.dt_s = 1e-12;
    c.brake = BrakeModel::Hydraulic(HydraulicParams {
        dead_time_s: 1.0,
        ..HydraulicParams::default()
    });
    assert!(refused(c.clone()).contains("`dt_s` = 1e-12 s"));
    // A bench whose limits allow it still cannot hold 1e12 steps of dead time (8 TB).
    c.params.limits.dt_s = Range::new(1e-12, 1e-2);
    let e = refused(c);
    assert_eq!(
        e,
        "invalid parameter `hydraulic.dead_time_s` = 1: is 1e12 plant steps of 1e-12 s; \
         the dead-time buffer holds at most 1e6 steps"
    );
    // 1e6 steps exactly is fine.
    let mut c = BenchConfig::default();
    c.params.dt_s = 1e-6;
    c.brake = BrakeModel::Hydraulic(HydraulicParams {
        dead_time_s: 1.0,
        ..HydraulicParams::default()
    });
    Bench::new(c).unwrap();
}

#[test]
fn the_initial_speed_and_the_load_schedule_stay_within_the_bench_limits() {
    let mut c = BenchConfig {
        initial_speed_mps: 60.0, // 216 km/h
        ..BenchConfig::default()
    };
    assert_eq!(
        refused(c.clone()),
        "invalid parameter `initial_speed_mps` = 60 m/s: must lie in [0, 55.55555555555556] m/s"
    );
    c.params.limits = BenchLimits::default().with_max_belt_speed_kph(250.0);
    Bench::new(c).unwrap();
    let c = BenchConfig {
        initial_setpoints: absbench_plant::Setpoints::straight(2e4),
        ..BenchConfig::default()
    };
    let e = refused(c);
    assert!(
        e.contains("initial_setpoints.normal_load_n")
            && e.contains("20000")
            && e.contains("[0, 10000]"),
        "{e}"
    );
    let mut c = BenchConfig::default();
    c.params.limits.normal_load_n = Range::new(0.0, f64::NAN);
    assert!(refused(c).contains("limits.normal_load_n.max"));
}

#[test]
fn schedules_are_bounded_in_points() {
    let pts: Vec<(f64, f64)> = (0..=MAX_SCHEDULE_POINTS).map(|i| (i as f64, 1.0)).collect();
    let e = Schedule::linear(pts).unwrap_err();
    assert!(
        matches!(e, PlantError::Schedule { index: 100_000, .. }),
        "{e}"
    );
    assert!(
        e.to_string()
            .contains("at most 100000 points, found 100001")
    );
}
