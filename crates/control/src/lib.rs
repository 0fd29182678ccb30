//! The paper's fuzzy ABS controller, its estimators, and baseline controllers.
//!
//! Where this crate sits: the runner (`absbench-sim`) samples the bench (`absbench-plant`) every
//! 10 ms into an [`absbench_core::Measurement`] and calls [`Controller::step`] on a controller built
//! here; the returned pressure command drives the bench's valve. This crate depends on
//! `absbench-core` and `absbench-fuzzy` only, never on the plant: a controller sees what the paper's
//! controller sees (measured wheel speed, measured brake pressure, the driver's demand, its own
//! state and the sample time), except the [`baseline::Oracle`], which is given the truth.
//!
//! - [`PaperFuzzy`]: Cabrera et al., IEEE TVT 54(6) 2005, Fig. 5 — RLS µ̂ (eq. 4–5), v̂ (eq. 6),
//!   ŝ (eq. 1), road-type fuzzy block (Fig. 7–8), s_ref = 0.3·road type, pressure fuzzy block on
//!   e, de (eq. 7). The fuzzy blocks are the shipped `.fis` files ([`shipped`]) or the user's.
//! - [`estimate`]: the RLS (both variants), the belt-speed estimator and their chain.
//! - [`baseline`]: `none`, `bang-bang` (MATLAB `sldemo_absbrake`), `pi`, `bosch`, `oracle`.
//! - [`build`] turns a [`ControllerConfig`] into a `Box<dyn Controller>`.
//!
//! The estimator chain is hardened for the bench's real sensors (a notched-disc wheel sensor with
//! period timing, a pressure sensor with an offset) by guards that are not in the paper, each
//! documented on [`estimate::ObserverParams`] / [`PaperFuzzyParams`] and switchable off.
//!
//! Every controller is deterministic, does not allocate in `step`, and survives any measurement
//! (NaN, ±∞, negative, absurd): it falls back to a safe, finite command in
//! [0, min(driver demand, max pressure)] and reports the problem in [`Signals::fault`].
//!
//! # Examples
//!
//! ```
//! use absbench_control::{ControllerConfig, ControllerKind, build};
//! use absbench_core::{Measurement, Signals, units::BAR_TO_PA};
//!
//! let mut ctrl = build(&ControllerConfig::default_for(ControllerKind::PaperFuzzy))?;
//! let mut signals = Signals::default();
//! // The wheel rolls freely at 27.2 m/s and the driver stamps on the pedal.
//! let mut meas = Measurement {
//!     wheel_omega_rad_s: 27.2 / 0.28,
//!     driver_demand_pa: 100.0 * BAR_TO_PA,
//!     ..Measurement::default()
//! };
//! let cmd = ctrl.step(&meas, 0.01, &mut signals);
//! // ABS is not engaged yet, but the slip-rate cap bounds the first application until the
//! // friction estimate exists: 7 /s · Iw · v̂ / (re · KB) ≈ 54 bar at 27.2 m/s.
//! assert_eq!(signals.abs_active, 0.0);
//! assert!((cmd.pressure_pa / BAR_TO_PA - 54.4).abs() < 0.1);
//! // 10 ms later the wheel has lost 30 % of its speed: ABS engages and lowers the pressure.
//! meas.t_s = 0.01;
//! meas.wheel_omega_rad_s *= 0.7;
//! meas.brake_pressure_pa = 60.0 * BAR_TO_PA;
//! let cmd = ctrl.step(&meas, 0.01, &mut signals);
//! assert_eq!(signals.abs_active, 1.0);
//! assert!(cmd.pressure_pa < 100.0 * BAR_TO_PA);
//! # Ok::<(), absbench_control::ControlError>(())
//! ```

pub mod baseline;
mod error;
pub mod estimate;
mod fis_role;
mod fuzzy_block;
pub mod input;
mod model;
mod paper;
pub mod shipped;

use absbench_core::Controller;
pub use absbench_core::Signals;

pub use error::ControlError;
pub use estimate::RlsVariant;
pub use model::BenchModel;
pub use paper::{PaperFuzzy, PaperFuzzyParams, RoadInput};

use baseline::{
    BangBang, BangBangParams, Bosch, BoschParams, Oracle, OracleParams, PassThrough, Pi, PiParams,
};

/// The kinds of controller this crate builds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ControllerKind {
    /// `none`: the driver's demand passes straight through.
    None,
    /// `paper-fuzzy`: the paper's controller ([`PaperFuzzy`]).
    PaperFuzzy,
    /// `bang-bang`: [`baseline::BangBang`].
    BangBang,
    /// `pi`: [`baseline::Pi`].
    Pi,
    /// `bosch`: [`baseline::Bosch`].
    Bosch,
    /// `oracle`: [`baseline::Oracle`].
    Oracle,
}

impl ControllerKind {
    /// Every kind, in a fixed order.
    pub const ALL: [ControllerKind; 6] = [
        Self::None,
        Self::PaperFuzzy,
        Self::BangBang,
        Self::Pi,
        Self::Bosch,
        Self::Oracle,
    ];

