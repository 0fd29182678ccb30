//! `bang-bang`: MATLAB's `sldemo_absbrake` controller.

use absbench_core::{BrakeCommand, Controller, Measurement, Signals, units::BAR_TO_PA};

use super::modulating;
use crate::error::{ControlError, check_positive, check_range};
use crate::estimate::ObserverParams;
use crate::front_end::FrontEnd;
use crate::model::BenchModel;

/// Parameters of [`BangBang`].
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BangBangParams {
    /// The controller's model of the bench.
    #[cfg_attr(feature = "serde", serde(skip))]
    pub model: BenchModel,
    /// Nominal sample time, s (fallback for an invalid `dt_s`). Default 0.01 s.
    #[cfg_attr(feature = "serde", serde(skip))]
    pub sample_time_s: f64,
    /// The speed estimator (the paper's chain). Default [`ObserverParams::default`].
    pub estimator: ObserverParams,
    /// Slip target. Default 0.2 (as in `sldemo_absbrake`).
    pub slip_ref: f64,
    /// Magnitude of the pressure rate, Pa/s. Default 1000 bar/s = 1e8 Pa/s.
    #[cfg_attr(
        feature = "serde",
        serde(rename = "rate_bar_per_s", with = "crate::serde_units::bar")
    )]
    pub rate_pa_per_s: f64,
    /// Below this estimated belt speed the driver's demand passes straight through, m/s.
    /// Default 3 m/s.
    pub cutout_speed_mps: f64,
    /// Slip-rate cap ṡ_max, 1/s (0 = off): the command never exceeds
    /// `P̂_hold + ṡ_max·Iw·v̂/(re·KB)` (the paper controller's guard, see the module docs).
    /// Default 3 /s: tighter than the other controllers' 7 /s, because the law itself pushes
    /// the pressure up at the full rate whenever ŝ < 0.2, on every surface.
    pub slip_rate_limit_per_s: f64,
    /// Decay of the cap's µ̂ peak-hold, 1/s. Default 0.5 /s.
    pub cap_mu_decay_per_s: f64,
    /// The cap's µ̂ peak-hold is released to µ̂ while ŝ exceeds this (the wheel runs away: the
    /// surface may have changed). 1 = never. Default 0.25 (the law's target is 0.2).
    pub cap_release_slip: f64,
    /// The cap engages once ŝ has exceeded this (before, the first application in the linear
    /// zone is not capped: there µ̂ reads only the friction in use, and the cap would ramp the
    /// pressure up by its allowance per sample, slowly at low speed). 0 = from the start, the
    /// default: 0.08 raises the utilisation at 5–7 m/s by 0.1–0.3 but lets the first application
    /// lock the wheel on snow and ice below 25 m/s (0.05–0.47 s on the real bench).
    pub cap_engage_slip: f64,
}

impl Default for BangBangParams {
    fn default() -> Self {
        Self {
            model: BenchModel::default(),
            sample_time_s: 0.01,
            estimator: ObserverParams::default(),
            slip_ref: 0.2,
            rate_pa_per_s: 1000.0 * BAR_TO_PA,
            cutout_speed_mps: 3.0,
            slip_rate_limit_per_s: 3.0,
            cap_mu_decay_per_s: 0.5,
            cap_release_slip: 0.25,
            cap_engage_slip: 0.0,
        }
    }
}

impl BangBangParams {
    /// Checks every field.
    ///
    /// # Errors
    ///
    /// [`ControlError::InvalidParam`] naming the first bad field.
    pub fn validate(&self) -> Result<(), ControlError> {
        const C: &str = "bang-bang";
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
        check_positive(C, "rate_pa_per_s", self.rate_pa_per_s)?;
        crate::error::check_speed(C, "cutout_speed_mps", self.cutout_speed_mps)?;
        self.cap_settings().validate(C)?;
        Ok(())
    }
}

/// MATLAB `sldemo_absbrake`: slip error e = s_ref − ŝ, pressure rate `dP/dt = rate·sign(e)`,
/// integrated and clipped to [0, min(driver demand, max pressure, slip-rate cap)]; the integrator
/// starts at 0 as in the demo. The demo's first-order hydraulic lag is the bench's own valve here.
/// The cap (see [`BangBangParams::slip_rate_limit_per_s`]) is a guard, not part of the law. The
/// slip comes from the paper's estimator chain (RLS → eq. 6 → eq. 1), not from a vehicle-speed
/// sensor as in the demo. Below the cut-out speed the demand passes through.
/// An invalid wheel speed holds the last command.
///
/// # Examples
///
/// ```
/// use absbench_control::baseline::{BangBang, BangBangParams};
/// use absbench_core::{Controller, Measurement, Signals};
/// let mut c = BangBang::new(&BangBangParams::default())?;
/// let meas = Measurement { wheel_omega_rad_s: 90.0, driver_demand_pa: 1.0e7, ..Measurement::default() };
/// // Slip 0 < 0.2: the pressure ramps up at 1000 bar/s.
/// assert_eq!(c.step(&meas, 0.01, &mut Signals::default()).pressure_pa, 1.0e6);
/// # Ok::<(), absbench_control::ControlError>(())
/// ```
#[derive(Debug, Clone)]
pub struct BangBang {
    params: BangBangParams,
    front: FrontEnd,
    command_pa: f64,
    prev_error: Option<f64>,
}

impl BangBang {
    /// Validates `params` and builds the controller.
    ///
    /// # Errors
    ///
    /// [`ControlError::InvalidParam`] for a bad parameter.
    pub fn new(params: &BangBangParams) -> Result<Self, ControlError> {
        params.validate()?;
        Ok(Self {
            params: *params,
            front: FrontEnd::new(
                &params.model,
                params.sample_time_s,
                &params.estimator,
                params.cap_settings(),
            ),
            command_pa: 0.0,
            prev_error: None,
        })
    }
}

impl Controller for BangBang {
    fn name(&self) -> &'static str {
        "bang-bang"
    }

    fn reset(&mut self) {
        self.front.reset();
        self.command_pa = 0.0;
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
        if !valid {
            self.command_pa = self.command_pa.min(ceiling);
        } else if obs.belt_speed_mps < self.params.cutout_speed_mps {
            self.command_pa = ceiling;
        } else {
            let rate = if error > 0.0 {
                self.params.rate_pa_per_s
            } else if error < 0.0 {
                -self.params.rate_pa_per_s
            } else {
                0.0
            };
            self.command_pa = (self.command_pa + rate * input.dt_s).clamp(0.0, ceiling.min(cap));
        }
        self.front.note_command(self.command_pa);
        *signals = Signals {
            mu_est: obs.mu,
            belt_speed_est_mps: obs.belt_speed_mps,
            slip_est: obs.slip,
            slip_ref: self.params.slip_ref,
            slip_error: error,
            slip_error_delta: derror,
            abs_active: modulating(self.command_pa, ceiling),
            fault: fault_flags,
            ..Signals::default()
        };
        BrakeCommand {
            pressure_pa: self.command_pa,
        }
    }
}
