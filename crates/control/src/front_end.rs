//! The front end every estimator-based controller shares: input guard → estimator chain →
//! slip-rate cap, in that order, once per sample.
//!
//! The paper's controller, `bang-bang`, `pi` and `bosch` differ only in their control laws; each
//! calls [`FrontEnd::step`] first and [`FrontEnd::note_command`] last, so that a comparison
//! measures the laws and not four copies of the same prologue.

use absbench_core::{Measurement, fault};

use crate::estimate::{Observer, ObserverOutput, ObserverParams};
use crate::input::{InputGuard, Inputs};
use crate::model::BenchModel;

/// The four settings of the slip-rate cap, as every controller that uses it names them
/// (`slip_rate_limit_per_s`, `cap_mu_decay_per_s`, `cap_release_slip`, `cap_engage_slip`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct CapSettings {
    pub limit_per_s: f64,
    pub mu_decay_per_s: f64,
    pub release_slip: f64,
    pub engage_slip: f64,
}

impl CapSettings {
    /// Checks the four settings, naming the field of `controller`.
    pub(crate) fn validate(
        &self,
        controller: &'static str,
    ) -> Result<(), crate::error::ControlError> {
        use crate::error::check_range;
        let unit = "must be in [0, 1]";
        let rate = "must be in [0, 1e4] /s";
        check_range(
            controller,
            "slip_rate_limit_per_s",
            self.limit_per_s,
            0.0,
            1e4,
            rate,
        )?;
        check_range(
            controller,
            "cap_mu_decay_per_s",
            self.mu_decay_per_s,
            0.0,
            1e4,
            rate,
        )?;
        check_range(
            controller,
            "cap_release_slip",
            self.release_slip,
            0.0,
            1.0,
            unit,
        )?;
        check_range(
            controller,
            "cap_engage_slip",
            self.engage_slip,
            0.0,
            1.0,
            unit,
        )
    }
}

/// `cap_settings()` for parameter structs that hold the cap's four settings as flat fields (their
/// scenario keys are flat too: `slip_rate_limit_per_s`, `cap_mu_decay_per_s`, `cap_release_slip`,
/// `cap_engage_slip`).
macro_rules! impl_cap_settings {
    ($($params:ty),* $(,)?) => {
        $(impl $params {
            /// The slip-rate cap's settings.
            pub(crate) fn cap_settings(&self) -> CapSettings {
                CapSettings {
                    limit_per_s: self.slip_rate_limit_per_s,
                    mu_decay_per_s: self.cap_mu_decay_per_s,
                    release_slip: self.cap_release_slip,
                    engage_slip: self.cap_engage_slip,
                }
            }
        })*
    };
}

impl_cap_settings!(
    crate::PaperFuzzyParams,
    crate::baseline::BangBangParams,
    crate::baseline::PiParams,
    crate::baseline::BoschParams,
);

/// The slip-rate cap (a guard, not a control law; see `PaperFuzzyParams::slip_rate_limit_per_s`):
/// the command is capped at `P̂ + ṡ_max·Iw·v̂/(re·KB)` with `P̂ = µ̂_hold·Fz·re/KB`, the pressure the
/// estimated friction balances. A pressure excess ΔP over P̂ drives the slip at
/// `ṡ = re·KB·ΔP/(Iw·v)`, so the cap bounds how fast any law can push the wheel towards lock; the
/// allowance shrinks with v̂, where the slip loop's gain (∝ 1/v) is highest. µ̂_hold is a
/// peak-hold of µ̂ decaying at `mu_decay_per_s` (µ̂ dips each time the slip swings low in a
/// cycle). While ŝ exceeds `release_slip` the wheel is running away: the hold is released to µ̂
/// itself (the µ̂ read at high slip is the friction of the surface the wheel is on now; after a
/// jump to lower µ the hold would otherwise keep the old surface's pressure allowed for seconds)
/// and the allowance is dropped, so the cap is `P̂ = µ̂·Fz·re/KB`: no pressure excess while the
/// slip runs away.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct SlipRateCap {
    mu_hold: f64,
    engaged: bool,
}

