//! Helpers shared by the integration tests.

use absbench_plant::{
    Bench, BenchConfig, BenchState, BrakeModel, FrictionCurve, Integrator, SensorParams,
    StepOutcome, SurfaceSchedule,
};

/// A bench config with an ideal brake and ideal sensors on one constant surface.
pub fn ideal_config(curve: FrictionCurve, v0_mps: f64, integrator: Integrator) -> BenchConfig {
    let mut c = BenchConfig {
        surface: SurfaceSchedule::constant(curve),
        brake: BrakeModel::Ideal,
        sensors: SensorParams::ideal(),
        initial_speed_mps: v0_mps,
        ..BenchConfig::default()
    };
    c.params.integrator = integrator;
    c
}

/// Steps at a constant command until the bench reports `Stopped` (at most `max_steps`); returns the
/// final state and asserts the physical invariants on every step.
pub fn run_to_stop(bench: &mut Bench, command_pa: f64, max_steps: u64) -> BenchState {
    for _ in 0..max_steps {
        let out = bench.step(command_pa);
        check_invariants(bench.state());
        if out == StepOutcome::Stopped {
            return *bench.state();
        }
    }
    panic!("no stop within {max_steps} steps: {:?}", bench.state());
}

/// ω ≥ 0, v ≥ 0, everything finite, slip in [−1, 1].
pub fn check_invariants(s: &BenchState) {
    assert!(s.wheel_omega_rad_s >= 0.0, "{s:?}");
    assert!(s.belt_speed_mps >= 0.0, "{s:?}");
    assert!((-1.0..=1.0).contains(&s.slip), "{s:?}");
    for x in [
        s.t_s,
        s.belt_speed_mps,
        s.belt_distance_m,
        s.wheel_omega_rad_s,
        s.slip,
        s.mu,
        s.tire_force_n,
        s.brake_torque_nm,
        s.caliper_pressure_pa,
        s.peak_mu,
        s.peak_slip,
    ] {
        assert!(x.is_finite(), "{s:?}");
    }
}
