//! The estimator chain of the paper's Fig. 5: RLS µ̂ → v̂ (eq. 6) → ŝ (eq. 1).

use absbench_core::conventions;

use super::{BeltSpeedEstimator, Rls, RlsVariant};
use crate::error::{ControlError, check_non_negative, check_positive, check_range};
use crate::model::BenchModel;

/// Settings of the [`Observer`]. The defaults are the paper's (eq. 4–6) plus the documented
/// guards, each of which can be switched off.
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObserverParams {
    /// Covariance update of the RLS. Default [`RlsVariant::Paper`].
    pub rls: RlsVariant,
    /// RLS forgetting factor λ ∈ (0, 1]. Default 0.9 (paper).
    pub forgetting: f64,
    /// Initial RLS covariance P(0) > 0. Default 10 (paper).
    pub initial_covariance: f64,
    /// The paper variant's covariance boost c ≥ 0 in eq. 5. Default 1000 (paper).
    pub covariance_boost: f64,
    /// Freeze rule: the RLS does not update (µ̂ is held) while the slip at either end of the
    /// derivative interval exceeds this, i.e. while the wheel is (nearly) locked and eq. 3 no longer
    /// describes it (the wheel speed is clamped at 0, the brake torque is not balanced by ω̇).
    /// In (0, 1]. Default 0.9.
    pub freeze_slip: f64,
    /// The RLS also freezes while the wheel's circumferential speed ω·re at either end of the
    /// interval is below this, m/s (a stopped or locked wheel, also once v̂ has reached 0 and the
    /// slip guard reads 0). Default 0.5 m/s.
    pub freeze_wheel_speed_mps: f64,
    /// µ̂ is clamped to `[0, mu_max]` for the fuzzy blocks and the outputs, and to
    /// `[−mu_max, mu_max]` where it drives eq. 6 (see [`Observer::update`]). Default 1.5.
    pub mu_max: f64,
    /// If `true`, Y uses the mean of the pressures measured at the two ends of the interval,
    /// (PB(t) + PB(t−1))/2: the mean brake torque over the interval whose speed change
    /// ω(t) − ω(t−1) it balances. `false` uses PB(t) as printed in eq. 4, which with a pressure
    /// that moves by tens of bar per sample misreads µ by ±0.1 or more. Default `true`.
    pub pressure_average: bool,
    /// If `true`, the RLS skips an interval in which the wheel-speed reading did not change
    /// (bitwise equal to the previous one) or had not changed at its start. A notched-disc sensor
    /// with period timing holds its reading until the next notch passes; a held reading says
    /// nothing about ω̇, and taking it as ω̇ = 0 reads µ = PB·KB/(Fz·re) just when the wheel runs
    /// into lock (the reading freezes as the wheel stops). Default `true`.
    pub skip_stale_readings: bool,
    /// Notches on the wheel-speed disc (0: unknown). With period timing no notch can have passed
    /// while a reading is held, so the wheel turned less than one notch pitch 2π/N in that time:
    /// the observer takes ω ≤ (2π/N)/t_held for the slip once the reading has been held for
    /// t_held ≥ one sample and the held value itself would have moved the wheel by at least one
    /// pitch in t_held (only below about two notches per sample, so that a steady reading from an
    /// exact sensor is never mistaken for a stale one). Default 100 (the bench's disc).
    pub wheel_notches: u32,
    /// Pressure-sensor zero calibration: once the command has been 0 for this many samples (the
    /// caliper has emptied), the measured pressure is the sensor's offset; it is tracked with a
    /// gain of 0.05 per sample (while the reading is within ±1 bar) and subtracted before eq. 4.
    /// Eq. 4 cannot tell a constant pressure offset from friction: +0.05 bar reads as µ +0.001,
    /// which eq. 6 integrates into 0.1–0.3 m/s of v̂ error over a long low-µ stop. The controller
    /// reports its commands with [`Observer::note_command`]. 0 = off. Default 20 (0.2 s).
    pub pressure_zero_settle_samples: u32,
    /// Free-rolling re-anchor: after this many samples in a row with the measured brake pressure
    /// below 0.5 bar and the wheel's circumferential acceleration within ±1 m/s², the wheel rolls
    /// freely at the belt speed (an unbraked tyre carries no slip), so v̂ is set to ω·re. Without
    /// it, a controller that has released the brake on a v̂ that is too high can never see the
    /// error: with no brake torque µ̂ → 0, eq. 6 stops v̂, and the slip it reads keeps the brake
    /// off (the `pi` baseline coasted at 4 m/s on ice this way). 0 = off. Default 10 (0.1 s).
    pub free_rolling_samples: u32,
    /// If `true`, v̂ is raised to the wheel's circumferential speed ω·re whenever it falls below it
    /// (a braked wheel never runs faster than the belt), using the lower of the last two readings
    /// so that a single noisy reading cannot latch v̂ high. Not in the paper; it stops a µ̂ that is
    /// too high from dragging v̂ below the wheel. Default `true`.
    pub wheel_speed_floor: bool,
}

