//! The controller unit against the native controller, sample for sample.
//!
//! 1. Every kind on the paper's Fig. 14 scenario: `absbench run`'s trace gives the inputs the
//!    native controller saw at each control instant; the unit, fed the same inputs through the
//!    `Model` interface, must give the same command (bit for bit) and the same signals.
//! 2. Every kind on a synthetic input sequence with NaN and absurd values, against a native
//!    controller built from the same configuration.

use std::path::Path;

use absbench_control::{ControllerConfig, ControllerKind, ControllerPlan, build};
use absbench_core::{Measurement, Signals, Truth};
use absbench_fmu::config::UnitConfig;
use absbench_fmu::pack::stage_resources;
use absbench_fmu::{FmiVersion, Model};
use absbench_sim::trace::Channel;
use absbench_sim::{RunPlan, Runner, Scenario};

fn unit(cfg: &ControllerConfig, dir: &Path) -> Box<dyn Model> {
    let (unit, files) = UnitConfig::controller(cfg, FmiVersion::V2).unwrap();
    stage_resources(dir, &unit, &files).unwrap();
    unit.build(dir).unwrap()
}

fn vr(m: &dyn Model, name: &str) -> u32 {
    m.variables()
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no {name}"))
        .value_reference
}

fn fig14_plan() -> RunPlan {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper/fig14-dry-wet.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let scenario = Scenario::parse(&text, &path).unwrap();
    RunPlan::new(&scenario).unwrap()
}

/// The kind's default parameters on the scenario's bench (as a scenario naming only the kind).
fn on_bench(kind: ControllerKind, base: &ControllerConfig) -> ControllerConfig {
    let mut c = ControllerConfig::default_for(kind);
    c.set_bench(*base.model(), base.sample_time_s());
    if let (Some(e), Some(b)) = (c.estimator_mut(), base.estimator()) {
        e.wheel_notches = b.wheel_notches;
    }
    c
}

#[test]
fn every_kind_equals_absbench_run_on_fig14_sample_for_sample() {
    let base = fig14_plan();
    for kind in ControllerKind::ALL_WITH_TUNED {
        let mut plan = base.clone();
        let cfg = on_bench(kind, base.controller.config());
        plan.controller = ControllerPlan::new(cfg.clone()).unwrap();
        let out = Runner::new(&plan).unwrap().run().unwrap();
        let tr = &out.trace;
        let dir = tempfile::tempdir().unwrap();
        let mut m = unit(&cfg, dir.path());
        m.exit_initialization().unwrap();
        let period = cfg.sample_time_s();
        let ins: Vec<(u32, Channel)> = [
            ("wheel_omega_meas_rad_s", Channel::WheelOmegaMeas),
            ("pressure_meas_pa", Channel::PressureMeas),
            ("pressure_demand_pa", Channel::PressureDemand),
        ]
        .into_iter()
        .chain(
            (kind == ControllerKind::Oracle)
                .then_some([
                    ("belt_speed_mps", Channel::BeltSpeed),
                    ("wheel_omega_rad_s", Channel::WheelOmega),
                    ("slip_peak", Channel::SlipPeak),
                    ("mu_peak", Channel::MuPeak),
                    ("pressure_caliper_pa", Channel::PressureCaliper),
                ])
                .into_iter()
                .flatten(),
        )
        .map(|(n, c)| (vr(m.as_ref(), n), c))
        .collect();
        let outs: Vec<(u32, Channel)> = [
            ("pressure_cmd_pa", Channel::PressureCmd),
            ("mu_est", Channel::MuEst),
            ("slip_est", Channel::SlipEst),
            ("slip_ref", Channel::SlipRef),
            ("abs_active", Channel::AbsActive),
            ("fault", Channel::Fault),
        ]
        .into_iter()
        .map(|(n, c)| (vr(m.as_ref(), n), c))
        .collect();
        let t = tr.get(Channel::Time);
        let mut samples = 0;
        let mut last_instant = -1i64;
        #[allow(clippy::needless_range_loop)]
        for row in 0..tr.len() {
            // Rows at the control instants (the record period divides the control period);
            // the last row (at standstill) repeats the last instant's measurement.
            let k = (t[row] / period).round();
            #[allow(clippy::cast_possible_truncation)]
            let ki = k as i64;
            if (t[row] - k * period).abs() > 1e-9 || ki == last_instant || row + 1 == tr.len() {
                continue;
            }
            last_instant = ki;
            for (r, c) in &ins {
                m.set_real(*r, tr.get(*c)[row]).unwrap();
            }
            m.do_step(t[row], period).unwrap();
            for (r, c) in &outs {
                let want = tr.get(*c)[row];
                let got = m.get_real(*r).unwrap();
                assert!(
                    got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                    "{kind}: first differing sample at t = {} s (row {row}), channel {}: unit {got}, absbench run {want}",
                    t[row],
                    c.name()
                );
            }
            samples += 1;
        }
        assert!(samples > 100, "{kind}: {samples} samples");
    }
}

