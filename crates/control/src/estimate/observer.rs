//! The estimator chain of the paper's Fig. 5: RLS µ̂ → v̂ (eq. 6) → ŝ (eq. 1).

use absbench_core::conventions;

use super::{BeltSpeedEstimator, Rls, RlsVariant};
use crate::error::{ControlError, check_non_negative, check_positive, check_range};
use crate::model::BenchModel;

/// Settings of the [`Observer`]. The defaults are the paper's (eq. 5) plus the documented guards.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObserverParams {
    /// Covariance update of the RLS. Default [`RlsVariant::Paper`].
    pub rls: RlsVariant,
    /// RLS forgetting factor λ ∈ (0, 1]. Default 0.9 (paper).
    pub forgetting: f64,
    /// Initial RLS covariance P(0) > 0. Default 10 (paper).
    pub initial_covariance: f64,
    /// The paper variant's covariance boost c ≥ 0 in eq. 5. Default 1000 (paper).
    pub covariance_boost: f64,
    /// Freeze rule: the RLS does not update (µ̂ is held) while the slip at either end of the
    /// derivative interval exceeds this, i.e. while the wheel is (nearly) locked and eq. 3 no longer
    /// describes it (the wheel speed is clamped at 0, the brake torque is not balanced by ω̇).
    /// In (0, 1]. Default 0.9.
    pub freeze_slip: f64,
    /// µ̂ is clamped to `[0, mu_max]` before it drives eq. 6 and the fuzzy blocks. Default 1.5.
    pub mu_max: f64,
    /// If `true`, v̂ is raised to the wheel's circumferential speed ω·re whenever it falls below it
    /// (a braked wheel never runs faster than the belt). Not in the paper; it stops a µ̂ that is too
    /// high from dragging v̂ below the wheel. Default `true`.
    pub wheel_speed_floor: bool,
}

impl Default for ObserverParams {
    fn default() -> Self {
        Self {
            rls: RlsVariant::Paper,
            forgetting: 0.9,
            initial_covariance: 10.0,
            covariance_boost: 1000.0,
            freeze_slip: 0.9,
            mu_max: 1.5,
            wheel_speed_floor: true,
        }
    }
}

impl ObserverParams {
    /// Checks every field.
    ///
    /// # Errors
    ///
    /// [`ControlError::InvalidParam`] naming the first bad field.
    pub fn validate(&self) -> Result<(), ControlError> {
        const C: &str = "estimator";
        check_range(
            C,
            "forgetting",
            self.forgetting,
            f64::MIN_POSITIVE,
            1.0,
            "must be in (0, 1]",
        )?;
        check_positive(C, "initial_covariance", self.initial_covariance)?;
        check_non_negative(C, "covariance_boost", self.covariance_boost)?;
        check_range(
            C,
            "freeze_slip",
            self.freeze_slip,
            f64::MIN_POSITIVE,
            1.0,
            "must be in (0, 1]",
        )?;
        check_positive(C, "mu_max", self.mu_max)?;
        Ok(())
    }
}

/// What the [`Observer`] knows after one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObserverOutput {
    /// Friction estimate µ̂, clamped to `[0, mu_max]`.
    pub mu: f64,
    /// Belt-speed estimate v̂, m/s (≥ 0; 0 until the first valid wheel speed).
    pub belt_speed_mps: f64,
    /// Slip estimate ŝ by eq. 1 (with the low-speed guard of [`conventions::slip`]); held at the
    /// last value when the wheel speed is missing.
    pub slip: f64,
    /// Measured wheel angular acceleration (ω(t) − ω(t−1))/tm, rad/s²; `NaN` when either sample
    /// is missing.
    pub wheel_accel_rad_s2: f64,
    /// `true` when the RLS did not update this sample (freeze rule, or a missing input).
    pub frozen: bool,
    /// `true` when the RLS state went non-finite and was reset this sample.
    pub reset: bool,
    /// `true` once a valid wheel speed has initialised v̂.
    pub initialised: bool,
}

