//! The hydraulic brake: proportional valve, lines and caliper (paper Section II, Fig. 4).

use crate::error::{PlantError, in_range};
use crate::fmt::fmt_num;
use crate::limits::bounds;
use absbench_core::nominal;

/// Parameters of the proportional valve and hydraulics between the pressure command and the caliper.
/// `Default` is the bench's nominal valve ([`absbench_core::nominal`]: 10 ms dead time, 20 ms
/// lag). The rate limits are a design choice (the reconstruction gives none): 3000 bar/s up and 6000 bar/s down, so that with τ = 20 ms they bind only on steps
/// larger than 60 bar (up) or 120 bar (down) and the reconstruction's lag dominates.
///
/// # Model
///
/// `PB(t)` follows the command delayed by the dead time, through a first-order lag
/// `τ·dPB/dt = Pcmd(t − Td) − PB`, discretised exactly per step, with the change per step limited to
/// `rise_rate_pa_per_s·dt` upwards and `fall_rate_pa_per_s·dt` downwards, and `PB ∈ [0, p_max]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HydraulicParams {
    /// Transport delay of the valve and lines, s (rounded to whole plant steps). Default 0.010.
    pub dead_time_s: f64,
    /// First-order time constant τ, s (0: no lag). Default 0.020.
    pub time_constant_s: f64,
    /// Largest pressure rise rate, Pa/s. Default 3e8 (3000 bar/s).
    pub rise_rate_pa_per_s: f64,
    /// Largest pressure fall (dump) rate, Pa/s. Default 6e8 (6000 bar/s).
    pub fall_rate_pa_per_s: f64,
}

impl Default for HydraulicParams {
    fn default() -> Self {
        Self {
            dead_time_s: nominal::VALVE_DEAD_TIME_S,
            time_constant_s: nominal::VALVE_TIME_CONSTANT_S,
            rise_rate_pa_per_s: nominal::VALVE_RISE_RATE_PA_PER_S,
            fall_rate_pa_per_s: nominal::VALVE_FALL_RATE_PA_PER_S,
        }
    }
}

impl HydraulicParams {
    /// Checks every field against its physical range ([`crate::limits::bounds`]).
    ///
    /// # Errors
    ///
    /// [`PlantError::OutOfRange`] (`hydraulic.<field>`) naming the value and the range: a dead time
    /// outside [0, 1] s, a time constant outside [0, 1] s, rates outside [1e4, 1e12] Pa/s (NaN
    /// never passes).
    pub fn validate(&self) -> Result<(), PlantError> {
        in_range(
            "hydraulic.dead_time_s",
            self.dead_time_s,
            bounds::DEAD_TIME_S,
            "s",
        )?;
        in_range(
            "hydraulic.time_constant_s",
            self.time_constant_s,
            bounds::TIME_CONSTANT_S,
            "s",
        )?;
        in_range(
            "hydraulic.rise_rate_pa_per_s",
            self.rise_rate_pa_per_s,
            bounds::PRESSURE_RATE_PA_PER_S,
            "Pa/s",
        )?;
        in_range(
            "hydraulic.fall_rate_pa_per_s",
            self.fall_rate_pa_per_s,
            bounds::PRESSURE_RATE_PA_PER_S,
            "Pa/s",
        )
    }

    /// [`HydraulicParams::validate`], and that the dead-time buffer for the plant step `dt_s` is at
    /// most [`bounds::MAX_DEAD_TIME_STEPS`] (1e6) samples, so that building the bench never makes a
    /// huge allocation.
    ///
    /// # Errors
    ///
    /// As [`HydraulicParams::validate`]; [`PlantError::InvalidParam`] on `hydraulic.dead_time_s`
    /// when `dead_time_s / dt_s` exceeds the limit or `dt_s` is not positive.
    pub fn validate_for_step(&self, dt_s: f64) -> Result<(), PlantError> {
        self.validate()?;
        let steps = self.dead_time_s / dt_s;
        if !(dt_s > 0.0 && steps <= bounds::MAX_DEAD_TIME_STEPS) {
            return Err(PlantError::param(
                "hydraulic.dead_time_s",
                self.dead_time_s,
                format!(
                    "is {} plant steps of {} s; the dead-time buffer holds at most {} steps",
                    fmt_num(steps),
                    fmt_num(dt_s),
                    fmt_num(bounds::MAX_DEAD_TIME_STEPS)
                ),
            ));
        }
        Ok(())
    }
}

/// How the pressure command reaches the caliper.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BrakeModel {
    /// The caliper pressure equals the command, clipped to [0, p_max] (the "simulated" model).
    Ideal,
    /// Proportional valve with dead time, lag and rate limits (the "real" bench).
    Hydraulic(HydraulicParams),
}

impl Default for BrakeModel {
    fn default() -> Self {
        Self::Hydraulic(HydraulicParams::default())
    }
}

