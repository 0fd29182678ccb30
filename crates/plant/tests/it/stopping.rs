//! The acceptance physics: stopping distances of a locked wheel and of a peak-holding wheel.

use crate::util::{check_invariants, ideal_config, run_to_stop};
use absbench_core::units::G_MPS2;
use absbench_plant::{
    Bench, BenchConfig, FrictionCurve, Integrator, Road, StepOutcome, SurfaceSchedule,
    TabulatedCurve,
};
use std::path::Path;
use std::sync::Arc;

fn measured_curve() -> FrictionCurve {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../surfaces/imma-belt-measured.csv");
    FrictionCurve::Table(Arc::new(TabulatedCurve::from_csv_path(&path).unwrap()))
}

fn curves() -> Vec<(String, FrictionCurve)> {
    let mut v: Vec<(String, FrictionCurve)> =
        [Road::DryAsphalt, Road::WetAsphalt, Road::Snow, Road::Ice]
            .iter()
            .map(|r| (format!("burckhardt {r}"), r.burckhardt()))
            .collect();
    v.push(("pacejka dry".into(), Road::DryAsphalt.pacejka().unwrap()));
    v.push(("measured".into(), measured_curve()));
    v
}

#[test]
fn a_locked_wheel_stops_in_v0_squared_over_2_mu_at_full_slip_g() {
    let v0 = 27.2;
    for (name, curve) in curves() {
        // The full "real" bench: hydraulic valve and realistic sensors.
        let c = BenchConfig {
            surface: SurfaceSchedule::constant(curve.clone()),
            initial_speed_mps: v0,
            ..BenchConfig::default()
        };
        let max = c.params.max_pressure_pa;
        let stop = c.params.stop_speed_mps;
        let mut b = Bench::new(c).unwrap();
        let end = run_to_stop(&mut b, max, 2_000_000);
        let mu1 = curve.mu(1.0);
        let expected = (v0 * v0 - stop * stop) / (2.0 * mu1 * G_MPS2);
        let err = (end.belt_distance_m - expected) / expected;
        assert!(
            err.abs() < 0.03,
            "{name}: {} m vs {expected} m",
            end.belt_distance_m
        );
        assert!(end.wheel_locked, "{name}");
        // Ideal brake: no valve delay to offset the lock-up transient, in which the wheel passes
        // the peak of the curve (dry asphalt: the wheel needs 0.19 s to lock, the stop is 3.3 %
        // short).
        let c = ideal_config(curve.clone(), v0, Integrator::SemiImplicitEuler);
        let mut b = Bench::new(c).unwrap();
        let end = run_to_stop(&mut b, max, 2_000_000);
        let err = (end.belt_distance_m - expected) / expected;
        assert!(
            err.abs() < 0.04,
            "{name} ideal: {} m vs {expected} m",
            end.belt_distance_m
        );
    }
}

/// Holds the slip at the current surface's peak using the true state (an ideal controller acting on
/// every plant step through an ideal brake).
fn peak_holding_stop(curve: FrictionCurve, v0: f64, integrator: Integrator) -> (f64, f64) {
    let c = ideal_config(curve, v0, integrator);
    let p = c.params;
    let mut b = Bench::new(c).unwrap();
    let mut slip_err_sum = 0.0;
    let mut n = 0.0;
    loop {
        let s = *b.state();
        let decel = s.peak_mu * G_MPS2;
        // Torque that keeps the slip steady at s*, plus a proportional correction on the slip error.
        let equilibrium_nm = s.peak_mu * s.normal_load_n * p.rolling_radius_m
            + p.wheel_inertia_kg_m2 * decel * (1.0 - s.peak_slip) / p.rolling_radius_m;
        let torque_nm = equilibrium_nm - 3000.0 * (s.slip - s.peak_slip);
        let out = b.step(torque_nm / p.brake_gain_nm_per_pa);
        check_invariants(b.state());
        if b.state().belt_speed_mps > 3.0 && b.t_s() > 0.2 {
            slip_err_sum += (b.state().slip - b.state().peak_slip).abs();
            n += 1.0;
        }
        if out == StepOutcome::Stopped {
            return (b.state().belt_distance_m, slip_err_sum / n);
        }
    }
}

#[test]
fn a_peak_holding_wheel_stops_in_v0_squared_over_2_peak_mu_g() {
    let v0 = 27.2;
    for (name, curve) in curves() {
        if name.contains("ice") {
            // Ice (c3 = 0) peaks at s = 1: that is the locked-wheel case above.
            continue;
        }
        for integrator in [Integrator::SemiImplicitEuler, Integrator::Rk4] {
            let (_, mu_star) = curve.peak();
            let expected = (v0 * v0 - 0.01) / (2.0 * mu_star * G_MPS2);
            let (d, mean_slip_err) = peak_holding_stop(curve.clone(), v0, integrator);
            let err = (d - expected) / expected;
            assert!(
                err.abs() < 0.01,
                "{name} {integrator:?}: {d} m vs {expected} m"
            );
            assert!(mean_slip_err < 0.01, "{name}: slip error {mean_slip_err}");
        }
    }
}