impl SlipRateCap {
    /// Updates the peak-hold with this sample's µ̂ and returns the cap, Pa (`+∞` when the limit
    /// is 0: off, and until ŝ has once exceeded `engage_slip`: the first application in the
    /// linear zone is not capped, where µ̂ only reads the friction in use and a cap on it would
    /// ramp the pressure up by the allowance per sample).
    pub(crate) fn update(
        &mut self,
        model: &BenchModel,
        settings: &CapSettings,
        obs: &ObserverOutput,
        dt_s: f64,
    ) -> f64 {
        let (mu, slip) = (obs.mu, obs.slip);
        let running_away = slip > settings.release_slip;
        if settings.engage_slip <= 0.0 || slip > settings.engage_slip {
            self.engaged = true;
        }
        if mu.is_finite() {
            self.mu_hold = if running_away {
                mu
            } else {
                mu.max(self.mu_hold - settings.mu_decay_per_s * dt_s)
            };
        }
        if settings.limit_per_s <= 0.0 || !self.engaged {
            f64::INFINITY
        } else if running_away {
            model.balance_pressure_pa(self.mu_hold)
        } else {
            model.balance_pressure_pa(self.mu_hold)
                + settings.limit_per_s * model.wheel_inertia_kg_m2 * obs.belt_speed_mps.max(0.0)
                    / (model.rolling_radius_m * model.brake_gain_nm_per_pa)
        }
    }

    /// Forgets the peak-hold and the engagement.
    pub(crate) fn reset(&mut self) {
        self.mu_hold = 0.0;
        self.engaged = false;
    }
}

/// What the front end knows after one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Front {
    /// The validated inputs.
    pub input: Inputs,
    /// The estimator chain's output.
    pub obs: ObserverOutput,
    /// The slip-rate cap, Pa (`+∞` when off or not engaged yet).
    pub cap_pa: f64,
    /// Fault flags so far (the inputs' and an estimator reset).
    pub fault: u32,
}

impl Front {
    /// Whether this sample's wheel speed was valid and the estimator has started.
    pub(crate) fn valid(&self) -> bool {
        self.input.omega_rad_s.is_some() && self.obs.initialised
    }
}

/// Input guard → estimator chain → slip-rate cap.
#[derive(Debug, Clone)]
pub(crate) struct FrontEnd {
    model: BenchModel,
    guard: InputGuard,
    observer: Observer,
    cap: SlipRateCap,
    cap_settings: CapSettings,
}

impl FrontEnd {
    /// A front end for `model`, with `sample_time_s` as the fallback time step.
    pub(crate) fn new(
        model: &BenchModel,
        sample_time_s: f64,
        estimator: &ObserverParams,
        cap_settings: CapSettings,
    ) -> Self {
        Self {
            model: *model,
            guard: InputGuard::new(model, sample_time_s),
            observer: Observer::new(model, estimator),
            cap: SlipRateCap::default(),
            cap_settings,
        }
    }

    /// One sample: checks the measurement, updates the estimates and the cap. No allocation.
    pub(crate) fn step(&mut self, meas: &Measurement, dt_s: f64) -> Front {
        let input = self.guard.check(meas, dt_s);
        let mut fault_flags = input.fault;
        let obs = self
            .observer
            .update(input.omega_rad_s, input.pressure_pa, input.dt_s);
        if obs.reset {
            fault_flags |= fault::ESTIMATE_RESET;
        }
        let cap_pa = self
            .cap
            .update(&self.model, &self.cap_settings, &obs, input.dt_s);
        Front {
            input,
            obs,
            cap_pa,
            fault: fault_flags,
        }
    }

    /// Tells the estimator the command sent this sample (its pressure-zero calibration needs it).
    pub(crate) fn note_command(&mut self, command_pa: f64) {
        self.observer.note_command(command_pa);
    }

    /// Back to the state at construction.
    pub(crate) fn reset(&mut self) {
        self.guard.reset();
        self.observer.reset();
        self.cap.reset();
    }

    /// The estimator chain (for inspection).
    pub(crate) fn observer(&self) -> &Observer {
        &self.observer
    }
}
