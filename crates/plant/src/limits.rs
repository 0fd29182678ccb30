//! The bench's range table: what the IMMa bench can physically do (belt speed, load, pressure, time
//! step, and the movement actuators), and the fixed physical bounds of the model's parameters.
//!
//! [`BenchLimits`] is a parameter of the bench ([`crate::BenchParams::limits`]): a scenario may
//! describe a bigger or smaller bench. The scenario validation, the application's supervisor and
//! test suites read it through the `check_*` methods, which name the quantity, the value and the
//! range in their error.

use crate::error::PlantError;
use crate::fmt::fmt_num;
use absbench_core::units::{BAR_TO_PA, kph_to_mps, mps_to_kph};
use std::fmt;

/// A closed range `[min, max]` of a quantity, SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Smallest allowed value.
    pub min: f64,
    /// Largest allowed value.
    pub max: f64,
}

impl Range {
    /// The range `[min, max]`.
    #[must_use]
    pub const fn new(min: f64, max: f64) -> Self {
        Self { min, max }
    }

    /// Whether `value` lies in `[min, max]` (never for NaN).
    #[must_use]
    pub fn contains(&self, value: f64) -> bool {
        value >= self.min && value <= self.max
    }

    /// `Ok` when `value` lies in the range, else a [`LimitError`] naming `quantity` and `unit`.
    ///
    /// # Errors
    ///
    /// [`LimitError`] when `value` is NaN or outside `[min, max]`.
    pub fn check(
        &self,
        quantity: &'static str,
        unit: &'static str,
        value: f64,
    ) -> Result<(), LimitError> {
        if self.contains(value) {
            Ok(())
        } else {
            Err(LimitError {
                quantity,
                value,
                range: *self,
                unit,
            })
        }
    }

    /// Whether the range is well formed: finite ends, `min ≤ max`.
    fn is_well_formed(&self) -> bool {
        self.min.is_finite() && self.max.is_finite() && self.min <= self.max
    }
}

impl fmt::Display for Range {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "[{}, {}]", fmt_num(self.min), fmt_num(self.max))
    }
}

/// A value outside the bench's range: names the quantity, the value and the range (SI units).
///
/// ```
/// use absbench_plant::BenchLimits;
/// let e = BenchLimits::default().check_normal_load_n(2e4).unwrap_err();
/// assert_eq!(e.to_string(), "normal_load_n = 20000 N is outside the bench's range [0, 10000] N");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("{quantity} = {} {unit} is outside the bench's range {range} {unit}", fmt_num(*.value))]
pub struct LimitError {
    /// The quantity, as a unit-suffixed name (`belt_speed_mps`, `normal_load_n`, …).
    pub quantity: &'static str,
    /// The offending value, SI.
    pub value: f64,
    /// The allowed range, SI.
    pub range: Range,
    /// The SI unit (`m/s`, `N`, `Pa`, `s`, `rad`, `m`).
    pub unit: &'static str,
}

/// The bench's physical ranges, SI units. `Default` is the IMMa bench as this project models it.
///
/// | quantity | default | source |
/// |---|---|---|
/// | belt speed | 0 … 200 km/h (55.6 m/s) | the bench's specification |
/// | vertical load Fz | 0 … 10 kN | design choice: a passenger-car tire bench (nominal 3.2 kN) |
/// | caliper pressure | 0 … 200 bar | design choice: rating of a passenger-car brake circuit (nominal maximum 100 bar) |
/// | plant time step | 1e-6 … 1e-2 s | below 1 µs a 10-s run takes 10⁷ steps and gains nothing; above 10 ms the step exceeds the control period |
/// | camber | ±8°, at most 20°/s | design choice: passenger-car tire-bench range |
/// | slip angle | ±15°, at most 40°/s | design choice: passenger-car tire-bench range |
/// | vertical load rate | at most 50 kN/s | design choice: a hydraulic load servo |
/// | lateral belt position | ±0.1 m, at most 0.2 m/s | design choice: ±100 mm of lateral travel |
///
/// The movement actuators ([`crate::movement`]) clamp their setpoints to these ranges and move no
/// faster than these rates; the scenario validation and the main application's supervisor refuse
/// a test program that asks for more.
///
/// ```
/// use absbench_plant::BenchLimits;
/// let limits = BenchLimits::default();
/// assert_eq!(limits.max_belt_speed_kph(), 200.0);
/// assert!(limits.check_belt_speed_mps(27.2).is_ok());
/// let e = limits.check_belt_speed_mps(60.0).unwrap_err();
/// assert_eq!(e.quantity, "belt_speed_mps");
/// assert!(e.to_string().contains("[0, 55.55"), "{e}");
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BenchLimits {
    /// Largest belt speed, m/s. Default 200 km/h ([`BenchLimits::max_belt_speed_kph`]); the belt
    /// speed range is `[0, max_belt_speed_mps]`.
    pub max_belt_speed_mps: f64,
    /// Vertical load Fz, N. Default [0, 10 000].
    pub normal_load_n: Range,
    /// Caliper pressure, Pa. Default [0, 200 bar]; `BenchParams::max_pressure_pa` must lie in it.
    pub pressure_pa: Range,
    /// Plant time step, s. Default [1e-6, 1e-2].
    pub dt_s: Range,
    /// Camber angle, rad. Default ±8°.
    pub camber_rad: Range,
    /// Slip angle, rad. Default ±15°.
    pub slip_angle_rad: Range,
    /// Lateral position of the wheel on the belt (0 = centre line), m. Default ±0.1.
    pub lateral_position_m: Range,
    /// Fastest camber movement, rad/s. Default 20°/s.
    pub camber_rate_rad_per_s: f64,
    /// Fastest slip-angle movement, rad/s. Default 40°/s.
    pub slip_angle_rate_rad_per_s: f64,
    /// Fastest vertical-load change, N/s. Default 50 000 N/s.
    pub normal_load_rate_n_per_s: f64,
    /// Fastest lateral belt movement, m/s. Default 0.2 m/s.
    pub lateral_rate_m_per_s: f64,
}

