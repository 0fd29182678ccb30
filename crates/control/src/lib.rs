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
mod front_end;
mod fuzzy_block;
pub mod input;
mod model;
mod paper;
pub mod road_class;
#[cfg(feature = "serde")]
pub mod serde_units;
pub mod shipped;

use absbench_core::Controller;
pub use absbench_core::Signals;

pub use error::ControlError;
pub use estimate::RlsVariant;
pub use model::BenchModel;
pub use paper::{PaperFuzzy, PaperFuzzyParams, RoadInput};

use std::path::{Path, PathBuf};
use std::sync::Arc;

use absbench_fuzzy::Fis;
use baseline::{
    BangBang, BangBangParams, Bosch, BoschParams, Oracle, OracleParams, PassThrough,
    PassThroughParams, Pi, PiParams,
};
use estimate::ObserverParams;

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
    /// `fuzzy-tuned`: the paper's controller ([`PaperFuzzy`]) with the tuned `.fis` files
    /// ([`shipped::TUNED_ROAD_TYPE_FIS`], [`shipped::TUNED_PRESSURE_FIS`]) as its defaults.
    FuzzyTuned,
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

    /// Every kind, the tuned paper controller last: [`ControllerKind::ALL`] plus
    /// [`ControllerKind::FuzzyTuned`]. (`ALL` is the set the reports compare; the tuned kind is
    /// asked for by name.)
    pub const ALL_WITH_TUNED: [ControllerKind; 7] = [
        Self::None,
        Self::PaperFuzzy,
        Self::BangBang,
        Self::Pi,
        Self::Bosch,
        Self::Oracle,
        Self::FuzzyTuned,
    ];

    /// Parses a kind name: `none`, `paper-fuzzy`, `bang-bang`, `pi`, `bosch`, `oracle`,
    /// `fuzzy-tuned`.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL_WITH_TUNED.into_iter().find(|k| k.name() == name)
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
            Self::FuzzyTuned => "fuzzy-tuned",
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
    /// `none` (the demand is clipped to the model's maximum pressure).
    None(PassThroughParams),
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
    /// `fuzzy-tuned`: the paper controller's parameters; `road_fis` / `pressure_fis` = `None`
    /// means the tuned shipped files.
    FuzzyTuned(PaperFuzzyParams),
}

impl ControllerConfig {
    /// The default parameters of `kind`.
    #[must_use]
    pub fn default_for(kind: ControllerKind) -> Self {
        match kind {
            ControllerKind::None => Self::None(PassThroughParams::default()),
            ControllerKind::PaperFuzzy => Self::PaperFuzzy(PaperFuzzyParams::default()),
            ControllerKind::BangBang => Self::BangBang(BangBangParams::default()),
            ControllerKind::Pi => Self::Pi(PiParams::default()),
            ControllerKind::Bosch => Self::Bosch(BoschParams::default()),
            ControllerKind::Oracle => Self::Oracle(OracleParams::default()),
            ControllerKind::FuzzyTuned => Self::FuzzyTuned(PaperFuzzyParams::default()),
        }
    }

    /// The kind of this configuration.
    #[must_use]
    pub fn kind(&self) -> ControllerKind {
        match self {
            Self::None(_) => ControllerKind::None,
            Self::PaperFuzzy(_) => ControllerKind::PaperFuzzy,
            Self::BangBang(_) => ControllerKind::BangBang,
            Self::Pi(_) => ControllerKind::Pi,
            Self::Bosch(_) => ControllerKind::Bosch,
            Self::Oracle(_) => ControllerKind::Oracle,
            Self::FuzzyTuned(_) => ControllerKind::FuzzyTuned,
        }
    }

    /// The bench model inside the configuration: the bench the controller runs on.
    #[must_use]
    pub fn model(&self) -> &BenchModel {
        match self {
            Self::None(p) => &p.model,
            Self::PaperFuzzy(p) => &p.model,
            Self::BangBang(p) => &p.model,
            Self::Pi(p) => &p.model,
            Self::Bosch(p) => &p.model,
            Self::Oracle(p) => &p.model,
            Self::FuzzyTuned(p) => &p.model,
        }
    }