impl Default for ObserverParams {
    fn default() -> Self {
        Self {
            rls: RlsVariant::Paper,
            forgetting: 0.9,
            initial_covariance: 10.0,
            covariance_boost: 1000.0,
            freeze_slip: 0.9,
            freeze_wheel_speed_mps: 0.5,
            mu_max: 1.5,
            pressure_average: true,
            skip_stale_readings: true,
            wheel_notches: 100,
            pressure_zero_settle_samples: 20,
            free_rolling_samples: 10,
            wheel_speed_floor: true,
        }
    }
}

impl ObserverParams {
    /// Checks every field.
    ///
    /// # Errors
    ///
    /// [`ControlError::InvalidParam`] naming the first bad field.
    pub fn validate(&self) -> Result<(), ControlError> {
        const C: &str = "estimator";
        check_range(
            C,
            "forgetting",
            self.forgetting,
            f64::MIN_POSITIVE,
            1.0,
            "must be in (0, 1]",
        )?;
        check_positive(C, "initial_covariance", self.initial_covariance)?;
        check_non_negative(C, "covariance_boost", self.covariance_boost)?;
        check_range(
            C,
            "freeze_slip",
            self.freeze_slip,
            f64::MIN_POSITIVE,
            1.0,
            "must be in (0, 1]",
        )?;
        crate::error::check_speed(C, "freeze_wheel_speed_mps", self.freeze_wheel_speed_mps)?;
        check_range(
            C,
            "mu_max",
            self.mu_max,
            1e-3,
            10.0,
            "must be in [0.001, 10]",
        )?;
        let n = |v: u32| f64::from(v);
        check_range(
            C,
            "wheel_notches",
            n(self.wheel_notches),
            0.0,
            1e4,
            "must be in 0..=10000 (0: unknown)",
        )?;
        let samples = "must be in 0..=1000000 samples";
        check_range(
            C,
            "pressure_zero_settle_samples",
            n(self.pressure_zero_settle_samples),
            0.0,
            1e6,
            samples,
        )?;
        check_range(
            C,
            "free_rolling_samples",
            n(self.free_rolling_samples),
            0.0,
            1e6,
            samples,
        )?;
        Ok(())
    }
}

/// What the [`Observer`] knows after one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObserverOutput {
    /// Friction estimate µ̂, clamped to `[0, mu_max]`.
    pub mu: f64,
    /// Belt-speed estimate v̂, m/s (≥ 0; 0 until the first valid wheel speed).
    pub belt_speed_mps: f64,
    /// Slip estimate ŝ by eq. 1 (with the low-speed guard of [`conventions::slip`]), from the
    /// wheel speed after the held-reading bound of [`ObserverParams::wheel_notches`]; held at the
    /// last value when the wheel speed is missing.
    pub slip: f64,
    /// Measured wheel angular acceleration (ω(t) − ω(t−1))/tm from the raw readings, rad/s²;
    /// `NaN` when either sample is missing.
    pub wheel_accel_rad_s2: f64,
    /// `true` when the RLS did not update this sample (freeze rule, stale reading or a missing
    /// input).
    pub frozen: bool,
    /// `true` when the RLS state went non-finite and was reset this sample.
    pub reset: bool,
    /// `true` once a valid wheel speed has initialised v̂.
    pub initialised: bool,
}

