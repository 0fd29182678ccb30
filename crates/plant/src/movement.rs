//! The bench's movement actuators (paper Section II, Fig. 4, process 2): tire camber, slip angle,
//! vertical load and the belt's lateral position, and the test program that drives them.
//!
//! Each actuator follows its setpoint through a rate limit and a first-order lag, per plant step:
//!
//! ```text
//! Δ = (setpoint − x) · (1 − e^(−dt/τ))      (exact discretisation of the lag; τ = 0: Δ = setpoint − x)
//! x ← x + clamp(Δ, −rate·dt, +rate·dt)
//! ```
//!
//! An actuator at its setpoint stays there bit for bit (Δ = 0). Setpoints are clamped to the bench's
//! ranges ([`crate::BenchLimits`]): a setpoint beyond an end stop drives the actuator to the stop.
//! The ranges and the largest rates are the bench's range table ([`crate::BenchLimits`]); the lags
//! are [`MovementParams`].

use crate::error::PlantError;
use crate::limits::{BenchLimits, Range};
use crate::schedule::Schedule;

/// The four movement setpoints (or positions), SI.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Setpoints {
    /// Tire camber angle γ, rad (positive: top of the tire leaning out, ISO).
    pub camber_rad: f64,
    /// Slip angle α, rad (angle between the wheel plane and the belt's direction of travel).
    pub slip_angle_rad: f64,
    /// Vertical load Fz, N.
    pub normal_load_n: f64,
    /// Lateral position of the wheel on the belt (0 = centre line), m.
    pub lateral_position_m: f64,
}

impl Setpoints {
    /// Straight-line braking at the load `normal_load_n`: no camber, no slip angle, centred.
    #[must_use]
    pub fn straight(normal_load_n: f64) -> Self {
        Self {
            normal_load_n,
            ..Self::default()
        }
    }

    /// The setpoints clamped to the bench's ranges (NaN stays NaN: [`MovementActuators::set`]
    /// replaces it by the current position).
    #[must_use]
    pub fn clamped(&self, limits: &BenchLimits) -> Self {
        let c = |x: f64, r: Range| x.clamp(r.min, r.max);
        Self {
            camber_rad: c(self.camber_rad, limits.camber_rad),
            slip_angle_rad: c(self.slip_angle_rad, limits.slip_angle_rad),
            normal_load_n: c(self.normal_load_n, limits.normal_load_n),
            lateral_position_m: c(self.lateral_position_m, limits.lateral_position_m),
        }
    }

    /// Whether all four are finite.
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.camber_rad.is_finite()
            && self.slip_angle_rad.is_finite()
            && self.normal_load_n.is_finite()
            && self.lateral_position_m.is_finite()
    }

    /// Checks the setpoints against the bench's ranges.
    ///
    /// # Errors
    ///
    /// [`PlantError::OutOfRange`] naming `{prefix}camber_rad`, … with the value and the range.
    pub fn validate(&self, prefix: &str, limits: &BenchLimits) -> Result<(), PlantError> {
        let named = |name: &str, e| PlantError::limit(format!("{prefix}{name}"), e);
        limits
            .check_camber_rad(self.camber_rad)
            .map_err(|e| named("camber_rad", e))?;
        limits
            .check_slip_angle_rad(self.slip_angle_rad)
            .map_err(|e| named("slip_angle_rad", e))?;
        limits
            .check_normal_load_n(self.normal_load_n)
            .map_err(|e| named("normal_load_n", e))?;
        limits
            .check_lateral_position_m(self.lateral_position_m)
            .map_err(|e| named("lateral_position_m", e))
    }
}

