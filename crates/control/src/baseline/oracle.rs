//! `oracle`: knows the true surface and belt speed; the reference for the physical limit.

use absbench_core::{
    BrakeCommand, Controller, Measurement, Signals, conventions, units::BAR_TO_PA,
};

use super::modulating;
use crate::error::{ControlError, check_non_negative, check_range};
use crate::input::InputGuard;
use crate::model::BenchModel;

/// Fault flag (in [`Signals::fault`], a control-crate bit above the core's flags): the oracle got no
/// [`Measurement::truth`] and passed the driver's demand through.
pub const TRUTH_MISSING: u32 = 1 << 16;

/// A reported peak slip at or above this marks a monotone µ–s curve (no interior peak).
const MONOTONE_PEAK_SLIP: f64 = 0.95;

/// Parameters of [`Oracle`].
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OracleParams {
    /// The controller's model of the bench (the feedforward uses it).
    #[cfg_attr(feature = "serde", serde(skip))]
    pub model: BenchModel,
    /// Nominal sample time, s (fallback for an invalid `dt_s`). Default 0.01 s.
    #[cfg_attr(feature = "serde", serde(skip))]
    pub sample_time_s: f64,
    /// Slip target = `peak_slip_fraction`·s*, clamped to `[min_slip_ref, max_slip_ref]`.
    /// Default 1.0 (track s* itself).
    pub peak_slip_fraction: f64,
    /// Lower clamp of the slip target. Default 0.02.
    pub min_slip_ref: f64,
    /// Upper clamp of the slip target (monotone curves such as ice report s* at the end of the
    /// curve). Default 0.3.
    pub max_slip_ref: f64,
    /// Proportional gain at µ* = 1, Pa per unit slip error; the gain used is µ*·`kp_pa` (see
    /// [`Oracle`]). Default 180 bar = 1.8e7 Pa (three times the balance pressure at µ* = 1).
    #[cfg_attr(
        feature = "serde",
        serde(rename = "kp_bar", with = "crate::serde_units::bar")
    )]
    pub kp_pa: f64,
    /// Integral gain at µ* = 1, Pa/s per unit slip error; scaled by µ* like `kp_pa`.
    /// Default 1800 bar/s = 1.8e8 Pa/s.
    #[cfg_attr(
        feature = "serde",
        serde(rename = "ki_bar_per_s", with = "crate::serde_units::bar")
    )]
    pub ki_pa_per_s: f64,
    /// Add the feedforward P* = µ*·Fz·re/KB (the pressure that balances the peak friction torque).
    /// Default `true`.
    pub feedforward: bool,
    /// Below this true belt speed the driver's demand passes straight through, m/s. Default 0.5 m/s:
    /// the oracle is the physical limit, not a production ABS, so it keeps the peak almost to
    /// standstill (the slip is still well defined there since it knows the true speed); with the
    /// production 3 m/s it loses 1–2 % of the ideal stop to the locked end.
    pub cutout_speed_mps: f64,
    /// Slip target on a monotone curve (one whose reported peak slip is ≥ 0.95, such as ice,
    /// which reaches µ* at the end of the curve). Default 0.1.
    pub monotone_slip_ref: f64,
    /// Gain scheduling: below this true belt speed both gains scale with v / `gain_speed_ref_mps`
    /// (at least 0.1), since the slip loop's gain grows as 1/v. 0 = off. Default 25 m/s.
    pub gain_speed_ref_mps: f64,
}

impl Default for OracleParams {
    fn default() -> Self {
        Self {
            model: BenchModel::default(),
            sample_time_s: 0.01,
            peak_slip_fraction: 1.0,
            min_slip_ref: 0.02,
            max_slip_ref: 0.3,
            kp_pa: 180.0 * BAR_TO_PA,
            ki_pa_per_s: 1800.0 * BAR_TO_PA,
            feedforward: true,
            cutout_speed_mps: 0.5,
            monotone_slip_ref: 0.1,
            gain_speed_ref_mps: 25.0,
        }
    }
}

