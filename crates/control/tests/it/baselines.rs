//! Regression tests for the baselines' robustness guards: with their default
//! parameters `bang-bang`, `pi` and `bosch` must not lock the wheel on low µ or on a jump to
//! low µ, on the test-only bench of `util.rs` (exact wheel-speed sensor: the test bench's notched
//! disc times notches on its 0.1 ms integration grid, which at 100 notches quantises the reading
//! by ±15 %; the real bench's 100-notch sensor is exercised through absbench-sim). Before the
//! guards, each of these cases locked the wheel for 0.2–8 s on the real bench.

use absbench_control::baseline::{
    BangBang, BangBangParams, Bosch, BoschParams, BoschPhase, Pi, PiParams,
};
use absbench_core::{Controller, Measurement, Signals};

use crate::util::{self, Sample, Surface};

const NOTCHES: u32 = 100;

fn bang_bang() -> BangBang {
    let mut p = BangBangParams::default();
    p.estimator.wheel_notches = NOTCHES;
    BangBang::new(&p).unwrap()
}

fn pi() -> Pi {
    let mut p = PiParams::default();
    p.estimator.wheel_notches = NOTCHES;
    Pi::new(&p).unwrap()
}

fn bosch() -> Bosch {
    let mut p = BoschParams::default();
    p.estimator.wheel_notches = NOTCHES;
    Bosch::new(&p).unwrap()
}

fn run(c: &mut dyn Controller, surface: &dyn Fn(f64) -> Surface, v0_mps: f64) -> Vec<Sample> {
    c.reset();
    util::run(c, surface, v0_mps, 100.0, 70.0)
}