/// The lags of the movement actuators, s (their ranges and rate limits are [`BenchLimits`]).
///
/// Defaults (design choices for a passenger-car tire bench's hydraulic positioners): camber and
/// slip angle 0.05 s, vertical load 0.02 s, lateral belt position 0.1 s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MovementParams {
    /// Camber positioner time constant, s.
    pub camber_time_constant_s: f64,
    /// Slip-angle (steer) positioner time constant, s.
    pub slip_angle_time_constant_s: f64,
    /// Vertical load servo time constant, s.
    pub normal_load_time_constant_s: f64,
    /// Lateral belt positioner time constant, s.
    pub lateral_time_constant_s: f64,
}

impl Default for MovementParams {
    fn default() -> Self {
        Self {
            camber_time_constant_s: 0.05,
            slip_angle_time_constant_s: 0.05,
            normal_load_time_constant_s: 0.02,
            lateral_time_constant_s: 0.1,
        }
    }
}

/// The range of every actuator time constant, s: 0 (no lag) … 10.
pub const TIME_CONSTANT_RANGE_S: Range = Range::new(0.0, 10.0);

impl MovementParams {
    /// Checks each time constant lies in [`TIME_CONSTANT_RANGE_S`].
    ///
    /// # Errors
    ///
    /// [`PlantError::OutOfRange`] naming `movement.camber_time_constant_s`, … .
    pub fn validate(&self) -> Result<(), PlantError> {
        for (name, v) in [
            (
                "movement.camber_time_constant_s",
                self.camber_time_constant_s,
            ),
            (
                "movement.slip_angle_time_constant_s",
                self.slip_angle_time_constant_s,
            ),
            (
                "movement.normal_load_time_constant_s",
                self.normal_load_time_constant_s,
            ),
            (
                "movement.lateral_time_constant_s",
                self.lateral_time_constant_s,
            ),
        ] {
            crate::error::in_range(name, v, TIME_CONSTANT_RANGE_S, " s")?;
        }
        Ok(())
    }
}

/// One actuator: position, lag factor and largest move per step.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Axis {
    x: f64,
    alpha: f64,
    max_step: f64,
}

impl Axis {
    fn new(x0: f64, tau_s: f64, rate_per_s: f64, dt_s: f64) -> Self {
        let alpha = if tau_s > 0.0 {
            1.0 - (-dt_s / tau_s).exp()
        } else {
            1.0
        };
        Self {
            x: x0,
            alpha,
            max_step: rate_per_s * dt_s,
        }
    }

    #[inline]
    fn step(&mut self, setpoint: f64) {
        let d = (setpoint - self.x) * self.alpha;
        self.x += d.clamp(-self.max_step, self.max_step);
    }
}

/// The four actuators' state. No allocation.
#[derive(Debug, Clone, PartialEq)]
pub struct MovementActuators {
    limits: BenchLimits,
    setpoints: Setpoints,
    camber: Axis,
    slip_angle: Axis,
    load: Axis,
    lateral: Axis,
}

impl MovementActuators {
    /// Actuators at `initial` (positions and setpoints), stepping at `dt_s`.
    #[must_use]
    pub fn new(
        params: &MovementParams,
        limits: &BenchLimits,
        initial: Setpoints,
        dt_s: f64,
    ) -> Self {
        let initial = initial.clamped(limits);
        Self {
            limits: *limits,
            setpoints: initial,
            camber: Axis::new(
                initial.camber_rad,
                params.camber_time_constant_s,
                limits.camber_rate_rad_per_s,
                dt_s,
            ),
            slip_angle: Axis::new(
                initial.slip_angle_rad,
                params.slip_angle_time_constant_s,
                limits.slip_angle_rate_rad_per_s,
                dt_s,
            ),
            load: Axis::new(
                initial.normal_load_n,
                params.normal_load_time_constant_s,
                limits.normal_load_rate_n_per_s,
                dt_s,
            ),
            lateral: Axis::new(
                initial.lateral_position_m,
                params.lateral_time_constant_s,
                limits.lateral_rate_m_per_s,
                dt_s,
            ),
        }
    }

