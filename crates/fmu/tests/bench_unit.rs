//! The bench unit against the runner: coupled to the native controller in the co-simulation order
//! (bench outputs → controller → bench input → bench step) it reproduces `absbench run` bit for
//! bit; its parameters refuse bad values; its step allocates nothing.

use std::path::{Path, PathBuf};

use absbench_control::ControllerKind;
use absbench_core::{Measurement, Signals, Truth};
use absbench_fmu::Model;
use absbench_fmu::bench::{BenchModel, BenchUnitConfig, VR_PRESSURE_CMD};
use absbench_sim::{Channel, RunPlan, Runner, Scenario};
use absbench_test_support::allocations_during;

#[global_allocator]
static GLOBAL: absbench_test_support::CountingAlloc = absbench_test_support::CountingAlloc;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn fig14() -> Scenario {
    Scenario::from_path(&repo().join("scenarios/paper/fig14-dry-wet.toml")).unwrap()
}

fn get(m: &BenchModel, name: &str) -> f64 {
    let vr = m
        .value_reference(name)
        .unwrap_or_else(|| panic!("no variable {name}"));
    m.get_real(vr).unwrap()
}

/// What the controller sees, read from the bench unit's outputs (as an importer couples them).
fn measurement(m: &BenchModel, wants_truth: bool) -> Measurement {
    Measurement {
        t_s: get(m, "t_s"),
        wheel_omega_rad_s: get(m, "wheel_omega_meas_rad_s"),
        brake_pressure_pa: get(m, "pressure_meas_pa"),
        driver_demand_pa: get(m, "pressure_demand_pa"),
        belt_speed_mps: get(m, "belt_speed_meas_mps"),
        truth: wants_truth.then(|| Truth {
            belt_speed_mps: get(m, "belt_speed_mps"),
            wheel_omega_rad_s: get(m, "wheel_omega_rad_s"),
            peak_slip: get(m, "slip_peak"),
            peak_mu: get(m, "mu_peak"),
            caliper_pressure_pa: get(m, "pressure_caliper_pa"),
        }),
    }
}

/// The co-simulation of the scenario: the command at each control instant and the stopping
/// distance.
fn cosimulate(scenario: &Scenario) -> (Vec<f64>, f64) {
    let plan = RunPlan::new(scenario).unwrap();
    let mut bench = BenchModel::from_scenario(scenario).unwrap();
    bench.exit_initialization().unwrap();
    let mut ctrl = plan.controller.build().unwrap();
    let wants = ctrl.wants_truth();
    let cp = bench.communication_step_s();
    let steps = (scenario.duration_s / cp).round() as u64;
    let mut signals = Signals::default();
    let mut cmds = Vec::new();
    for j in 0..steps {
        if get(&bench, "standstill") == 1.0 {
            break;
        }
        let meas = measurement(&bench, wants);
        let cmd = ctrl.step(&meas, cp, &mut signals);
        cmds.push(cmd.pressure_pa);
        bench.set_real(VR_PRESSURE_CMD, cmd.pressure_pa).unwrap();
        bench.do_step(j as f64 * cp, cp).unwrap();
    }
    (cmds, get(&bench, "belt_distance_m"))
}

/// Compares the co-simulation with `Runner` on `scenario`; panics naming the first differing
/// sample.
fn check_reproduces_runner(scenario: &Scenario) {
    let plan = RunPlan::new(scenario).unwrap();
    let run = Runner::new(&plan).unwrap().run().unwrap();
    let t = run.trace.get(Channel::Time);
    let cmd = run.trace.get(Channel::PressureCmd);
    let dist = run.trace.get(Channel::BeltDistance);
    let (cmds, distance_m) = cosimulate(scenario);
    let (tpc, tpr) = (plan.ticks_per_control, plan.ticks_per_record);
    assert_eq!(tpc % tpr, 0, "control instants are recorded rows");
    let dt = plan.bench.params.dt_s;
    let mut compared = 0;
    for (j, &c) in cmds.iter().enumerate() {
        let tick = j as u64 * tpc;
        let row = (tick / tpr) as usize;
        assert!(
            row < t.len(),
            "{}: control step {j} past the runner's trace",
            scenario.name
        );
        assert_eq!(t[row].to_bits(), (tick as f64 * dt).to_bits());
        assert!(
            c.to_bits() == cmd[row].to_bits(),
            "{}: the first differing command is at t = {} s (control step {j}): runner {} Pa, \
             co-simulation {} Pa",
            scenario.name,
            t[row],
            cmd[row],
            c
        );
        compared += 1;
    }
    // Every control instant of the runner's trace was compared.
    let runner_instants = t
        .iter()
        .enumerate()
        .filter(|&(r, _)| (r as u64 * tpr).is_multiple_of(tpc) && r + 1 < t.len())
        .count();
    assert!(
        compared >= runner_instants,
        "{}: {compared} commands compared, the runner has {runner_instants}",
        scenario.name
    );
    let runner_distance_m = *dist.last().unwrap();
    assert_eq!(
        distance_m.to_bits(),
        runner_distance_m.to_bits(),
        "{}: stopping distance {distance_m} m, runner {runner_distance_m} m",
        scenario.name
    );
}