/// The cases: a full-demand stop on snow and on ice, and jumps to lower µ at speed.
type Case = (&'static str, Box<dyn Fn(f64) -> Surface>, f64);

fn cases() -> Vec<Case> {
    vec![
        ("snow", Box::new(|_| util::SNOW), 27.2),
        ("ice", Box::new(|_| util::ICE), 27.2),
        ("snow 12 m/s", Box::new(|_| util::SNOW), 12.0),
        (
            "wet -> snow @ 1.0 s",
            Box::new(|t| if t < 1.0 { util::WET } else { util::SNOW }),
            27.2,
        ),
        (
            "wet -> ice @ 0.8 s",
            Box::new(|t| if t < 0.8 { util::WET } else { util::ICE }),
            30.0,
        ),
        (
            "ice -> dry @ 2.0 s",
            Box::new(|t| if t < 2.0 { util::ICE } else { util::DRY }),
            27.2,
        ),
    ]
}

fn check_no_lock(label: &str, c: &mut dyn Controller, min_utilisation: f64) {
    for (name, surface, v0) in cases() {
        let r = run(c, surface.as_ref(), v0);
        assert!(r.last().unwrap().t_s < 69.0, "{label} {name}: did not stop");
        let lock = util::lock_time_s(&r, 3.0);
        assert_eq!(lock, 0.0, "{label} {name}: wheel locked for {lock} s");
        let eps = util::utilisation(&r, 3.0, 0.3, 99.0);
        assert!(
            eps >= min_utilisation,
            "{label} {name}: utilisation {eps} < {min_utilisation}"
        );
    }
}

#[test]
fn bang_bang_does_not_lock_on_low_mu_or_a_jump_to_low_mu() {
    check_no_lock("bang-bang", &mut bang_bang(), 0.75);
}

#[test]
fn pi_does_not_lock_on_low_mu_or_a_jump_to_low_mu() {
    check_no_lock("pi", &mut pi(), 0.85);
}

#[test]
fn bosch_does_not_lock_on_low_mu_or_a_jump_to_low_mu() {
    // Bosch's cycle runs the slip well below the peak on snow at low speed (≈ 0.65 here).
    check_no_lock("bosch", &mut bosch(), 0.6);
}

#[test]
fn without_the_guards_the_baselines_lock_on_snow() {
    // The guards are what makes the difference (the test above cannot pass vacuously).
    let snow = |_: f64| util::SNOW;
    let mut p = PiParams {
        reset_slip: 1.0,
        slip_rate_limit_per_s: 0.0,
        ..PiParams::default()
    };
    p.estimator.wheel_notches = NOTCHES;
    let r = run(&mut Pi::new(&p).unwrap(), &snow, 27.2);
    assert!(util::lock_time_s(&r, 3.0) > 0.1, "pi without guards");
    let mut p = BangBangParams {
        slip_rate_limit_per_s: 0.0,
        ..BangBangParams::default()
    };
    p.estimator.wheel_notches = NOTCHES;
    let r = run(&mut BangBang::new(&p).unwrap(), &snow, 27.2);
    assert!(
        util::lock_time_s(&r, 3.0) > 0.1,
        "bang-bang without the cap"
    );
}

#[test]
fn pi_resets_its_integrator_to_the_balance_pressure_on_a_runaway() {
    // Full demand, no slip yet: the integrator sits at the demand. Then a reading that says the
    // slip has run away past reset_slip: the command falls to (at most) the pressure the
    // estimated friction balances, not to demand − Kp·e.
    let mut c = pi();
    let mut sig = Signals::default();
    let v = 27.2;
    let mut meas = Measurement {
        wheel_omega_rad_s: v / 0.28,
        driver_demand_pa: 1.0e7,
        brake_pressure_pa: 0.0,
        ..Measurement::default()
    };
    for i in 0..5 {
        meas.t_s = f64::from(i) * 0.01;
        c.step(&meas, 0.01, &mut sig);
    }
    let first = sig;
    assert!(first.slip_est < 0.05);
    let mut last = 0.0;
    for (i, omega_frac) in [0.6, 0.5].iter().enumerate() {
        meas.t_s = (5 + i) as f64 * 0.01;
        meas.wheel_omega_rad_s = omega_frac * v / 0.28;
        meas.brake_pressure_pa = 8.0e6;
        last = c.step(&meas, 0.01, &mut sig).pressure_pa;
    }
    assert!(sig.slip_est > 0.2, "slip estimate {}", sig.slip_est);
    // Kp·e alone would leave ≥ 100 − 100·0.4 = 60 bar.
    assert!(last < 3.0e6, "command after the runaway {last} Pa");
}

#[test]
fn bosch_hold_keeps_the_caliper_pressure_not_the_demand() {
    // The wheel decelerates beyond −a while the caliper has reached 40 bar of a 100 bar demand:
    // the hold phase holds 40 bar.
    let mut c = bosch();
    let mut sig = Signals::default();
    let v = 27.2;
    let mut omega = v / 0.28;
    let mut meas = Measurement {
        wheel_omega_rad_s: omega,
        driver_demand_pa: 1.0e7,
        brake_pressure_pa: 0.0,
        ..Measurement::default()
    };
    for i in 0..3 {
        meas.t_s = f64::from(i) * 0.01;
        c.step(&meas, 0.01, &mut sig);
    }
    assert_eq!(c.phase(), BoschPhase::Build);
    // −80 m/s² at the rim: past −a = 25 m/s² even in the two-sample mean used at this speed
    // (−40 m/s²); slip still small.
    omega -= 80.0 * 0.01 / 0.28;
    meas.t_s = 0.03;
    meas.wheel_omega_rad_s = omega;
    meas.brake_pressure_pa = 4.0e6;
    let cmd = c.step(&meas, 0.01, &mut sig).pressure_pa;
    assert_eq!(c.phase(), BoschPhase::HoldDecel);
    assert!((cmd - 4.0e6).abs() < 1.0, "held {cmd} Pa");
}

#[test]
fn oracle_does_not_lock_after_a_jump_from_ice_to_asphalt() {
    // The integral built on ice must not be multiplied by asphalt's µ* after the jump.
    use absbench_control::baseline::{Oracle, OracleParams};
    let mut c = Oracle::new(&OracleParams::default()).unwrap();
    for (name, high) in [("dry", util::DRY), ("wet", util::WET)] {
        let surface = move |t: f64| if t < 3.0 { util::ICE } else { high };
        let r = run(&mut c, &surface, 27.2);
        let lock = util::lock_time_s(&r, 3.0);
        assert_eq!(lock, 0.0, "oracle ice -> {name}: wheel locked for {lock} s");
        let eps = util::utilisation(&r, 3.0, 3.2, 99.0);
        assert!(eps >= 0.9, "oracle ice -> {name}: utilisation {eps}");
    }
}

#[test]
fn oracle_integral_built_on_ice_is_not_amplified_on_asphalt() {
    // On ice with the slip below target the integrator winds up to its bound; right after a jump to
    // dry asphalt, with the slip near the dry target, the command must be near P*_dry (≈ 70 bar),
    // not P* + µ*_dry·(bound per unit µ) (≥ 170 bar, i.e. the 100 bar ceiling: a lock).
    use absbench_control::baseline::{Oracle, OracleParams};
    use absbench_core::Truth;
    let mut c = Oracle::new(&OracleParams::default()).unwrap();
    let mut sig = Signals::default();
    let v = 25.0;
    let step = |c: &mut Oracle, sig: &mut Signals, slip: f64, s: Surface| {
        let omega = v * (1.0 - slip) / 0.28;
        let meas = Measurement {
            wheel_omega_rad_s: omega,
            driver_demand_pa: 1.0e7,
            brake_pressure_pa: 5.0e6,
            truth: Some(Truth {
                belt_speed_mps: v,
                wheel_omega_rad_s: omega,
                peak_slip: s.peak_slip(),
                peak_mu: s.peak_mu(),
                caliper_pressure_pa: 5.0e6,
            }),
            ..Measurement::default()
        };
        c.step(&meas, 0.01, sig).pressure_pa
    };
    for _ in 0..200 {
        step(&mut c, &mut sig, 0.05, util::ICE);
    }
    let dry_target = util::DRY.peak_slip();
    let after = step(&mut c, &mut sig, dry_target - 0.02, util::DRY);
    let model = absbench_control::BenchModel::default();
    let p_star = model.balance_pressure_pa(util::DRY.peak_mu());
    assert!(
        after < p_star + 15.0e5,
        "command after the jump {after} Pa, P* {p_star} Pa"
    );
}

/// Regression: on ice (a monotone curve, whose reported "peak" is at the end of the curve) the
/// oracle aimed at its slip clamp 0.3 and, with speed-independent gains, passed slip 0.5 on the
/// first application for 0.25–0.3 s at 5–15 m/s on the real bench (absbench-sim). It now aims at
/// `monotone_slip_ref` (0.1) and schedules its gains with the speed.
#[test]
fn oracle_does_not_lock_on_ice_at_low_speed() {
    use absbench_control::baseline::{Oracle, OracleParams};
    let ice = |_t: f64| util::ICE;
    for v0 in [5.0, 7.0, 10.0, 15.0] {
        let mut c = Oracle::new(&OracleParams::default()).unwrap();
        let r = run(&mut c, &ice, v0);
        let lock = util::lock_time_s(&r, 3.0);
        assert_eq!(lock, 0.0, "oracle on ice from {v0} m/s locked for {lock} s");
        let slip = util::median_slip(&r, 3.0, 0.3, 99.0);
        assert!(
            slip < 0.2,
            "oracle on ice from {v0} m/s: median slip {slip}"
        );
    }
}

/// Records the Bosch phase of every sample (test-only wrapper: the log allocates).
struct PhaseLog {
    inner: Bosch,
    phases: Vec<u8>,
}

impl Controller for PhaseLog {
    fn name(&self) -> &'static str {
        "bosch"
    }
    fn reset(&mut self) {
        self.inner.reset();
        self.phases.clear();
    }
    fn step(
        &mut self,
        meas: &Measurement,
        dt_s: f64,
        signals: &mut Signals,
    ) -> absbench_core::BrakeCommand {
        let cmd = self.inner.step(meas, dt_s, signals);
        self.phases.push(self.inner.phase().number());
        cmd
    }
}

