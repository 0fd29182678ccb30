//! The UN ECE R13-H Annex 6 ABS tests on the absbench bench, adapted honestly to one wheel on a
//! belt: the suite ([`Suite`], a TOML file with the regulation's defaults), the procedures, the
//! verdicts and `r13h.json` ([`R13hReport`]).
//!
//! | test | paragraph | here |
//! |---|---|---|
//! | utilisation of adhesion ε = z_AL / k_M ≥ 0.75 | Annex 6 §5.1.1, §5.1.2; Appendix 2 | per surface |
//! | k: ABS off, constant pressures, from 50 km/h, z = 0.566 / t (40 → 20 km/h) | Appendix 2 §1.1 | [`k_series`] |
//! | z_AL: ABS on, full demand, from 55 km/h, z_AL = 0.849 / t_m (45 → 15 km/h, 3 runs) | Appendix 2 §1.2 | per controller |
//! | no lock under sudden full application, 40 km/h and 0.8·v_max ≤ 120 km/h | Annex 6 §5.2.1 | high- and low-adhesion surface |
//! | µ-jump high → low, no lock; k_H ≥ 0.5, k_H / k_L ≥ 2 | Annex 6 §5.2.2 | at a high and a low speed |
//! | µ-jump low → high, deceleration rises "within a reasonable time" | Annex 6 §5.2.3 | at about 50 km/h |
//! | split-µ | Annex 6 §5.3 | not applicable to one wheel (said in the report) |
//!
//! The regulation's text could not be consulted while this was written: the paragraph numbers
//! are those of R13-H Annex 6 as the authors remember them (R13 Annex 13 and EU 2015/68 carry the
//! same procedure under other numbers) and should be checked against the text before a report is
//! held against the regulation. The figures (50, 40, 20, 55, 45, 15 km/h, 0.566, 0.849, 0.75,
//! 0.8·v_max ≤ 120 km/h, k_H ≥ 0.5, k_H / k_L ≥ 2) are the annex's; the lock definition, the
//! series' pressures and the "reasonable time" are design choices, each stated where it is used.
//!
//! # Examples
//!
//! ```no_run
//! let suite = absbench_r13h::Suite::defaults()?;
//! let report = absbench_r13h::run_suite(&suite, None)?;
//! for c in &report.controllers {
//!     println!("{}: {}", c.controller, c.verdict.label());
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod procedures;
pub mod results;
pub mod suite;

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use absbench_control::ControllerKind;
use absbench_core::units::{BAR_TO_PA, G_MPS2, mps_to_kph};
use absbench_plant::Road;
use absbench_sim::{Channel, Trace, fmt_num};
use rayon::prelude::*;

use procedures::{
    constant_surface, cycling_before, find_lock, jump_distance, jump_surfaces, rise_time_s, run,
    scenario, time_between_s, valve_rise_time_s,
};
pub use results::*;
pub use suite::{Suite, SuiteError, SuiteProblem};

/// Why a suite could not be run (a result that fails a limit is a verdict, not one of these).
#[derive(Debug, thiserror::Error)]
pub enum R13hError {
    /// The µ-jump pair does not qualify (Annex 6 §5.2.2); the jumps are refused. The message names
    /// the suite file, the pair, both k, the ratio and the limits.
    #[error("{message}")]
    PairRefused {
        /// The whole message.
        message: String,
        /// k_H / k_L.
        ratio: f64,
    },
    /// The k series found no k on a surface.
    #[error("{suite}: k series on {surface}: {reason}")]
    NoK {
        /// The suite file.
        suite: String,
        /// The surface.
        surface: String,
        /// Why.
        reason: String,
    },
    /// Stopped from outside (SIGINT, SIGTERM).
    #[error("interrupted")]
    Interrupted,
}

/// The rows kept per run for the figures (at most).
const CURVE_POINTS: usize = 1500;