    /// Sets new setpoints, clamped to the bench's ranges; a non-finite setpoint holds that actuator
    /// where it is.
    pub fn set(&mut self, setpoints: &Setpoints) {
        let hold = |new: f64, x: f64| if new.is_finite() { new } else { x };
        let sp = Setpoints {
            camber_rad: hold(setpoints.camber_rad, self.camber.x),
            slip_angle_rad: hold(setpoints.slip_angle_rad, self.slip_angle.x),
            normal_load_n: hold(setpoints.normal_load_n, self.load.x),
            lateral_position_m: hold(setpoints.lateral_position_m, self.lateral.x),
        };
        self.setpoints = sp.clamped(&self.limits);
    }

    /// Holds every actuator where it is (setpoint = position).
    pub fn hold(&mut self) {
        self.setpoints = self.positions();
    }

    /// The current setpoints.
    #[must_use]
    pub fn setpoints(&self) -> Setpoints {
        self.setpoints
    }

    /// The actuators' positions.
    #[must_use]
    pub fn positions(&self) -> Setpoints {
        Setpoints {
            camber_rad: self.camber.x,
            slip_angle_rad: self.slip_angle.x,
            normal_load_n: self.load.x,
            lateral_position_m: self.lateral.x,
        }
    }

    /// Whether every actuator sits at its setpoint (then [`MovementActuators::step`] changes
    /// nothing).
    #[must_use]
    pub fn settled(&self) -> bool {
        self.positions() == self.setpoints
    }

    /// Advances every actuator by one plant step. No allocation.
    #[inline]
    pub fn step(&mut self) {
        let sp = self.setpoints;
        self.camber.step(sp.camber_rad);
        self.slip_angle.step(sp.slip_angle_rad);
        self.load.step(sp.normal_load_n);
        self.lateral.step(sp.lateral_position_m);
    }
}

/// What a movement schedule is a function of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MovementAxis {
    /// Time since the start, s.
    #[default]
    Time,
    /// Belt travel since the start, m.
    Distance,
}

/// A movement setpoint as a function of time or of belt distance.
#[derive(Debug, Clone, PartialEq)]
pub struct MovementSchedule {
    /// What the schedule's abscissa is.
    pub axis: MovementAxis,
    /// The setpoint over that abscissa (SI).
    pub schedule: Schedule,
}

impl MovementSchedule {
    /// A constant setpoint.
    #[must_use]
    pub fn constant(value: f64) -> Self {
        Self {
            axis: MovementAxis::Time,
            schedule: Schedule::constant(value),
        }
    }

    /// The setpoint at time `t_s` and belt distance `distance_m`. No allocation.
    #[must_use]
    pub fn at(&self, t_s: f64, distance_m: f64) -> f64 {
        match self.axis {
            MovementAxis::Time => self.schedule.at(t_s),
            MovementAxis::Distance => self.schedule.at(distance_m),
        }
    }
}

/// The test program's movements: one schedule per actuator (paper Table I).
#[derive(Debug, Clone, PartialEq)]
pub struct MovementProgram {
    /// Camber γ, rad.
    pub camber: MovementSchedule,
    /// Slip angle α, rad.
    pub slip_angle: MovementSchedule,
    /// Vertical load Fz, N (the scenario's `[load]`).
    pub normal_load: MovementSchedule,
    /// Lateral belt position, m.
    pub lateral_position: MovementSchedule,
}

impl MovementProgram {
    /// Constant setpoints.
    #[must_use]
    pub fn constant(sp: Setpoints) -> Self {
        Self {
            camber: MovementSchedule::constant(sp.camber_rad),
            slip_angle: MovementSchedule::constant(sp.slip_angle_rad),
            normal_load: MovementSchedule::constant(sp.normal_load_n),
            lateral_position: MovementSchedule::constant(sp.lateral_position_m),
        }
    }