    /// Sets the bench the controller runs on: its model and its sample time (the runner's
    /// control period), s. Every kind carries both.
    pub fn set_bench(&mut self, model: BenchModel, sample_time_s: f64) {
        let (m, st) = match self {
            Self::None(p) => (&mut p.model, &mut p.sample_time_s),
            Self::PaperFuzzy(p) => (&mut p.model, &mut p.sample_time_s),
            Self::BangBang(p) => (&mut p.model, &mut p.sample_time_s),
            Self::Pi(p) => (&mut p.model, &mut p.sample_time_s),
            Self::Bosch(p) => (&mut p.model, &mut p.sample_time_s),
            Self::Oracle(p) => (&mut p.model, &mut p.sample_time_s),
            Self::FuzzyTuned(p) => (&mut p.model, &mut p.sample_time_s),
        };
        *m = model;
        *st = sample_time_s;
    }

    /// Replaces the bench model inside the configuration (e.g. with the scenario's).
    pub fn set_model(&mut self, model: BenchModel) {
        let st = self.sample_time_s();
        self.set_bench(model, st);
    }

    /// The nominal sample time, s.
    #[must_use]
    pub fn sample_time_s(&self) -> f64 {
        match self {
            Self::None(p) => p.sample_time_s,
            Self::PaperFuzzy(p) => p.sample_time_s,
            Self::BangBang(p) => p.sample_time_s,
            Self::Pi(p) => p.sample_time_s,
            Self::Bosch(p) => p.sample_time_s,
            Self::Oracle(p) => p.sample_time_s,
            Self::FuzzyTuned(p) => p.sample_time_s,
        }
    }

    /// The estimator settings, for the kinds that use the paper's estimator chain.
    #[must_use]
    pub fn estimator(&self) -> Option<&ObserverParams> {
        match self {
            Self::PaperFuzzy(p) | Self::FuzzyTuned(p) => Some(&p.estimator),
            Self::BangBang(p) => Some(&p.estimator),
            Self::Pi(p) => Some(&p.estimator),
            Self::Bosch(p) => Some(&p.estimator),
            Self::None(_) | Self::Oracle(_) => None,
        }
    }

    /// The estimator settings, mutable (see [`ControllerConfig::estimator`]).
    pub fn estimator_mut(&mut self) -> Option<&mut ObserverParams> {
        match self {
            Self::PaperFuzzy(p) | Self::FuzzyTuned(p) => Some(&mut p.estimator),
            Self::BangBang(p) => Some(&mut p.estimator),
            Self::Pi(p) => Some(&mut p.estimator),
            Self::Bosch(p) => Some(&mut p.estimator),
            Self::None(_) | Self::Oracle(_) => None,
        }
    }

    /// Below this speed the controller hands the driver's demand back, m/s (`none`: 0, it never
    /// modulates).
    #[must_use]
    pub fn cutout_speed_mps(&self) -> f64 {
        match self {
            Self::None(_) => 0.0,
            Self::PaperFuzzy(p) => p.cutout_speed_mps,
            Self::BangBang(p) => p.cutout_speed_mps,
            Self::Pi(p) => p.cutout_speed_mps,
            Self::Bosch(p) => p.cutout_speed_mps,
            Self::Oracle(p) => p.cutout_speed_mps,
            Self::FuzzyTuned(p) => p.cutout_speed_mps,
        }
    }