fn curve(label: String, trace: &Trace) -> RunCurve {
    let n = trace.len();
    let step = n.div_ceil(CURVE_POINTS).max(1);
    let pick = |c: Channel| -> Vec<f64> { trace.get(c).iter().step_by(step).copied().collect() };
    RunCurve {
        label,
        t_s: pick(Channel::Time),
        belt_kph: pick(Channel::BeltSpeed)
            .into_iter()
            .map(mps_to_kph)
            .collect(),
        wheel_kph: pick(Channel::WheelSpeed)
            .into_iter()
            .map(mps_to_kph)
            .collect(),
        slip: pick(Channel::Slip),
        pressure_bar: pick(Channel::PressureCaliper)
            .into_iter()
            .map(|p| p / BAR_TO_PA)
            .collect(),
    }
}

/// The pair check of Annex 6 §5.2.2, before the jumps run: k_H ≥ `min_k_high` and
/// k_H / k_L ≥ `min_ratio`.
///
/// # Errors
///
/// [`R13hError::PairRefused`] with the ratio, for a pair that does not qualify.
pub fn check_pair(suite: &Suite, k_high: f64, k_low: f64) -> Result<PairCheck, R13hError> {
    let m = &suite.mu_jump;
    let ratio = k_high / k_low;
    let ok = k_high >= m.min_k_high && ratio.is_finite() && ratio >= m.min_ratio;
    if !ok {
        return Err(R13hError::PairRefused {
            message: format!(
                "{}: mu_jump: the pair {} / {} does not qualify: k_H = {k_high:.3}, k_L = {k_low:.3}, \
                 k_H / k_L = {ratio:.2} (the annex asks k_H >= {} and k_H / k_L >= {})",
                suite.path.display(),
                m.high.name(),
                m.low.name(),
                fmt_num(m.min_k_high),
                fmt_num(m.min_ratio)
            ),
            ratio,
        });
    }
    Ok(PairCheck {
        high: m.high.name().to_owned(),
        low: m.low.name().to_owned(),
        k_high,
        k_low,
        ratio,
        min_k_high: m.min_k_high,
        min_ratio: m.min_ratio,
    })
}

/// One run of the k series at `pressure_pa`: ABS off (`none`), constant pressure, from 50 km/h.
fn k_point(suite: &Suite, road: Road, pressure_pa: f64) -> KPoint {
    let a = &suite.adhesion;
    let (from, to) = a.k_window_mps;
    let s = scenario(
        suite,
        ControllerKind::None,
        constant_surface(road),
        a.k_initial_speed_mps,
        pressure_pa,
        to - 0.5,
        suite.seed,
    );
    let (t_s, locked) = match run(&s) {
        Ok(tr) => {
            let lock = find_lock(&tr, suite.lock.lock_slip, to, 0.0);
            (time_between_s(&tr, from, to), lock.at_s.is_some())
        }
        Err(_) => (None, false),
    };
    KPoint {
        pressure_bar: pressure_pa / BAR_TO_PA,
        t_s,
        z: t_s.map(|t| a.k_constant / t),
        locked,
    }
}