    /// Parses a kind name: `none`, `paper-fuzzy`, `bang-bang`, `pi`, `bosch`, `oracle`.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// The kind's name, as on the command line and in [`Controller::name`].
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Self::None => "none",
            Self::PaperFuzzy => "paper-fuzzy",
            Self::BangBang => "bang-bang",
            Self::Pi => "pi",
            Self::Bosch => "bosch",
            Self::Oracle => "oracle",
        }
    }
}

impl std::fmt::Display for ControllerKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A controller with its parameters: what [`build`] builds.
#[derive(Debug, Clone, PartialEq)]
pub enum ControllerConfig {
    /// `none` (the demand is clipped to the default model's maximum pressure; use
    /// [`baseline::PassThrough::new`] directly for another model).
    None,
    /// `paper-fuzzy`.
    PaperFuzzy(PaperFuzzyParams),
    /// `bang-bang`.
    BangBang(BangBangParams),
    /// `pi`.
    Pi(PiParams),
    /// `bosch`.
    Bosch(BoschParams),
    /// `oracle`.
    Oracle(OracleParams),
}

impl ControllerConfig {
    /// The default parameters of `kind`.
    #[must_use]
    pub fn default_for(kind: ControllerKind) -> Self {
        match kind {
            ControllerKind::None => Self::None,
            ControllerKind::PaperFuzzy => Self::PaperFuzzy(PaperFuzzyParams::default()),
            ControllerKind::BangBang => Self::BangBang(BangBangParams::default()),
            ControllerKind::Pi => Self::Pi(PiParams::default()),
            ControllerKind::Bosch => Self::Bosch(BoschParams::default()),
            ControllerKind::Oracle => Self::Oracle(OracleParams::default()),
        }
    }

    /// The kind of this configuration.
    #[must_use]
    pub fn kind(&self) -> ControllerKind {
        match self {
            Self::None => ControllerKind::None,
            Self::PaperFuzzy(_) => ControllerKind::PaperFuzzy,
            Self::BangBang(_) => ControllerKind::BangBang,
            Self::Pi(_) => ControllerKind::Pi,
            Self::Bosch(_) => ControllerKind::Bosch,
            Self::Oracle(_) => ControllerKind::Oracle,
        }
    }

    /// The bench model inside the configuration (`None` for [`ControllerConfig::None`]).
    #[must_use]
    pub fn model(&self) -> Option<&BenchModel> {
        match self {
            Self::None => None,
            Self::PaperFuzzy(p) => Some(&p.model),
            Self::BangBang(p) => Some(&p.model),
            Self::Pi(p) => Some(&p.model),
            Self::Bosch(p) => Some(&p.model),
            Self::Oracle(p) => Some(&p.model),
        }
    }

    /// Replaces the bench model inside the configuration (e.g. with the scenario's); no effect on
    /// [`ControllerConfig::None`].
    pub fn set_model(&mut self, model: BenchModel) {
        match self {
            Self::None => {}
            Self::PaperFuzzy(p) => p.model = model,
            Self::BangBang(p) => p.model = model,
            Self::Pi(p) => p.model = model,
            Self::Bosch(p) => p.model = model,
            Self::Oracle(p) => p.model = model,
        }
    }

    /// Checks the parameters (without loading `.fis` files).
    ///
    /// # Errors
    ///
    /// [`ControlError::InvalidParam`] naming the first bad field.
    pub fn validate(&self) -> Result<(), ControlError> {
        match self {
            Self::None => Ok(()),
            Self::PaperFuzzy(p) => p.validate(),
            Self::BangBang(p) => p.validate(),
            Self::Pi(p) => p.validate(),
            Self::Bosch(p) => p.validate(),
            Self::Oracle(p) => p.validate(),
        }
    }
}

/// Builds the controller `config` describes (validating it and loading its `.fis` files).
///
/// # Errors
///
/// [`ControlError::InvalidParam`] for a bad parameter; [`ControlError::FisLoad`] and
/// [`ControlError::FisShape`] for a `.fis` file that cannot be used.
pub fn build(config: &ControllerConfig) -> Result<Box<dyn Controller>, ControlError> {
    Ok(match config {
        ControllerConfig::None => Box::new(PassThrough::new(&BenchModel::default())),
        ControllerConfig::PaperFuzzy(p) => Box::new(PaperFuzzy::new(p)?),
        ControllerConfig::BangBang(p) => Box::new(BangBang::new(p)?),
        ControllerConfig::Pi(p) => Box::new(Pi::new(p)?),
        ControllerConfig::Bosch(p) => Box::new(Bosch::new(p)?),
        ControllerConfig::Oracle(p) => Box::new(Oracle::new(p)?),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kind_names_round_trip() {
        for k in ControllerKind::ALL {
            assert_eq!(ControllerKind::from_name(k.name()), Some(k));
            assert_eq!(ControllerConfig::default_for(k).kind(), k);
        }
        assert_eq!(ControllerKind::from_name("abs"), None);
    }

    #[test]
    fn defaults_validate() {
        for k in ControllerKind::ALL {
            ControllerConfig::default_for(k).validate().unwrap();
        }
    }
}