/// The first part of the paper's controller (Fig. 5): RLS friction estimate (eq. 4–5), belt-speed
/// estimate (eq. 6) and slip (eq. 1), with the freeze rule and guards of [`ObserverParams`].
///
/// Inputs are already validated by the caller: `None` means "missing or invalid this sample".
/// v̂ starts at ω·re of the first valid wheel speed (the wheel rolls freely before braking).
///
/// # Examples
///
/// ```
/// use absbench_control::BenchModel;
/// use absbench_control::estimate::{Observer, ObserverParams};
/// let mut obs = Observer::new(&BenchModel::default(), &ObserverParams::default());
/// let out = obs.update(Some(27.2 / 0.28), Some(0.0), 0.01);
/// assert!((out.belt_speed_mps - 27.2).abs() < 1e-9);
/// assert_eq!(out.slip, 0.0);
/// ```
#[derive(Debug, Clone)]
pub struct Observer {
    rolling_radius_m: f64,
    pressure_coeff: f64,
    regressor: f64,
    notch_pitch_rad: f64,
    params: ObserverParams,
    rls: Rls,
    belt: BeltSpeedEstimator,
    prev_omega_rad_s: Option<f64>,
    /// Whether the previous reading differed from the one before it (a notch had passed).
    prev_fresh: bool,
    /// How long the current reading has been held, s.
    held_s: f64,
    prev_pressure_pa: Option<f64>,
    prev_slip: f64,
    /// Samples since the command became 0.
    zero_command_samples: u32,
    /// Estimated pressure-sensor offset, Pa.
    pressure_offset_pa: f64,
    /// Samples in a row that looked free-rolling.
    free_samples: u32,
    initialised: bool,
}

/// Brake pressure below which a wheel counts as unbraked, Pa (0.5 bar).
const FREE_ROLLING_PRESSURE_PA: f64 = 0.5e5;
/// Largest circumferential acceleration of a wheel that counts as rolling with the belt, m/s².
const FREE_ROLLING_ACCEL_MPS2: f64 = 1.0;

/// Largest pressure-sensor offset the zero calibration accepts, Pa (1 bar).
const MAX_PRESSURE_OFFSET_PA: f64 = 1.0e5;
/// Gain of the zero calibration per sample.
const PRESSURE_ZERO_GAIN: f64 = 0.05;

impl Observer {
    /// A new observer for `model` (validated by the caller).
    #[must_use]
    pub fn new(model: &BenchModel, params: &ObserverParams) -> Self {
        Self {
            rolling_radius_m: model.rolling_radius_m,
            pressure_coeff: model.brake_gain_nm_per_pa / model.wheel_inertia_kg_m2,
            regressor: model.regressor_rad_s2(),
            notch_pitch_rad: if params.wheel_notches > 0 {
                std::f64::consts::TAU / f64::from(params.wheel_notches)
            } else {
                0.0
            },
            params: *params,
            rls: Rls::new(
                params.rls,
                params.forgetting,
                params.initial_covariance,
                params.covariance_boost,
            ),
            belt: BeltSpeedEstimator::new(model),
            prev_omega_rad_s: None,
            prev_fresh: true,
            held_s: 0.0,
            prev_pressure_pa: None,
            prev_slip: 0.0,
            zero_command_samples: 0,
            pressure_offset_pa: 0.0,
            free_samples: 0,
            initialised: false,
        }
    }