impl Default for BenchLimits {
    fn default() -> Self {
        let camber = 8.0_f64.to_radians();
        let slip_angle = 15.0_f64.to_radians();
        Self {
            max_belt_speed_mps: kph_to_mps(200.0),
            normal_load_n: Range::new(0.0, 10_000.0),
            pressure_pa: Range::new(0.0, 200.0 * BAR_TO_PA),
            dt_s: Range::new(1e-6, 1e-2),
            camber_rad: Range::new(-camber, camber),
            slip_angle_rad: Range::new(-slip_angle, slip_angle),
            lateral_position_m: Range::new(-0.1, 0.1),
            camber_rate_rad_per_s: 20.0_f64.to_radians(),
            slip_angle_rate_rad_per_s: 40.0_f64.to_radians(),
            normal_load_rate_n_per_s: 50_000.0,
            lateral_rate_m_per_s: 0.2,
        }
    }
}

impl BenchLimits {
    /// The largest belt speed in km/h (for files and reports).
    #[must_use]
    pub fn max_belt_speed_kph(&self) -> f64 {
        mps_to_kph(self.max_belt_speed_mps)
    }

    /// The same limits with the largest belt speed given in km/h.
    #[must_use]
    pub fn with_max_belt_speed_kph(self, kph: f64) -> Self {
        Self {
            max_belt_speed_mps: kph_to_mps(kph),
            ..self
        }
    }

    /// The belt speed range `[0, max_belt_speed_mps]`, m/s.
    #[must_use]
    pub fn belt_speed_mps(&self) -> Range {
        Range::new(0.0, self.max_belt_speed_mps)
    }

    /// Checks a belt speed, m/s (also the initial speed of a run).
    ///
    /// # Errors
    ///
    /// [`LimitError`] (`belt_speed_mps`) outside `[0, max_belt_speed_mps]` or NaN.
    pub fn check_belt_speed_mps(&self, value: f64) -> Result<(), LimitError> {
        self.belt_speed_mps().check("belt_speed_mps", "m/s", value)
    }

    /// Checks a vertical load, N.
    ///
    /// # Errors
    ///
    /// [`LimitError`] (`normal_load_n`) outside [`BenchLimits::normal_load_n`] or NaN.
    pub fn check_normal_load_n(&self, value: f64) -> Result<(), LimitError> {
        self.normal_load_n.check("normal_load_n", "N", value)
    }

    /// Checks a caliper pressure, Pa.
    ///
    /// # Errors
    ///
    /// [`LimitError`] (`pressure_pa`) outside [`BenchLimits::pressure_pa`] or NaN.
    pub fn check_pressure_pa(&self, value: f64) -> Result<(), LimitError> {
        self.pressure_pa.check("pressure_pa", "Pa", value)
    }

    /// Checks a plant time step, s.
    ///
    /// # Errors
    ///
    /// [`LimitError`] (`dt_s`) outside [`BenchLimits::dt_s`] or NaN.
    pub fn check_dt_s(&self, value: f64) -> Result<(), LimitError> {
        self.dt_s.check("dt_s", "s", value)
    }

