//! `none`: the driver's demand passes straight through.

use absbench_core::{BrakeCommand, Controller, Measurement, Signals};

use crate::input::InputGuard;
use crate::model::BenchModel;

/// Parameters of [`PassThrough`]: only the bench it runs on (its maximum pressure clips the
/// demand). A scenario's `[controller]` table for `none` takes no keys but `kind`.
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PassThroughParams {
    /// The controller's model of the bench (only `max_pressure_pa` is used).
    #[cfg_attr(feature = "serde", serde(skip))]
    pub model: BenchModel,
    /// Nominal sample time, s (fallback for an invalid `dt_s`). Default 0.01 s.
    #[cfg_attr(feature = "serde", serde(skip))]
    pub sample_time_s: f64,
}

impl Default for PassThroughParams {
    fn default() -> Self {
        Self {
            model: BenchModel::default(),
            sample_time_s: 0.01,
        }
    }
}

impl PassThroughParams {
    /// Checks the model and the sample time.
    ///
    /// # Errors
    ///
    /// [`crate::ControlError::InvalidParam`] naming the first bad field.
    pub fn validate(&self) -> Result<(), crate::ControlError> {
        self.model.validate()?;
        crate::error::check_range(
            "none",
            "sample_time_s",
            self.sample_time_s,
            1e-6,
            1.0,
            "must be in [1e-6, 1] s",
        )
    }
}

/// No ABS: the driver's demand (clipped to [0, max pressure]) passes straight through, so the wheel
/// locks whenever the demand exceeds what it can take. An invalid demand is replaced by the last
/// valid one (0 if none) and flagged.
///
/// # Examples
///
/// ```
/// use absbench_control::{BenchModel, baseline::PassThrough};
/// use absbench_core::{Controller, Measurement, Signals};
/// let mut c = PassThrough::new(&BenchModel::default());
/// let meas = Measurement { driver_demand_pa: 4.0e6, ..Measurement::default() };
/// assert_eq!(c.step(&meas, 0.01, &mut Signals::default()).pressure_pa, 4.0e6);
/// ```
#[derive(Debug, Clone)]
pub struct PassThrough {
    guard: InputGuard,
}

impl PassThrough {
    /// A pass-through for `model` (only its maximum pressure is used).
    #[must_use]
    pub fn new(model: &BenchModel) -> Self {
        Self {
            guard: InputGuard::new(model, 0.01),
        }
    }

    /// A pass-through with `params` (the bench model and the nominal sample time).
    #[must_use]
    pub fn with_params(params: &PassThroughParams) -> Self {
        Self {
            guard: InputGuard::new(&params.model, params.sample_time_s),
        }
    }
}

impl Controller for PassThrough {
    fn name(&self) -> &'static str {
        "none"
    }

    fn reset(&mut self) {
        self.guard.reset();
    }

    fn step(&mut self, meas: &Measurement, dt_s: f64, signals: &mut Signals) -> BrakeCommand {
        let input = self.guard.check(meas, dt_s);
        *signals = Signals {
            abs_active: 0.0,
            fault: input.fault,
            ..Signals::default()
        };
        BrakeCommand {
            pressure_pa: input.ceiling_pa,
        }
    }
}