impl OracleParams {
    /// Checks every field.
    ///
    /// # Errors
    ///
    /// [`ControlError::InvalidParam`] naming the first bad field.
    pub fn validate(&self) -> Result<(), ControlError> {
        const C: &str = "oracle";
        self.model.validate()?;
        check_range(
            C,
            "sample_time_s",
            self.sample_time_s,
            1e-6,
            1.0,
            "must be in [1e-6, 1] s",
        )?;
        check_range(
            C,
            "peak_slip_fraction",
            self.peak_slip_fraction,
            0.0,
            2.0,
            "must be in [0, 2]",
        )?;
        check_range(
            C,
            "min_slip_ref",
            self.min_slip_ref,
            0.0,
            1.0,
            "must be in [0, 1]",
        )?;
        check_range(
            C,
            "max_slip_ref",
            self.max_slip_ref,
            self.min_slip_ref,
            1.0,
            "must be in [min_slip_ref, 1]",
        )?;
        check_non_negative(C, "kp_pa", self.kp_pa)?;
        check_non_negative(C, "ki_pa_per_s", self.ki_pa_per_s)?;
        crate::error::check_speed(C, "cutout_speed_mps", self.cutout_speed_mps)?;
        crate::error::check_speed(C, "gain_speed_ref_mps", self.gain_speed_ref_mps)?;
        check_range(
            C,
            "monotone_slip_ref",
            self.monotone_slip_ref,
            0.0,
            1.0,
            "must be in [0, 1]",
        )?;
        Ok(())
    }
}

/// The reference controller: it sees [`Measurement::truth`] (true belt speed, true wheel speed,
/// the current surface's s* and µ*) and tracks s* on the true slip with the feedforward
/// `P* = µ*·Fz·re/KB` (the pressure whose torque balances the peak friction torque) plus a PI whose
/// gains are scheduled with µ*:
///
/// ```text
/// P = P* + µ*·kp·e + I,   I += µ*·ki·e·tm,   e = s_target − s_true
/// ```
///
/// clipped to [0, min(driver demand, max pressure)], with conditional-integration anti-windup.
/// The integrator holds pascals (each increment scaled by the µ* of its sample), so that at a
/// jump from ice to asphalt an integral built on ice is not multiplied by the new µ* (µ*·I with I
/// in "pascals per unit µ" amplified it 20-fold and locked the wheel on the high-µ surface); at a
/// jump to lower µ* it shrinks by µ*_new/µ*_old, as before.
/// Scaling by µ* gives the same relative authority on ice (P* ≈ 3 bar) as on dry asphalt
/// (P* ≈ 70 bar); fixed gains either lock the wheel on ice or crawl on dry. It marks what the bench allows physically, for comparing the other controllers.
///
/// Without truth (or with a non-finite one) it passes the driver's demand and sets
/// [`TRUTH_MISSING`].
///
/// # Examples
///
/// ```
/// use absbench_control::baseline::{Oracle, OracleParams, TRUTH_MISSING};
/// use absbench_core::{Controller, Measurement, Signals};
/// let mut c = Oracle::new(&OracleParams::default())?;
/// assert!(c.wants_truth());
/// let mut sig = Signals::default();
/// let meas = Measurement { driver_demand_pa: 1.0e7, ..Measurement::default() };
/// assert_eq!(c.step(&meas, 0.01, &mut sig).pressure_pa, 1.0e7);
/// assert_ne!(sig.fault & TRUTH_MISSING, 0);
/// # Ok::<(), absbench_control::ControlError>(())
/// ```
#[derive(Debug, Clone)]
pub struct Oracle {
    params: OracleParams,
    guard: InputGuard,
    integral_pa: f64,
    prev_error: Option<f64>,
    prev_peak_mu: Option<f64>,
}

impl Oracle {
    /// Validates `params` and builds the controller.
    ///
    /// # Errors
    ///
    /// [`ControlError::InvalidParam`] for a bad parameter.
    pub fn new(params: &OracleParams) -> Result<Self, ControlError> {
        params.validate()?;
        Ok(Self {
            params: *params,
            guard: InputGuard::new(&params.model, params.sample_time_s),
            integral_pa: 0.0,
            prev_error: None,
            prev_peak_mu: None,
        })
    }
}

