//! `bosch`: the Bosch ABS control cycle (phases 1–8 on the wheel-deceleration thresholds −a, +a,
//! +A and the slip threshold λ1), as described in the Bosch Automotive Handbook ("Antilock
//! braking system (ABS)", control cycle on a high-µ road) and in Burckhardt, *Fahrwerktechnik:
//! Radschlupf-Regelsysteme* (Vogel, 1993).

use absbench_core::{BrakeCommand, Controller, Measurement, Signals, units::BAR_TO_PA};

use super::modulating;
use crate::error::{ControlError, check_positive, check_range};
use crate::estimate::ObserverParams;
use crate::front_end::FrontEnd;
use crate::model::BenchModel;

/// Parameters of [`Bosch`]. Thresholds are on the wheel's circumferential acceleration ω̇·re,
/// computed from the measured ω. The books give the structure of the cycle, not its numbers:
/// every threshold, step size and interval here is a design choice for this bench (each default
/// is documented here and in the README, with the reason), not Bosch's production calibration.
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoschParams {
    /// The controller's model of the bench.
    #[cfg_attr(feature = "serde", serde(skip))]
    pub model: BenchModel,
    /// Nominal sample time, s (fallback for an invalid `dt_s`). Default 0.01 s.
    #[cfg_attr(feature = "serde", serde(skip))]
    pub sample_time_s: f64,
    /// The speed estimator used for the slip threshold (the paper's chain).
    pub estimator: ObserverParams,
    /// Deceleration threshold `a` (the −a switch), m/s², > 0. Default 25 m/s²: well above the
    /// largest belt deceleration µ*·g ≈ 11.5 m/s², since on this bench (re·KB/Iw = 3.5 m/s² per
    /// bar) every re-application step decelerates a stable wheel by a further 5–10 m/s² (15 m/s²
    /// tripped at every step, and phase 8 then dumped far below the peak: ε 0.77 on Fig. 14).
    pub decel_threshold_mps2: f64,
    /// Acceleration threshold `+a`, m/s², > 0. Default 5 m/s² (reached even on ice, where the
    /// wheel can re-accelerate at up to ≈ 10 m/s²; on dry asphalt it means the pressure is
    /// ≈ 1.5 bar below what the friction balances).
    pub accel_threshold_mps2: f64,
    /// High acceleration threshold `+A`, m/s² (≥ `+a`). Default 40 m/s² (≈ 11 bar below the
    /// balance pressure: the dump went too deep, build fast).
    pub high_accel_threshold_mps2: f64,
    /// Slip threshold λ1 that starts a dump once −a has been passed (and in every phase but the
    /// dump's own: a wheel beyond λ1 is dumped), in [0, 1]. Default 0.15 (just below the peak of
    /// dry asphalt, 0.17; past the flat peaks of wet asphalt and snow, where µ(0.15) ≥ 0.97 µ*).
    pub slip_threshold: f64,
    /// Pressure build rate of phase 5 (+A), Pa/s, > 0. Default 1500 bar/s.
    #[cfg_attr(
        feature = "serde",
        serde(rename = "build_rate_bar_per_s", with = "crate::serde_units::bar")
    )]
    pub build_rate_pa_per_s: f64,
    /// Smallest dump of a runaway, as a rate, Pa/s, > 0: while ŝ > `runaway_slip` a dump pulse
    /// (phases 3 and 8) lowers the command by at least this × the sample time. Default 1500 bar/s
    /// (15 bar per 10-ms sample: a wheel that jumped from dry asphalt to ice must lose ≈ 65 bar
    /// fast). Not applied below `runaway_slip`: on snow (P_lock ≈ 20 bar) 15-bar pulses dumped to
    /// zero and the wheel spun up to zero slip every cycle.
    #[cfg_attr(
        feature = "serde",
        serde(rename = "dump_rate_bar_per_s", with = "crate::serde_units::bar")
    )]
    pub dump_rate_pa_per_s: f64,
    /// Phase 7: largest re-application step, Pa, > 0. Default 5 bar.
    #[cfg_attr(
        feature = "serde",
        serde(rename = "step_bar", with = "crate::serde_units::bar")
    )]
    pub step_pa: f64,
    /// Phase 7: samples between steps (≥ 1; the pressure holds in between). Default 2 (a step
    /// every 20 ms).
    pub step_interval_samples: u32,
    /// Below this estimated belt speed the driver's demand passes straight through, m/s.
    /// Default 3 m/s.
    pub cutout_speed_mps: f64,
    /// Low-µ adaptation: a re-application step is at most this fraction of the lock pressure
    /// learned at the last dump (the pressure held when the wheel ran past λ1), so that on ice
    /// (lock ≈ 3 bar) a step is a fraction of a bar, not 5 bar. 1 = steps of `step_pa` only.
    /// Default 0.1.
    pub step_lock_fraction: f64,
    /// Above the learned lock pressure, stepped re-application slows down by this factor (more
    /// samples between steps): the wheel went unstable there last cycle. The steps go on (µ may
    /// have risen). Default 4.
    pub above_lock_slowdown: u32,
    /// The learned lock pressure is forgotten after this long without a dump, s (the surface may
    /// have changed: after a jump from ice to asphalt, steps of a tenth of the ice lock pressure
    /// would take seconds to reach the new level). Default 0.3 s (a cycle on snow takes
    /// 0.2–0.3 s: with 0.15 s the level was forgotten within each cycle and the 5-bar steps came
    /// back, ε 0.87 on Fig. 14 instead of 0.90; 0.5 s: 0.87 on Figs. 15 and 16).
    pub lock_memory_s: f64,
    /// Slip-rate cap ṡ_max, 1/s (0 = off): the command never exceeds
    /// `P̂_hold + ṡ_max·Iw·v̂/(re·KB)` (the paper controller's guard, see the module docs).
    /// Default 7 /s.
    pub slip_rate_limit_per_s: f64,
    /// Decay of the cap's µ̂ peak-hold, 1/s. Default 0.5 /s.
    pub cap_mu_decay_per_s: f64,
    /// The cap's µ̂ peak-hold is released to µ̂ while ŝ exceeds this (the wheel runs away: the
    /// surface may have changed). 1 = never. Default 0.2 (0.3 left 0.1–0.2 s more lock after
    /// jumps to ice at 15–28 m/s: the dump at `dump_rate_pa_per_s` is slower than the wheel).
    pub cap_release_slip: f64,
    /// The cap engages once ŝ has exceeded this (before, the first application in the linear
    /// zone is not capped: there µ̂ reads only the friction in use, and the cap would ramp the
    /// pressure up by its allowance per sample, slowly at low speed). 0 = from the start, the
    /// default: 0.08 raises the utilisation at 5–7 m/s by 0.1–0.3 but lets the first application
    /// lock the wheel on snow and ice below 25 m/s (0.05–0.47 s on the real bench).
    pub cap_engage_slip: f64,
    /// Wheel acceleration: mean of the last `accel_filter_samples` raw differences
    /// (ω_k − ω_k−1)/tm, plus one more sample per `accel_filter_speed_mps` of v̂; in
    /// [1, 8]. Default 1 (no filter at low speed: each sample of delay
    /// lets the wheel run further past the peak).
    pub accel_filter_samples: u32,
    /// See `accel_filter_samples`, m/s, ≥ 0 (0 = a fixed length). Default 20 m/s (2 samples from
    /// 20 m/s, 3 from 40 m/s): the period-timing jitter of the notched disc puts noise ∝ ω² on the
    /// acceleration (≈ ±14 m/s² RMS at 27 m/s, ±45 m/s² at 45 m/s), which at 45–55 m/s tripped
    /// −a every few samples (without it ε was 0.35–0.43 from 45–55 m/s on dry asphalt, concrete
    /// and cobblestone; with it 0.66–0.80).
    pub accel_filter_speed_mps: f64,
    /// Phases 3 and 8: one dump pulse lowers the command by this fraction of P_lock (the pressure
    /// held when the dump began), in (0, 1]. Default 0.25 (dry asphalt: ≈ 18 bar; 0.2 raised ε
    /// on Fig. 13 but locked 16 of the 294 matrix runs instead of 7).
    pub dump_step_fraction: f64,
    /// Phases 3 and 8: samples from one dump pulse to the next while ŝ ≤ `runaway_slip` (≥ 1; the
    /// command holds in between). Default 3: the valve's 10-ms dead time + 20-ms lag and one
    /// sample of sensing pass before a pulse shows in the wheel's acceleration (with 2 the
    /// second pulse came before the first was seen: ε 0.86–0.90 on the paper tests and 11 of
    /// the 294 matrix runs locked, instead of 7).
    pub dump_interval_samples: u32,
    /// Phases 3 and 8: above this ŝ the wheel is running away (e.g. after a jump to lower µ) and
    /// a dump pulse is given every sample, in [0, 1]. Default 0.25 (0.2: 4 of the 294 matrix
    /// runs locked instead of 7, but ε fell to 0.87 on Fig. 14 and to 0.84 on wet → snow on the
    /// test bench of the integration tests; 0.3: the same 7, 0.4: 14 locked).
    pub runaway_slip: f64,
    /// Phase 4: if +a is not reached within this time while ŝ ≤ λ1, the stepped rise (7)
    /// begins, s, > 0. Default 0.05 s (the dump was just deep enough: the wheel is stable;
    /// 0.1 s cost 0.02 of ε on Fig. 13).
    pub hold_timeout_s: f64,
    /// Phase 7: its first pulse raises the command to at least this fraction of P_lock, in
    /// [0, 1] (0 = off). Default 0.9 (a design choice standing in for the book's adaptive
    /// pulse trains, which start the re-application from what the last cycle learned): with 0,
    /// ε on the paper tests fell to 0.83–0.89 and Fig. 16 locked 0.07 s; with 0.85 it was
    /// 0.88–0.91, but 12 of the 294 matrix runs locked instead of 7).
    pub reapply_fraction: f64,
}

