//! Feeds arbitrary bytes to the scenario reader (`Scenario::parse`); whatever it accepts is planned,
//! built and run for at most 300 plant steps, and the bench's state must stay finite and in range.
//! Whatever the reader accepts must be safe to run: a NaN, an infinite or negative speed, or a
//! panic here is a finding.
#![no_main]

use std::path::Path;

use absbench_sim::{RunPlan, Scenario};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    // Relative paths resolve against a folder that holds nothing: no file system access beyond it.
    let Ok(scenario) = Scenario::parse(text, Path::new("/nonexistent/fuzz.toml")) else {
        return;
    };
    let plan = RunPlan::new(&scenario).expect("a parsed scenario plans");
    let mut bench = absbench_plant::Bench::new(plan.bench.clone()).expect("a parsed scenario builds");
    let mut controller = plan.controller.build().expect("a planned controller builds");
    let mut signals = absbench_core::Signals::default();
    let mut cmd = absbench_core::BrakeCommand::default();
    let v0 = scenario.initial_speed_mps;
    for k in 0..300u64 {
        if k % plan.ticks_per_control == 0 {
            let demand = plan.demand.at(bench.t_s());
            let mut meas = bench.measure(demand);
            if controller.wants_truth() {
                meas.truth = Some(bench.truth());
            }
            cmd = controller.step(&meas, plan.control_period_s, &mut signals);
            assert!(cmd.pressure_pa.is_finite() && cmd.pressure_pa >= 0.0, "{cmd:?}");
        }
        let outcome = bench.step(cmd.pressure_pa);
        let s = bench.state();
        assert!(
            s.belt_speed_mps.is_finite() && s.belt_speed_mps >= 0.0 && s.belt_speed_mps <= v0 * 1.01 + 1e-9,
            "belt speed {} (v0 {v0})",
            s.belt_speed_mps
        );
        assert!(s.wheel_omega_rad_s.is_finite() && s.wheel_omega_rad_s >= 0.0, "ω {}", s.wheel_omega_rad_s);
        assert!(s.mu.is_finite() && s.mu.abs() <= 3.0 + 1e-9, "µ {}", s.mu);
        assert!(s.tire_force_n.is_finite(), "Fx {}", s.tire_force_n);
        assert!(s.caliper_pressure_pa.is_finite() && s.caliper_pressure_pa >= -1.0, "p {}", s.caliper_pressure_pa);
        if matches!(outcome, absbench_plant::StepOutcome::Stopped) {
            break;
        }
    }
});
