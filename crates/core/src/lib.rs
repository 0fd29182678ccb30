//! Boundary types shared by the bench (`absbench-plant`), the controllers (`absbench-control`) and the
//! runner (`absbench-sim`).
//!
//! A controller only ever sees a [`Measurement`] and returns a [`BrakeCommand`]. The plant never depends
//! on the controllers and the controllers never depend on the plant: this crate is the only thing they
//! share, so the compiler enforces the separation between true state and what a controller may see.
//!
//! ```
//! use absbench_core::{units, BrakeCommand, Controller, Measurement, Signals};
//!
//! /// The driver's demand passes straight through.
//! struct PassThrough;
//! impl Controller for PassThrough {
//!     fn name(&self) -> &'static str { "pass-through" }
//!     fn reset(&mut self) {}
//!     fn step(&mut self, meas: &Measurement, _dt_s: f64, signals: &mut Signals) -> BrakeCommand {
//!         *signals = Signals::default();
//!         BrakeCommand { pressure_pa: meas.driver_demand_pa }
//!     }
//! }
//!
//! let mut c = PassThrough;
//! let meas = Measurement { driver_demand_pa: 50.0 * units::BAR_TO_PA, ..Measurement::default() };
//! let cmd = c.step(&meas, 0.01, &mut Signals::default());
//! assert_eq!(cmd.pressure_pa, 5.0e6);
//! ```

pub mod conventions;
pub mod io;
pub mod nominal;
pub mod units;

/// What a controller may see at one control instant: sensor readings only, never the true state.
///
/// Produced by the bench's sensors (`absbench-plant`), consumed by [`Controller::step`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Measurement {
    /// Time of the sample, s.
    pub t_s: f64,
    /// Measured wheel angular speed, rad/s (from the notched-disc sensor; ≥ 0 when healthy).
    pub wheel_omega_rad_s: f64,
    /// Measured brake (caliper line) pressure, Pa.
    pub brake_pressure_pa: f64,
    /// The driver's brake-pressure demand (pedal), Pa. ABS may only reduce it.
    pub driver_demand_pa: f64,
    /// Measured belt speed, m/s: the bench's "real" speed sensor. The paper's controller does not use it
    /// (it estimates the belt speed); it is here for baselines that are explicitly allowed a reference
    /// speed and for traces. `NaN` when the bench has no such sensor.
    pub belt_speed_mps: f64,
    /// Ground truth for the `oracle` controller only. The runner fills it only for controllers whose
    /// [`Controller::wants_truth`] is `true`; every other controller gets `None`.
    pub truth: Option<Truth>,
}

/// The true state a reference ("oracle") controller is allowed to know. Never given to real controllers.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Truth {
    /// True belt (vehicle) speed, m/s.
    pub belt_speed_mps: f64,
    /// True wheel angular speed, rad/s.
    pub wheel_omega_rad_s: f64,
    /// Slip at the peak of the current surface's µ–s curve, s* (dimensionless, in [0, 1]).
    pub peak_slip: f64,
    /// Peak friction coefficient of the current surface, µ* (dimensionless).
    pub peak_mu: f64,
    /// True caliper pressure, Pa.
    pub caliper_pressure_pa: f64,
}

/// A controller's output: the pressure command sent to the proportional valve.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BrakeCommand {
    /// Commanded caliper pressure, Pa (≥ 0; the actuator clips it to its maximum).
    pub pressure_pa: f64,
}

/// Bit flags reported in [`Signals::fault`].
pub mod fault {
    /// No fault.
    pub const NONE: u32 = 0;
    /// The wheel-speed measurement was not finite or was negative.
    pub const WHEEL_SPEED_INVALID: u32 = 1 << 0;
    /// The pressure measurement was not finite or was negative / implausibly high.
    pub const PRESSURE_INVALID: u32 = 1 << 1;
    /// The driver demand was not finite or negative.
    pub const DEMAND_INVALID: u32 = 1 << 2;
    /// The time step was not finite or not positive.
    pub const DT_INVALID: u32 = 1 << 3;
    /// An internal estimate went non-finite and was reset.
    pub const ESTIMATE_RESET: u32 = 1 << 4;
    /// A measurement was finite but physically implausible (e.g. a jump no wheel can make).
    pub const IMPLAUSIBLE: u32 = 1 << 5;
    /// A fuzzy block fired no rule: its output is the midpoint of its range (MATLAB's
    /// convention), not an answer to its inputs.
    pub const FUZZY_NO_RULE_FIRED: u32 = 1 << 6;
    /// A fuzzy block's output was not finite (NaN or infinite).
    pub const FUZZY_NON_FINITE: u32 = 1 << 7;
    /// A fuzzy block's output left the range of its role and was clamped to it.
    pub const FUZZY_SATURATED: u32 = 1 << 8;

