//! Sensors through the bench: period timing, latency, noise, determinism, ideal mode.

use absbench_core::units::bar_to_pa;
use absbench_plant::{Bench, BenchConfig, BrakeModel, Road, SensorParams, SurfaceSchedule};
use std::f64::consts::TAU;

fn config(sensors: SensorParams) -> BenchConfig {
    BenchConfig {
        brake: BrakeModel::Ideal,
        sensors,
        surface: SurfaceSchedule::constant(Road::DryAsphalt.burckhardt()),
        ..BenchConfig::default()
    }
}

#[test]
fn free_rolling_wheel_speed_is_exact_by_period_timing() {
    // A 10-ms notch count at 97 rad/s with 100 notches would quantise in steps of 6.3 rad/s;
    // period timing reads the speed to round-off.
    let s = SensorParams {
        notch_jitter_s: 0.0,
        ..SensorParams::default()
    };
    let mut b = Bench::new(config(s)).unwrap();
    let omega = b.state().wheel_omega_rad_s;
    for k in 0..1000 {
        b.step(0.0);
        if k % 100 == 99 {
            let m = b.measure(0.0);
            assert!((m.wheel_omega_rad_s - omega).abs() < 1e-6 * omega, "{m:?}");
        }
    }
}

#[test]
fn reading_updates_only_at_notches_so_latency_grows_as_the_wheel_slows() {
    let s = SensorParams {
        notch_jitter_s: 0.0,
        wheel_timeout_s: 10.0,
        ..SensorParams::default()
    };
    let mut c = config(s);
    // No tire force: the wheel decelerates at a constant rate under the brake.
    c.initial_setpoints.normal_load_n = 0.0;
    let kb = c.params.brake_gain_nm_per_pa;
    let iw = c.params.wheel_inertia_kg_m2;
    let pressure = bar_to_pa(8.0);
    let alpha = kb * pressure / iw; // rad/s²
    let pitch = TAU / f64::from(s.wheel_notches);
    let mut b = Bench::new(c).unwrap();
    let mut prev_reading = f64::NAN;
    let mut updates = 0;
    let mut max_err_fast: f64 = 0.0;
    let mut max_err_slow: f64 = 0.0;
    while b.state().wheel_omega_rad_s > 2.0 {
        b.step(pressure);
        let m = b.measure(0.0);
        let truth = b.state().wheel_omega_rad_s;
        // The reading is the mean speed over the last notch interval, which ended at most one
        // interval ago: it lags the truth by about 1.5 intervals of deceleration.
        let interval = pitch / truth;
        let err = m.wheel_omega_rad_s - truth;
        assert!(
            err >= -1e-9,
            "a period reading never undershoots a slowing wheel"
        );
        assert!(err <= alpha * 2.0 * interval + 1e-6, "{err} vs {interval}");
        if truth > 80.0 {
            max_err_fast = max_err_fast.max(err);
        } else if truth < 10.0 {
            max_err_slow = max_err_slow.max(err);
        }
        if m.wheel_omega_rad_s != prev_reading {
            updates += 1;
            prev_reading = m.wheel_omega_rad_s;
        }
    }
    // Latency (and so the error under deceleration) is much larger at low speed.
    assert!(
        max_err_slow > 5.0 * max_err_fast,
        "{max_err_slow} vs {max_err_fast}"
    );
    // The reading changed once per notch, not once per plant step.
    let angle_turned = b.state().wheel_angle_rad;
    let notches = (angle_turned / pitch).floor() as i64;
    assert!(
        (updates as i64 - notches).abs() <= 2,
        "{updates} vs {notches}"
    );
}

#[test]
fn a_locked_wheel_reads_zero_after_the_timeout() {
    let mut b = Bench::new(config(SensorParams::default())).unwrap();
    let max = b.config().params.max_pressure_pa;
    let mut locked_t = None;
    for _ in 0..5000 {
        b.step(max);
        if locked_t.is_none() && b.state().wheel_locked {
            locked_t = Some(b.t_s());
        }
    }
    let t_lock = locked_t.unwrap();
    assert!(b.t_s() > t_lock + 0.11);
    assert_eq!(b.measure(max).wheel_omega_rad_s, 0.0);
}

#[test]
fn pressure_and_belt_sensors_are_noisy_around_the_truth() {
    let mut b = Bench::new(config(SensorParams::default())).unwrap();
    for _ in 0..100 {
        b.step(bar_to_pa(30.0));
    }
    let n = 2000;
    let (mut sum_p, mut sum_v, mut distinct) = (0.0, 0.0, 0);
    let mut last = 0.0;
    for _ in 0..n {
        b.step(bar_to_pa(30.0));
        let m = b.measure(0.0);
        // The noise belongs to the plant tick: reading twice at one tick reads the same value.
        assert_eq!(m, b.measure(0.0));
        let truth = b.state();
        sum_p += m.brake_pressure_pa - truth.caliper_pressure_pa;
        sum_v += m.belt_speed_mps - truth.belt_speed_mps;
        if m.brake_pressure_pa != last {
            distinct += 1;
        }
        last = m.brake_pressure_pa;
    }
    let mean_p = sum_p / n as f64;
    let mean_v = sum_v / n as f64;
    // Offset 5e3 Pa, noise 2e4 Pa: the mean of 2000 readings is within 4 standard errors.
    assert!(
        (mean_p - 5e3).abs() < 4.0 * 2e4 / (n as f64).sqrt(),
        "{mean_p}"
    );
    assert!(mean_v.abs() < 4.0 * 0.02 / (n as f64).sqrt(), "{mean_v}");
    assert_eq!(distinct, n);
}

#[test]
fn ideal_sensors_read_the_truth_and_seeds_change_the_noise() {
    let mut b = Bench::new(config(SensorParams::ideal())).unwrap();
    for _ in 0..500 {
        b.step(bar_to_pa(50.0));
        let m = b.measure(1.0);
        let s = b.state();
        assert_eq!(m.wheel_omega_rad_s, s.wheel_omega_rad_s);
        assert_eq!(m.brake_pressure_pa, s.caliper_pressure_pa);
        assert_eq!(m.belt_speed_mps, s.belt_speed_mps);
        assert_eq!(m.driver_demand_pa, 1.0);
        assert_eq!(m.t_s, b.t_s());
        assert!(m.truth.is_none());
    }
    let t = b.truth();
    assert_eq!(t.belt_speed_mps, b.state().belt_speed_mps);
    assert_eq!(t.peak_mu, b.state().peak_mu);
    let readings = |seed| {
        let s = SensorParams {
            seed,
            ..SensorParams::default()
        };
        let mut b = Bench::new(config(s)).unwrap();
        (0..50)
            .map(|_| {
                b.step(bar_to_pa(20.0));
                b.measure(0.0).brake_pressure_pa.to_bits()
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(readings(1), readings(1));
    assert_ne!(readings(1), readings(2));
}