    /// Checks a camber angle, rad.
    ///
    /// # Errors
    ///
    /// [`LimitError`] (`camber_rad`) outside [`BenchLimits::camber_rad`] or NaN.
    pub fn check_camber_rad(&self, value: f64) -> Result<(), LimitError> {
        self.camber_rad.check("camber_rad", "rad", value)
    }

    /// Checks a slip angle, rad.
    ///
    /// # Errors
    ///
    /// [`LimitError`] (`slip_angle_rad`) outside [`BenchLimits::slip_angle_rad`] or NaN.
    pub fn check_slip_angle_rad(&self, value: f64) -> Result<(), LimitError> {
        self.slip_angle_rad.check("slip_angle_rad", "rad", value)
    }

    /// Checks a lateral position of the wheel on the belt, m.
    ///
    /// # Errors
    ///
    /// [`LimitError`] (`lateral_position_m`) outside [`BenchLimits::lateral_position_m`] or NaN.
    pub fn check_lateral_position_m(&self, value: f64) -> Result<(), LimitError> {
        self.lateral_position_m
            .check("lateral_position_m", "m", value)
    }

    /// Checks the table itself: finite ranges with `min ≤ max`, a positive maximum belt speed,
    /// non-negative load and pressure, a positive time step.
    ///
    /// # Errors
    ///
    /// [`PlantError::InvalidParam`] naming the field (`limits.dt_s.min`, …) and its value.
    pub fn validate(&self) -> Result<(), PlantError> {
        let v = self.max_belt_speed_mps;
        if !(v.is_finite() && v > 0.0) {
            return Err(PlantError::param(
                "limits.max_belt_speed_mps",
                v,
                "must be finite and > 0",
            ));
        }
        let ranges: [(&str, &Range, f64); 6] = [
            ("normal_load_n", &self.normal_load_n, 0.0),
            ("pressure_pa", &self.pressure_pa, 0.0),
            ("dt_s", &self.dt_s, f64::MIN_POSITIVE),
            ("camber_rad", &self.camber_rad, f64::NEG_INFINITY),
            ("slip_angle_rad", &self.slip_angle_rad, f64::NEG_INFINITY),
            (
                "lateral_position_m",
                &self.lateral_position_m,
                f64::NEG_INFINITY,
            ),
        ];
        for (name, rate) in [
            ("camber_rate_rad_per_s", self.camber_rate_rad_per_s),
            ("slip_angle_rate_rad_per_s", self.slip_angle_rate_rad_per_s),
            ("normal_load_rate_n_per_s", self.normal_load_rate_n_per_s),
            ("lateral_rate_m_per_s", self.lateral_rate_m_per_s),
        ] {
            if !(rate.is_finite() && rate > 0.0) {
                return Err(PlantError::param(
                    format!("limits.{name}"),
                    rate,
                    "must be finite and > 0",
                ));
            }
        }
        for (name, r, lowest) in ranges {
            if !r.is_well_formed() {
                let (end, value) = if r.min.is_finite() && !r.max.is_finite() {
                    ("max", r.max)
                } else {
                    ("min", r.min)
                };
                return Err(PlantError::param(
                    format!("limits.{name}.{end}"),
                    value,
                    format!("the range {r} must have finite ends with min <= max"),
                ));
            }
            if r.min < lowest {
                return Err(PlantError::param(
                    format!("limits.{name}.min"),
                    r.min,
                    if lowest == 0.0 {
                        "must be >= 0"
                    } else {
                        "must be > 0"
                    },
                ));
            }
        }
        Ok(())
    }
}

/// Fixed physical bounds of the model's parameters (SI). Values outside them are refused by
/// [`crate::BenchParams::validate`] and [`crate::HydraulicParams::validate`]: they describe no
/// tire test bench, and some of them break the numerics (a belt inertia of 1e-9 kg·m² stops the
/// belt within a few steps; a dead time of 1e12 steps would allocate terabytes).
pub mod bounds {
    use super::Range;
    use absbench_core::units::BAR_TO_PA;