#[test]
fn fig14_cosimulation_reproduces_the_runner_bit_for_bit() {
    let s = fig14();
    check_reproduces_runner(&s);
    // And the stop was reached (the comparison covers the whole braking).
    let (cmds, d) = cosimulate(&s);
    assert!(cmds.len() > 100 && cmds.len() < 1000, "{}", cmds.len());
    assert!(d > 20.0 && d < 80.0, "{d}");
}

#[test]
fn every_controller_kind_is_reproduced() {
    let s = fig14();
    for kind in ControllerKind::ALL_WITH_TUNED {
        check_reproduces_runner(&s.with_controller(kind));
    }
}

#[test]
fn a_wrong_command_is_seen_as_a_difference() {
    // The comparison can fail: a bench fed a command scaled by 0.9 stops elsewhere.
    let s = fig14();
    let plan = RunPlan::new(&s).unwrap();
    let run = Runner::new(&plan).unwrap().run().unwrap();
    let runner_d = *run.trace.get(Channel::BeltDistance).last().unwrap();
    let mut bench = BenchModel::from_scenario(&s).unwrap();
    bench.exit_initialization().unwrap();
    let mut ctrl = plan.controller.build().unwrap();
    let mut signals = Signals::default();
    let cp = bench.communication_step_s();
    for j in 0..1000 {
        if get(&bench, "standstill") == 1.0 {
            break;
        }
        let cmd = ctrl.step(&measurement(&bench, false), cp, &mut signals);
        bench
            .set_real(VR_PRESSURE_CMD, 0.9 * cmd.pressure_pa)
            .unwrap();
        bench.do_step(f64::from(j) * cp, cp).unwrap();
    }
    assert_ne!(get(&bench, "belt_distance_m"), runner_d);
}

#[test]
fn the_step_does_not_allocate() {
    let s = fig14();
    let mut bench = BenchModel::from_scenario(&s).unwrap();
    bench.exit_initialization().unwrap();
    let cp = bench.communication_step_s();
    let vrs: Vec<u32> = bench
        .variables()
        .iter()
        .map(|v| v.value_reference)
        .collect();
    let mut sum = 0.0;
    let n = allocations_during(|| {
        for j in 0..800 {
            bench.set_real(VR_PRESSURE_CMD, 4.0e6).unwrap();
            bench.do_step(f64::from(j) * cp, cp).unwrap();
            for &vr in &vrs {
                sum += bench.get_real(vr).unwrap();
            }
        }
    });
    assert!(sum.is_finite());
    assert_eq!(n, 0, "{n} allocations in 800 communication steps");
    // Past standstill too (the brake held at full pressure stops the belt within 8 s).
    assert_eq!(get(&bench, "standstill"), 1.0);
}

#[test]
fn parameters_have_the_scenario_defaults_units_and_ranges() {
    let s = fig14();
    let bench = BenchModel::from_scenario(&s).unwrap();
    let v = |name: &str| {
        bench
            .variables()
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("{name}"))
            .clone()
    };
    let dt = v("bench.dt_s");
    assert_eq!(dt.start, s.bench.dt_s);
    assert_eq!((dt.min, dt.max), (Some(1e-6), Some(1e-2)));
    assert_eq!(dt.unit, "s");
    assert_eq!(v("bench.initial_speed_mps").start, 27.2);
    assert_eq!(v("bench.max_pressure_pa").unit, "Pa");
    assert_eq!(v("bench.stop_speed_mps").start, s.stop_speed_mps);
    // Value references are the positions.
    for (i, var) in bench.variables().iter().enumerate() {
        assert_eq!(var.value_reference as usize, i, "{}", var.name);
    }
    // Every trace channel the bench knows is an output under the trace's own name.
    for name in [
        "belt_speed_mps",
        "belt_speed_meas_mps",
        "wheel_omega_meas_rad_s",
        "pressure_meas_pa",
        "pressure_demand_pa",
        "belt_distance_m",
        "slip_peak",
        "mu_peak",
        "lateral_position_m",
    ] {
        assert!(Channel::from_name(name).is_some(), "{name}");
        assert_eq!(v(name).causality, absbench_fmu::Causality::Output);
    }
}

