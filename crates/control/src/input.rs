//! Validation of the measurements every controller sees (the fault handling shared by all of them).
//!
//! A measurement is *invalid* when it is not finite, negative, or physically implausible for the
//! [`BenchModel`]:
//! - wheel speed above [`MAX_WHEEL_SPEED_RAD_S`], or a change since the previous valid sample that
//!   needs more than four times [`BenchModel::max_wheel_accel_rad_s2`] (after
//!   [`JUMP_RESYNC_SAMPLES`] such rejections in a row the new level is accepted as real);
//! - brake pressure below −1 bar (a sensor offset up to that is clamped to 0) or above 1.5 times
//!   the model's maximum pressure;
//! - driver demand negative or not finite (values above the maximum pressure are clipped to it);
//! - a time step that is not finite, ≤ 0 or above 1 s (the nominal sample time is used instead).
//!
//! Invalid values are reported as `None` with the matching [`fault`] flags set.

use absbench_core::{Measurement, fault, units::BAR_TO_PA};

use crate::model::BenchModel;

/// Largest plausible wheel speed, rad/s (280 m/s at re = 0.28 m, far above any bench speed).
pub const MAX_WHEEL_SPEED_RAD_S: f64 = 1000.0;

/// After this many implausible wheel-speed jumps in a row, the new level is accepted.
pub const JUMP_RESYNC_SAMPLES: u32 = 3;

/// One sample's validated inputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Inputs {
    /// Measured wheel speed, rad/s, if valid.
    pub omega_rad_s: Option<f64>,
    /// Measured brake pressure, Pa (≥ 0), if valid.
    pub pressure_pa: Option<f64>,
    /// The command ceiling: the driver's demand (the last valid one if this one is invalid, 0 if
    /// there never was one), clipped to the model's maximum pressure, Pa.
    pub ceiling_pa: f64,
    /// The time step to use, s.
    pub dt_s: f64,
    /// Fault flags raised by the checks.
    pub fault: u32,
}

/// Stateful measurement checker (it remembers the last valid wheel speed and demand).
#[derive(Debug, Clone)]
pub(crate) struct InputGuard {
    max_pressure_pa: f64,
    max_pressure_meas_pa: f64,
    max_wheel_accel_rad_s2: f64,
    nominal_dt_s: f64,
    prev_omega_rad_s: Option<f64>,
    rejected_jumps: u32,
    last_demand_pa: Option<f64>,
}

impl InputGuard {
    /// A guard for `model`, with `nominal_dt_s` as the fallback time step.
    pub fn new(model: &BenchModel, nominal_dt_s: f64) -> Self {
        Self {
            max_pressure_pa: model.max_pressure_pa,
            max_pressure_meas_pa: 1.5 * model.max_pressure_pa,
            max_wheel_accel_rad_s2: 4.0 * model.max_wheel_accel_rad_s2(),
            nominal_dt_s,
            prev_omega_rad_s: None,
            rejected_jumps: 0,
            last_demand_pa: None,
        }
    }

    /// Back to the state at construction.
    pub fn reset(&mut self) {
        self.prev_omega_rad_s = None;
        self.rejected_jumps = 0;
        self.last_demand_pa = None;
    }

    /// Checks one sample.
    pub fn check(&mut self, meas: &Measurement, dt_s: f64) -> Inputs {
        let mut fault = fault::NONE;
        let dt_s = if dt_s.is_finite() && dt_s > 0.0 && dt_s <= 1.0 {
            dt_s
        } else {
            fault |= fault::DT_INVALID;
            self.nominal_dt_s
        };

        let d = meas.driver_demand_pa;
        if d.is_finite() && d >= 0.0 {
            self.last_demand_pa = Some(d.min(self.max_pressure_pa));
        } else {
            fault |= fault::DEMAND_INVALID;
        }
        let ceiling_pa = self.last_demand_pa.unwrap_or(0.0);

        let p = meas.brake_pressure_pa;
        let pressure_pa = if !p.is_finite() {
            fault |= fault::PRESSURE_INVALID;
            None
        } else if !(-BAR_TO_PA..=self.max_pressure_meas_pa).contains(&p) {
            fault |= fault::PRESSURE_INVALID | fault::IMPLAUSIBLE;
            None
        } else {
            Some(p.max(0.0))
        };

        let w = meas.wheel_omega_rad_s;
        let omega_rad_s = if !w.is_finite() || w < 0.0 {
            fault |= fault::WHEEL_SPEED_INVALID;
            None
        } else if w > MAX_WHEEL_SPEED_RAD_S {
            fault |= fault::WHEEL_SPEED_INVALID | fault::IMPLAUSIBLE;
            None
        } else {
            match self.prev_omega_rad_s {
                Some(prev)
                    if (w - prev).abs() > self.max_wheel_accel_rad_s2 * dt_s
                        && self.rejected_jumps < JUMP_RESYNC_SAMPLES =>
                {
                    self.rejected_jumps += 1;
                    fault |= fault::WHEEL_SPEED_INVALID | fault::IMPLAUSIBLE;
                    None
                }
                _ => {
                    self.rejected_jumps = 0;
                    self.prev_omega_rad_s = Some(w);
                    Some(w)
                }
            }
        };

        Inputs {
            omega_rad_s,
            pressure_pa,
            ceiling_pa,
            dt_s,
            fault,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn meas(omega: f64, p: f64, d: f64) -> Measurement {
        Measurement {
            wheel_omega_rad_s: omega,
            brake_pressure_pa: p,
            driver_demand_pa: d,
            ..Measurement::default()
        }
    }

    #[test]
    fn healthy_sample_passes() {
        let mut g = InputGuard::new(&BenchModel::default(), 0.01);
        let i = g.check(&meas(90.0, 5.0e6, 2.0e7), 0.01);
        assert_eq!(i.fault, fault::NONE);
        assert_eq!(i.omega_rad_s, Some(90.0));
        assert_eq!(i.pressure_pa, Some(5.0e6));
        assert_eq!(
            i.ceiling_pa, 1.0e7,
            "demand clipped to the maximum pressure"
        );
    }

    #[test]
    fn each_bad_value_sets_its_flag() {
        let mut g = InputGuard::new(&BenchModel::default(), 0.01);
        g.check(&meas(90.0, 0.0, 5.0e6), 0.01);
        let i = g.check(&meas(f64::NAN, f64::INFINITY, -1.0), f64::NAN);
        assert_eq!(i.omega_rad_s, None);
        assert_eq!(i.pressure_pa, None);
        assert_eq!(i.ceiling_pa, 5.0e6, "last valid demand held");
        assert_eq!(i.dt_s, 0.01);
        for f in [
            fault::WHEEL_SPEED_INVALID,
            fault::PRESSURE_INVALID,
            fault::DEMAND_INVALID,
            fault::DT_INVALID,
        ] {
            assert_ne!(i.fault & f, 0, "flag {f}");
        }
    }

    #[test]
    fn implausible_jump_is_rejected_then_resynced() {
        let mut g = InputGuard::new(&BenchModel::default(), 0.01);
        g.check(&meas(90.0, 0.0, 0.0), 0.01);
        for _ in 0..JUMP_RESYNC_SAMPLES {
            let i = g.check(&meas(900.0, 0.0, 0.0), 0.01);
            assert_eq!(i.omega_rad_s, None);
            assert_ne!(i.fault & fault::IMPLAUSIBLE, 0);
        }
        let i = g.check(&meas(900.0, 0.0, 0.0), 0.01);
        assert_eq!(i.omega_rad_s, Some(900.0));
    }
}
