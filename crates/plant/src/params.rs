//! Bench parameters (docs/model.md §1, the reconstructed Table V).

use crate::error::{PlantError, in_range, positive};
use crate::limits::{BenchLimits, bounds};
use absbench_core::nominal;
use absbench_core::units::G_MPS2;

/// The fixed-step integration method of the wheel and belt equations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Integrator {
    /// Linearly implicit (Rosenbrock–) Euler, first order: the wheel equation is treated implicitly
    /// through the local slope of the µ–s curve, which keeps it stable near lock and at low speed
    /// where the wheel equation is stiff; the belt equation is explicit. One friction evaluation per
    /// step. The default.
    #[default]
    SemiImplicitEuler,
    /// Classic fourth-order Runge–Kutta on (v, ω), with the friction curve frozen in time over the
    /// step. At low speed, where the wheel equation gets stiff, the step is split into enough
    /// sub-steps to stay inside RK4's stability region. Four friction evaluations per (sub-)step.
    Rk4,
}

impl Integrator {
    /// Kebab-case name (`semi-implicit-euler`, `rk4`).
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Self::SemiImplicitEuler => "semi-implicit-euler",
            Self::Rk4 => "rk4",
        }
    }

    /// Parses [`Integrator::name`].
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "semi-implicit-euler" => Some(Self::SemiImplicitEuler),
            "rk4" => Some(Self::Rk4),
            _ => None,
        }
    }
}

/// Physical parameters of the tire test bench, SI units. `Default` is the bench's nominal numbers,
/// [`absbench_core::nominal`] (reconstructed: the paper's Table V was lost; these fit every
/// constraint in its text), with the range table [`BenchLimits::default`].
///
/// # Model
///
/// Paper eq. 2–3, with TM = 0 while braking (clutch open):
///
/// ```text
/// Iw · dω/dt = Fx · re − TB               wheel
/// (IB / RT) · dv/dt = TM − Fx · RT         belt + drums, v = belt surface speed
/// Fx = µ(s) · Fz,   TB = KB · pad · PB,   s = (v − ω·re) / max(v, v_min)   (eq. 1)
/// ```
///
/// With the default `IB = (Fz/g)·RT²` the belt decelerates at exactly `µ·g`: the bench emulates a
/// quarter car.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BenchParams {
    /// Nominal vertical load Fz, N. Default 3200 (front wheel of a ≈ 1.1 t car). The load actually
    /// applied is the vertical actuator's ([`crate::BenchConfig::initial_setpoints`], then the test
    /// program's setpoints); this value sets the default belt inertia.
    pub normal_load_n: f64,
    /// Effective rolling radius re, m. Default 0.28.
    pub rolling_radius_m: f64,
    /// Wheel + hub + disc inertia Iw, kg·m². Default 1.2.
    pub wheel_inertia_kg_m2: f64,
    /// Brake gain KB, N·m/Pa. Default 15 N·m/bar = 15e-5 N·m/Pa.
    pub brake_gain_nm_per_pa: f64,
    /// Maximum caliper pressure, Pa. Default 100 bar = 1e7 Pa.
    pub max_pressure_pa: f64,
    /// Drum radius RT, m. Default 0.25 (only IB/RT² matters).
    pub drum_radius_m: f64,
    /// Belt + drum inertia IB, kg·m². Default (Fz/g)·RT² ≈ 20.39.
    pub belt_inertia_kg_m2: f64,
    /// Fixed integration step, s. Default 1e-4 (the 10-ms controller runs every 100 steps).
    pub dt_s: f64,
    /// The run ends when the belt speed is at or below this, m/s. Default 0.1.
    pub stop_speed_mps: f64,
    /// Integration method. Default [`Integrator::SemiImplicitEuler`].
    pub integrator: Integrator,
    /// The bench's physical ranges (belt speed, load, pressure, time step, actuators). Default
    /// [`BenchLimits::default`]; [`BenchParams::validate`] and [`crate::BenchConfig::validate`]
    /// check the other parameters against it.
    pub limits: BenchLimits,
}

impl Default for BenchParams {
    fn default() -> Self {
        Self {
            normal_load_n: nominal::NORMAL_LOAD_N,
            rolling_radius_m: nominal::ROLLING_RADIUS_M,
            wheel_inertia_kg_m2: nominal::WHEEL_INERTIA_KG_M2,
            brake_gain_nm_per_pa: nominal::BRAKE_GAIN_NM_PER_PA,
            max_pressure_pa: nominal::MAX_PRESSURE_PA,
            drum_radius_m: nominal::DRUM_RADIUS_M,
            belt_inertia_kg_m2: nominal::BELT_INERTIA_KG_M2,
            dt_s: nominal::PLANT_DT_S,
            stop_speed_mps: nominal::STOP_SPEED_MPS,
            integrator: Integrator::SemiImplicitEuler,
            limits: BenchLimits::default(),
        }
    }
}

impl BenchParams {
    /// The belt inertia that makes the belt decelerate at `µ·g` for the load `normal_load_n`:
    /// `(Fz/g)·RT²`, kg·m².
    #[must_use]
    pub fn quarter_car_belt_inertia_kg_m2(&self) -> f64 {
        self.normal_load_n / G_MPS2 * self.drum_radius_m * self.drum_radius_m
    }

