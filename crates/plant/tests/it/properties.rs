//! Property tests: interpolants stay within their data, the bench keeps its invariants under any
//! command sequence.

use crate::util::check_invariants;
use absbench_plant::{
    Bench, BenchConfig, Integrator, Road, Schedule, SensorParams, SurfaceSchedule, TabulatedCurve,
};
use proptest::prelude::*;

/// Strictly increasing slips in [0, 1] with µ values in [0, 1.5].
fn table_points() -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
    prop::collection::vec((0.001f64..0.2, 0.0f64..1.5), 2..30).prop_map(|steps| {
        let mut s = 0.0;
        let mut slips = Vec::new();
        let mut mus = Vec::new();
        let total: f64 = steps.iter().map(|x| x.0).sum();
        for (i, (ds, mu)) in steps.iter().enumerate() {
            slips.push(if i == 0 { 0.0 } else { s });
            mus.push(*mu);
            s += ds / total;
        }
        (slips, mus)
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn pchip_stays_between_neighbouring_knots((slips, mus) in table_points(), x in 0.0f64..1.0) {
        let t = TabulatedCurve::from_points(slips, mus).unwrap();
        let k = t.slips().partition_point(|&s| s <= x).max(1) - 1;
        let y = t.mu(x);
        if k + 1 < t.slips().len() {
            let (a, b) = (t.mus()[k], t.mus()[k + 1]);
            prop_assert!(y >= a.min(b) - 1e-12 && y <= a.max(b) + 1e-12);
        } else {
            prop_assert_eq!(y, *t.mus().last().unwrap());
        }
        prop_assert!(t.mu_and_slope(x).1.is_finite());
        prop_assert!(t.peak().1 >= y - 1e-12);
    }

    #[test]
    fn linear_schedule_stays_within_its_values(
        pts in prop::collection::vec((0.01f64..1.0, -5.0f64..5.0), 1..10),
        t in -1.0f64..12.0,
    ) {
        let mut time = 0.0;
        let points: Vec<(f64, f64)> = pts.iter().map(|&(dt, v)| { time += dt; (time, v) }).collect();
        let s = Schedule::linear(points).unwrap();
        let (lo, hi) = s.range();
        let y = s.at(t);
        prop_assert!(y >= lo - 1e-12 && y <= hi + 1e-12);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn the_bench_keeps_its_invariants_under_any_commands(
        commands in prop::collection::vec(prop_oneof![
            -1.0e7f64..2.0e7,
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(0.0),
        ], 1..40),
        road in 0usize..7,
        v0 in 0.0f64..40.0,
        rk4 in any::<bool>(),
        seed in any::<u64>(),
    ) {
        let mut c = BenchConfig {
            surface: SurfaceSchedule::constant(Road::ALL[road].burckhardt()),
            initial_speed_mps: v0,
            sensors: SensorParams { seed, ..SensorParams::default() },
            ..BenchConfig::default()
        };
        c.params.integrator = if rk4 { Integrator::Rk4 } else { Integrator::SemiImplicitEuler };
        let max = c.params.max_pressure_pa;
        let mut b = Bench::new(c).unwrap();
        for cmd in commands {
            for _ in 0..250 {
                b.step(cmd);
                let s = b.state();
                check_invariants(s);
                prop_assert!(s.caliper_pressure_pa >= 0.0 && s.caliper_pressure_pa <= max);
                prop_assert!(s.belt_speed_mps <= v0 + 1e-9);
            }
            let m = b.measure(cmd);
            prop_assert!(m.wheel_omega_rad_s.is_finite() && m.wheel_omega_rad_s >= 0.0);
            prop_assert!(m.brake_pressure_pa.is_finite() && m.brake_pressure_pa >= 0.0);
            prop_assert!(m.belt_speed_mps.is_finite());
        }
    }
}