/// The transitions the Bosch cycle allows (phase numbers of the book's cycle, `BoschPhase` docs).
const BOSCH_EDGES: [(u8, u8); 16] = [
    (1, 2),
    (1, 3),
    (2, 1),
    (2, 3),
    (2, 7),
    (3, 4),
    (4, 3),
    (4, 5),
    (4, 7),
    (5, 6),
    (6, 5),
    (6, 7),
    (7, 1),
    (7, 3),
    (7, 8),
    (8, 4),
];

/// Regression for the 8-phase cycle: on a dry stop from 27.2 m/s the phases follow the book's
/// order (1 build → 2 hold at −a → 3 dump at λ1 → 4 hold → … → 7 stepped rise → 8 dump at −a →
/// 4 …), every transition is one the cycle allows, and the cycle repeats. The previous law had
/// six phases and no phase 8 (it went from −a in the stepped rise to a hold).
#[test]
fn bosch_visits_the_phases_of_the_book_in_order_on_a_dry_stop() {
    let mut c = PhaseLog {
        inner: bosch(),
        phases: Vec::new(),
    };
    let r = run(&mut c, &|_| util::DRY, 27.2);
    assert_eq!(util::lock_time_s(&r, 3.0), 0.0);
    let mut seq: Vec<u8> = c.phases.clone();
    seq.dedup();
    for w in seq.windows(2) {
        assert!(
            BOSCH_EDGES.contains(&(w[0], w[1])),
            "transition {} -> {} is not in the cycle: {seq:?}",
            w[0],
            w[1]
        );
    }
    // The first cycle: build, hold at −a, dump at λ1, hold (possibly after re-builds at 2 → 1).
    let first_dump = seq.iter().position(|&p| p == 3).expect("a dump at λ1");
    assert!(
        seq[..first_dump].iter().all(|&p| p == 1 || p == 2),
        "{seq:?}"
    );
    assert_eq!(seq[first_dump + 1], 4, "{seq:?}");
    // Later cycles: the stepped rise ends in a dump at −a (8), followed by the hold (4).
    let eights = seq.windows(3).filter(|w| w == &[7, 8, 4]).count();
    assert!(eights >= 3, "7 → 8 → 4 only {eights} times: {seq:?}");
    for phase in 1..=8 {
        assert!(seq.contains(&phase), "phase {phase} never visited: {seq:?}");
    }
}

