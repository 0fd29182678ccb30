//! The baselines of the co-simulation overhead, on the paper's Fig. 14 scenario to standstill
//! (357 control steps of 10 ms): the native run in-process (`Runner`, trace recorded, as
//! `absbench run` does without its files), and the bench unit coupled to the native controller
//! through the `Model` trait (the FMU's own per-step work, without an importer).
//! `cargo bench -p absbench-fmu --bench overhead`; the fmpy figure comes from
//! `tests/python/test_speed.py`.

// `criterion_group!` generates an undocumented `pub fn`.
#![allow(missing_docs)]

use std::hint::black_box;
use std::path::Path;

use absbench_core::{Measurement, Signals, Truth};
use absbench_fmu::Model;
use absbench_fmu::bench::{BenchModel, VR_PRESSURE_CMD};
use absbench_sim::{RunPlan, Runner, Scenario};
use criterion::{Criterion, criterion_group, criterion_main};

fn fig14() -> Scenario {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper/fig14-dry-wet.toml");
    Scenario::from_path(&path).expect("the Fig. 14 scenario")
}

fn get(m: &BenchModel, vr: u32) -> f64 {
    m.get_real(vr).expect("a bench output")
}

/// The co-simulation through the `Model` trait; returns the number of control steps.
fn cosimulate(scenario: &Scenario, plan: &RunPlan) -> u64 {
    let mut bench = BenchModel::from_scenario(scenario).expect("the bench unit");
    bench.exit_initialization().expect("initialises");
    let vr = |n: &str| bench.value_reference(n).expect("a bench variable");
    let [t, w, p, d, b, bt, wt, sp, mp, pc, still] = [
        "t_s",
        "wheel_omega_meas_rad_s",
        "pressure_meas_pa",
        "pressure_demand_pa",
        "belt_speed_meas_mps",
        "belt_speed_mps",
        "wheel_omega_rad_s",
        "slip_peak",
        "mu_peak",
        "pressure_caliper_pa",
        "standstill",
    ]
    .map(vr);
    let mut ctrl = plan.controller.build().expect("the controller");
    let wants = ctrl.wants_truth();
    let cp = bench.communication_step_s();
    let steps = (scenario.duration_s / cp).round() as u64;
    let mut signals = Signals::default();
    let mut j = 0;
    while j < steps && get(&bench, still) != 1.0 {
        let meas = Measurement {
            t_s: get(&bench, t),
            wheel_omega_rad_s: get(&bench, w),
            brake_pressure_pa: get(&bench, p),
            driver_demand_pa: get(&bench, d),
            belt_speed_mps: get(&bench, b),
            truth: wants.then(|| Truth {
                belt_speed_mps: get(&bench, bt),
                wheel_omega_rad_s: get(&bench, wt),
                peak_slip: get(&bench, sp),
                peak_mu: get(&bench, mp),
                caliper_pressure_pa: get(&bench, pc),
            }),
        };
        let cmd = ctrl.step(&meas, cp, &mut signals);
        bench
            .set_real(VR_PRESSURE_CMD, cmd.pressure_pa)
            .expect("a finite command");
        bench.do_step(j as f64 * cp, cp).expect("steps");
        j += 1;
    }
    j
}

fn overhead(c: &mut Criterion) {
    let scenario = fig14();
    let plan = RunPlan::new(&scenario).expect("plans");
    let steps = cosimulate(&scenario, &plan);
    assert!(
        steps > 300,
        "Fig. 14 reaches standstill after ~357 steps ({steps})"
    );
    c.bench_function("native_runner_fig14_to_standstill", |b| {
        b.iter(|| {
            let run = Runner::new(black_box(&plan))
                .expect("builds")
                .run()
                .expect("runs");
            black_box(run.trace.len())
        });
    });
    c.bench_function("model_cosim_fig14_to_standstill", |b| {
        b.iter(|| black_box(cosimulate(black_box(&scenario), &plan)));
    });
}

criterion_group!(benches, overhead);
criterion_main!(benches);
