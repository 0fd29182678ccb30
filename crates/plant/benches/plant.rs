//! Plant benchmarks: one plant step, and a 10-s braking run at maximum pressure without control.

use absbench_plant::{
    Bench, BenchConfig, BrakeModel, Integrator, Road, SensorParams, Setpoints, StepOutcome,
    SurfaceSchedule,
};
use criterion::{Criterion, criterion_main};
use std::hint::black_box;

fn config(integrator: Integrator, ideal: bool, road: Road) -> BenchConfig {
    let mut c = BenchConfig {
        surface: SurfaceSchedule::constant(road.burckhardt()),
        ..BenchConfig::default()
    };
    c.params.integrator = integrator;
    if ideal {
        c.brake = BrakeModel::Ideal;
        c.sensors = SensorParams::ideal();
    }
    c
}

fn one_step(c: &mut Criterion, name: &str, cfg: BenchConfig) {
    let fresh = Bench::new(cfg).expect("valid config");
    let mut bench = fresh.clone();
    let mut k = 0u64;
    c.bench_function(name, |b| {
        b.iter(|| {
            // A pressure pattern that cycles like ABS (8 bar ↔ 60 bar every 50 ms).
            k += 1;
            let cmd = if (k / 500).is_multiple_of(2) {
                6.0e6
            } else {
                0.8e6
            };
            if bench.step(black_box(cmd)) == StepOutcome::Stopped {
                bench = fresh.clone();
            }
            black_box(bench.state().slip)
        })
    });
}

fn benches(c: &mut Criterion) {
    one_step(
        c,
        "plant_step_semi_implicit_hydraulic_sensors",
        config(Integrator::SemiImplicitEuler, false, Road::DryAsphalt),
    );
    one_step(
        c,
        "plant_step_semi_implicit_ideal",
        config(Integrator::SemiImplicitEuler, true, Road::DryAsphalt),
    );
    one_step(
        c,
        "plant_step_rk4_hydraulic_sensors",
        config(Integrator::Rk4, false, Road::DryAsphalt),
    );
    // The combined-slip tyre model: slip angle 4°, camber 1° (the straight cases above take the
    // longitudinal path).
    let cornering = |mut c: BenchConfig| {
        c.initial_setpoints = Setpoints {
            slip_angle_rad: 4.0_f64.to_radians(),
            camber_rad: 1.0_f64.to_radians(),
            ..c.initial_setpoints
        };
        c
    };
    one_step(
        c,
        "plant_step_semi_implicit_ideal_combined",
        cornering(config(
            Integrator::SemiImplicitEuler,
            true,
            Road::DryAsphalt,
        )),
    );
    one_step(
        c,
        "plant_step_semi_implicit_hydraulic_sensors_combined",
        cornering(config(
            Integrator::SemiImplicitEuler,
            false,
            Road::DryAsphalt,
        )),
    );
    one_step(
        c,
        "plant_step_rk4_hydraulic_sensors_combined",
        cornering(config(Integrator::Rk4, false, Road::DryAsphalt)),
    );
    let mut pacejka = config(Integrator::SemiImplicitEuler, false, Road::DryAsphalt);
    pacejka.surface = SurfaceSchedule::constant(Road::DryAsphalt.pacejka().expect("preset"));
    one_step(c, "plant_step_semi_implicit_pacejka", pacejka.clone());
    one_step(
        c,
        "plant_step_semi_implicit_pacejka_combined",
        cornering(pacejka),
    );

    // A 10-s run at maximum pressure, no control: 100 000 steps at 1e-4 s on snow (the locked wheel
    // is still sliding at 10 s), with a measurement every 10 ms as a controller would take.
    let cfg = config(Integrator::SemiImplicitEuler, false, Road::Snow);
    let max = cfg.params.max_pressure_pa;
    c.bench_function("stop_10s_max_pressure_100k_steps", |b| {
        b.iter(|| {
            let mut bench = Bench::new(cfg.clone()).expect("valid config");
            let mut sum = 0.0;
            for k in 0..100_000u32 {
                bench.step(max);
                if k % 100 == 99 {
                    sum += bench.measure(max).wheel_omega_rad_s;
                }
            }
            black_box((sum, bench.state().belt_speed_mps))
        })
    });
}

#[allow(missing_docs)]
mod group {
    criterion::criterion_group!(plant, super::benches);
}
criterion_main!(group::plant);