impl Controller for Oracle {
    fn name(&self) -> &'static str {
        "oracle"
    }

    fn wants_truth(&self) -> bool {
        true
    }

    fn reset(&mut self) {
        self.guard.reset();
        self.integral_pa = 0.0;
        self.prev_error = None;
        self.prev_peak_mu = None;
    }

    fn step(&mut self, meas: &Measurement, dt_s: f64, signals: &mut Signals) -> BrakeCommand {
        let input = self.guard.check(meas, dt_s);
        let ceiling = input.ceiling_pa;
        let p = &self.params;
        let truth = meas.truth.filter(|t| {
            t.belt_speed_mps.is_finite()
                && t.belt_speed_mps >= 0.0
                && t.wheel_omega_rad_s.is_finite()
                && t.peak_slip.is_finite()
                && t.peak_mu.is_finite()
        });
        let Some(truth) = truth else {
            *signals = Signals {
                abs_active: 0.0,
                fault: input.fault | TRUTH_MISSING,
                ..Signals::default()
            };
            return BrakeCommand {
                pressure_pa: ceiling,
            };
        };
        let slip = conventions::slip(
            truth.belt_speed_mps,
            truth.wheel_omega_rad_s.max(0.0),
            p.model.rolling_radius_m,
        );
        // A monotone curve (ice) reports its "peak" at the end of the curve: it has no peak, and
        // past its knee every slip gives µ*, so aim well short of lock instead.
        let slip_ref = if truth.peak_slip >= MONOTONE_PEAK_SLIP {
            p.monotone_slip_ref
        } else {
            (p.peak_slip_fraction * truth.peak_slip).clamp(p.min_slip_ref, p.max_slip_ref)
        };
        let error = slip_ref - slip;
        let derror = self.prev_error.map_or(0.0, |prev| error - prev);
        self.prev_error = Some(error);
        let command = if truth.belt_speed_mps < p.cutout_speed_mps {
            ceiling
        } else {
            let peak_mu = truth.peak_mu.max(0.0);
            // A change to lower µ*: the integral shrinks in proportion (what it corrected scales
            // with the friction); a change to higher µ* keeps it (no amplification).
            if let Some(prev) = self.prev_peak_mu
                && peak_mu < prev
                && prev > 0.0
            {
                self.integral_pa *= peak_mu / prev;
            }
            self.prev_peak_mu = Some(peak_mu);
            let feedforward_pa = if p.feedforward {
                p.model.balance_pressure_pa(peak_mu)
            } else {
                0.0
            };
            // The slip loop's gain grows as 1/v (ṡ = re·KB·ΔP/(Iw·v)): scale both gains with v
            // below `gain_speed_ref_mps` so the loop keeps its speed of response without
            // overshooting into lock at low speed.
            let sched = if p.gain_speed_ref_mps > 0.0 {
                (truth.belt_speed_mps / p.gain_speed_ref_mps).clamp(0.1, 1.0)
            } else {
                1.0
            };
            let kp = peak_mu * p.kp_pa * sched;
            let ki = peak_mu * p.ki_pa_per_s * sched;
            let unsat = feedforward_pa + kp * error + self.integral_pa;
            let saturated = (unsat >= ceiling && error > 0.0) || (unsat <= 0.0 && error < 0.0);
            if !saturated {
                self.integral_pa += ki * error * input.dt_s;
            }
            // Keep the integrator within what the actuator can use, at the scale of the current
            // surface (±µ*·max pressure; also right after a change of surface).
            let limit = peak_mu * p.model.max_pressure_pa;
            self.integral_pa = self.integral_pa.clamp(-limit, limit);
            (feedforward_pa + kp * error + self.integral_pa).clamp(0.0, ceiling)
        };
        *signals = Signals {
            belt_speed_est_mps: truth.belt_speed_mps,
            slip_est: slip,
            slip_ref,
            slip_error: error,
            slip_error_delta: derror,
            abs_active: modulating(command, ceiling),
            fault: input.fault,
            ..Signals::default()
        };
        BrakeCommand {
            pressure_pa: command,
        }
    }
}