impl Default for BoschParams {
    fn default() -> Self {
        Self {
            model: BenchModel::default(),
            sample_time_s: 0.01,
            estimator: ObserverParams::default(),
            decel_threshold_mps2: 25.0,
            accel_threshold_mps2: 5.0,
            high_accel_threshold_mps2: 40.0,
            slip_threshold: 0.15,
            build_rate_pa_per_s: 1500.0 * BAR_TO_PA,
            dump_rate_pa_per_s: 1500.0 * BAR_TO_PA,
            step_pa: 5.0 * BAR_TO_PA,
            step_interval_samples: 2,
            cutout_speed_mps: 3.0,
            step_lock_fraction: 0.1,
            above_lock_slowdown: 4,
            lock_memory_s: 0.3,
            slip_rate_limit_per_s: 7.0,
            cap_mu_decay_per_s: 0.5,
            cap_release_slip: 0.2,
            cap_engage_slip: 0.0,
            accel_filter_samples: 1,
            accel_filter_speed_mps: 20.0,
            dump_step_fraction: 0.25,
            dump_interval_samples: 3,
            runaway_slip: 0.25,
            hold_timeout_s: 0.05,
            reapply_fraction: 0.9,
        }
    }
}

impl BoschParams {
    /// Samples in the wheel-acceleration mean at the estimated speed `v_mps`
    /// (`accel_filter_samples` + ⌊v/`accel_filter_speed_mps`⌋, at most 8).
    fn accel_filter_len(&self, v_mps: f64) -> usize {
        let extra = if self.accel_filter_speed_mps > 0.0 && v_mps.is_finite() {
            (v_mps.max(0.0) / self.accel_filter_speed_mps).floor()
        } else {
            0.0
        };
        ((f64::from(self.accel_filter_samples) + extra) as usize)
            .min(MAX_ACCEL_FILTER_SAMPLES as usize)
    }

