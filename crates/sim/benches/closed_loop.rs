//! A full 10-s closed-loop run: plant at 1e-4 s, the paper's controller every 10 ms, trace recorded
//! at 1 kHz. Target ≤ 5 ms per run (2000× real time) on one core.

// `criterion_group!` generates an undocumented `pub fn`.
#![allow(missing_docs)]

use std::hint::black_box;
use std::path::Path;

use absbench_sim::{Runner, Scenario, Trace};
use criterion::{Criterion, criterion_group, criterion_main};

/// 10 s of braking that never reaches standstill within the run: wet → snow from 27.2 m/s, so the
/// whole 100 000 plant steps run.
const SCENARIO: &str = r#"name = "bench"
initial_speed_mps = 27.2
duration_s = 10.0
[controller]
kind = "paper-fuzzy"
[[surface]]
from_s = 0.0
road = "wet-asphalt"
[[surface]]
from_s = 1.5
road = "snow"
"#;

fn closed_loop(c: &mut Criterion) {
    let scenario = Scenario::parse(SCENARIO, Path::new("bench.toml")).expect("valid scenario");
    let probe =
        Runner::new(&absbench_sim::RunPlan::new(&scenario).expect("plans")).expect("builds");
    let mut trace = Trace::with_capacity(probe.trace_capacity());
    let mut probe = probe;
    probe.run_into(&mut trace).expect("runs");
    assert!(
        trace.len() > 9000,
        "the benchmark run must last the full 10 s ({} samples)",
        trace.len()
    );
    c.bench_function("closed_loop_10s_10khz", |b| {
        b.iter(|| {
            // Building the bench and controller (parsing the .fis files) is part of a run.
            let mut runner =
                Runner::new(&absbench_sim::RunPlan::new(black_box(&scenario)).expect("plans"))
                    .expect("builds");
            trace.clear();
            black_box(runner.run_into(&mut trace).expect("runs"));
            black_box(trace.len())
        });
    });
}

/// The same run with the pass-through controller and ideal sensors/brake, to split the cost between
/// the plant, the sensors and the controller.
fn closed_loop_parts(c: &mut Criterion) {
    for (label, extra, kind) in [
        ("closed_loop_10s_10khz_none", "", "none"),
        (
            "closed_loop_10s_10khz_none_ideal",
            "[sensors]\nideal = true\n[brake]\nmodel = \"ideal\"\n",
            "none",
        ),
    ] {
        let text = SCENARIO
            .replace("paper-fuzzy", kind)
            .replace("[[surface]]\nfrom_s = 1.5\nroad = \"snow\"\n", "")
            + extra
            + "[demand]\nconstant_bar = 0.0\n";
        let scenario = Scenario::parse(&text, Path::new("bench.toml")).expect("valid scenario");
        let mut trace = Trace::with_capacity(
            Runner::new(&absbench_sim::RunPlan::new(&scenario).expect("plans"))
                .expect("builds")
                .trace_capacity(),
        );
        c.bench_function(label, |b| {
            b.iter(|| {
                let mut runner =
                    Runner::new(&absbench_sim::RunPlan::new(black_box(&scenario)).expect("plans"))
                        .expect("builds");
                trace.clear();
                black_box(runner.run_into(&mut trace).expect("runs"));
                black_box(trace.len())
            });
        });
    }
}

criterion_group!(benches, closed_loop, closed_loop_parts);
criterion_main!(benches);