    /// Checks the parameters (without loading `.fis` files).
    ///
    /// # Errors
    ///
    /// [`ControlError::InvalidParam`] naming the first bad field.
    pub fn validate(&self) -> Result<(), ControlError> {
        match self {
            Self::None(p) => p.validate(),
            Self::PaperFuzzy(p) => p.validate(),
            Self::BangBang(p) => p.validate(),
            Self::Pi(p) => p.validate(),
            Self::Bosch(p) => p.validate(),
            Self::Oracle(p) => p.validate(),
            Self::FuzzyTuned(p) => p.validate(),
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
    ControllerPlan::new(config.clone())?.build()
}

/// One fuzzy system of a plan: where it came from and the parsed system.
#[derive(Debug, Clone)]
pub struct LoadedFis {
    /// The file, or `<shipped NAME>` for an embedded one.
    pub path: PathBuf,
    /// The parsed system (shared: building a controller clones it, never re-reads the file).
    pub fis: Arc<Fis>,
}

/// A validated controller configuration with its fuzzy systems loaded, each `.fis` file read
/// and checked once: what a runner builds its controller from, as many times as it needs.
#[derive(Debug, Clone)]
pub struct ControllerPlan {
    config: ControllerConfig,
    /// The paper controller's road-type and pressure systems.
    paper_systems: Option<(LoadedFis, LoadedFis)>,
}

impl ControllerPlan {
    /// Validates `config` and loads (and checks) its fuzzy systems.
    ///
    /// # Errors
    ///
    /// As [`build`].
    pub fn new(config: ControllerConfig) -> Result<Self, ControlError> {
        config.validate()?;
        let paper_systems = match &config {
            ControllerConfig::PaperFuzzy(p) => Some(paper::load_systems(p, false)?),
            ControllerConfig::FuzzyTuned(p) => Some(paper::load_systems(p, true)?),
            _ => None,
        };
        Ok(Self {
            config,
            paper_systems,
        })
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// The fuzzy systems the plan loaded (road type, pressure), for the paper's controller.
    #[must_use]
    pub fn paper_systems(&self) -> Option<(&LoadedFis, &LoadedFis)> {
        self.paper_systems.as_ref().map(|(r, p)| (r, p))
    }

    /// Builds a fresh controller (no file is read).
    ///
    /// # Errors
    ///
    /// [`ControlError::InvalidParam`] or [`ControlError::FisShape`] (never for a plan made by
    /// [`ControllerPlan::new`], which checks both).
    pub fn build(&self) -> Result<Box<dyn Controller>, ControlError> {
        Ok(match (&self.config, &self.paper_systems) {
            (ControllerConfig::None(p), _) => {
                p.validate()?;
                Box::new(PassThrough::with_params(p))
            }
            (
                ControllerConfig::PaperFuzzy(p) | ControllerConfig::FuzzyTuned(p),
                Some((road, pressure)),
            ) => Box::new(PaperFuzzy::from_loaded(p, road, pressure)?),
            (ControllerConfig::PaperFuzzy(p), None) => Box::new(PaperFuzzy::new(p)?),
            (ControllerConfig::FuzzyTuned(p), None) => {
                let (road, pressure) = paper::load_systems(p, true)?;
                Box::new(PaperFuzzy::from_loaded(p, &road, &pressure)?)
            }
            (ControllerConfig::BangBang(p), _) => Box::new(BangBang::new(p)?),
            (ControllerConfig::Pi(p), _) => Box::new(Pi::new(p)?),
            (ControllerConfig::Bosch(p), _) => Box::new(Bosch::new(p)?),
            (ControllerConfig::Oracle(p), _) => Box::new(Oracle::new(p)?),
        })
    }
}

/// Reads a `.fis` file (for [`LoadedFis`]).
pub(crate) fn read_fis(path: &Path) -> Result<LoadedFis, ControlError> {
    let fis = Fis::from_path(path).map_err(|source| ControlError::FisLoad {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(LoadedFis {
        path: path.to_path_buf(),
        fis: Arc::new(fis),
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
    fn tuned_kind_by_name() {
        assert_eq!(
            ControllerKind::from_name("fuzzy-tuned"),
            Some(ControllerKind::FuzzyTuned)
        );
        assert_eq!(
            ControllerConfig::default_for(ControllerKind::FuzzyTuned).kind(),
            ControllerKind::FuzzyTuned
        );
        assert!(!ControllerKind::ALL.contains(&ControllerKind::FuzzyTuned));
    }

    #[test]
    fn defaults_validate() {
        for k in ControllerKind::ALL_WITH_TUNED {
            ControllerConfig::default_for(k).validate().unwrap();
        }
    }
}