/// The first part of the paper's controller (Fig. 5): RLS friction estimate (eq. 4–5), belt-speed
/// estimate (eq. 6) and slip (eq. 1), with the freeze rule and guards of [`ObserverParams`].
///
/// Inputs are already validated by the caller: `None` means "missing or invalid this sample".
/// v̂ starts at ω·re of the first valid wheel speed (the wheel rolls freely before braking).
///
/// # Examples
///
/// ```
/// use absbench_control::BenchModel;
/// use absbench_control::estimate::{Observer, ObserverParams};
/// let mut obs = Observer::new(&BenchModel::default(), &ObserverParams::default());
/// let out = obs.update(Some(27.2 / 0.28), Some(0.0), 0.01);
/// assert!((out.belt_speed_mps - 27.2).abs() < 1e-9);
/// assert_eq!(out.slip, 0.0);
/// ```
#[derive(Debug, Clone)]
pub struct Observer {
    rolling_radius_m: f64,
    pressure_coeff: f64,
    regressor: f64,
    params: ObserverParams,
    rls: Rls,
    belt: BeltSpeedEstimator,
    prev_omega_rad_s: Option<f64>,
    prev_slip: f64,
    initialised: bool,
}

impl Observer {
    /// A new observer for `model` (validated by the caller).
    #[must_use]
    pub fn new(model: &BenchModel, params: &ObserverParams) -> Self {
        Self {
            rolling_radius_m: model.rolling_radius_m,
            pressure_coeff: model.brake_gain_nm_per_pa / model.wheel_inertia_kg_m2,
            regressor: model.regressor_rad_s2(),
            params: *params,
            rls: Rls::new(
                params.rls,
                params.forgetting,
                params.initial_covariance,
                params.covariance_boost,
            ),
            belt: BeltSpeedEstimator::new(model),
            prev_omega_rad_s: None,
            prev_slip: 0.0,
            initialised: false,
        }
    }

    /// Back to the state at construction.
    pub fn reset(&mut self) {
        self.rls.reset();
        self.belt.init(0.0);
        self.prev_omega_rad_s = None;
        self.prev_slip = 0.0;
        self.initialised = false;
    }

    /// The RLS estimator (for inspection).
    #[must_use]
    pub fn rls(&self) -> &Rls {
        &self.rls
    }

    /// One sample: `omega_rad_s` the measured wheel speed, `pressure_pa` the measured brake
    /// pressure (either `None` when missing/invalid), `dt_s` the time since the previous sample.
    pub fn update(
        &mut self,
        omega_rad_s: Option<f64>,
        pressure_pa: Option<f64>,
        dt_s: f64,
    ) -> ObserverOutput {
        let re = self.rolling_radius_m;
        if !self.initialised {
            if let Some(omega) = omega_rad_s {
                self.belt.init(omega * re);
                self.initialised = true;
                self.prev_omega_rad_s = Some(omega);
                self.prev_slip = 0.0;
            }
            return ObserverOutput {
                mu: self.mu(),
                belt_speed_mps: self.belt.speed_mps(),
                slip: self.prev_slip,
                wheel_accel_rad_s2: f64::NAN,
                frozen: true,
                reset: false,
                initialised: self.initialised,
            };
        }

        // 1. RLS (eq. 4–5), unless the wheel is (nearly) locked at either end of the interval.
        let mut frozen = true;
        let mut reset = false;
        let mut wheel_accel_rad_s2 = f64::NAN;
        if let (Some(omega), Some(prev)) = (omega_rad_s, self.prev_omega_rad_s) {
            wheel_accel_rad_s2 = (omega - prev) / dt_s;
            let pre_slip = conventions::slip(self.belt.speed_mps(), omega, re);
            let locked =
                pre_slip > self.params.freeze_slip || self.prev_slip > self.params.freeze_slip;
            if let (false, Some(p)) = (locked, pressure_pa) {
                let y = wheel_accel_rad_s2 + p * self.pressure_coeff;
                reset = self.rls.update_checked(y, self.regressor);
                frozen = false;
            }
        }
        let mu = self.mu();

        // 2. Belt speed (eq. 6), TM = 0.
        self.belt.update(mu, 0.0, dt_s);
        if let (true, Some(omega)) = (self.params.wheel_speed_floor, omega_rad_s) {
            self.belt.raise_to(omega * re);
        }

        // 3. Slip (eq. 1).
        if let Some(omega) = omega_rad_s {
            self.prev_slip = conventions::slip(self.belt.speed_mps(), omega, re);
        }
        self.prev_omega_rad_s = omega_rad_s;
        ObserverOutput {
            mu,
            belt_speed_mps: self.belt.speed_mps(),
            slip: self.prev_slip,
            wheel_accel_rad_s2,
            frozen,
            reset,
            initialised: true,
        }
    }

    fn mu(&self) -> f64 {
        self.rls.theta().clamp(0.0, self.params.mu_max)
    }
}
