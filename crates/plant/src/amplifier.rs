//! The proportional valve's amplifier card: the known voltage–pressure relationship through which the
//! braking control drives the valve (paper Section II, Fig. 4, process 1).
//!
//! The card maps a command voltage `u ∈ [0, max_voltage_v]` linearly onto a pressure setpoint
//! `p = u · pressure_per_volt_pa_per_v`. A controller's pressure command reaches the valve as
//! `p → u = p / gain (clamped to [0, max_voltage_v]) → gain · u`, both in `absbench run` and in the
//! main application, whose command frames carry `u`: the same two operations in the same order, so
//! that a lockstep test over the network reproduces an offline run bit for bit.
//!
//! Default: 0–10 V onto 0 … the bench's maximum pressure (design choice: the usual industrial
//! 0–10 V analogue input of a proportional pressure valve's amplifier).

use crate::error::{PlantError, in_range};
use crate::limits::Range;

/// Range of the amplifier's full-scale voltage, V.
pub const MAX_VOLTAGE_RANGE_V: Range = Range::new(0.1, 100.0);

/// The amplifier card's voltage–pressure map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValveAmplifier {
    /// Full-scale command voltage, V (default 10).
    pub max_voltage_v: f64,
    /// Pressure setpoint per volt, Pa/V (default: maximum pressure / 10 V).
    pub pressure_per_volt_pa_per_v: f64,
}

impl ValveAmplifier {
    /// The default card for a bench whose valve reaches `max_pressure_pa`: 0–10 V onto
    /// 0 … `max_pressure_pa`.
    #[must_use]
    pub fn for_max_pressure(max_pressure_pa: f64) -> Self {
        Self {
            max_voltage_v: 10.0,
            pressure_per_volt_pa_per_v: max_pressure_pa / 10.0,
        }
    }

    /// Checks the full-scale voltage (0.1 … 100 V) and that the gain is finite and > 0.
    ///
    /// # Errors
    ///
    /// [`PlantError::OutOfRange`] or [`PlantError::InvalidParam`] naming `amplifier.max_voltage_v`
    /// or `amplifier.pressure_per_volt_pa_per_v`.
    pub fn validate(&self) -> Result<(), PlantError> {
        in_range(
            "amplifier.max_voltage_v",
            self.max_voltage_v,
            MAX_VOLTAGE_RANGE_V,
            " V",
        )?;
        let g = self.pressure_per_volt_pa_per_v;
        if !(g.is_finite() && g > 0.0) {
            return Err(PlantError::param(
                "amplifier.pressure_per_volt_pa_per_v",
                g,
                "must be finite and > 0",
            ));
        }
        Ok(())
    }

    /// The command voltage for a pressure command, V, in `[0, max_voltage_v]` (NaN stays NaN).
    #[inline]
    #[must_use]
    pub fn voltage_for(&self, pressure_pa: f64) -> f64 {
        let u = pressure_pa / self.pressure_per_volt_pa_per_v;
        if u < 0.0 {
            0.0
        } else if u > self.max_voltage_v {
            self.max_voltage_v
        } else {
            u
        }
    }

    /// The valve's pressure setpoint for a command voltage, Pa (the voltage clamped to
    /// `[0, max_voltage_v]`; NaN stays NaN and the brake treats it as 0).
    #[inline]
    #[must_use]
    pub fn pressure_for(&self, voltage_v: f64) -> f64 {
        let u = if voltage_v < 0.0 {
            0.0
        } else if voltage_v > self.max_voltage_v {
            self.max_voltage_v
        } else {
            voltage_v
        };
        u * self.pressure_per_volt_pa_per_v
    }

    /// A pressure command as the valve receives it: `pressure_for(voltage_for(p))`.
    #[inline]
    #[must_use]
    pub fn through(&self, pressure_pa: f64) -> f64 {
        self.pressure_for(self.voltage_for(pressure_pa))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_map_is_linear_clamped_and_round_trips_closely() {
        let a = ValveAmplifier::for_max_pressure(1.0e7);
        a.validate().unwrap();
        assert_eq!(a.voltage_for(5.0e6), 5.0);
        assert_eq!(a.voltage_for(-1.0), 0.0);
        assert_eq!(a.voltage_for(2.0e7), 10.0);
        assert_eq!(a.pressure_for(11.0), 1.0e7);
        assert!(a.voltage_for(f64::NAN).is_nan());
        for p in [0.0, 1.0, 12_345.678, 3.3e6, 9.999_999e6] {
            let q = a.through(p);
            assert!((q - p).abs() <= 2.0 * f64::EPSILON * p, "{p} → {q}");
        }
        let bad = ValveAmplifier {
            max_voltage_v: 0.0,
            ..a
        };
        assert!(
            bad.validate()
                .unwrap_err()
                .to_string()
                .contains("max_voltage_v")
        );
    }
}
