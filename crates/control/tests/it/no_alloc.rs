//! No allocation per step: a counting global allocator (counted per thread, because the other
//! tests of this binary run in parallel), a warm-up, then zero allocations over 10k steps.
#![allow(unsafe_code)]

use absbench_control::{ControllerConfig, ControllerKind, PaperFuzzyParams, RoadInput, build};
use absbench_core::{Measurement, Signals, Truth, units::BAR_TO_PA};

#[global_allocator]
static GLOBAL: absbench_test_support::CountingAlloc = absbench_test_support::CountingAlloc;

fn allocs() -> u64 {
    absbench_test_support::allocations_on_this_thread()
}

fn meas(k: usize) -> Measurement {
    let t = k as f64 * 0.01;
    let v = (27.2 - 5.0 * t).max(0.0);
    let slip = 0.15 + 0.12 * (t * 50.0).sin();
    let bad = k.is_multiple_of(97); // sprinkle faults in too
    Measurement {
        t_s: t,
        wheel_omega_rad_s: if bad {
            f64::NAN
        } else {
            v * (1.0 - slip) / 0.28
        },
        brake_pressure_pa: (40.0 + 30.0 * (t * 20.0).cos()) * BAR_TO_PA,
        driver_demand_pa: 100.0 * BAR_TO_PA,
        belt_speed_mps: v,
        truth: Some(Truth {
            belt_speed_mps: v,
            wheel_omega_rad_s: v * (1.0 - slip) / 0.28,
            peak_slip: 0.13,
            peak_mu: 0.8,
            caliper_pressure_pa: 0.0,
        }),
    }
}

#[test]
fn no_controller_allocates_per_step() {
    let mut configs: Vec<ControllerConfig> = ControllerKind::ALL
        .into_iter()
        .map(ControllerConfig::default_for)
        .collect();
    configs.push(ControllerConfig::PaperFuzzy(PaperFuzzyParams {
        road_input: RoadInput::Slope,
        ..PaperFuzzyParams::default()
    }));
    for cfg in configs {
        let mut c = build(&cfg).unwrap();
        let mut sig = Signals::default();
        let measurements: Vec<Measurement> = (0..10_000).map(meas).collect();
        for m in &measurements[..100] {
            c.step(m, 0.01, &mut sig);
        }
        let before = allocs();
        let mut sum = 0.0;
        for m in &measurements {
            sum += c.step(m, 0.01, &mut sig).pressure_pa;
        }
        c.reset();
        let after = allocs();
        assert!(sum.is_finite());
        assert_eq!(after - before, 0, "{:?} allocated", cfg.kind());
    }
}

/// The fuzzy blocks' status path (no rule fired, saturated and clamped) allocates nothing either.
#[test]
fn fuzzy_block_faults_do_not_allocate_per_step() {
    use std::io::Write;
    let head = "[System]\nName='h'\nType='sugeno'\nNumInputs=2\nNumOutputs=1\nNumRules=1\n\
        AndMethod='min'\nOrMethod='max'\nImpMethod='prod'\nAggMethod='sum'\nDefuzzMethod='wtaver'\n\
        [Input1]\nName='e'\nRange=[-1 0.3]\nNumMFs=1\nMF1='t':'trimf',[0.29 0.3 0.31]\n\
        [Input2]\nName='de'\nRange=[-1 1]\nNumMFs=1\nMF1='t':'trimf',[-2 0 2]\n\
        [Output1]\nName='p'\nRange=[-5 120]\nNumMFs=1\nMF1='z':'constant',[1e6]\n[Rules]\n";
    for (rule, flag) in [
        ("0 0, 1 (1) : 1\n", absbench_core::fault::FUZZY_SATURATED),
        (
            "1 0, 1 (1) : 1\n",
            absbench_core::fault::FUZZY_NO_RULE_FIRED,
        ),
    ] {
        let mut f = tempfile::Builder::new().suffix(".fis").tempfile().unwrap();
        f.write_all(format!("{head}{rule}").as_bytes()).unwrap();
        let cfg = ControllerConfig::PaperFuzzy(PaperFuzzyParams {
            pressure_fis: Some(f.path().to_path_buf()),
            ..PaperFuzzyParams::default()
        });
        let mut c = build(&cfg).unwrap();
        let mut sig = Signals::default();
        let measurements: Vec<Measurement> = (0..10_000).map(meas).collect();
        for m in &measurements[..100] {
            c.step(m, 0.01, &mut sig);
        }
        let before = allocs();
        let mut seen = 0;
        for m in &measurements {
            c.step(m, 0.01, &mut sig);
            seen |= sig.fault;
        }
        let after = allocs();
        assert_ne!(seen & flag, 0, "the status path was taken");
        assert_eq!(after - before, 0, "flag {flag}: allocated");
    }
}
