//! Every controller survives zero, NaN, ±∞ and absurd measurements: finite command in
//! [0, max pressure], and the fault is reported in its signals.

use absbench_control::{
    BenchModel, ControllerConfig, ControllerKind, baseline::TRUTH_MISSING, build,
};
use absbench_core::{Controller, Measurement, Signals, Truth, fault, units::BAR_TO_PA};
use proptest::prelude::*;

fn healthy(k: usize) -> Measurement {
    let t = k as f64 * 0.01;
    let v = 27.2 - 8.0 * t;
    let slip = 0.1 + 0.05 * (t * 40.0).sin();
    Measurement {
        t_s: t,
        wheel_omega_rad_s: v * (1.0 - slip) / 0.28,
        brake_pressure_pa: 40.0 * BAR_TO_PA,
        driver_demand_pa: 100.0 * BAR_TO_PA,
        belt_speed_mps: v,
        truth: Some(Truth {
            belt_speed_mps: v,
            wheel_omega_rad_s: v * (1.0 - slip) / 0.28,
            peak_slip: 0.17,
            peak_mu: 1.17,
            caliper_pressure_pa: 40.0 * BAR_TO_PA,
        }),
    }
}

fn all() -> Vec<Box<dyn Controller>> {
    ControllerKind::ALL
        .into_iter()
        .map(|k| build(&ControllerConfig::default_for(k)).unwrap())
        .collect()
}

fn in_range(p: f64) -> bool {
    p.is_finite() && (0.0..=BenchModel::default().max_pressure_pa).contains(&p)
}

#[test]
fn bad_values_are_flagged_and_the_command_stays_safe() {
    // −5 bar: below the −1 bar a pressure sensor offset may read.
    let bad = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -5.0e5, 1.0e12];
    for mut c in all() {
        for (field, flag) in [
            (0, fault::WHEEL_SPEED_INVALID),
            (1, fault::PRESSURE_INVALID),
            (2, fault::DEMAND_INVALID),
        ] {
            for &x in &bad {
                if field == 2 && x == 1.0e12 {
                    continue; // a huge demand is legal: it is clipped to the maximum
                }
                c.reset();
                let mut sig = Signals::default();
                let mut last = f64::NAN;
                for k in 0..30 {
                    last = c.step(&healthy(k), 0.01, &mut sig).pressure_pa;
                }
                let mut m = healthy(30);
                match field {
                    0 => m.wheel_omega_rad_s = x,
                    1 => m.brake_pressure_pa = x,
                    _ => m.driver_demand_pa = x,
                }
                let cmd = c.step(&m, 0.01, &mut sig).pressure_pa;
                assert!(in_range(cmd), "{} field {field} = {x}: {cmd}", c.name());
                // The oracle reads no sensor but the demand: a bad ω or pressure does not concern it.
                if c.name() != "oracle" || field == 2 {
                    assert_ne!(sig.fault & flag, 0, "{} field {field} = {x}", c.name());
                }
                if field == 0 && c.name() != "oracle" && c.name() != "none" {
                    // An invalid wheel speed holds the last valid command.
                    assert_eq!(cmd, last, "{} holds on bad ω = {x}", c.name());
                }
            }
        }
    }
}

#[test]
fn bad_dt_falls_back_to_the_sample_time() {
    for mut c in all() {
        let mut sig = Signals::default();
        for dt in [0.0, -0.01, f64::NAN, f64::INFINITY, 1.0e9] {
            let cmd = c.step(&healthy(0), dt, &mut sig).pressure_pa;
            assert!(in_range(cmd), "{} dt = {dt}: {cmd}", c.name());
            assert_ne!(sig.fault & fault::DT_INVALID, 0, "{} dt = {dt}", c.name());
        }
    }
}

#[test]
fn all_zero_measurements_are_safe() {
    for mut c in all() {
        let mut sig = Signals::default();
        for _ in 0..100 {
            let cmd = c.step(&Measurement::default(), 0.01, &mut sig).pressure_pa;
            assert_eq!(cmd, 0.0, "{}: zero demand gives zero command", c.name());
        }
    }
}

#[test]
fn oracle_without_truth_passes_the_demand_and_says_so() {
    let mut c = build(&ControllerConfig::default_for(ControllerKind::Oracle)).unwrap();
    let mut sig = Signals::default();
    let m = Measurement {
        truth: None,
        ..healthy(3)
    };
    assert_eq!(c.step(&m, 0.01, &mut sig).pressure_pa, m.driver_demand_pa);
    assert_ne!(sig.fault & TRUTH_MISSING, 0);
}

#[test]
fn wheel_sensor_dropout_recovers() {
    // NaN for 20 samples in the middle of a stop, then healthy again: the faults clear.
    for mut c in all() {
        let mut sig = Signals::default();
        for k in 0..100 {
            let mut m = healthy(k);
            if (40..60).contains(&k) {
                m.wheel_omega_rad_s = f64::NAN;
            }
            let cmd = c.step(&m, 0.01, &mut sig).pressure_pa;
            assert!(in_range(cmd), "{} k {k}: {cmd}", c.name());
        }
        assert_eq!(sig.fault, fault::NONE, "{}", c.name());
    }
}

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.0),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        -1.0e3..1.0e3f64,
        -2.0e7..2.0e7f64,
        any::<f64>(),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_measurements_give_a_finite_command_in_range(
        seq in prop::collection::vec((any_f64(), any_f64(), any_f64(), any_f64(), any_f64()), 1..60)
    ) {
        for mut c in all() {
            let mut sig = Signals::default();
            for (k, &(w, p, d, v, dt)) in seq.iter().enumerate() {
                let base = healthy(k);
                let m = Measurement {
                    wheel_omega_rad_s: w,
                    brake_pressure_pa: p,
                    driver_demand_pa: d,
                    truth: base.truth.map(|t| Truth { belt_speed_mps: v, ..t }),
                    ..base
                };
                let cmd = c.step(&m, dt, &mut sig).pressure_pa;
                prop_assert!(in_range(cmd), "{} step {}: {}", c.name(), k, cmd);
                prop_assert!(sig.abs_active.is_nan() || sig.abs_active == 0.0 || sig.abs_active == 1.0);
            }
        }
    }
}
