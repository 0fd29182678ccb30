//! One control step of each controller, on a synthetic braking trajectory (slip cycling between
//! 0.05 and 0.25 around a belt decelerating at 0.8 g), so that every fuzzy rule region is visited.
//!
//! Run: `cargo bench -p absbench-control --bench controller -- --warm-up-time 1 --measurement-time 3`
// `criterion_group!` generates an undocumented `pub fn`.
#![allow(missing_docs)]

use std::hint::black_box;

use absbench_control::{ControllerConfig, ControllerKind, build};
use absbench_core::{Measurement, Signals, Truth, units::BAR_TO_PA};
use criterion::{Criterion, criterion_group, criterion_main};

const N: usize = 256;

fn trajectory() -> Vec<Measurement> {
    (0..N)
        .map(|k| {
            let t_s = k as f64 * 0.01;
            let v = 27.2 - 0.8 * 9.81 * t_s;
            let slip = 0.15 + 0.1 * (t_s * 2.0 * std::f64::consts::PI * 8.0).sin();
            let omega = v * (1.0 - slip) / 0.28;
            Measurement {
                t_s,
                wheel_omega_rad_s: omega,
                brake_pressure_pa: (40.0 + 20.0 * (t_s * 50.0).cos()) * BAR_TO_PA,
                driver_demand_pa: 100.0 * BAR_TO_PA,
                belt_speed_mps: v,
                truth: Some(Truth {
                    belt_speed_mps: v,
                    wheel_omega_rad_s: omega,
                    peak_slip: 0.13,
                    peak_mu: 0.8,
                    caliper_pressure_pa: 40.0 * BAR_TO_PA,
                }),
            }
        })
        .collect()
}

fn bench_steps(c: &mut Criterion) {
    let traj = trajectory();
    for kind in ControllerKind::ALL {
        let mut ctrl = build(&ControllerConfig::default_for(kind)).expect("default builds");
        let mut signals = Signals::default();
        let mut k = 0usize;
        c.bench_function(&format!("step_{}", kind.name()), |b| {
            b.iter(|| {
                if k == N {
                    k = 0;
                    ctrl.reset();
                }
                let cmd = ctrl.step(black_box(&traj[k]), 0.01, &mut signals);
                k += 1;
                black_box(cmd)
            })
        });
    }
}

criterion_group!(benches, bench_steps);
criterion_main!(benches);