    /// Every flag with its name, as messages and reports print it.
    pub const ALL: &[(u32, &str)] = &[
        (WHEEL_SPEED_INVALID, "wheel-speed-invalid"),
        (PRESSURE_INVALID, "pressure-invalid"),
        (DEMAND_INVALID, "demand-invalid"),
        (DT_INVALID, "dt-invalid"),
        (ESTIMATE_RESET, "estimate-reset"),
        (IMPLAUSIBLE, "implausible"),
        (FUZZY_NO_RULE_FIRED, "fuzzy-no-rule-fired"),
        (FUZZY_NON_FINITE, "fuzzy-non-finite"),
        (FUZZY_SATURATED, "fuzzy-saturated"),
    ];
}

/// A controller's internal signals at one control instant, for traces and metrics (the paper's Table II
/// outputs that belong to the controller). Every field is `NaN` when the controller does not produce it.
///
/// A fixed struct rather than a free-form slice: the metrics (µ̂ and v̂ errors, road-type accuracy) need
/// the same named channels from every controller, and a struct costs nothing on the hot path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Signals {
    /// Estimated friction coefficient µ̂ (dimensionless).
    pub mu_est: f64,
    /// Estimated belt speed v̂, m/s.
    pub belt_speed_est_mps: f64,
    /// Estimated slip ŝ (dimensionless, braking positive).
    pub slip_est: f64,
    /// Road type from the road-type block, in [0, 1] (0 = low adherence, 1 = high).
    pub road_type: f64,
    /// Slip reference s_ref (dimensionless).
    pub slip_ref: f64,
    /// Slip error e = s_ref − ŝ.
    pub slip_error: f64,
    /// Change of the slip error over one sample, de = e(t) − e(t − tm).
    pub slip_error_delta: f64,
    /// Raw output of the pressure fuzzy block (before clipping), Pa.
    pub pressure_block_pa: f64,
    /// 1 while ABS is modulating the pressure, 0 while the driver's demand passes through.
    pub abs_active: f64,
    /// Fault flags, see [`fault`]; 0 when healthy.
    pub fault: u32,
}

impl Default for Signals {
    fn default() -> Self {
        Self {
            mu_est: f64::NAN,
            belt_speed_est_mps: f64::NAN,
            slip_est: f64::NAN,
            road_type: f64::NAN,
            slip_ref: f64::NAN,
            slip_error: f64::NAN,
            slip_error_delta: f64::NAN,
            pressure_block_pa: f64::NAN,
            abs_active: f64::NAN,
            fault: fault::NONE,
        }
    }
}

/// A brake controller: called once per control period with the latest measurements.
///
/// Implementations must be deterministic and must not allocate in [`Controller::step`].
pub trait Controller: Send {
    /// Short kind name, as used on the command line (`paper-fuzzy`, `bang-bang`, …).
    fn name(&self) -> &'static str;
    /// Whether this controller is a reference that may see the ground truth ([`Measurement::truth`]).
    fn wants_truth(&self) -> bool {
        false
    }
    /// Return to the state at construction (start of a run).
    fn reset(&mut self);
    /// One control period. `dt_s` is the time since the previous call (the sample time, 0.01 s by
    /// default). Writes its internal signals into `signals` and returns the pressure command.
    /// Must not allocate or panic, whatever the measurement holds.
    fn step(&mut self, meas: &Measurement, dt_s: f64, signals: &mut Signals) -> BrakeCommand;
}

impl<C: Controller + ?Sized> Controller for Box<C> {
    fn name(&self) -> &'static str {
        (**self).name()
    }
    fn wants_truth(&self) -> bool {
        (**self).wants_truth()
    }
    fn reset(&mut self) {
        (**self).reset()
    }
    fn step(&mut self, meas: &Measurement, dt_s: f64, signals: &mut Signals) -> BrakeCommand {
        (**self).step(meas, dt_s, signals)
    }
}
