//! The controller's knowledge of the bench (the paper's Table V).

use absbench_core::nominal;

use crate::error::{ControlError, check_positive};

/// What a controller knows about the bench it runs on (paper Table V, reconstructed in docs/model.md §1).
///
/// These are the controller's *model* of the bench, not the bench itself: a scenario may give the
/// controller a wrong model on purpose to test robustness. All fields SI.
///
/// # Model
///
/// Wheel (paper eq. 3, first line): `Iw·ω̇ = µ·Fz·re − PB·KB`.
/// Belt + drums (eq. 3, second line): `(IB/RT)·v̇ = TM − µ·Fz·RT`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BenchModel {
    /// Vertical load on the wheel Fz, N. Default 3200 N.
    pub normal_load_n: f64,
    /// Effective rolling radius re, m. Default 0.28 m.
    pub rolling_radius_m: f64,
    /// Wheel + hub + disc inertia Iw, kg·m². Default 1.2 kg·m².
    pub wheel_inertia_kg_m2: f64,
    /// Brake gain KB (torque per caliper pressure), N·m/Pa. Default 15 N·m/bar = 1.5e-4 N·m/Pa.
    pub brake_gain_nm_per_pa: f64,
    /// Driver drum radius RT, m. Default 0.25 m.
    pub drum_radius_m: f64,
    /// Belt + drum inertia IB, kg·m². Default (Fz/g)·RT² ≈ 20.39 kg·m² (a quarter car).
    pub belt_inertia_kg_m2: f64,
    /// Largest caliper pressure the hydraulics can give, Pa. Default 100 bar = 1e7 Pa.
    pub max_pressure_pa: f64,
}

impl Default for BenchModel {
    fn default() -> Self {
        Self {
            normal_load_n: nominal::NORMAL_LOAD_N,
            rolling_radius_m: nominal::ROLLING_RADIUS_M,
            wheel_inertia_kg_m2: nominal::WHEEL_INERTIA_KG_M2,
            brake_gain_nm_per_pa: nominal::BRAKE_GAIN_NM_PER_PA,
            drum_radius_m: nominal::DRUM_RADIUS_M,
            belt_inertia_kg_m2: nominal::BELT_INERTIA_KG_M2,
            max_pressure_pa: nominal::MAX_PRESSURE_PA,
        }
    }
}

impl BenchModel {
    /// Checks that every field is finite and positive.
    ///
    /// # Errors
    ///
    /// [`ControlError::InvalidParam`] naming the first bad field.
    pub fn validate(&self) -> Result<(), ControlError> {
        const C: &str = "bench model";
        check_positive(C, "normal_load_n", self.normal_load_n)?;
        check_positive(C, "rolling_radius_m", self.rolling_radius_m)?;
        check_positive(C, "wheel_inertia_kg_m2", self.wheel_inertia_kg_m2)?;
        check_positive(C, "brake_gain_nm_per_pa", self.brake_gain_nm_per_pa)?;
        check_positive(C, "drum_radius_m", self.drum_radius_m)?;
        check_positive(C, "belt_inertia_kg_m2", self.belt_inertia_kg_m2)?;
        check_positive(C, "max_pressure_pa", self.max_pressure_pa)?;
        Ok(())
    }

    /// The RLS regressor Φ = Fz·re/Iw of eq. 4, 1/s².
    #[must_use]
    pub fn regressor_rad_s2(&self) -> f64 {
        self.normal_load_n * self.rolling_radius_m / self.wheel_inertia_kg_m2
    }

    /// The caliper pressure whose brake torque balances the friction torque at `mu`:
    /// `PB = µ·Fz·re/KB`, Pa (the equilibrium pressure of eq. 3 with ω̇ = 0).
    #[must_use]
    pub fn balance_pressure_pa(&self, mu: f64) -> f64 {
        mu * self.normal_load_n * self.rolling_radius_m / self.brake_gain_nm_per_pa
    }

    /// The largest wheel angular acceleration magnitude the model allows, rad/s²: full brake torque
    /// plus the friction torque at µ = 1.5. Measurements implying four times this are implausible.
    #[must_use]
    pub fn max_wheel_accel_rad_s2(&self) -> f64 {
        (self.brake_gain_nm_per_pa * self.max_pressure_pa
            + 1.5 * self.normal_load_n * self.rolling_radius_m)
            / self.wheel_inertia_kg_m2
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use absbench_core::units::BAR_TO_PA;

    #[test]
    fn default_is_model_md() {
        let m = BenchModel::default();
        m.validate().unwrap();
        assert!((m.belt_inertia_kg_m2 - 20.394).abs() < 1e-3);
        // Lock pressure on dry asphalt (µ* = 1.17) ≈ 70 bar (docs/model.md §1).
        assert!((m.balance_pressure_pa(1.17) / BAR_TO_PA - 69.9).abs() < 0.1);
    }

    #[test]
    fn validate_names_the_field() {
        let m = BenchModel {
            wheel_inertia_kg_m2: f64::NAN,
            ..BenchModel::default()
        };
        let e = m.validate().unwrap_err().to_string();
        assert!(e.contains("wheel_inertia_kg_m2"), "{e}");
    }
}