    /// The setpoints at time `t_s` and belt distance `distance_m`. No allocation.
    #[must_use]
    pub fn at(&self, t_s: f64, distance_m: f64) -> Setpoints {
        Setpoints {
            camber_rad: self.camber.at(t_s, distance_m),
            slip_angle_rad: self.slip_angle.at(t_s, distance_m),
            normal_load_n: self.normal_load.at(t_s, distance_m),
            lateral_position_m: self.lateral_position.at(t_s, distance_m),
        }
    }

    /// The setpoints at the start (t = 0, distance 0): where the actuators begin.
    #[must_use]
    pub fn initial(&self) -> Setpoints {
        self.at(0.0, 0.0)
    }
}

impl Default for MovementProgram {
    fn default() -> Self {
        Self::constant(Setpoints::straight(absbench_core::nominal::NORMAL_LOAD_N))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn actuators(tau_s: f64) -> MovementActuators {
        let p = MovementParams {
            camber_time_constant_s: tau_s,
            slip_angle_time_constant_s: tau_s,
            normal_load_time_constant_s: tau_s,
            lateral_time_constant_s: tau_s,
        };
        MovementActuators::new(
            &p,
            &BenchLimits::default(),
            Setpoints::straight(3200.0),
            1e-4,
        )
    }

    #[test]
    fn at_its_setpoint_an_actuator_does_not_move_bit_for_bit() {
        let mut a = actuators(0.05);
        let before = a.positions();
        for _ in 0..1000 {
            a.step();
        }
        assert_eq!(a.positions(), before);
        assert!(a.settled());
    }

    #[test]
    fn the_rate_limit_bounds_the_speed_and_the_lag_settles() {
        let l = BenchLimits::default();
        let mut a = actuators(0.0);
        a.set(&Setpoints {
            slip_angle_rad: 4.0_f64.to_radians(),
            ..Setpoints::straight(3200.0)
        });
        a.step();
        let moved = a.positions().slip_angle_rad;
        assert!(
            (moved - l.slip_angle_rate_rad_per_s * 1e-4).abs() < 1e-15,
            "{moved}"
        );
        for _ in 0..100_000 {
            a.step();
        }
        assert_eq!(a.positions().slip_angle_rad, 4.0_f64.to_radians());
        let mut lagged = actuators(0.05);
        lagged.set(&Setpoints {
            normal_load_n: 3300.0,
            ..Setpoints::straight(3200.0)
        });
        // 100 N is within the rate limit: a pure first-order lag, 63 % after τ.
        for _ in 0..500 {
            lagged.step();
        }
        let x = lagged.positions().normal_load_n;
        assert!(
            (x - (3200.0 + 100.0 * (1.0 - (-1.0_f64).exp()))).abs() < 1e-6,
            "{x}"
        );
    }

    #[test]
    fn setpoints_are_clamped_and_nan_holds() {
        let l = BenchLimits::default();
        let mut a = actuators(0.0);
        a.set(&Setpoints {
            camber_rad: 1.0,
            slip_angle_rad: f64::NAN,
            normal_load_n: 1e9,
            lateral_position_m: -5.0,
        });
        let sp = a.setpoints();
        assert_eq!(sp.camber_rad, l.camber_rad.max);
        assert_eq!(sp.slip_angle_rad, 0.0);
        assert_eq!(sp.normal_load_n, l.normal_load_n.max);
        assert_eq!(sp.lateral_position_m, l.lateral_position_m.min);
        a.hold();
        assert!(a.settled());
    }

    #[test]
    fn a_program_reads_time_or_distance() {
        let p = MovementProgram {
            slip_angle: MovementSchedule {
                axis: MovementAxis::Distance,
                schedule: Schedule::steps(vec![(0.0, 0.0), (10.0, 0.07)]).unwrap(),
            },
            ..MovementProgram::default()
        };
        assert_eq!(p.at(100.0, 9.9).slip_angle_rad, 0.0);
        assert_eq!(p.at(0.0, 10.0).slip_angle_rad, 0.07);
        assert_eq!(
            p.initial(),
            Setpoints::straight(absbench_core::nominal::NORMAL_LOAD_N)
        );
    }
}