fn synthetic(n: usize) -> Vec<Measurement> {
    (0..n)
        .map(|k| {
            #[allow(clippy::cast_precision_loss)]
            let t = k as f64 * 0.01;
            let mut m = Measurement {
                t_s: t,
                wheel_omega_rad_s: (27.0 - 9.0 * t).max(0.0) / 0.28
                    * (1.0 - 0.2 * (t * 7.0).sin().abs()),
                brake_pressure_pa: 6e6 * (t * 10.0).min(1.0),
                driver_demand_pa: 8e6,
                belt_speed_mps: f64::NAN,
                truth: Some(Truth {
                    belt_speed_mps: (27.0 - 9.0 * t).max(0.0),
                    wheel_omega_rad_s: (27.0 - 9.0 * t).max(0.0) / 0.28 * 0.9,
                    peak_slip: 0.15,
                    peak_mu: 1.0,
                    caliper_pressure_pa: 6e6,
                }),
            };
            match k {
                40 => m.wheel_omega_rad_s = f64::NAN,
                41 => m.brake_pressure_pa = f64::INFINITY,
                42 => m.driver_demand_pa = -1.0,
                43 => m.wheel_omega_rad_s = 1e9,
                _ => {}
            }
            m
        })
        .collect()
}

#[test]
fn every_kind_equals_the_native_controller_on_a_synthetic_sequence() {
    for kind in ControllerKind::ALL_WITH_TUNED {
        let cfg = ControllerConfig::default_for(kind);
        let dir = tempfile::tempdir().unwrap();
        let mut m = unit(&cfg, dir.path());
        m.exit_initialization().unwrap();
        let mut native = build(&cfg).unwrap();
        let wants_truth = native.wants_truth();
        let mut signals = Signals::default();
        let names = [
            "wheel_omega_meas_rad_s",
            "pressure_meas_pa",
            "pressure_demand_pa",
            "belt_speed_mps",
            "wheel_omega_rad_s",
            "slip_peak",
            "mu_peak",
            "pressure_caliper_pa",
        ];
        let cmd_vr = vr(m.as_ref(), "pressure_cmd_pa");
        let fault_vr = vr(m.as_ref(), "fault");
        for (k, meas) in synthetic(300).iter().enumerate() {
            let tr = meas.truth.unwrap_or_default();
            let vals = [
                meas.wheel_omega_rad_s,
                meas.brake_pressure_pa,
                meas.driver_demand_pa,
                tr.belt_speed_mps,
                tr.wheel_omega_rad_s,
                tr.peak_slip,
                tr.peak_mu,
                tr.caliper_pressure_pa,
            ];
            let n = if wants_truth { 8 } else { 3 };
            for (name, v) in names.iter().zip(vals).take(n) {
                m.set_real(vr(m.as_ref(), name), v).unwrap();
            }
            let mut nm = *meas;
            if !wants_truth {
                nm.truth = None;
            }
            let want = native.step(&nm, 0.01, &mut signals).pressure_pa;
            m.do_step(meas.t_s, 0.01).unwrap();
            let got = m.get_real(cmd_vr).unwrap();
            assert_eq!(
                got.to_bits(),
                want.to_bits(),
                "{kind}: sample {k}: {got} vs {want}"
            );
            assert!(got.is_finite(), "{kind}: sample {k}");
            assert_eq!(
                m.get_integer(fault_vr).unwrap(),
                i32::try_from(signals.fault).unwrap(),
                "{kind}: sample {k}"
            );
        }
        // The NaN sample raised the fault flag (every kind but `none` guards its inputs).
        if kind != ControllerKind::None {
            let mut m2 = unit(&cfg, dir.path());
            m2.exit_initialization().unwrap();
            for (name, v) in names
                .iter()
                .zip([f64::NAN, 1e6, 8e6, 20.0, 60.0, 0.1, 1.0, 1e6])
                .take(if wants_truth { 8 } else { 3 })
            {
                m2.set_real(vr(m2.as_ref(), name), v).unwrap();
            }
            m2.do_step(0.0, 0.01).unwrap();
            assert!(m2.get_real(cmd_vr).unwrap().is_finite(), "{kind}");
            assert_ne!(m2.get_integer(fault_vr).unwrap(), 0, "{kind}");
        }
    }
}