    /// Back to the state at construction.
    pub fn reset(&mut self) {
        self.rls.reset();
        self.belt.init(0.0);
        self.prev_omega_rad_s = None;
        self.prev_fresh = true;
        self.held_s = 0.0;
        self.prev_pressure_pa = None;
        self.prev_slip = 0.0;
        self.zero_command_samples = 0;
        self.pressure_offset_pa = 0.0;
        self.free_samples = 0;
        self.initialised = false;
    }

    /// Tells the observer the command just sent, Pa (for the pressure zero calibration of
    /// [`ObserverParams::pressure_zero_settle_samples`]).
    pub fn note_command(&mut self, command_pa: f64) {
        if command_pa <= 0.0 {
            self.zero_command_samples = self.zero_command_samples.saturating_add(1);
        } else {
            self.zero_command_samples = 0;
        }
    }

    /// The estimated pressure-sensor offset, Pa.
    #[must_use]
    pub fn pressure_offset_pa(&self) -> f64 {
        self.pressure_offset_pa
    }

    /// The RLS estimator (for inspection).
    #[must_use]
    pub fn rls(&self) -> &Rls {
        &self.rls
    }

    /// One sample: `omega_rad_s` the measured wheel speed, `pressure_pa` the measured brake
    /// pressure (either `None` when missing/invalid), `dt_s` the time since the previous sample.
    pub fn update(
        &mut self,
        omega_rad_s: Option<f64>,
        pressure_pa: Option<f64>,
        dt_s: f64,
    ) -> ObserverOutput {
        let re = self.rolling_radius_m;
        let settle = self.params.pressure_zero_settle_samples;
        let settled = settle > 0 && self.zero_command_samples >= settle;
        if let (true, Some(p)) = (settled, pressure_pa)
            && p.abs() <= MAX_PRESSURE_OFFSET_PA
        {
            self.pressure_offset_pa += PRESSURE_ZERO_GAIN * (p - self.pressure_offset_pa);
        }
        let pressure_pa = pressure_pa.map(|p| p - self.pressure_offset_pa);
        if !self.initialised {
            if let Some(omega) = omega_rad_s {
                self.belt.init(omega * re);
                self.initialised = true;
                self.prev_omega_rad_s = Some(omega);
                self.prev_slip = 0.0;
            }
            self.prev_pressure_pa = pressure_pa;
            return ObserverOutput {
                mu: self.mu(),
                belt_speed_mps: self.belt.speed_mps(),
                slip: self.prev_slip,
                wheel_accel_rad_s2: f64::NAN,
                frozen: true,
                reset: false,
                initialised: self.initialised,
            };
        }

        // 1. RLS (eq. 4–5), unless the wheel is (nearly) locked at either end of the interval
        //    or the reading is stale.
        let mut frozen = true;
        let mut reset = false;
        let mut wheel_accel_rad_s2 = f64::NAN;
        let mut fresh = true;
        if let (Some(omega), Some(prev)) = (omega_rad_s, self.prev_omega_rad_s) {
            wheel_accel_rad_s2 = (omega - prev) / dt_s;
            fresh = omega.to_bits() != prev.to_bits();
            let stale = self.params.skip_stale_readings && !(fresh && self.prev_fresh);
            let pre_slip = conventions::slip(self.belt.speed_mps(), omega, re);
            let slow = omega.min(prev) * re < self.params.freeze_wheel_speed_mps;
            let locked = pre_slip > self.params.freeze_slip
                || self.prev_slip > self.params.freeze_slip
                || slow;
            if let (false, false, Some(p)) = (locked, stale, pressure_pa) {
                let p = match (self.params.pressure_average, self.prev_pressure_pa) {
                    (true, Some(prev_p)) => 0.5 * (p + prev_p),
                    _ => p,
                };
                let y = wheel_accel_rad_s2 + p * self.pressure_coeff;
                reset = self.rls.update_checked(y, self.regressor);
                frozen = false;
            }
        }
        self.held_s = if fresh { 0.0 } else { self.held_s + dt_s };
        self.prev_pressure_pa = pressure_pa;
        let mu = self.mu();

        // 2. Belt speed (eq. 6), TM = 0.
        // Eq. 6 integrates the unclamped θ (bounded to ±mu_max only against blow-up): clamping
        // a noisy θ at 0 before integrating rectifies the noise into a bias (on ice, µ ≈ 0.05 with
        // noise of a few 0.01, v̂ fell 1.5 m/s behind the belt over a 60-s stop). µ̂ as reported
        // and as fed to the fuzzy blocks stays clamped to [0, mu_max].
        let mu_for_speed = self
            .rls
            .theta()
            .clamp(-self.params.mu_max, self.params.mu_max);
        self.belt.update(mu_for_speed, 0.0, dt_s);
        if let (true, Some(omega)) = (self.params.wheel_speed_floor, omega_rad_s) {
            // The lower of the last two readings: one reading that timing jitter pushed high
            // (±0.4 % per notch interval at speed) must not latch into v̂, which eq. 6 never
            // brings back down.
            let floor_omega = self.prev_omega_rad_s.map_or(omega, |prev| omega.min(prev));
            self.belt.raise_to(floor_omega * re);
        }
        let free = matches!(pressure_pa, Some(p) if p < FREE_ROLLING_PRESSURE_PA)
            && (wheel_accel_rad_s2 * re).abs() <= FREE_ROLLING_ACCEL_MPS2;
        self.free_samples = if free {
            self.free_samples.saturating_add(1)
        } else {
            0
        };
        let n_free = self.params.free_rolling_samples;
        if let (true, Some(omega)) = (n_free > 0 && self.free_samples >= n_free, omega_rad_s) {
            self.belt.init(omega * re);
        }

        // 3. Slip (eq. 1), with the held-reading bound on ω.
        if let Some(omega) = omega_rad_s {
            let omega = self.held_bound(omega, dt_s);
            self.prev_slip = conventions::slip(self.belt.speed_mps(), omega, re);
        }
        self.prev_omega_rad_s = omega_rad_s;
        self.prev_fresh = fresh;
        ObserverOutput {
            mu,
            belt_speed_mps: self.belt.speed_mps(),
            slip: self.prev_slip,
            wheel_accel_rad_s2,
            frozen,
            reset,
            initialised: true,
        }
    }