#[test]
fn bad_parameters_are_refused_with_the_field_and_range() {
    let s = fig14();
    let mut bench = BenchModel::from_scenario(&s).unwrap();
    let vr = |b: &BenchModel, n: &str| b.value_reference(n).unwrap();
    let e = bench.set_real(vr(&bench, "bench.dt_s"), 0.5).unwrap_err();
    assert!(
        e.contains("bench.dt_s") && e.contains("0.5") && e.contains("0.01"),
        "{e}"
    );
    let e = bench
        .set_real(vr(&bench, "bench.rolling_radius_m"), f64::NAN)
        .unwrap_err();
    assert!(e.contains("bench.rolling_radius_m"), "{e}");
    let e = bench
        .set_real(vr(&bench, "bench.initial_speed_mps"), 100.0)
        .unwrap_err();
    assert!(e.contains("initial_speed_mps"), "{e}");
    // In range but not dividing the 10-ms control period: refused at the end of initialisation.
    bench.set_real(vr(&bench, "bench.dt_s"), 3e-4).unwrap();
    let e = bench.exit_initialization().unwrap_err();
    assert!(
        e.contains("dt_s") && e.contains("fig14-dry-wet.toml"),
        "{e}"
    );
    // Reset brings the defaults back.
    bench.reset();
    assert_eq!(get(&bench, "bench.dt_s"), s.bench.dt_s);
    bench.exit_initialization().unwrap();
    // Parameters are fixed after initialisation; outputs cannot be set; unknown references.
    let e = bench
        .set_real(vr(&bench, "bench.wheel_inertia_kg_m2"), 1.0)
        .unwrap_err();
    assert!(e.contains("initialisation"), "{e}");
    let e = bench.set_real(vr(&bench, "slip"), 0.1).unwrap_err();
    assert!(e.contains("output"), "{e}");
    assert!(bench.get_real(10_000).is_err());
    assert!(bench.set_real(10_000, 1.0).is_err());
    assert!(bench.set_real(VR_PRESSURE_CMD, f64::NAN).is_err());
    // A step that is not the communication step, or out of order.
    let e = bench.do_step(0.0, 0.02).unwrap_err();
    assert!(e.contains("0.01"), "{e}");
    let e = bench.do_step(0.5, 0.01).unwrap_err();
    assert!(e.contains("t = 0 s"), "{e}");
    let e = bench.enter_initialization(1.0).unwrap_err();
    assert!(e.contains("t = 0"), "{e}");
    assert!(bench.enter_initialization(0.0).is_ok());
}

#[test]
fn a_parameter_changes_the_run() {
    let s = fig14();
    let run = |gain: Option<f64>| {
        let mut b = BenchModel::from_scenario(&s).unwrap();
        if let Some(g) = gain {
            let vr = b.value_reference("bench.brake_gain_nm_per_pa").unwrap();
            b.set_real(vr, g).unwrap();
        }
        b.exit_initialization().unwrap();
        for j in 0..50 {
            b.set_real(VR_PRESSURE_CMD, 2.0e6).unwrap();
            b.do_step(f64::from(j) * 0.01, 0.01).unwrap();
        }
        get(&b, "wheel_omega_rad_s")
    };
    let nominal = run(None);
    assert_eq!(run(Some(s.bench.brake_gain_nm_per_pa)), nominal);
    assert_ne!(run(Some(2.0 * s.bench.brake_gain_nm_per_pa)), nominal);
}

#[test]
fn reset_and_two_instances_give_the_same_run() {
    let s = fig14();
    let mut a = BenchModel::from_scenario(&s).unwrap();
    let mut b = BenchModel::from_scenario(&s).unwrap();
    let go = |m: &mut BenchModel, p: f64| {
        m.exit_initialization().unwrap();
        for j in 0..100 {
            m.set_real(VR_PRESSURE_CMD, p).unwrap();
            m.do_step(f64::from(j) * 0.01, 0.01).unwrap();
        }
        get(m, "belt_distance_m")
    };
    let da = go(&mut a, 3.0e6);
    // Interleaved with another instance at another command: independent.
    let db = go(&mut b, 6.0e6);
    assert_ne!(da, db);
    a.reset();
    assert_eq!(get(&a, "belt_distance_m"), 0.0);
    assert_eq!(go(&mut a, 3.0e6).to_bits(), da.to_bits());
}

#[test]
fn resources_errors_name_the_file_and_line() {
    let dir = std::env::temp_dir().join(format!("absbench-fmu-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = |s: &str| BenchUnitConfig {
        scenario: s.to_owned(),
    };
    let e = BenchModel::new(cfg("missing.toml"), &dir).unwrap_err();
    assert!(e.contains("missing.toml"), "{e}");
    std::fs::write(
        dir.join("bad.toml"),
        "name = \"x\"\ninitial_speed_mps = -3.0\n",
    )
    .unwrap();
    let e = BenchModel::new(cfg("bad.toml"), &dir).unwrap_err();
    assert!(e.contains("bad.toml:2:"), "{e}");
    let e = BenchModel::new(cfg("/etc/passwd"), &dir).unwrap_err();
    assert!(e.contains("relative"), "{e}");
    std::fs::copy(
        repo().join("scenarios/paper/fig14-dry-wet.toml"),
        dir.join("s.toml"),
    )
    .unwrap();
    let m = BenchModel::new(cfg("s.toml"), &dir).unwrap();
    assert_eq!(m.communication_step_s(), 0.01);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn fig14s_controller_is_the_kinds_default() {
    // So a controller FMU exported with its defaults (`--kind paper-fuzzy`) is the scenario's
    // controller, and the co-simulation can be compared with `absbench run` (the Python tests).
    let s = fig14();
    for kind in ControllerKind::ALL_WITH_TUNED {
        assert_eq!(
            s.with_controller(kind).controller.config(),
            &absbench_control::ControllerConfig::default_for(kind),
            "{kind}"
        );
    }
}