#[test]
fn parameters_set_through_the_unit_reach_the_controller() {
    // The unit with kp changed equals a native controller configured with the same kp.
    let cfg = ControllerConfig::default_for(ControllerKind::Pi);
    let dir = tempfile::tempdir().unwrap();
    let mut m = unit(&cfg, dir.path());
    let kp = vr(m.as_ref(), "params.kp_bar");
    let default_kp = m.get_real(kp).unwrap();
    m.set_real(kp, default_kp * 2.0).unwrap();
    m.exit_initialization().unwrap();
    let mut changed = cfg.clone();
    if let ControllerConfig::Pi(p) = &mut changed {
        p.kp_pa *= 2.0;
    }
    let mut native = build(&changed).unwrap();
    let mut signals = Signals::default();
    let cmd_vr = vr(m.as_ref(), "pressure_cmd_pa");
    for meas in synthetic(120) {
        m.set_real(0, meas.wheel_omega_rad_s).unwrap();
        m.set_real(1, meas.brake_pressure_pa).unwrap();
        m.set_real(2, meas.driver_demand_pa).unwrap();
        m.do_step(meas.t_s, 0.01).unwrap();
        let nm = Measurement {
            truth: None,
            ..meas
        };
        let want = native.step(&nm, 0.01, &mut signals).pressure_pa;
        assert_eq!(m.get_real(cmd_vr).unwrap().to_bits(), want.to_bits());
    }
    // Reset: back to the defaults.
    m.reset();
    assert_eq!(m.get_real(kp).unwrap(), default_kp);
}

#[test]
fn stated_parameter_bounds_are_the_ones_validate_enforces() {
    use absbench_fmu::{Causality, VarType};
    let mut bounded = 0;
    for kind in ControllerKind::ALL_WITH_TUNED {
        let cfg = ControllerConfig::default_for(kind);
        let dir = tempfile::tempdir().unwrap();
        let mut m = unit(&cfg, dir.path());
        let params: Vec<_> = m
            .variables()
            .iter()
            .filter(|v| v.causality == Causality::Parameter)
            .cloned()
            .collect();
        for p in params {
            let step = if p.var_type == VarType::Integer {
                1.0
            } else {
                1e-9
            };
            if let Some(min) = p.min {
                assert!(p.start >= min, "{kind} {}", p.name);
                m.set_real(p.value_reference, min).unwrap();
                assert!(
                    m.set_real(p.value_reference, min - step).is_err(),
                    "{kind} {}",
                    p.name
                );
                bounded += 1;
            }
            if let Some(max) = p.max {
                assert!(p.start <= max, "{kind} {}", p.name);
                m.set_real(p.value_reference, max).unwrap();
                assert!(
                    m.set_real(p.value_reference, max + step).is_err(),
                    "{kind} {}",
                    p.name
                );
                bounded += 1;
            }
            m.set_real(p.value_reference, p.start).unwrap();
        }
    }
    assert!(bounded > 50, "{bounded}");
}