/// The actuator's state. Built once; [`Actuator::step`] does not allocate.
#[derive(Debug, Clone)]
pub(crate) struct Actuator {
    max_pressure_pa: f64,
    hydraulic: bool,
    /// Dead-time ring buffer (empty for no delay).
    delay: Vec<f64>,
    head: usize,
    alpha: f64,
    max_rise_pa: f64,
    max_fall_pa: f64,
    pressure_pa: f64,
}

impl Actuator {
    pub(crate) fn new(model: &BrakeModel, max_pressure_pa: f64, dt_s: f64) -> Self {
        match *model {
            BrakeModel::Ideal => Self {
                max_pressure_pa,
                hydraulic: false,
                delay: Vec::new(),
                head: 0,
                alpha: 1.0,
                max_rise_pa: f64::INFINITY,
                max_fall_pa: f64::INFINITY,
                pressure_pa: 0.0,
            },
            BrakeModel::Hydraulic(h) => {
                let n = (h.dead_time_s / dt_s).round() as usize;
                let alpha = if h.time_constant_s > 0.0 {
                    1.0 - (-dt_s / h.time_constant_s).exp()
                } else {
                    1.0
                };
                Self {
                    max_pressure_pa,
                    hydraulic: true,
                    delay: vec![0.0; n],
                    head: 0,
                    alpha,
                    max_rise_pa: h.rise_rate_pa_per_s * dt_s,
                    max_fall_pa: h.fall_rate_pa_per_s * dt_s,
                    pressure_pa: 0.0,
                }
            }
        }
    }

    /// Caliper pressure, Pa.
    #[cfg(test)]
    pub(crate) fn pressure_pa(&self) -> f64 {
        self.pressure_pa
    }

    /// Advances one plant step with the given command; returns the new caliper pressure.
    pub(crate) fn step(&mut self, command_pa: f64) -> f64 {
        let cmd = if command_pa.is_nan() {
            0.0
        } else {
            command_pa.clamp(0.0, self.max_pressure_pa)
        };
        if !self.hydraulic {
            self.pressure_pa = cmd;
            return cmd;
        }
        let delayed = if self.delay.is_empty() {
            cmd
        } else {
            let out = self.delay[self.head];
            self.delay[self.head] = cmd;
            self.head += 1;
            if self.head == self.delay.len() {
                self.head = 0;
            }
            out
        };
        let change =
            (self.alpha * (delayed - self.pressure_pa)).clamp(-self.max_fall_pa, self.max_rise_pa);
        self.pressure_pa = (self.pressure_pa + change).clamp(0.0, self.max_pressure_pa);
        self.pressure_pa
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const DT: f64 = 1e-4;

    #[test]
    fn ideal_clips() {
        let mut a = Actuator::new(&BrakeModel::Ideal, 1e7, DT);
        assert_eq!(a.step(5e6), 5e6);
        assert_eq!(a.step(2e7), 1e7);
        assert_eq!(a.step(-1.0), 0.0);
        assert_eq!(a.step(f64::NAN), 0.0);
    }

    #[test]
    fn dead_time_then_first_order_lag() {
        let h = HydraulicParams {
            rise_rate_pa_per_s: 1e12,
            fall_rate_pa_per_s: 1e12,
            ..HydraulicParams::default()
        };
        let mut a = Actuator::new(&BrakeModel::Hydraulic(h), 1e7, DT);
        // 100 steps of dead time: nothing happens.
        for _ in 0..100 {
            assert_eq!(a.step(5e6), 0.0);
        }
        // Then p(k) = 5e6·(1 − e^(−k·dt/τ)).
        let mut p = 0.0;
        for _ in 0..200 {
            p = a.step(5e6);
        }
        assert_relative_eq!(
            p,
            5e6 * (1.0 - (-200.0 * DT / 0.02_f64).exp()),
            max_relative = 1e-9
        );
    }

    #[test]
    fn rate_limits_and_bounds() {
        let h = HydraulicParams {
            dead_time_s: 0.0,
            time_constant_s: 0.0,
            ..HydraulicParams::default()
        };
        let mut a = Actuator::new(&BrakeModel::Hydraulic(h), 1e7, DT);
        let p1 = a.step(1e9);
        assert_relative_eq!(p1, 3e8 * DT, max_relative = 1e-12);
        for _ in 0..10_000 {
            let p = a.step(1e9);
            assert!((0.0..=1e7).contains(&p));
        }
        assert_eq!(a.pressure_pa(), 1e7);
        let p2 = a.step(0.0);
        assert_relative_eq!(1e7 - p2, 6e8 * DT, max_relative = 1e-9);
        for _ in 0..10_000 {
            assert!(a.step(-5.0) >= 0.0);
        }
        assert_eq!(a.pressure_pa(), 0.0);
    }

    #[test]
    fn validation_names_fields() {
        let h = HydraulicParams {
            time_constant_s: -0.1,
            ..HydraulicParams::default()
        };
        let msg = h.validate().unwrap_err().to_string();
        assert!(msg.contains("hydraulic.time_constant_s") && msg.contains("-0.1"));
    }
}