    /// Checks every field.
    ///
    /// # Errors
    ///
    /// [`ControlError::InvalidParam`] naming the first bad field.
    pub fn validate(&self) -> Result<(), ControlError> {
        const C: &str = "bosch";
        self.model.validate()?;
        self.estimator.validate()?;
        check_range(
            C,
            "sample_time_s",
            self.sample_time_s,
            1e-6,
            1.0,
            "must be in [1e-6, 1] s",
        )?;
        check_positive(C, "decel_threshold_mps2", self.decel_threshold_mps2)?;
        check_positive(C, "accel_threshold_mps2", self.accel_threshold_mps2)?;
        check_range(
            C,
            "high_accel_threshold_mps2",
            self.high_accel_threshold_mps2,
            self.accel_threshold_mps2,
            f64::MAX,
            "must be finite and >= accel_threshold_mps2",
        )?;
        check_range(
            C,
            "slip_threshold",
            self.slip_threshold,
            0.0,
            1.0,
            "must be in [0, 1]",
        )?;
        check_positive(C, "build_rate_pa_per_s", self.build_rate_pa_per_s)?;
        check_positive(C, "dump_rate_pa_per_s", self.dump_rate_pa_per_s)?;
        check_positive(C, "step_pa", self.step_pa)?;
        if self.step_interval_samples == 0 {
            return Err(ControlError::InvalidParam {
                controller: C,
                field: "step_interval_samples",
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        crate::error::check_speed(C, "cutout_speed_mps", self.cutout_speed_mps)?;
        check_range(
            C,
            "step_lock_fraction",
            self.step_lock_fraction,
            1e-6,
            1.0,
            "must be in [1e-6, 1]",
        )?;
        if self.above_lock_slowdown == 0 {
            return Err(ControlError::InvalidParam {
                controller: C,
                field: "above_lock_slowdown",
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        check_positive(C, "lock_memory_s", self.lock_memory_s)?;
        if !(1..=MAX_ACCEL_FILTER_SAMPLES).contains(&self.accel_filter_samples) {
            return Err(ControlError::InvalidParam {
                controller: C,
                field: "accel_filter_samples",
                value: f64::from(self.accel_filter_samples),
                reason: "must be in [1, 8]",
            });
        }
        crate::error::check_speed(C, "accel_filter_speed_mps", self.accel_filter_speed_mps)?;
        check_range(
            C,
            "dump_step_fraction",
            self.dump_step_fraction,
            f64::MIN_POSITIVE,
            1.0,
            "must be in (0, 1]",
        )?;
        if self.dump_interval_samples == 0 {
            return Err(ControlError::InvalidParam {
                controller: C,
                field: "dump_interval_samples",
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        check_range(
            C,
            "runaway_slip",
            self.runaway_slip,
            0.0,
            1.0,
            "must be in [0, 1]",
        )?;
        check_positive(C, "hold_timeout_s", self.hold_timeout_s)?;
        check_range(
            C,
            "reapply_fraction",
            self.reapply_fraction,
            0.0,
            1.0,
            "must be in [0, 1]",
        )?;
        self.cap_settings().validate(C)?;
        Ok(())
    }
}

/// The phases of the Bosch cycle, numbered as in the Bosch Automotive Handbook's high-µ control
/// cycle (phases 1–8).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BoschPhase {
    /// 1: pressure build (the driver's demand passes, bounded by the slip-rate cap).
    #[default]
    Build,
    /// 2: −a passed: pressure held until the slip threshold λ1 is crossed.
    HoldDecel,
    /// 3: λ1 crossed: pressure dump until the deceleration is back above −a.
    Dump,
    /// 4: pressure held while the wheel re-accelerates (past +a).
    HoldAccel,
    /// 5: +A exceeded: pressure build while the acceleration stays above +A.
    BuildHigh,
    /// 6: below +A again: pressure held while the acceleration stays above +a.
    HoldHigh,
    /// 7: below +a: stepped (pulsed) pressure rise until −a is passed again.
    Stepped,
    /// 8: −a passed during the stepped rise: pressure dump at once, without waiting for λ1.
    DumpDirect,
}

impl BoschPhase {
    /// The phase number 1–8.
    #[must_use]
    pub fn number(self) -> u8 {
        match self {
            Self::Build => 1,
            Self::HoldDecel => 2,
            Self::Dump => 3,
            Self::HoldAccel => 4,
            Self::BuildHigh => 5,
            Self::HoldHigh => 6,
            Self::Stepped => 7,
            Self::DumpDirect => 8,
        }
    }

    fn dumping(self) -> bool {
        matches!(self, Self::Dump | Self::DumpDirect)
    }
}

/// Largest [`BoschParams::accel_filter_samples`].
const MAX_ACCEL_FILTER_SAMPLES: u32 = 8;

/// Moving mean of the last n wheel-acceleration samples (fixed storage, no allocation).
#[derive(Debug, Clone, Copy, PartialEq)]
struct AccelFilter {
    buf: [f64; MAX_ACCEL_FILTER_SAMPLES as usize],
    len: usize,
    next: usize,
}

impl AccelFilter {
    const fn new() -> Self {
        Self {
            buf: [0.0; MAX_ACCEL_FILTER_SAMPLES as usize],
            len: 0,
            next: 0,
        }
    }

    /// Adds a sample (`NaN` empties the window) and returns the mean of the last `n` samples
    /// (fewer while the window fills), `NaN` while empty.
    fn push(&mut self, x: f64, n: usize) -> f64 {
        const CAP: usize = MAX_ACCEL_FILTER_SAMPLES as usize;
        if !x.is_finite() {
            *self = Self::new();
            return f64::NAN;
        }
        self.buf[self.next] = x;
        self.next = (self.next + 1) % CAP;
        self.len = (self.len + 1).min(CAP);
        let n = n.clamp(1, self.len);
        let mut sum = 0.0;
        for k in 1..=n {
            sum += self.buf[(self.next + CAP - k) % CAP];
        }
        sum / n as f64
    }
}

/// What one step of the phase machine works on.
#[derive(Debug, Clone, Copy)]
struct Sample {
    /// Wheel circumferential acceleration (filtered), m/s².
    accel_mps2: f64,
    /// Estimated slip ŝ.
    slip: f64,
    /// The command held from the last sample, Pa.
    held_pa: f64,
    /// Measured brake pressure, Pa (`None` when invalid).
    measured_pa: Option<f64>,
    /// The driver's demand (clipped to the maximum), Pa.
    demand_pa: f64,
    /// The command's upper bound: demand and slip-rate cap, Pa.
    ceiling: f64,
    /// Sample time, s.
    dt_s: f64,
}

/// The Bosch ABS control cycle (Bosch Automotive Handbook, "Antilock braking system (ABS)",
/// control cycle on a high-µ road; Burckhardt, *Fahrwerktechnik: Radschlupf-Regelsysteme*,
/// Vogel 1993): phase logic on the wheel's circumferential acceleration `a_w = ω̇·re` (from the
/// measured ω, mean over [`BoschParams::accel_filter_samples`] samples) with the thresholds −a,
/// +a and +A, and on the estimated slip with the threshold λ1:
///
/// | phase | pressure | leaves when |
/// |---|---|---|
/// | 1 build | driver's demand | a_w < −a → 2; ŝ > λ1 → 3 |
/// | 2 hold | held | ŝ > λ1 → 3; a_w > −a → 1 (first cycle) or 7 |
/// | 3 dump | pulses of −`dump_step_fraction`·P_lock | a_w > −a and (ŝ < λ1 or a_w > +a) → 4 |
/// | 4 hold | held | a_w > +A → 5; a_w < +a after +a (or after `hold_timeout_s`) → 7; a_w < +a and ŝ > λ1 → 3 |
/// | 5 build | +build rate | a_w < +A → 6 |
/// | 6 hold | held | a_w < +a → 7; a_w > +A → 5 |
/// | 7 stepped | first pulse to `reapply_fraction`·P_lock, then +step every n samples | a_w < −a → 8; ŝ > λ1 → 3; the demand reached → 1 |
/// | 8 dump | as 3 | as 3 |
///
/// P_lock is the lower of the command and the measured caliper pressure when the last dump began
/// (the wheel became unstable there; the caliper lags the command by the valve's dead time and
/// lag). A dump pulse every `dump_interval_samples`, or every sample while ŝ > `runaway_slip`.
///
/// Departures from the book's cycle, each needed on this bench (README): the dump goes on while a
/// wheel that is not re-accelerating is still beyond λ1 (a locked wheel has a_w = 0 > −a, which
/// would otherwise end the dump at once, e.g. on ice); in phase 4 a wheel that stays beyond λ1
/// without reaching +a is dumped again (the book's low-µ cycle); ŝ > λ1 also dumps from phases 1
/// and 7 (at low speed a wheel can pass the peak without reaching −a); phase 5 builds only below
/// λ1 (a wheel spinning up from a lock on snow exceeds +A at slip 0.6); and the dump pulses and
/// re-application steps are sized from P_lock (a design choice in place of the book's adaptive
/// pulse trains).
///
/// Low-µ and high → low µ handling: leaving phase 1 holds the *measured* caliper pressure (the
/// inlet valve closes; the demand it was rising to is not what the caliper has); P_lock bounds
/// the re-application steps ([`BoschParams::step_lock_fraction`]) and slows them above it
/// ([`BoschParams::above_lock_slowdown`]) until it is forgotten ([`BoschParams::lock_memory_s`]);
/// every phase is bounded by the slip-rate cap ([`BoschParams::slip_rate_limit_per_s`]).
///
/// Below the cut-out speed the demand passes through. An invalid wheel speed holds the command.
/// The current phase is available from [`Bosch::phase`]; the signals carry µ̂, v̂, ŝ and the slip
/// threshold λ1 as `slip_ref`.
///
/// # Examples
///
/// ```
/// use absbench_control::baseline::{Bosch, BoschParams, BoschPhase};
/// use absbench_core::{Controller, Measurement, Signals};
/// let mut c = Bosch::new(&BoschParams::default())?;
/// let meas = Measurement { wheel_omega_rad_s: 90.0, driver_demand_pa: 1.0e7, ..Measurement::default() };
/// assert_eq!(c.step(&meas, 0.01, &mut Signals::default()).pressure_pa, 1.0e7);
/// assert_eq!(c.phase(), BoschPhase::Build);
/// # Ok::<(), absbench_control::ControlError>(())
/// ```
#[derive(Debug, Clone)]
pub struct Bosch {
    params: BoschParams,
    front: FrontEnd,
    phase: BoschPhase,
    command_pa: Option<f64>,
    /// Samples since the last re-application step (phase 7) or dump pulse (phases 3 and 8).
    samples_since_pulse: u32,
    /// Time in the current phase, s.
    phase_time_s: f64,
    /// Whether +a has been exceeded in the current phase 4.
    seen_plus_a: bool,
    /// Pressure held when the last dump began (learned lock level), Pa; ∞ until learned.
    lock_pa: f64,
    /// Time since the lock level was learned, s.
    lock_age_s: f64,
    accel: AccelFilter,
}

impl Bosch {
    /// Validates `params` and builds the controller.
    ///
    /// # Errors
    ///
    /// [`ControlError::InvalidParam`] for a bad parameter.
    pub fn new(params: &BoschParams) -> Result<Self, ControlError> {
        params.validate()?;
        Ok(Self {
            params: *params,
            front: FrontEnd::new(
                &params.model,
                params.sample_time_s,
                &params.estimator,
                params.cap_settings(),
            ),
            phase: BoschPhase::Build,
            command_pa: None,
            samples_since_pulse: 0,
            phase_time_s: 0.0,
            seen_plus_a: false,
            lock_pa: f64::INFINITY,
            lock_age_s: 0.0,
            accel: AccelFilter::new(),
        })
    }

    /// The current phase.
    #[must_use]
    pub fn phase(&self) -> BoschPhase {
        self.phase
    }

    /// The next phase from the current one.
    fn transition(&self, accel_mps2: f64, slip: f64, held_pa: f64, demand_pa: f64) -> BoschPhase {
        use BoschPhase as B;
        let p = &self.params;
        let below_minus_a = accel_mps2 < -p.decel_threshold_mps2;
        let above_plus_a = accel_mps2 > p.accel_threshold_mps2;
        let above_plus_big_a = accel_mps2 > p.high_accel_threshold_mps2;
        let beyond_slip = slip > p.slip_threshold;
        match self.phase {
            B::Build if beyond_slip => B::Dump,
            B::Build if below_minus_a => B::HoldDecel,
            B::HoldDecel if beyond_slip => B::Dump,
            // The wheel took the pressure step and is stable: build on (first cycle) or go on
            // with the stepped rise.
            B::HoldDecel if !below_minus_a => {
                if self.lock_pa.is_finite() {
                    B::Stepped
                } else {
                    B::Build
                }
            }
            B::Dump | B::DumpDirect if !below_minus_a && (!beyond_slip || above_plus_a) => {
                B::HoldAccel
            }
            B::HoldAccel if above_plus_big_a && !beyond_slip => B::BuildHigh,
            B::HoldAccel if !above_plus_a && beyond_slip => B::Dump,
            B::HoldAccel
                if !above_plus_a && (self.seen_plus_a || self.phase_time_s >= p.hold_timeout_s) =>
            {
                B::Stepped
            }
            B::BuildHigh if !above_plus_big_a => B::HoldHigh,
            B::HoldHigh if above_plus_big_a && !beyond_slip => B::BuildHigh,
            B::HoldHigh if !above_plus_a => B::Stepped,
            B::Stepped if beyond_slip => B::Dump,
            B::Stepped if below_minus_a => B::DumpDirect,
            B::Stepped if held_pa >= demand_pa => B::Build,
            other => other,
        }
    }

    /// One transition of the phase machine and the command it gives.
    fn advance(&mut self, s: &Sample) -> f64 {
        use BoschPhase as B;
        let Sample {
            accel_mps2,
            slip,
            mut held_pa,
            measured_pa,
            demand_pa,
            ceiling,
            dt_s,
        } = *s;
        let previous = self.phase;
        self.phase = self.transition(accel_mps2, slip, held_pa, demand_pa);
        let p = &self.params;
        if previous == B::Build
            && self.phase != B::Build
            && let Some(measured_pa) = measured_pa
        {
            // Holding means closing the inlet valve: the caliper keeps what it has reached, not
            // the demand it was still rising towards.
            held_pa = held_pa.min(measured_pa.max(0.0));
        }
        let entered = self.phase != previous;
        if entered {
            self.phase_time_s = 0.0;
            self.samples_since_pulse = 0;
            self.seen_plus_a = false;
        } else {
            self.phase_time_s += dt_s;
        }
        if self.phase == B::HoldAccel && accel_mps2 > p.accel_threshold_mps2 {
            self.seen_plus_a = true;
        }
        self.lock_age_s += dt_s;
        if self.phase.dumping() && !previous.dumping() {
            // The wheel became unstable at this pressure: the lock level for the next cycle.
            // The caliper lags the command (valve dead time and lag): the lower of the two.
            self.lock_pa = measured_pa.map_or(held_pa, |m| held_pa.min(m.max(0.0)));
            self.lock_age_s = 0.0;
        } else if self.lock_age_s > p.lock_memory_s {
            self.lock_pa = f64::INFINITY;
        }
        match self.phase {
            B::Build => ceiling,
            B::HoldDecel | B::HoldAccel | B::HoldHigh => held_pa,
            B::Dump | B::DumpDirect => {
                // Every sample while the wheel runs away (ŝ > runaway_slip), else one pulse per
                // dump_interval_samples (the hydraulics need that long to show its effect).
                let runaway = slip > p.runaway_slip;
                let pulse = self.samples_since_pulse == 0 || runaway;
                self.samples_since_pulse += 1;
                if self.samples_since_pulse >= p.dump_interval_samples {
                    self.samples_since_pulse = 0;
                }
                if pulse {
                    let base = if self.lock_pa.is_finite() {
                        self.lock_pa
                    } else {
                        held_pa
                    };
                    // The rate floor only for a runaway: on snow (P_lock ≈ 20 bar) 15 bar pulses
                    // dumped to zero and the wheel spun up to zero slip every cycle.
                    let floor = if runaway {
                        p.dump_rate_pa_per_s * dt_s
                    } else {
                        0.0
                    };
                    held_pa - (p.dump_step_fraction * base).max(floor)
                } else {
                    held_pa
                }
            }
            B::BuildHigh => held_pa + p.build_rate_pa_per_s * dt_s,
            B::Stepped => {
                if entered && self.lock_pa.is_finite() {
                    // First pulse of the re-application: back to a fraction of the lock level.
                    return held_pa
                        .max(p.reapply_fraction * self.lock_pa)
                        .clamp(0.0, ceiling);
                }
                self.samples_since_pulse += 1;
                let interval = if held_pa >= self.lock_pa {
                    p.step_interval_samples
                        .saturating_mul(p.above_lock_slowdown)
                } else {
                    p.step_interval_samples
                };
                if self.samples_since_pulse >= interval {
                    self.samples_since_pulse = 0;
                    // Never below step_lock_fraction·step_pa, so that a lock level learned near
                    // 0 cannot stall the re-application.
                    let step = (p.step_lock_fraction * self.lock_pa)
                        .clamp(p.step_lock_fraction * p.step_pa, p.step_pa);
                    held_pa + step
                } else {
                    held_pa
                }
            }
        }
        .clamp(0.0, ceiling)
    }
}

impl Controller for Bosch {
    fn name(&self) -> &'static str {
        "bosch"
    }

    fn reset(&mut self) {
        self.front.reset();
        self.phase = BoschPhase::Build;
        self.command_pa = None;
        self.samples_since_pulse = 0;
        self.phase_time_s = 0.0;
        self.seen_plus_a = false;
        self.lock_pa = f64::INFINITY;
        self.lock_age_s = 0.0;
        self.accel = AccelFilter::new();
    }

    fn step(&mut self, meas: &Measurement, dt_s: f64, signals: &mut Signals) -> BrakeCommand {
        let front = self.front.step(meas, dt_s);
        let (input, obs, cap) = (front.input, front.obs, front.cap_pa);
        let fault_flags = front.fault;
        let ceiling = input.ceiling_pa;
        let held = self.command_pa.map_or(ceiling, |c| c.min(ceiling));
        let p = &self.params;
        let accel_mps2 = self.accel.push(
            obs.wheel_accel_rad_s2 * self.params.model.rolling_radius_m,
            p.accel_filter_len(obs.belt_speed_mps),
        );
        let command = if input.omega_rad_s.is_none() || !obs.initialised {
            held
        } else if obs.belt_speed_mps < self.params.cutout_speed_mps {
            self.phase = BoschPhase::Build;
            ceiling
        } else if accel_mps2.is_finite() {
            self.advance(&Sample {
                accel_mps2,
                slip: obs.slip,
                held_pa: held,
                measured_pa: input.pressure_pa,
                demand_pa: ceiling,
                ceiling: ceiling.min(cap),
                dt_s: input.dt_s,
            })
        } else {
            // First valid sample after a gap: no acceleration yet.
            held
        };
        if input.omega_rad_s.is_some() && obs.initialised {
            self.command_pa = Some(command);
        }
        self.front.note_command(command);
        *signals = Signals {
            mu_est: obs.mu,
            belt_speed_est_mps: obs.belt_speed_mps,
            slip_est: obs.slip,
            slip_ref: self.params.slip_threshold,
            abs_active: modulating(command, ceiling),
            fault: fault_flags,
            ..Signals::default()
        };
        BrakeCommand {
            pressure_pa: command,
        }
    }
}

#[cfg(test)]
#[path = "bosch_tests.rs"]
mod tests;