    /// The wheel speed to use for the slip: the reading, or the pitch over the holding time when
    /// a held reading contradicts the absence of notches (see [`ObserverParams::wheel_notches`]).
    fn held_bound(&self, omega_rad_s: f64, dt_s: f64) -> f64 {
        let pitch = self.notch_pitch_rad;
        let low_rate = omega_rad_s * dt_s < 2.0 * pitch;
        if pitch > 0.0 && self.held_s > 0.0 && low_rate && omega_rad_s * self.held_s > pitch {
            pitch / self.held_s
        } else {
            omega_rad_s
        }
    }

    fn mu(&self) -> f64 {
        self.rls.theta().clamp(0.0, self.params.mu_max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn held_reading_bounds_the_wheel_speed() {
        let m = BenchModel::default();
        let params = ObserverParams {
            wheel_notches: 48,
            ..ObserverParams::default()
        };
        let mut obs = Observer::new(&m, &params);
        let pitch = std::f64::consts::TAU / 48.0;
        obs.update(Some(20.0), Some(0.0), 0.01);
        obs.update(Some(19.0), Some(0.0), 0.01);
        // 19 rad/s is below two notches per sample (26 rad/s); held for 10, 20, 30 ms.
        for k in 1..=3 {
            let out = obs.update(Some(19.0), Some(0.0), 0.01);
            let omega = pitch / (0.01 * f64::from(k));
            let expect = (out.belt_speed_mps - omega * m.rolling_radius_m) / out.belt_speed_mps;
            approx::assert_abs_diff_eq!(out.slip, expect, epsilon = 1e-12);
            assert!(out.frozen, "a held reading does not update the RLS");
        }
        // A fresh reading lifts the bound.
        let out = obs.update(Some(18.0), Some(0.0), 0.01);
        let expect = (out.belt_speed_mps - 18.0 * m.rolling_radius_m) / out.belt_speed_mps;
        approx::assert_abs_diff_eq!(out.slip, expect, epsilon = 1e-12);
    }

    #[test]
    fn steady_fast_reading_is_not_taken_as_stale() {
        let m = BenchModel::default();
        let mut obs = Observer::new(&m, &ObserverParams::default());
        for _ in 0..20 {
            let out = obs.update(Some(90.0), Some(0.0), 0.01);
            assert_eq!(out.slip, 0.0);
        }
    }

    #[test]
    fn pressure_zero_is_calibrated_while_the_command_is_zero() {
        let m = BenchModel::default();
        let mut obs = Observer::new(&m, &ObserverParams::default());
        let offset = 0.05e5;
        for k in 0..200 {
            obs.note_command(if k < 50 { 1.0e6 } else { 0.0 });
            obs.update(Some(90.0 - 0.01 * f64::from(k)), Some(offset), 0.01);
        }
        approx::assert_abs_diff_eq!(obs.pressure_offset_pa(), offset, epsilon = 10.0);
        // A non-zero command stops the calibration; an implausible reading is ignored.
        let mut obs = Observer::new(&m, &ObserverParams::default());
        for k in 0..100 {
            obs.note_command(0.0);
            obs.update(Some(90.0 - 0.01 * f64::from(k)), Some(5.0e5), 0.01);
        }
        assert_eq!(obs.pressure_offset_pa(), 0.0);
    }

    #[test]
    fn free_rolling_wheel_reanchors_the_belt_speed() {
        // v̂ starts 2 m/s too high; the brake is off and the wheel rolls at a steady 20 m/s.
        let m = BenchModel::default();
        let mut obs = Observer::new(&m, &ObserverParams::default());
        obs.update(Some(22.0 / m.rolling_radius_m), Some(0.0), 0.01);
        let omega = 20.0 / m.rolling_radius_m;
        let mut last = None;
        for k in 0..12 {
            // Tiny changes so that the reading is never held.
            let out = obs.update(Some(omega + 1e-6 * f64::from(k)), Some(0.0), 0.01);
            last = Some(out);
        }
        let out = last.unwrap();
        approx::assert_abs_diff_eq!(out.belt_speed_mps, 20.0, epsilon = 1e-3);
        approx::assert_abs_diff_eq!(out.slip, 0.0, epsilon = 1e-3);
        // A braked wheel is never re-anchored.
        let mut obs = Observer::new(&m, &ObserverParams::default());
        obs.update(Some(22.0 / m.rolling_radius_m), Some(0.0), 0.01);
        for k in 0..12 {
            obs.update(Some(omega + 1e-6 * f64::from(k)), Some(20.0e5), 0.01);
        }
        assert!(obs.update(Some(omega), Some(20.0e5), 0.01).slip > 0.05);
    }

    #[test]
    fn pressure_average_uses_both_ends() {
        // ω constant, pressure 0 then 40 bar: Y = (0 + 20 bar)·KB/Iw with the mean, 40 bar without.
        let m = BenchModel::default();
        let run = |avg: bool| {
            let p = ObserverParams {
                pressure_average: avg,
                skip_stale_readings: false,
                ..ObserverParams::default()
            };
            let mut obs = Observer::new(&m, &p);
            obs.update(Some(90.0), Some(0.0), 0.01);
            obs.update(Some(90.0), Some(40.0e5), 0.01).mu
        };
        let expect = |bar: f64| bar * 1.0e5 / m.balance_pressure_pa(1.0);
        approx::assert_abs_diff_eq!(run(true), expect(20.0), epsilon = 1e-6);
        approx::assert_abs_diff_eq!(run(false), expect(40.0), epsilon = 1e-6);
    }
}
