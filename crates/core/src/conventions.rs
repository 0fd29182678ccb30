//! Sign conventions, in one place. Every model's docs link here.
//!
//! - **Belt speed** `v` (m/s) is the speed of the belt surface under the tyre, ≥ 0. It plays the role of
//!   the vehicle speed (the bench emulates a quarter car).
//! - **Wheel angular speed** `ω` (rad/s) is ≥ 0 while rolling forward; the bench clamps it at 0.
//! - **Slip** (paper eq. 1) `s = (v − ω·re) / max(v, v_min)`, positive while braking, in [0, 1] for a
//!   braked wheel. `v_min` guards the division at standstill ([`SLIP_SPEED_FLOOR_MPS`]).
//! - **Brake torque** `TB = KB·PB ≥ 0`; it opposes the wheel's rotation.
//! - **Longitudinal force** `Fx = µ(s)·Fz ≥ 0` while braking: it spins the wheel up and slows the belt.
//! - **Pressures** are absolute caliper pressures above atmospheric, in Pa, in [0, p_max].

/// The speed below which the slip denominator is held, m/s (docs/model.md §1: v_min ≈ 0.1 m/s).
pub const SLIP_SPEED_FLOOR_MPS: f64 = 0.1;

/// Braking slip by eq. 1 with the low-speed guard: `(v − ω·re) / max(v, v_min)`.
///
/// ```
/// use absbench_core::conventions::slip;
/// assert_eq!(slip(20.0, 0.0, 0.3), 1.0);
/// assert!((slip(20.0, 60.0, 0.3) - 0.1).abs() < 1e-12);
/// ```
#[must_use]
pub fn slip(belt_speed_mps: f64, wheel_omega_rad_s: f64, rolling_radius_m: f64) -> f64 {
    (belt_speed_mps - wheel_omega_rad_s * rolling_radius_m)
        / belt_speed_mps.max(SLIP_SPEED_FLOOR_MPS)
}