/// The k procedure on `road` (Appendix 2 §1.1), single-wheel adaptation: ABS off, a series of
/// increasing constant brake pressures, each run from 50 km/h; t from 40 to 20 km/h; t_min the
/// fastest run without lock above 20 km/h (lock below 20 km/h is allowed); t_m the mean of the
/// times within [t_min, 1.05·t_min]; k = 0.566 / t_m. No axle-load transfer and no second axle:
/// k_M = k. The bench has no rolling-resistance term, so the formula's rolling-resistance term is
/// zero.
///
/// The series (a design choice): `k_steps_per_level` even pressures over (0, p_max], then
/// `k_levels − 1` more levels, each as many pressures across the bracket around the previous
/// level's fastest run. The runs of a level go in parallel.
///
/// # Errors
///
/// A message if no run of the series passed from 40 to 20 km/h without lock.
pub fn k_series(suite: &Suite, road: Road) -> Result<SurfaceK, String> {
    let a = &suite.adhesion;
    let pmax = suite.base.bench.max_pressure_pa;
    let (mut lo, mut hi) = (0.0, pmax);
    let mut series: Vec<KPoint> = Vec::new();
    for _ in 0..a.k_levels {
        let n = a.k_steps_per_level;
        let pressures: Vec<f64> = (1..=n)
            .map(|i| lo + (hi - lo) * i as f64 / n as f64)
            .filter(|p| {
                !series
                    .iter()
                    .any(|q| (q.pressure_bar * BAR_TO_PA - p).abs() < 1.0)
            })
            .collect();
        let level: Vec<KPoint> = pressures
            .par_iter()
            .map(|&p| k_point(suite, road, p))
            .collect();
        series.extend(level);
        series.sort_by(|x, y| x.pressure_bar.total_cmp(&y.pressure_bar));
        let best = series
            .iter()
            .enumerate()
            .filter(|(_, q)| !q.locked)
            .filter_map(|(i, q)| q.t_s.map(|t| (i, t)))
            .min_by(|x, y| x.1.total_cmp(&y.1));
        match best {
            Some((i, _)) => {
                lo = if i == 0 {
                    0.0
                } else {
                    series[i - 1].pressure_bar * BAR_TO_PA
                };
                hi = series
                    .get(i + 1)
                    .map_or(pmax, |q| q.pressure_bar * BAR_TO_PA);
            }
            // Every run locked (a surface whose peak needs less than the series' first
            // pressure): refine below the lowest pressure that locked.
            None => {
                lo = 0.0;
                hi = series.first().map_or(pmax, |q| q.pressure_bar * BAR_TO_PA);
            }
        }
    }
    let times: Vec<f64> = series
        .iter()
        .filter(|q| !q.locked)
        .filter_map(|q| q.t_s)
        .collect();
    let t_min = times.iter().copied().fold(f64::INFINITY, f64::min);
    if !t_min.is_finite() {
        return Err(format!(
            "no pressure of the series brought the belt from {} to {} km/h without wheel lock",
            fmt_num(mps_to_kph(a.k_window_mps.0)),
            fmt_num(mps_to_kph(a.k_window_mps.1))
        ));
    }
    let band: Vec<f64> = times
        .iter()
        .copied()
        .filter(|&t| t <= (1.0 + a.k_band) * t_min)
        .collect();
    let t_m = band.iter().sum::<f64>() / band.len() as f64;
    let k = a.k_constant / t_m;
    let (_, mu_peak) = road.burckhardt().peak();
    let k_error = (k - mu_peak) / mu_peak;
    let k_agrees = k_error.abs() <= a.k_check_tolerance;
    let k_note = (!k_agrees).then(|| {
        format!(
            "k is {:.1} % {} µ*: the series' pressures bracket the peak only to their step, and the \
             times averaged within the band include runs below the peak",
            100.0 * k_error.abs(),
            if k_error < 0.0 { "below" } else { "above" }
        )
    });
    let class = if k >= a.high_min_k {
        AdhesionClass::High
    } else if k <= a.low_max_k {
        AdhesionClass::Low
    } else {
        AdhesionClass::Intermediate
    };
    Ok(SurfaceK {
        surface: road.name().to_owned(),
        class,
        k,
        t_min_s: t_min,
        t_m_s: t_m,
        runs_averaged: band.len(),
        mu_peak,
        k_error,
        k_agrees,
        k_note,
        series,
    })
}

/// One controller test to run.
#[derive(Debug, Clone, Copy)]
enum Job {
    Adhesion(usize),
    Lock(usize, f64),
    HighToLow(usize),
    LowToHigh,
}

fn kph(v: f64) -> String {
    format!("{:.0}", mps_to_kph(v))
}

