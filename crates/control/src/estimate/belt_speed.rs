//! Belt-speed estimate by integrating the belt equation (paper eq. 6).

use crate::model::BenchModel;

/// Belt (vehicle) speed estimate v̂.
///
/// # Model
///
/// Eq. 6, the belt equation of eq. 3 integrated over one sample with the friction estimate µ̂:
///
/// ```text
/// v(t) = v(t−1) + (RT/IB)·(TM − µ̂·Fz·RT)·tm,   TM = 0 while braking (clutch open)
/// ```
///
/// With the default model IB = (Fz/g)·RT², so v̂ falls at µ̂·g. The estimate never goes below 0.
///
/// # Examples
///
/// ```
/// use absbench_control::{BenchModel, estimate::BeltSpeedEstimator};
/// let mut v = BeltSpeedEstimator::new(&BenchModel::default());
/// v.init(27.2);
/// v.update(1.0, 0.0, 0.01);
/// assert!((v.speed_mps() - (27.2 - 9.80665 * 0.01)).abs() < 1e-9);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeltSpeedEstimator {
    /// RT/IB, 1/(kg·m).
    drum_over_inertia: f64,
    normal_load_n: f64,
    drum_radius_m: f64,
    speed_mps: f64,
}

impl BeltSpeedEstimator {
    /// A new estimator at v̂ = 0; call [`BeltSpeedEstimator::init`] with the first speed.
    #[must_use]
    pub fn new(model: &BenchModel) -> Self {
        Self {
            drum_over_inertia: model.drum_radius_m / model.belt_inertia_kg_m2,
            normal_load_n: model.normal_load_n,
            drum_radius_m: model.drum_radius_m,
            speed_mps: 0.0,
        }
    }

    /// Sets v̂ (e.g. to ω·re at the first sample, while the wheel still rolls freely).
    pub fn init(&mut self, speed_mps: f64) {
        self.speed_mps = speed_mps.max(0.0);
    }

    /// One step of eq. 6 with friction estimate `mu`, motor torque `motor_torque_nm` (TM, 0 while
    /// braking) over `dt_s`. Returns the new v̂, m/s (≥ 0). Non-finite inputs leave v̂ unchanged.
    pub fn update(&mut self, mu: f64, motor_torque_nm: f64, dt_s: f64) -> f64 {
        let dv = self.drum_over_inertia
            * (motor_torque_nm - mu * self.normal_load_n * self.drum_radius_m)
            * dt_s;
        if dv.is_finite() {
            self.speed_mps = (self.speed_mps + dv).max(0.0);
        }
        self.speed_mps
    }

    /// Raises v̂ to at least `floor_mps` (used with the wheel's circumferential speed: a braked
    /// wheel never runs faster than the belt).
    pub fn raise_to(&mut self, floor_mps: f64) {
        if floor_mps.is_finite() && floor_mps > self.speed_mps {
            self.speed_mps = floor_mps;
        }
    }

    /// The current estimate v̂, m/s.
    #[must_use]
    pub fn speed_mps(&self) -> f64 {
        self.speed_mps
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decelerates_at_mu_g_and_stops_at_zero() {
        let mut v = BeltSpeedEstimator::new(&BenchModel::default());
        v.init(1.0);
        for _ in 0..10 {
            v.update(0.5, 0.0, 0.01);
        }
        approx::assert_abs_diff_eq!(v.speed_mps(), 1.0 - 0.5 * 9.80665 * 0.1, epsilon = 1e-9);
        for _ in 0..100 {
            v.update(0.5, 0.0, 0.01);
        }
        assert_eq!(v.speed_mps(), 0.0);
        v.update(f64::NAN, 0.0, 0.01);
        assert_eq!(v.speed_mps(), 0.0);
    }

    #[test]
    fn motor_torque_accelerates() {
        let m = BenchModel::default();
        let mut v = BeltSpeedEstimator::new(&m);
        v.init(10.0);
        v.update(0.0, 100.0, 0.01);
        let expect = 10.0 + m.drum_radius_m / m.belt_inertia_kg_m2 * 100.0 * 0.01;
        approx::assert_abs_diff_eq!(v.speed_mps(), expect, epsilon = 1e-12);
    }
}
