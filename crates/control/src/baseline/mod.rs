//! Baseline controllers, so that every comparison has a reference.
//!
//! All of them see the same measurements as the paper's controller (measured ω, measured pressure,
//! driver demand), except [`Oracle`], which is allowed the ground truth. [`BangBang`], [`Pi`] and
//! [`Bosch`] take their slip from the same estimator chain as the paper's controller
//! ([`crate::estimate::Observer`]: RLS µ̂ → v̂ by eq. 6 → ŝ), so that a comparison measures the
//! control law, not a better speed sensor.

mod bang_bang;
mod bosch;
mod oracle;
mod pass_through;
mod pi;

pub use bang_bang::{BangBang, BangBangParams};
pub use bosch::{Bosch, BoschParams, BoschPhase};
pub use oracle::{Oracle, OracleParams, TRUTH_MISSING};
pub use pass_through::{PassThrough, PassThroughParams};
pub use pi::{Pi, PiParams};

/// `1.0` when the command is below the ceiling (the controller lowers the driver's demand).
pub(crate) fn modulating(command_pa: f64, ceiling_pa: f64) -> f64 {
    if command_pa < ceiling_pa - 1.0 {
        1.0
    } else {
        0.0
    }
}

/// Checks the four settings of the slip-rate cap as every controller that uses it names them.
pub(crate) fn validate_cap(
    controller: &'static str,
    limit_per_s: f64,
    mu_decay_per_s: f64,
    release_slip: f64,
    engage_slip: f64,
) -> Result<(), crate::error::ControlError> {
    crate::front_end::CapSettings {
        limit_per_s,
        mu_decay_per_s,
        release_slip,
        engage_slip,
    }
    .validate(controller)
}

/// The slip-rate cap the baselines share with the paper's controller (a guard, not a control law;
/// see `PaperFuzzyParams::slip_rate_limit_per_s`): the command is capped at
/// `P̂ + ṡ_max·Iw·v̂/(re·KB)` with `P̂ = µ̂_hold·Fz·re/KB`, the pressure the estimated friction
/// balances. A pressure excess ΔP over P̂ drives the slip at `ṡ = re·KB·ΔP/(Iw·v)`, so the cap
/// bounds how fast any law can push the wheel towards lock; the allowance shrinks with v̂, where
/// the slip loop's gain (∝ 1/v) is highest. µ̂_hold is a peak-hold of µ̂ decaying at
/// `mu_decay_per_s` (µ̂ dips each time the slip swings low in a cycle). While ŝ exceeds
/// `release_slip` the wheel is running away: the hold is released to µ̂ itself (the µ̂ read at
/// high slip is the friction of the surface the wheel is on now; after a jump to lower µ the hold
/// would otherwise keep the old surface's pressure allowed for seconds) and the allowance is
/// dropped, so the cap is `P̂ = µ̂·Fz·re/KB`: no pressure excess while the slip runs away.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct SlipRateCap {
    mu_hold: f64,
    engaged: bool,
}

impl SlipRateCap {
    /// Updates the peak-hold with this sample's µ̂ and returns the cap, Pa (`+∞` when
    /// `limit_per_s` is 0: off, and until ŝ has once exceeded `engage_slip`: the first
    /// application in the linear zone is not capped, where µ̂ only reads the friction in use and
    /// a cap on it would ramp the pressure up by the allowance per sample).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn update(
        &mut self,
        model: &crate::model::BenchModel,
        mu: f64,
        slip: f64,
        belt_speed_mps: f64,
        limit_per_s: f64,
        mu_decay_per_s: f64,
        release_slip: f64,
        engage_slip: f64,
        dt_s: f64,
    ) -> f64 {
        let running_away = slip > release_slip;
        if engage_slip <= 0.0 || slip > engage_slip {
            self.engaged = true;
        }
        if mu.is_finite() {
            self.mu_hold = if running_away {
                mu
            } else {
                mu.max(self.mu_hold - mu_decay_per_s * dt_s)
            };
        }
        if limit_per_s <= 0.0 || !self.engaged {
            f64::INFINITY
        } else if running_away {
            model.balance_pressure_pa(self.mu_hold)
        } else {
            model.balance_pressure_pa(self.mu_hold)
                + limit_per_s * model.wheel_inertia_kg_m2 * belt_speed_mps.max(0.0)
                    / (model.rolling_radius_m * model.brake_gain_nm_per_pa)
        }
    }

    /// Forgets the peak-hold and the engagement.
    pub(crate) fn reset(&mut self) {
        self.mu_hold = 0.0;
        self.engaged = false;
    }
}
