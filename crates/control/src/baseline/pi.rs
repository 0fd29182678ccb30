//! `pi`: PI slip control to a fixed reference, with anti-windup.

use absbench_core::{BrakeCommand, Controller, Measurement, Signals, units::BAR_TO_PA};

use super::modulating;
use crate::error::{ControlError, check_non_negative, check_range};
use crate::estimate::ObserverParams;
use crate::front_end::FrontEnd;
use crate::model::BenchModel;

/// Parameters of [`Pi`].
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PiParams {
    /// The controller's model of the bench.
    #[cfg_attr(feature = "serde", serde(skip))]
    pub model: BenchModel,
    /// Nominal sample time, s (fallback for an invalid `dt_s`). Default 0.01 s.
    #[cfg_attr(feature = "serde", serde(skip))]
    pub sample_time_s: f64,
    /// The speed estimator (the paper's chain). Default [`ObserverParams::default`].
    pub estimator: ObserverParams,
    /// Fixed slip reference. Default 0.12.
    pub slip_ref: f64,
    /// Proportional gain, Pa per unit slip error. Default 100 bar = 1e7 Pa.
    #[cfg_attr(
        feature = "serde",
        serde(rename = "kp_bar", with = "crate::serde_units::bar")
    )]
    pub kp_pa: f64,
    /// Integral gain, Pa/s per unit slip error. Default 1000 bar/s = 1e8 Pa/s.
    #[cfg_attr(
        feature = "serde",
        serde(rename = "ki_bar_per_s", with = "crate::serde_units::bar")
    )]
    pub ki_pa_per_s: f64,
    /// Below this estimated belt speed the driver's demand passes straight through, m/s.
    /// Default 3 m/s.
    pub cutout_speed_mps: f64,
    /// Integrator reset: while ŝ exceeds this, the integrator is lowered to the pressure the
    /// estimated friction balances, P̂ = µ̂·Fz·re/KB (if it is above it). The slip has run away
    /// past any sensible reference; integrating the error would take hundreds of ms to unwind
    /// the pressure that caused it (the start of a stop with a full demand, a jump to lower µ).
    /// 1 = off. Default 0.2.
    pub reset_slip: f64,
    /// Slip-rate cap ṡ_max, 1/s (0 = off): the command never exceeds
    /// `P̂_hold + ṡ_max·Iw·v̂/(re·KB)` (the paper controller's guard, see the module docs).
    /// Default 7 /s.
    pub slip_rate_limit_per_s: f64,
    /// Decay of the cap's µ̂ peak-hold, 1/s. Default 0.5 /s.
    pub cap_mu_decay_per_s: f64,
    /// The cap's µ̂ peak-hold is released to µ̂ while ŝ exceeds this (the wheel runs away: the
    /// surface may have changed). 1 = never. Default 0.3.
    pub cap_release_slip: f64,
    /// The cap engages once ŝ has exceeded this (before, the first application in the linear
    /// zone is not capped: there µ̂ reads only the friction in use, and the cap would ramp the
    /// pressure up by its allowance per sample, slowly at low speed). 0 = from the start, the
    /// default: 0.08 raises the utilisation at 5–7 m/s by 0.1–0.3 but lets the first application
    /// lock the wheel on snow and ice below 25 m/s (0.05–0.47 s on the real bench).
    pub cap_engage_slip: f64,
    /// Gain scheduling: if > 0, Kp and Ki are scaled by `min(v̂ / this, 1)` (the slip loop's gain
    /// grows as 1/v, so fixed gains tuned at speed make the loop oscillate at low speed), m/s.
    /// 0 = fixed gains. Default 0.
    pub gain_speed_ref_mps: f64,
}

impl Default for PiParams {
    fn default() -> Self {
        Self {
            model: BenchModel::default(),
            sample_time_s: 0.01,
            estimator: ObserverParams::default(),
            slip_ref: 0.12,
            kp_pa: 100.0 * BAR_TO_PA,
            ki_pa_per_s: 1000.0 * BAR_TO_PA,
            cutout_speed_mps: 3.0,
            reset_slip: 0.2,
            slip_rate_limit_per_s: 7.0,
            cap_mu_decay_per_s: 0.5,
            cap_release_slip: 0.3,
            cap_engage_slip: 0.0,
            gain_speed_ref_mps: 0.0,
        }
    }
}

impl PiParams {
    /// Checks every field.
    ///
    /// # Errors
    ///
    /// [`ControlError::InvalidParam`] naming the first bad field.
    pub fn validate(&self) -> Result<(), ControlError> {
        const C: &str = "pi";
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
        check_range(C, "slip_ref", self.slip_ref, 0.0, 1.0, "must be in [0, 1]")?;
        check_non_negative(C, "kp_pa", self.kp_pa)?;
        check_non_negative(C, "ki_pa_per_s", self.ki_pa_per_s)?;
        crate::error::check_speed(C, "cutout_speed_mps", self.cutout_speed_mps)?;
        check_range(
            C,
            "reset_slip",
            self.reset_slip,
            0.0,
            1.0,
            "must be in [0, 1]",
        )?;
        self.cap_settings().validate(C)?;
        crate::error::check_speed(C, "gain_speed_ref_mps", self.gain_speed_ref_mps)?;
        Ok(())
    }
}