    /// Checks every field against its physical range.
    ///
    /// # Errors
    ///
    /// [`PlantError::InvalidParam`] or [`PlantError::OutOfRange`] naming the first bad field, its
    /// value and the range: a malformed [`BenchLimits`] table; a nominal load that is not > 0 or
    /// outside `limits.normal_load_n`; a maximum pressure that is not > 0 or outside
    /// `limits.pressure_pa`; a step outside `limits.dt_s` (default [1e-6, 1e-2] s); radii, inertias,
    /// brake gain and stop speed outside their fixed bounds ([`crate::limits::bounds`]).
    pub fn validate(&self) -> Result<(), PlantError> {
        let l = &self.limits;
        l.validate()?;
        positive("normal_load_n", self.normal_load_n)?;
        l.check_normal_load_n(self.normal_load_n)
            .map_err(|e| PlantError::limit("normal_load_n", e))?;
        in_range(
            "rolling_radius_m",
            self.rolling_radius_m,
            bounds::ROLLING_RADIUS_M,
            "m",
        )?;
        in_range(
            "wheel_inertia_kg_m2",
            self.wheel_inertia_kg_m2,
            bounds::WHEEL_INERTIA_KG_M2,
            "kg·m²",
        )?;
        in_range(
            "brake_gain_nm_per_pa",
            self.brake_gain_nm_per_pa,
            bounds::BRAKE_GAIN_NM_PER_PA,
            "N·m/Pa",
        )?;
        positive("max_pressure_pa", self.max_pressure_pa)?;
        l.check_pressure_pa(self.max_pressure_pa)
            .map_err(|e| PlantError::limit("max_pressure_pa", e))?;
        in_range(
            "drum_radius_m",
            self.drum_radius_m,
            bounds::DRUM_RADIUS_M,
            "m",
        )?;
        in_range(
            "belt_inertia_kg_m2",
            self.belt_inertia_kg_m2,
            bounds::BELT_INERTIA_KG_M2,
            "kg·m²",
        )?;
        l.check_dt_s(self.dt_s)
            .map_err(|e| PlantError::limit("dt_s", e))?;
        in_range(
            "stop_speed_mps",
            self.stop_speed_mps,
            bounds::STOP_SPEED_MPS,
            "m/s",
        )
    }

    /// How many plant steps make one control period, checking that `dt_s` divides it.
    ///
    /// # Errors
    ///
    /// [`PlantError::InvalidParam`] on `dt_s` when the control period is not a whole number of
    /// steps (relative tolerance 1e-9), or on `control_period_s` when it is not positive.
    pub fn steps_per_control_period(&self, control_period_s: f64) -> Result<u64, PlantError> {
        positive("control_period_s", control_period_s)?;
        positive("dt_s", self.dt_s)?;
        let ratio = control_period_s / self.dt_s;
        let n = ratio.round();
        if n < 1.0 || (ratio - n).abs() > 1e-9 * ratio {
            return Err(PlantError::param(
                "dt_s",
                self.dt_s,
                format!(
                    "does not divide the control period {} s",
                    crate::fmt::fmt_num(control_period_s)
                ),
            ));
        }
        Ok(n as u64)
    }

    /// Checks that `dt_s` divides `control_period_s`; see [`BenchParams::steps_per_control_period`].
    ///
    /// # Errors
    ///
    /// As [`BenchParams::steps_per_control_period`].
    pub fn validate_control_period(&self, control_period_s: f64) -> Result<(), PlantError> {
        self.steps_per_control_period(control_period_s).map(|_| ())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn defaults_are_model_md() {
        let p = BenchParams::default();
        p.validate().unwrap();
        assert_relative_eq!(p.belt_inertia_kg_m2, 20.394, epsilon = 1e-3);
        assert_eq!(p.belt_inertia_kg_m2, p.quarter_car_belt_inertia_kg_m2());
        assert_eq!(p.steps_per_control_period(0.01).unwrap(), 100);
    }

    #[test]
    fn rejects_impossible_values_naming_field_and_value() {
        let check = |p: BenchParams, field: &str, value: &str| {
            let msg = p.validate().unwrap_err().to_string();
            assert!(msg.contains(field) && msg.contains(value), "{msg}");
        };
        let d = BenchParams::default();
        check(
            BenchParams {
                wheel_inertia_kg_m2: -1.2,
                ..d
            },
            "wheel_inertia_kg_m2",
            "-1.2",
        );
        check(
            BenchParams {
                rolling_radius_m: 0.0,
                ..d
            },
            "rolling_radius_m",
            "= 0",
        );
        check(
            BenchParams {
                dt_s: f64::NAN,
                ..d
            },
            "dt_s",
            "NaN",
        );
        check(BenchParams { dt_s: 0.1, ..d }, "dt_s", "0.1");
        check(
            BenchParams {
                stop_speed_mps: -0.5,
                ..d
            },
            "stop_speed_mps",
            "-0.5",
        );
    }

    #[test]
    fn control_period_must_be_a_whole_number_of_steps() {
        let p = BenchParams {
            dt_s: 3e-4,
            ..BenchParams::default()
        };
        let msg = p.validate_control_period(0.01).unwrap_err().to_string();
        assert!(msg.contains("dt_s") && msg.contains("0.0003"), "{msg}");
        assert_eq!(
            BenchParams { dt_s: 2.5e-4, ..p }
                .steps_per_control_period(0.01)
                .unwrap(),
            40
        );
        assert!(BenchParams::default().validate_control_period(0.0).is_err());
    }
}