fn blank(id: String, test: &str, paragraph: &str, surface: String, v0: f64) -> TestResult {
    TestResult {
        id,
        test: test.to_owned(),
        paragraph: paragraph.to_owned(),
        surface,
        initial_speed_kph: mps_to_kph(v0),
        measured: None,
        limit: 0.0,
        pass_if: ">=",
        unit: "",
        verdict: Verdict::NotRun,
        required: true,
        detail: String::new(),
        zal: None,
        lock: None,
        jump: None,
        curves: Vec::new(),
    }
}

fn required(class: AdhesionClass) -> bool {
    class != AdhesionClass::Intermediate
}

struct Ctx<'a> {
    suite: &'a Suite,
    ks: &'a [SurfaceK],
    k_high: f64,
    k_low: f64,
}

impl Ctx<'_> {
    fn surface_k(&self, i: usize) -> &SurfaceK {
        &self.ks[i]
    }

    fn adhesion(&self, kind: ControllerKind, i: usize) -> TestResult {
        let s = self.suite;
        let a = &s.adhesion;
        let road = s.surfaces[i];
        let sk = self.surface_k(i);
        let mut r = blank(
            format!("adhesion/{}", road.name()),
            "utilisation of adhesion ε = z_AL / k_M",
            "R13-H Annex 6 §5.1.1–5.1.2; Appendix 2 §1",
            road.name().to_owned(),
            a.zal_initial_speed_mps,
        );
        r.limit = a.min_epsilon;
        r.required = required(sk.class);
        let mut times = Vec::with_capacity(a.zal_runs);
        for run_i in 0..a.zal_runs {
            let sc = scenario(
                s,
                kind,
                constant_surface(road),
                a.zal_initial_speed_mps,
                s.base.bench.max_pressure_pa,
                a.zal_window_mps.1 - 0.5,
                s.seed + run_i as u64,
            );
            match run(&sc) {
                Ok(tr) => {
                    if run_i == 0 {
                        r.curves
                            .push(curve(format!("{} z_AL run 1", kind.name()), &tr));
                    }
                    match time_between_s(&tr, a.zal_window_mps.0, a.zal_window_mps.1) {
                        Some(t) => times.push(t),
                        None => {
                            r.detail = format!(
                                "run {} did not pass from {} to {} km/h",
                                run_i + 1,
                                kph(a.zal_window_mps.0),
                                kph(a.zal_window_mps.1)
                            );
                            return r;
                        }
                    }
                }
                Err(e) => {
                    r.detail = e;
                    return r;
                }
            }
        }
        let t_m = times.iter().sum::<f64>() / times.len() as f64;
        let z_al = a.zal_constant / t_m;
        let eps = z_al / sk.k;
        r.measured = Some(eps);
        r.verdict = if eps >= a.min_epsilon {
            Verdict::Pass
        } else {
            Verdict::Fail
        };
        r.detail = format!(
            "z_AL = {z_al:.3} (t_m = {t_m:.3} s over {} runs), k_M = {:.3}, ε = {eps:.3}",
            times.len(),
            sk.k
        );
        r.zal = Some(ZalData {
            t_s: times,
            t_m_s: t_m,
            z_al,
            k_m: sk.k,
        });
        r
    }

    fn lock_verdict(&self, r: &mut TestResult, trace: &Trace) {
        let l = &self.suite.lock;
        let f = find_lock(trace, l.lock_slip, l.lock_min_speed_mps, 0.0);
        r.measured = Some(f.longest_s);
        r.limit = l.lock_duration_s;
        r.pass_if = "<=";
        r.unit = "s";
        r.verdict = if f.longest_s <= l.lock_duration_s {
            Verdict::Pass
        } else {
            Verdict::Fail
        };
        r.detail = match (f.at_s, f.at_speed_kph) {
            (Some(t), Some(v)) => format!(
                "longest slip ≥ {} above {} km/h: {:.3} s from t = {t:.2} s at {v:.0} km/h; max slip {:.2}",
                fmt_num(l.lock_slip),
                kph(l.lock_min_speed_mps),
                f.longest_s,
                f.max_slip
            ),
            _ => format!(
                "no slip ≥ {} above {} km/h; max slip {:.2}",
                fmt_num(l.lock_slip),
                kph(l.lock_min_speed_mps),
                f.max_slip
            ),
        };
        r.lock = Some(f);
    }

    fn lock(&self, kind: ControllerKind, i: usize, v0: f64) -> TestResult {
        let s = self.suite;
        let road = s.surfaces[i];
        let mut r = blank(
            format!("lock/{}/{}kph", road.name(), kph(v0)),
            "no wheel lock under sudden full application",
            "R13-H Annex 6 §5.2.1",
            road.name().to_owned(),
            v0,
        );
        r.required = required(self.surface_k(i).class);
        let sc = scenario(
            s,
            kind,
            constant_surface(road),
            v0,
            s.base.bench.max_pressure_pa,
            s.lock.lock_min_speed_mps * 0.95,
            s.seed,
        );
        match run(&sc) {
            Ok(tr) => {
                self.lock_verdict(&mut r, &tr);
                r.curves
                    .push(curve(format!("{} from {} km/h", kind.name(), kph(v0)), &tr));
            }
            Err(e) => r.detail = e,
        }
        r
    }

    /// A jump run: the pre-run places the jump, the run crosses it. Returns the trace and its data.
    fn jump_run(
        &self,
        kind: ControllerKind,
        first: Road,
        second: Road,
        j: &suite::JumpSpec,
    ) -> Result<(Trace, JumpData), String> {
        let s = self.suite;
        let at_m = jump_distance(s, kind, first, j, s.seed)?;
        let sc = scenario(
            s,
            kind,
            jump_surfaces(first, second, at_m),
            j.start_speed_mps,
            s.base.bench.max_pressure_pa,
            s.lock.lock_min_speed_mps * 0.95,
            s.seed,
        );
        let tr = run(&sc)?;
        let d = tr.get(Channel::BeltDistance);
        let t = tr.get(Channel::Time);
        let jump_at_s = d.iter().position(|&x| x >= at_m).map(|k| t[k]);
        let cycling = jump_at_s.is_some_and(|tj| cycling_before(&tr, tj, 0.5));
        let data = JumpData {
            from: first.name().to_owned(),
            to: second.name().to_owned(),
            start_kph: mps_to_kph(j.start_speed_mps),
            jump_kph: mps_to_kph(j.jump_speed_mps),
            jump_at_m: at_m,
            jump_at_s,
            cycling_before_jump: cycling,
            rise_time_s: None,
            reasonable_time_s: None,
            target_decel_mps2: None,
        };
        Ok((tr, data))
    }

    fn high_to_low(&self, kind: ControllerKind, n: usize) -> TestResult {
        let s = self.suite;
        let m = &s.mu_jump;
        let j = m.high_to_low[n];
        let mut r = blank(
            format!("mu-jump/high-to-low/{}kph", kph(j.jump_speed_mps)),
            "µ-jump high → low: no wheel lock",
            "R13-H Annex 6 §5.2.2",
            format!("{}→{}", m.high.name(), m.low.name()),
            j.start_speed_mps,
        );
        match self.jump_run(kind, m.high, m.low, &j) {
            Ok((tr, data)) => {
                self.lock_verdict(&mut r, &tr);
                r.detail = format!(
                    "jump at {} km/h ({:.1} m){}; {}",
                    kph(j.jump_speed_mps),
                    data.jump_at_m,
                    if data.cycling_before_jump {
                        ", ABS cycling on k_H"
                    } else {
                        ", ABS not cycling on k_H when the jump came"
                    },
                    r.detail
                );
                r.curves.push(curve(
                    format!("{} jump at {} km/h", kind.name(), kph(j.jump_speed_mps)),
                    &tr,
                ));
                r.jump = Some(data);
            }
            Err(e) => r.detail = e,
        }
        r
    }

    /// The "reasonable time" of §5.2.3: `valve_time_factor` times the valve's rise time for the
    /// pressure step from the low surface's peak to the high one's (dead time + ramp at the rise
    /// rate + 3 τ), and never below one control period per factor.
    fn reasonable_time_s(&self) -> f64 {
        let s = self.suite;
        let b = &s.base.bench;
        let delta_pa = (self.k_high - self.k_low) * b.normal_load_n * b.rolling_radius_m
            / b.brake_gain_nm_per_pa;
        let valve = valve_rise_time_s(&s.base.brake, delta_pa).max(s.base.control_period_s);
        s.mu_jump.valve_time_factor * valve
    }

    fn low_to_high(&self, kind: ControllerKind) -> TestResult {
        let s = self.suite;
        let m = &s.mu_jump;
        let j = m.low_to_high;
        let mut r = blank(
            format!("mu-jump/low-to-high/{}kph", kph(j.jump_speed_mps)),
            "µ-jump low → high: the deceleration rises to the high surface's value within a reasonable time",
            "R13-H Annex 6 §5.2.3",
            format!("{}→{}", m.low.name(), m.high.name()),
            j.start_speed_mps,
        );
        let reasonable = self.reasonable_time_s();
        let target = m.rise_fraction * self.k_high * G_MPS2;
        r.limit = reasonable;
        r.pass_if = "<=";
        r.unit = "s";
        match self.jump_run(kind, m.low, m.high, &j) {
            Ok((tr, mut data)) => {
                let rise = data
                    .jump_at_s
                    .and_then(|tj| rise_time_s(&tr, m.decel_window_s, tj, target));
                data.rise_time_s = rise;
                data.reasonable_time_s = Some(reasonable);
                data.target_decel_mps2 = Some(target);
                r.measured = rise;
                r.verdict = match rise {
                    Some(t) if t <= reasonable => Verdict::Pass,
                    _ => Verdict::Fail,
                };
                r.detail = match rise {
                    Some(t) => format!(
                        "deceleration reached {target:.2} m/s² ({} · k_H · g) {t:.3} s after the jump at {} km/h; reasonable time {reasonable:.3} s",
                        fmt_num(m.rise_fraction),
                        kph(j.jump_speed_mps)
                    ),
                    None => format!(
                        "deceleration never reached {target:.2} m/s² ({} · k_H · g) after the jump at {} km/h; reasonable time {reasonable:.3} s",
                        fmt_num(m.rise_fraction),
                        kph(j.jump_speed_mps)
                    ),
                };
                r.curves.push(curve(
                    format!("{} jump at {} km/h", kind.name(), kph(j.jump_speed_mps)),
                    &tr,
                ));
                r.jump = Some(data);
            }
            Err(e) => r.detail = e,
        }
        r
    }

    fn job(&self, kind: ControllerKind, job: Job) -> TestResult {
        match job {
            Job::Adhesion(i) => self.adhesion(kind, i),
            Job::Lock(i, v0) => self.lock(kind, i, v0),
            Job::HighToLow(n) => self.high_to_low(kind, n),
            Job::LowToHigh => self.low_to_high(kind),
        }
    }
}

