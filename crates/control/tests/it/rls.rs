//! RLS convergence (eq. 4–5) on synthetic wheel data, and the estimator's freeze on lock.

use absbench_control::BenchModel;
use absbench_control::estimate::{Observer, ObserverParams, Rls, RlsVariant};
use absbench_core::units::BAR_TO_PA;

/// Deterministic pseudo-noise in [-1, 1] (a 64-bit LCG), so the test needs no RNG crate.
struct Noise(u64);
impl Noise {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// Feeds the RLS with (Y, Φ) from the wheel equation at friction `mu(k)`, with the measured ω
/// disturbed by `noise_rad_s`; returns θ after every sample.
fn drive(variant: RlsVariant, mu: impl Fn(usize) -> f64, n: usize, noise_rad_s: f64) -> Vec<f64> {
    let m = BenchModel::default();
    let phi = m.regressor_rad_s2();
    let mut rls = Rls::new(variant, 0.9, 10.0, 1000.0);
    let mut noise = Noise(7);
    let (mut omega, tm) = (97.0, 0.01);
    let mut prev_meas = omega;
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let pressure_pa = (50.0 + 10.0 * (k as f64 * 0.3).sin()) * BAR_TO_PA;
        let torque = pressure_pa * m.brake_gain_nm_per_pa;
        omega += (mu(k) * phi - torque / m.wheel_inertia_kg_m2) * tm;
        let meas = omega + noise_rad_s * noise.next();
        let y = (meas - prev_meas) / tm + torque / m.wheel_inertia_kg_m2;
        prev_meas = meas;
        out.push(rls.update(y, phi));
    }
    out
}

#[test]
fn rls_converges_to_known_mu_both_variants() {
    for variant in [RlsVariant::Paper, RlsVariant::Standard] {
        let th = drive(variant, |_| 0.8, 50, 0.0);
        for (k, t) in th.iter().enumerate().skip(5) {
            assert!((t - 0.8).abs() < 1e-6, "{variant:?} sample {k}: {t}");
        }
    }
}

#[test]
fn rls_reconverges_after_a_step() {
    let step_at = 100;
    let mu = |k: usize| if k < step_at { 0.8 } else { 0.2 };
    for (variant, within) in [(RlsVariant::Paper, 3), (RlsVariant::Standard, 60)] {
        let th = drive(variant, mu, 300, 0.0);
        assert!(
            (th[step_at - 1] - 0.8).abs() < 1e-6,
            "{variant:?} before the step"
        );
        for (k, t) in th.iter().enumerate().skip(step_at + within) {
            assert!((t - 0.2).abs() < 1e-3, "{variant:?} sample {k}: {t}");
        }
    }
}

#[test]
fn standard_rls_averages_sensor_noise() {
    // ±0.02 rad/s of noise on ω is ±2 rad/s² on the difference, i.e. ±0.003 in µ per sample.
    let th = drive(RlsVariant::Standard, |_| 0.5, 400, 0.02);
    let tail = &th[100..];
    let mean = tail.iter().sum::<f64>() / tail.len() as f64;
    assert!((mean - 0.5).abs() < 2e-3, "mean {mean}");
    let worst = tail.iter().map(|t| (t - 0.5).abs()).fold(0.0, f64::max);
    assert!(worst < 0.01, "worst {worst}");
}

#[test]
fn estimator_freezes_while_the_wheel_is_locked() {
    let m = BenchModel::default();
    let mut obs = Observer::new(&m, &ObserverParams::default());
    let phi = m.regressor_rad_s2();
    let tm = 0.01;
    // Rolling and braking on µ = 0.7 at 40 bar: eq. 3 holds.
    let mut omega = 27.0 / m.rolling_radius_m;
    let p = 40.0 * BAR_TO_PA;
    obs.update(Some(omega), Some(p), tm);
    for _ in 0..20 {
        omega += (0.7 * phi - p * m.brake_gain_nm_per_pa / m.wheel_inertia_kg_m2) * tm;
        let out = obs.update(Some(omega), Some(p), tm);
        assert!(!out.frozen);
    }
    omega += (0.7 * phi - p * m.brake_gain_nm_per_pa / m.wheel_inertia_kg_m2) * tm;
    let before = obs.update(Some(omega), Some(p), tm);
    approx::assert_abs_diff_eq!(before.mu, 0.7, epsilon = 1e-6);
    // Lock: the wheel sits at ω = 0 under 100 bar. Unfrozen, the RLS would read
    // µ = PB·KB/(Fz·re) = 1.67 (clamped to 1.5). It must hold 0.7 instead.
    let mut frozen_samples = 0;
    for _ in 0..50 {
        let out = obs.update(Some(0.0), Some(100.0 * BAR_TO_PA), tm);
        if out.frozen {
            frozen_samples += 1;
        }
        approx::assert_abs_diff_eq!(out.mu, 0.7, epsilon = 1e-6);
        assert!(out.slip > 0.99);
    }
    // The first sample into the lock already sees ŝ ≈ 1 and freezes: all 50 are frozen.
    assert_eq!(frozen_samples, 50);
    // v̂ keeps integrating eq. 6 with the held µ̂ (0.7·g over 0.5 s).
    let v = obs.update(Some(0.0), Some(0.0), tm).belt_speed_mps;
    let expected = before.belt_speed_mps - 0.7 * 9.80665 * 0.51;
    assert!((v - expected).abs() < 0.01, "{v} vs {expected}");
}

#[test]
fn observer_initialises_from_the_first_wheel_speed() {
    let m = BenchModel::default();
    let mut obs = Observer::new(&m, &ObserverParams::default());
    let out = obs.update(None, Some(0.0), 0.01);
    assert!(!out.initialised);
    let out = obs.update(Some(90.0), None, 0.01);
    assert!(out.initialised);
    approx::assert_abs_diff_eq!(out.belt_speed_mps, 90.0 * 0.28, epsilon = 1e-12);
}
