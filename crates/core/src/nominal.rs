//! The bench's nominal numbers, in one place: the IMMa tire test bench as reconstructed from the
//! paper's text (its parameter tables were lost). The plant's `BenchParams::default`, the
//! controllers' `BenchModel::default` and the runner's metrics all start from these constants, so a
//! change here changes every default at once. They are defaults, not truths: every one is a
//! parameter a scenario can set.
//!
//! All values in SI units (bar and km/h appear only in the docs).
//!
//! ```
//! use absbench_core::nominal;
//! use absbench_core::units::G_MPS2;
//! // With IB = (Fz/g)·RT² the belt decelerates at µ·g: the bench emulates a quarter car.
//! let decel_per_mu = nominal::NORMAL_LOAD_N * nominal::DRUM_RADIUS_M.powi(2)
//!     / nominal::BELT_INERTIA_KG_M2;
//! assert!((decel_per_mu - G_MPS2).abs() < 1e-12);
//! ```

use crate::units::{BAR_TO_PA, G_MPS2};

/// Nominal vertical load on the wheel Fz, N: 3200 (the front wheel of a car of about 1.1 t).
pub const NORMAL_LOAD_N: f64 = 3200.0;

/// Effective rolling radius of the tyre re, m: 0.28.
pub const ROLLING_RADIUS_M: f64 = 0.28;

/// Inertia of wheel, hub and brake disc Iw, kg·m²: 1.2.
pub const WHEEL_INERTIA_KG_M2: f64 = 1.2;

/// Brake gain KB (brake torque per caliper pressure), N·m/Pa: 15 N·m/bar = 1.5e-4 N·m/Pa.
pub const BRAKE_GAIN_NM_PER_PA: f64 = 15.0 / BAR_TO_PA;

/// Largest caliper pressure of the hydraulics, Pa: 100 bar = 1e7 Pa.
pub const MAX_PRESSURE_PA: f64 = 100.0 * BAR_TO_PA;

/// Radius of the drums that drive the belt RT, m: 0.25 (only IB/RT² enters the belt equation).
pub const DRUM_RADIUS_M: f64 = 0.25;

/// Inertia of belt and drums IB, kg·m²: `(Fz/g)·RT²` ≈ 20.39, the value that makes the belt
/// decelerate at exactly µ·g under the nominal load (a quarter car).
pub const BELT_INERTIA_KG_M2: f64 = NORMAL_LOAD_N / G_MPS2 * DRUM_RADIUS_M * DRUM_RADIUS_M;

/// Fixed integration step of the plant, s: 1e-4 (100 steps per control period).
pub const PLANT_DT_S: f64 = 1.0e-4;

/// Sample time of the controllers, s: 0.01.
pub const CONTROL_PERIOD_S: f64 = 0.01;

/// Belt speed at which a run ends, m/s: 0.1 (the slip guard's floor).
pub const STOP_SPEED_MPS: f64 = 0.1;

/// Initial belt speed of the paper's tests, m/s: 27.2 (97.92 km/h).
pub const INITIAL_SPEED_MPS: f64 = 27.2;

/// Dead time of the proportional valve and the lines, s: 0.010.
pub const VALVE_DEAD_TIME_S: f64 = 0.010;

/// First-order time constant of the valve and caliper τ, s: 0.020.
pub const VALVE_TIME_CONSTANT_S: f64 = 0.020;

/// Largest rise rate of the caliper pressure, Pa/s: 3000 bar/s (a design choice: with τ = 20 ms it
/// binds only on steps above 60 bar, so the lag dominates).
pub const VALVE_RISE_RATE_PA_PER_S: f64 = 3000.0 * BAR_TO_PA;

/// Largest fall (dump) rate of the caliper pressure, Pa/s: 6000 bar/s (a design choice: binds only
/// on steps above 120 bar).
pub const VALVE_FALL_RATE_PA_PER_S: f64 = 6000.0 * BAR_TO_PA;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_are_the_documented_ones() {
        assert_eq!(BRAKE_GAIN_NM_PER_PA, 15.0e-5);
        assert_eq!(MAX_PRESSURE_PA, 1.0e7);
        assert!((BELT_INERTIA_KG_M2 - 20.394).abs() < 1e-3);
        assert_eq!((CONTROL_PERIOD_S / PLANT_DT_S).round(), 100.0);
        assert_eq!(VALVE_RISE_RATE_PA_PER_S, 3.0e8);
        assert_eq!(VALVE_FALL_RATE_PA_PER_S, 6.0e8);
    }
}
