//! `none`: the driver's demand passes straight through.

use absbench_core::{BrakeCommand, Controller, Measurement, Signals};

use crate::input::InputGuard;
use crate::model::BenchModel;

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