    /// Rolling radius re, m: 0.1 … 1 (passenger-car tires are 0.25–0.40 m).
    pub const ROLLING_RADIUS_M: Range = Range::new(0.1, 1.0);
    /// Wheel + hub + disc inertia Iw, kg·m²: 0.05 … 50 (a passenger-car wheel is ≈ 1).
    pub const WHEEL_INERTIA_KG_M2: Range = Range::new(0.05, 50.0);
    /// Drum radius RT, m: 0.05 … 2.
    pub const DRUM_RADIUS_M: Range = Range::new(0.05, 2.0);
    /// Belt + drum inertia IB, kg·m²: 0.1 … 1e4 (the quarter-car value for 3.2 kN on 0.25-m drums
    /// is ≈ 20).
    pub const BELT_INERTIA_KG_M2: Range = Range::new(0.1, 1.0e4);
    /// Brake gain KB, N·m/Pa: 0.5 … 100 N·m/bar (nominal 15 N·m/bar).
    pub const BRAKE_GAIN_NM_PER_PA: Range = Range::new(0.5 / BAR_TO_PA, 100.0 / BAR_TO_PA);
    /// Stop speed of a run, m/s: 0 … 10.
    pub const STOP_SPEED_MPS: Range = Range::new(0.0, 10.0);
    /// Pad friction factor on KB (dimensionless): 0 … 10.
    pub const PAD_FRICTION: Range = Range::new(0.0, 10.0);
    /// Valve dead time, s: 0 … 1.
    pub const DEAD_TIME_S: Range = Range::new(0.0, 1.0);
    /// Longest dead-time buffer, in plant steps (`dead_time_s / dt_s`): 1e6 (8 MB).
    pub const MAX_DEAD_TIME_STEPS: f64 = 1.0e6;
    /// Valve time constant τ, s: 0 … 1.
    pub const TIME_CONSTANT_S: Range = Range::new(0.0, 1.0);
    /// Pressure rise and fall rates, Pa/s: 0.1 bar/s … 1e7 bar/s (the top is "unlimited" in
    /// practice: 1000 bar per default step).
    pub const PRESSURE_RATE_PA_PER_S: Range = Range::new(1.0e4, 1.0e12);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_valid_and_checks_name_the_quantity() {
        let l = BenchLimits::default();
        l.validate().unwrap();
        assert!((l.max_belt_speed_kph() - 200.0).abs() < 1e-12);
        assert!(l.check_belt_speed_mps(55.0).is_ok());
        assert!(l.check_belt_speed_mps(f64::NAN).is_err());
        let e = l.check_belt_speed_mps(-1.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "belt_speed_mps = -1 m/s is outside the bench's range [0, 55.55555555555556] m/s"
        );
        assert_eq!(
            l.check_pressure_pa(3e7).unwrap_err().to_string(),
            "pressure_pa = 3e7 Pa is outside the bench's range [0, 2e7] Pa"
        );
        assert_eq!(
            l.check_dt_s(1e-12).unwrap_err().to_string(),
            "dt_s = 1e-12 s is outside the bench's range [1e-6, 0.01] s"
        );
        assert!(l.check_camber_rad(0.1).is_ok());
        assert_eq!(l.check_camber_rad(0.2).unwrap_err().quantity, "camber_rad");
        assert!(l.check_slip_angle_rad(-0.25).is_ok());
        assert!(l.check_slip_angle_rad(-0.3).is_err());
        assert!(l.check_lateral_position_m(0.1).is_ok());
        assert!(l.check_lateral_position_m(0.11).is_err());
        assert!(l.check_normal_load_n(1e4).is_ok());
        let faster = l.with_max_belt_speed_kph(250.0);
        assert!(faster.check_belt_speed_mps(60.0).is_ok());
    }

    #[test]
    fn validate_refuses_malformed_tables() {
        let d = BenchLimits::default();
        let msg = |l: BenchLimits| l.validate().unwrap_err().to_string();
        assert!(
            msg(BenchLimits {
                max_belt_speed_mps: 0.0,
                ..d
            })
            .contains("limits.max_belt_speed_mps")
        );
        let m = msg(BenchLimits {
            dt_s: Range::new(1e-3, 1e-4),
            ..d
        });
        assert!(
            m.contains("limits.dt_s.min") && m.contains("min <= max"),
            "{m}"
        );
        let m = msg(BenchLimits {
            normal_load_n: Range::new(-5.0, 1e4),
            ..d
        });
        assert!(
            m.contains("limits.normal_load_n.min") && m.contains("-5"),
            "{m}"
        );
        let m = msg(BenchLimits {
            pressure_pa: Range::new(0.0, f64::INFINITY),
            ..d
        });
        assert!(
            m.contains("limits.pressure_pa.max") && m.contains("inf"),
            "{m}"
        );
        let m = msg(BenchLimits {
            dt_s: Range::new(0.0, 1e-2),
            ..d
        });
        assert!(m.contains("limits.dt_s.min") && m.contains("> 0"), "{m}");
    }
}