/// Regression: adhesion utilisation of the Bosch cycle on the paper's surface sequences (Figs.
/// 14–16, from 27.2 m/s, µ jumps as in `scenarios/paper`) on the test bench of `util.rs`: at
/// least 0.85 (the previous law: 0.80–0.90 on the real bench; its deep dumps and slow 5-bar steps
/// from the bottom of each dump left the pressure far below the lock level).
#[test]
fn bosch_reaches_the_utilisation_target_on_the_paper_sequences() {
    type Sequence = (&'static str, Box<dyn Fn(f64) -> Surface>);
    let cases: [Sequence; 4] = [
        ("dry", Box::new(|_| util::DRY)),
        (
            "fig14 dry -> wet @ 1.0 s",
            Box::new(|t| if t < 1.0 { util::DRY } else { util::WET }),
        ),
        (
            "fig15 wet -> snow @ 1.5 s",
            Box::new(|t| if t < 1.5 { util::WET } else { util::SNOW }),
        ),
        (
            "fig16 wet -> ice @ 1.0 s",
            Box::new(|t| if t < 1.0 { util::WET } else { util::ICE }),
        ),
    ];
    let mut c = bosch();
    let mut failures = Vec::new();
    for (name, surface) in cases {
        let r = run(&mut c, surface.as_ref(), 27.2);
        let lock = util::lock_time_s(&r, 3.0);
        let eps = util::utilisation(&r, 3.0, 0.0, 99.0);
        if lock > 0.0 || eps < 0.85 {
            failures.push(format!("{name}: lock {lock} s, utilisation {eps:.3}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