/// The jobs of one controller, in report order.
fn jobs(suite: &Suite) -> Vec<Job> {
    let mut out = Vec::new();
    for i in 0..suite.surfaces.len() {
        out.push(Job::Adhesion(i));
    }
    for i in 0..suite.surfaces.len() {
        out.push(Job::Lock(i, suite.lock.low_speed_mps));
        out.push(Job::Lock(i, suite.lock_high_speed_mps()));
    }
    for n in 0..suite.mu_jump.high_to_low.len() {
        out.push(Job::HighToLow(n));
    }
    out.push(Job::LowToHigh);
    out
}

/// Why split-µ is not run.
pub const SPLIT_MU_NOTE: &str = "Split-µ (R13-H Annex 6 §5.3) does not apply to one wheel on a belt: \
     it asks for the two sides of a vehicle on surfaces of different adhesion, and the bench has one wheel.";

/// Runs the whole suite: the k series of every surface (and of the µ-jump pair), the pair check,
/// then every test of every controller, all in parallel (rayon). `stop`, when set, skips the
/// tests not yet started.
///
/// # Errors
///
/// [`R13hError::NoK`], [`R13hError::PairRefused`] before any controller runs, or
/// [`R13hError::Interrupted`].
pub fn run_suite(suite: &Suite, stop: Option<&AtomicBool>) -> Result<R13hReport, R13hError> {
    let started = Instant::now();
    let stopped = || stop.is_some_and(|f| f.load(Ordering::Relaxed));
    let mut roads = suite.surfaces.clone();
    for r in [suite.mu_jump.high, suite.mu_jump.low] {
        if !roads.contains(&r) {
            roads.push(r);
        }
    }
    let ks: Vec<SurfaceK> = roads
        .par_iter()
        .map(|&r| {
            k_series(suite, r).map_err(|reason| R13hError::NoK {
                suite: suite.path.display().to_string(),
                surface: r.name().to_owned(),
                reason,
            })
        })
        .collect::<Result<_, _>>()?;
    if stopped() {
        return Err(R13hError::Interrupted);
    }
    let k_of = |r: Road| ks[roads.iter().position(|&x| x == r).unwrap_or(0)].k;
    let pair = check_pair(suite, k_of(suite.mu_jump.high), k_of(suite.mu_jump.low))?;
    let ctx = Ctx {
        suite,
        ks: &ks,
        k_high: pair.k_high,
        k_low: pair.k_low,
    };
    let jobs = jobs(suite);
    let all: Vec<(ControllerKind, Job)> = suite
        .controllers
        .iter()
        .flat_map(|&k| jobs.iter().map(move |&j| (k, j)))
        .collect();
    let results: Vec<Option<TestResult>> = all
        .par_iter()
        .map(|&(k, j)| (!stopped()).then(|| ctx.job(k, j)))
        .collect();
    if stopped() {
        return Err(R13hError::Interrupted);
    }
    let mut results = results.into_iter().flatten();
    let controllers = suite
        .controllers
        .iter()
        .map(|k| {
            let tests: Vec<TestResult> = results.by_ref().take(jobs.len()).collect();
            let req = || tests.iter().filter(|t| t.required);
            let passed = req().filter(|t| t.verdict == Verdict::Pass).count();
            let failed = req().filter(|t| t.verdict == Verdict::Fail).count();
            let not_run = req().filter(|t| t.verdict == Verdict::NotRun).count();
            ControllerResult {
                controller: k.name().to_owned(),
                verdict: if failed + not_run == 0 {
                    Verdict::Pass
                } else {
                    Verdict::Fail
                },
                passed,
                failed,
                not_run,
                tests,
            }
        })
        .collect();
    let surfaces = ks[..suite.surfaces.len()].to_vec();
    Ok(R13hReport {
        schema_version: SCHEMA_VERSION,
        suite: suite.path.display().to_string(),
        absbench_version: env!("CARGO_PKG_VERSION"),
        bench: BenchInfo {
            max_belt_speed_kph: suite.base.bench.limits.max_belt_speed_kph(),
            lock_high_speed_kph: mps_to_kph(suite.lock_high_speed_mps()),
            rolling_resistance: "zero: the bench has no rolling-resistance term (the belt is \
                                 braked only by the tyre force)"
                .to_owned(),
            k_m: "k_M = k: one wheel, no second axle and no axle-load transfer".to_owned(),
        },
        surfaces,
        mu_jump_pair: pair,
        controllers,
        split_mu: SPLIT_MU_NOTE.to_owned(),
        elapsed_s: started.elapsed().as_secs_f64(),
    })
}