/// PI slip control: `P = Kp·e + I`, `I += Ki·e·tm`, e = s_ref − ŝ, clipped to
/// [0, min(driver demand, max pressure, slip-rate cap)] (the cap: see
/// [`PiParams::slip_rate_limit_per_s`] and the crate README; a guard, not the law).
///
/// Anti-windup by conditional integration: the integrator does not move when the output is
/// saturated and the error would push it further into saturation; it is also clamped to the
/// upper limit, and lowered to the balance pressure µ̂·Fz·re/KB while ŝ exceeds
/// [`PiParams::reset_slip`] (integrator reset on a runaway). The integrator starts at the
/// driver's demand (a bumpless start: the pressure does not wait for the integrator). The slip comes
/// from the paper's estimator chain. Below the cut-out speed the demand passes through (and the
/// integrator tracks it). An invalid wheel speed holds the last command.
///
/// # Examples
///
/// ```
/// use absbench_control::baseline::{Pi, PiParams};
/// use absbench_core::{Controller, Measurement, Signals};
/// let mut c = Pi::new(&PiParams::default())?;
/// let meas = Measurement { wheel_omega_rad_s: 90.0, driver_demand_pa: 3.0e6, ..Measurement::default() };
/// // Slip 0 < 0.12 and a low demand: the demand passes.
/// assert_eq!(c.step(&meas, 0.01, &mut Signals::default()).pressure_pa, 3.0e6);
/// # Ok::<(), absbench_control::ControlError>(())
/// ```
#[derive(Debug, Clone)]
pub struct Pi {
    params: PiParams,
    front: FrontEnd,
    integral_pa: Option<f64>,
    command_pa: Option<f64>,
    prev_error: Option<f64>,
}

impl Pi {
    /// Validates `params` and builds the controller.
    ///
    /// # Errors
    ///
    /// [`ControlError::InvalidParam`] for a bad parameter.
    pub fn new(params: &PiParams) -> Result<Self, ControlError> {
        params.validate()?;
        Ok(Self {
            params: *params,
            front: FrontEnd::new(
                &params.model,
                params.sample_time_s,
                &params.estimator,
                params.cap_settings(),
            ),
            integral_pa: None,
            command_pa: None,
            prev_error: None,
        })
    }
}

impl Controller for Pi {
    fn name(&self) -> &'static str {
        "pi"
    }

    fn reset(&mut self) {
        self.front.reset();
        self.integral_pa = None;
        self.command_pa = None;
        self.prev_error = None;
    }

    fn step(&mut self, meas: &Measurement, dt_s: f64, signals: &mut Signals) -> BrakeCommand {
        let front = self.front.step(meas, dt_s);
        let (input, obs, cap) = (front.input, front.obs, front.cap_pa);
        let fault_flags = front.fault;
        let ceiling = input.ceiling_pa;
        let error = self.params.slip_ref - obs.slip;
        let derror = self.prev_error.map_or(0.0, |p| error - p);
        self.prev_error = Some(error);
        let valid = front.valid();
        let p = &self.params;
        let command = if !valid {
            self.command_pa.map_or(ceiling, |c| c.min(ceiling))
        } else if obs.belt_speed_mps < self.params.cutout_speed_mps {
            self.integral_pa = Some(ceiling);
            ceiling
        } else {
            let upper = ceiling.min(cap);
            let mut integral = self.integral_pa.unwrap_or(ceiling).min(upper);
            if obs.slip > p.reset_slip {
                integral = integral.min(p.model.balance_pressure_pa(obs.mu));
            }
            let scale = if p.gain_speed_ref_mps > 0.0 {
                (obs.belt_speed_mps / p.gain_speed_ref_mps).min(1.0)
            } else {
                1.0
            };
            let proportional = scale * p.kp_pa * error;
            let unsat = proportional + integral;
            let saturated_high = unsat >= upper && error > 0.0;
            let saturated_low = unsat <= 0.0 && error < 0.0;
            let integral = if saturated_high || saturated_low {
                integral
            } else {
                integral + scale * p.ki_pa_per_s * error * input.dt_s
            };
            self.integral_pa = Some(integral);
            (proportional + integral).clamp(0.0, upper)
        };
        if valid {
            self.command_pa = Some(command);
        }
        self.front.note_command(command);
        *signals = Signals {
            mu_est: obs.mu,
            belt_speed_est_mps: obs.belt_speed_mps,
            slip_est: obs.slip,
            slip_ref: self.params.slip_ref,
            slip_error: error,
            slip_error_delta: derror,
            abs_active: modulating(command, ceiling),
            fault: fault_flags,
            ..Signals::default()
        };
        BrakeCommand {
            pressure_pa: command,
        }
    }
}
