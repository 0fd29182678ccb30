//! The combined-slip tyre model: longitudinal force Fx, side force Fy and aligning moment Mz from the
//! longitudinal slip κ, the slip angle α, the camber γ and the load Fz together.
//!
//! # Slip quantities
//!
//! κ is the braking slip of [`absbench_core::conventions::slip`] computed with the wheel-frame
//! forward speed `Vx = v·cos α`; the lateral slip is `sy = Vy / max(Vx, v_min)` with
//! `Vy = v·sin α` and the same guard `v_min` (so `sy = tan α` above the guard). Both are the
//! contact-patch slip velocities over one common speed, so the vector `(κ, sy)` points the way the
//! patch slides over the belt. A positive α gives a positive side force (to the wheel's left).
//!
//! # Model
//!
//! - **Load sensitivity** (every curve): the friction level is scaled by
//!   `λ(Fz) = max(1 + p_dx2·dfz, 0.1)`, `dfz = (Fz − Fz0)/Fz0`, `Fz0` = 3200 N
//!   ([`absbench_core::nominal::NORMAL_LOAD_N`]), `p_dx2 = −0.1`. At `Fz0` the factor is exactly 1.
//!   A linear fall with `dfz` as in the Magic Formula's friction coefficient (`µx = p_Dx1 +
//!   p_Dx2·dfz`, Pacejka, "Tire and Vehicle Dynamics", 3rd ed., 2012, ch. 4), here relative to the
//!   curve's own level; the value −0.1 is a design choice (a moderate fall of the peak with load),
//!   as is the floor 0.1 (reached only above 32 kN).
//! - **Burckhardt and tables, resultant slip**: `s = √(κ² + sy²)`, `µ_r = λ·µ(s)` with the curve's
//!   own µ(s) (Burckhardt, "Fahrwerktechnik: Radschlupf-Regelsysteme", Vogel, 1993, for the
//!   Burckhardt curve), and the force shared out by the slip direction:
//!   `Fx = µ_r·Fz·κ/s`, `Fy = µ_r·Fz·sy/s`. This isotropic resultant-slip sharing is a design
//!   choice after the resultant-slip idea used with the Burckhardt curve in the ABS literature; the
//!   lateral behaviour (cornering stiffness `λ·µ'(0)·Fz` per unit `tan α`) comes from the curve
//!   itself, so the presets need no extra lateral coefficients. A locked wheel (κ = 1) slides in the
//!   direction `(cos α, sin α)` of the wheel frame, and its force is `λ·µ(1)·Fz` in that direction
//!   (µ is held beyond s = 1). No aligning moment (`Mz = 0`).
//! - **Pacejka**: pure longitudinal `µx0(κ) = λ·D·sin(C·atan(B·κ − E·(B·κ − atan(B·κ))))` (the
//!   curve), pure lateral `µy0(sy) = λ·D·sin(Cy·atan(B·sy − E·(B·sy − atan(B·sy))))` with the curve's
//!   B, D, E and the side-force shape factor `Cy = 1.3` (design choice: the curve's peak and
//!   stiffness factor carried over, with a smaller shape factor, as side-force curves usually
//!   have). Combined slip by the Magic Formula's cosine-shaped weighting functions
//!   (Pacejka 2012, §4.3.2) with shape factors 1 and no curvature or shift, so
//!   `G = cos(atan(B_G·x)) = 1/√(1 + (B_G·x)²)`:
//!   `Fx = Gxα·µx0(κ)·Fz`, `Gxα = G(B_xα, sy)`, `B_xα = r_Bx1·cos(atan(r_Bx2·κ))`;
//!   `Fy = Gyκ·(µy0(sy) + camber)·Fz`, `Gyκ = G(B_yκ, κ)`, `B_yκ = r_By1·cos(atan(r_By2·sy))`;
//!   `r_Bx1 = 13`, `r_Bx2 = 9.7`, `r_By1 = 25`, `r_By2 = 16` (design choice, not a measured set:
//!   `r_Bx` gives a moderate fall of Fx with the slip angle, 9 % at the dry peak slip and α = 4°;
//!   `r_By` so that a locked wheel's force points along the sliding direction, within 1° on the
//!   dry preset and 6° on the others for |α| ≤ 15°, and the side force at the longitudinal peak is
//!   about what the friction circle leaves).
//!   Aligning moment through a pneumatic trail: `Mz = t·Gyκ·µy0·Fz`,
//!   `t = t0·cos(Ct·atan(Bt·sy))`, `t0 = 0.035 m`, `Ct = 1.2`, `Bt = 10` (design choice: a
//!   passenger-car trail that shrinks with the slip angle and turns slightly negative at full
//!   sliding, the Magic Formula's trail shape). Positive Mz has the sign of a positive side force's
//!   slip angle: it turns the wheel plane back towards the direction of travel.
//! - **Camber thrust** (every curve): `Fy_γ = λ·Cγ·γ·Fz`, `Cγ = 0.8` per rad (design choice for a
//!   radial passenger tyre, whose camber stiffness is a small fraction of its cornering stiffness:
//!   0.8 N/N per rad is 14 N per degree per kN).
//! - **Friction circle**: the side force is limited so that `√(Fx² + Fy²) ≤ λ·µ*·Fz`, µ* being the
//!   peak of the curve on s ∈ [0, 1]. Fx never exceeds that bound by itself (µ ≤ µ* and G ≤ 1), so
//!   the limit only trims Fy (camber thrust added to a saturated slip force). This is the **peak
//!   force bound** of the model: every force it returns lies inside that circle. During a surface
//!   ramp the bench blends the two curves' forces like their µ; the bound is then the blend of the
//!   two bounds.
//!
//! At α = γ = 0 the model gives `Fx = λ·µ(κ)·Fz` (the longitudinal curve) and no side force; the
//! bench then takes its longitudinal path, bit for bit the longitudinal-only model at the nominal load.

use super::FrictionCurve;
use crate::bench::at_least_zero;
use crate::limits::Range;
use crate::surface::{SurfacePoint, SurfaceSchedule};
use absbench_core::nominal::NORMAL_LOAD_N;

/// The combined model's coefficients (see the [module docs](self) for the equations and sources).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TyreParams {
    /// Nominal load Fz0, N (3200).
    pub nominal_load_n: f64,
    /// Load sensitivity of the friction level, `p_Dx2` (−0.1, design choice).
    pub load_sensitivity: f64,
    /// Floor of the load factor λ (0.1).
    pub load_factor_min: f64,
    /// Camber stiffness Cγ, N of side force per N of load per rad (0.8, design choice).
    pub camber_stiffness_per_rad: f64,
    /// Pacejka side-force shape factor Cy (1.3, design choice).
    pub pacejka_cy: f64,
    /// Pacejka weighting `r_Bx1` (13).
    pub r_bx1: f64,
    /// Pacejka weighting `r_Bx2` (9.7).
    pub r_bx2: f64,
    /// Pacejka weighting `r_By1` (25).
    pub r_by1: f64,
    /// Pacejka weighting `r_By2` (16).
    pub r_by2: f64,
    /// Pneumatic trail at zero slip angle t0, m (0.035).
    pub trail_m: f64,
    /// Trail shape factor Ct (1.2).
    pub trail_c: f64,
    /// Trail stiffness factor Bt (10).
    pub trail_b: f64,
}

/// The coefficient set the bench uses.
pub const TYRE: TyreParams = TyreParams {
    nominal_load_n: NORMAL_LOAD_N,
    load_sensitivity: -0.1,
    load_factor_min: 0.1,
    camber_stiffness_per_rad: 0.8,
    pacejka_cy: 1.3,
    r_bx1: 13.0,
    r_bx2: 9.7,
    r_by1: 25.0,
    r_by2: 16.0,
    trail_m: 0.035,
    trail_c: 1.2,
    trail_b: 10.0,
};

impl Default for TyreParams {
    fn default() -> Self {
        TYRE
    }
}

impl TyreParams {
    /// The load factor λ(Fz) on the friction level: exactly 1 at the nominal load.
    #[must_use]
    pub fn load_factor(&self, normal_load_n: f64) -> f64 {
        let dfz = (normal_load_n - self.nominal_load_n) / self.nominal_load_n;
        let f = 1.0 + self.load_sensitivity * dfz;
        if f < self.load_factor_min {
            self.load_factor_min
        } else {
            f
        }
    }
}

/// The inputs of one tyre-force evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TyreInputs {
    /// Longitudinal (braking) slip κ, dimensionless, finite with |κ| ≤ 1e6.
    pub slip: f64,
    /// Slip angle α, rad, |α| ≤ 1.55 (the lateral slip is tan α).
    pub slip_angle_rad: f64,
    /// Camber γ, rad, |γ| ≤ π/2.
    pub camber_rad: f64,
    /// Vertical load Fz, N, in [0, 1e5].
    pub normal_load_n: f64,
}

/// The forces of one evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TyreForces {
    /// Longitudinal force Fx in the wheel frame, N (positive while braking).
    pub fx_n: f64,
    /// Side force Fy, N (positive to the wheel's left; a positive slip angle gives a positive force).
    pub fy_n: f64,
    /// Aligning moment Mz, N·m (0 for Burckhardt and tables).
    pub mz_nm: f64,
    /// `Fx/Fz`.
    pub mu_x: f64,
    /// `Fy/Fz`.
    pub mu_y: f64,
    /// `∂(Fx/Fz)/∂κ` (for Pacejka without the weighting function's own κ-dependence: the integrator's
    /// stiffness estimate).
    pub dmu_x_dslip: f64,
    /// The peak force bound `λ·µ*·Fz`, N: `√(Fx² + Fy²)` never exceeds it.
    pub peak_force_n: f64,
}

/// An input of the tyre model that is not a number or out of its range.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("tyre input `{input}` = {} must be finite and in {range}", crate::fmt::fmt_num(*.value))]
pub struct TyreError {
    /// The input's name (`slip`, `slip_angle_rad`, `camber_rad`, `normal_load_n`).
    pub input: &'static str,
    /// Its value.
    pub value: f64,
    /// Its range.
    pub range: Range,
}

/// The ranges [`FrictionCurve::combined`] accepts.
pub mod ranges {
    use crate::limits::Range;
    /// κ.
    pub const SLIP: Range = Range::new(-1e6, 1e6);
    /// α, rad: ±1.55 (88.8°, inside ±π/2 so tan α stays finite).
    pub const SLIP_ANGLE_RAD: Range = Range::new(-1.55, 1.55);
    /// γ, rad.
    pub const CAMBER_RAD: Range =
        Range::new(-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2);
    /// Fz, N.
    pub const NORMAL_LOAD_N: Range = Range::new(0.0, 1e5);
}

impl TyreInputs {
    /// Checks every input (NaN and ±∞ are refused).
    ///
    /// # Errors
    ///
    /// [`TyreError`] naming the first bad input.
    pub fn validate(&self) -> Result<(), TyreError> {
        let check = |input: &'static str, value: f64, range: Range| {
            if range.contains(value) {
                Ok(())
            } else {
                Err(TyreError {
                    input,
                    value,
                    range,
                })
            }
        };
        check("slip", self.slip, ranges::SLIP)?;
        check(
            "slip_angle_rad",
            self.slip_angle_rad,
            ranges::SLIP_ANGLE_RAD,
        )?;
        check("camber_rad", self.camber_rad, ranges::CAMBER_RAD)?;
        check("normal_load_n", self.normal_load_n, ranges::NORMAL_LOAD_N)
    }
}

/// Force coefficients per unit load: (µx, µy, Mz per N of load in m, ∂µx/∂κ).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Coeffs {
    pub mu_x: f64,
    pub mu_y: f64,
    pub mz_m: f64,
    pub dmu_x: f64,
}

impl Coeffs {
    fn blend(self, other: Coeffs, w: f64) -> Coeffs {
        let b = |a: f64, c: f64| (1.0 - w) * a + w * c;
        Coeffs {
            mu_x: b(self.mu_x, other.mu_x),
            mu_y: b(self.mu_y, other.mu_y),
            mz_m: b(self.mz_m, other.mz_m),
            dmu_x: b(self.dmu_x, other.dmu_x),
        }
    }
}

/// `cos(atan(x)) = 1/√(1 + x²)`.
#[inline]
fn cos_atan(x: f64) -> f64 {
    1.0 / (1.0 + x * x).sqrt()
}

impl FrictionCurve {
    /// The combined-slip forces at `inputs` (equations and coefficient sources: the
    /// [module docs](crate::friction::combined)). Finds the curve's peak µ* for the force bound on
    /// each call (Pacejka: about 1100 evaluations): for repeated use take
    /// [`SurfaceSchedule::combined`], whose peaks are precomputed. No allocation.
    ///
    /// Every returned force satisfies `√(Fx² + Fy²) ≤ peak_force_n = λ(Fz)·µ*·Fz` (up to rounding).
    ///
    /// # Errors
    ///
    /// [`TyreError`] for a NaN, infinite or out-of-range input (see [`TyreInputs`]).
    pub fn combined(&self, inputs: &TyreInputs) -> Result<TyreForces, TyreError> {
        inputs.validate()?;
        let peak_mu = self.peak().1;
        Ok(forces(
            self.combined_coeffs(inputs, peak_mu, &TYRE),
            inputs,
            peak_mu,
        ))
    }

    fn combined_coeffs(&self, inputs: &TyreInputs, peak_mu: f64, p: &TyreParams) -> Coeffs {
        let lf = p.load_factor(inputs.normal_load_n);
        self.coeffs(
            inputs.slip,
            inputs.slip_angle_rad.tan(),
            inputs.camber_rad,
            lf,
            peak_mu,
            p,
        )
    }

    /// The combined model per unit load at slip `kappa`, lateral slip `sy`, camber `gamma`, load
    /// factor `lf`, with the friction circle of radius `lf·peak_mu`. No checks (the hot path).
    pub(crate) fn coeffs(
        &self,
        kappa: f64,
        sy: f64,
        gamma: f64,
        lf: f64,
        peak_mu: f64,
        p: &TyreParams,
    ) -> Coeffs {
        let camber = p.camber_stiffness_per_rad * gamma * lf;
        let (mu_x, mu_y_slip, mz_m, dmu_x, camber) = match *self {
            Self::Pacejka { b, d, e, .. } => {
                let (mx0, dmx0) = self.mu_and_slope(kappa);
                let x = b * sy.abs();
                let phi = x - e * (x - x.atan());
                let my0 = d * (p.pacejka_cy * phi.atan()).sin();
                let my0 = if sy < 0.0 { -my0 } else { my0 } * lf;
                let g_xa = cos_atan(p.r_bx1 * cos_atan(p.r_bx2 * kappa) * sy);
                let g_yk = cos_atan(p.r_by1 * cos_atan(p.r_by2 * sy) * kappa);
                let fy = g_yk * my0;
                let trail = p.trail_m * (p.trail_c * (p.trail_b * sy).atan()).cos();
                (
                    g_xa * mx0 * lf,
                    fy,
                    trail * fy,
                    g_xa * dmx0 * lf,
                    g_yk * camber,
                )
            }
            Self::Burckhardt { .. } | Self::Table(_) => {
                let s2 = kappa * kappa + sy * sy;
                let s = s2.sqrt();
                let (m, dm) = self.mu_and_slope(s);
                let (m, dm) = (m * lf, dm * lf);
                if s > 0.0 {
                    let (cx, cy) = (kappa / s, sy / s);
                    // ∂(µ(s)·κ/s)/∂κ = µ'·κ²/s² + µ·sy²/s³.
                    (m * cx, m * cy, 0.0, dm * cx * cx + m * cy * cy / s, camber)
                } else {
                    (0.0, 0.0, 0.0, dm, camber)
                }
            }
        };
        // Friction circle: trim the side force (slip part + camber thrust) to what Fx leaves.
        let radius = lf * peak_mu;
        let room = at_least_zero(radius * radius - mu_x * mu_x).sqrt();
        let mut mu_y = mu_y_slip + camber;
        if mu_y > room {
            mu_y = room;
        } else if mu_y < -room {
            mu_y = -room;
        }
        Coeffs {
            mu_x,
            mu_y,
            mz_m,
            dmu_x,
        }
    }
}

fn forces(c: Coeffs, inputs: &TyreInputs, peak_mu: f64) -> TyreForces {
    let fz = inputs.normal_load_n;
    TyreForces {
        fx_n: c.mu_x * fz,
        fy_n: c.mu_y * fz,
        mz_nm: c.mz_m * fz,
        mu_x: c.mu_x,
        mu_y: c.mu_y,
        dmu_x_dslip: c.dmu_x,
        peak_force_n: TYRE.load_factor(fz) * peak_mu * fz,
    }
}

impl SurfaceSchedule {
    /// The combined-slip forces on the surface at `at` (during a ramp the two curves' forces blend
    /// like their µ). Peaks are precomputed: no allocation, cheap enough for a hot path.
    ///
    /// # Errors
    ///
    /// [`TyreError`] for a NaN, infinite or out-of-range input (see [`TyreInputs`]), or a segment
    /// index out of range (reported as the input `segment`).
    pub fn combined(&self, at: SurfacePoint, inputs: &TyreInputs) -> Result<TyreForces, TyreError> {
        inputs.validate()?;
        let n = self.segments().len();
        if at.index >= n || !(0.0..=1.0).contains(&at.weight) {
            return Err(TyreError {
                input: "segment",
                value: at.index as f64 + at.weight,
                range: Range::new(0.0, n as f64),
            });
        }
        let lf = TYRE.load_factor(inputs.normal_load_n);
        let c = self.coeffs(
            at,
            inputs.slip,
            inputs.slip_angle_rad.tan(),
            inputs.camber_rad,
            lf,
            &TYRE,
        );
        let peak = self.peak_bound(at);
        Ok(forces(c, inputs, peak))
    }

    /// The bound's µ at `at`: the segment's peak, during a ramp the blend of the two peaks.
    fn peak_bound(&self, at: SurfacePoint) -> f64 {
        let one = |index| self.peak(SurfacePoint { index, weight: 1.0 }).1;
        let cur = one(at.index);
        if at.weight >= 1.0 || at.index == 0 {
            cur
        } else {
            (1.0 - at.weight) * one(at.index - 1) + at.weight * cur
        }
    }

    /// The combined model per unit load on the surface at `at`. No checks, no allocation.
    pub(crate) fn coeffs(
        &self,
        at: SurfacePoint,
        kappa: f64,
        sy: f64,
        gamma: f64,
        lf: f64,
        p: &TyreParams,
    ) -> Coeffs {
        let segs = self.segments();
        let peak = |index| self.peak(SurfacePoint { index, weight: 1.0 }).1;
        let cur = segs[at.index]
            .curve
            .coeffs(kappa, sy, gamma, lf, peak(at.index), p);
        if at.weight >= 1.0 || at.index == 0 {
            return cur;
        }
        let prev = segs[at.index - 1]
            .curve
            .coeffs(kappa, sy, gamma, lf, peak(at.index - 1), p);
        prev.blend(cur, at.weight)
    }
}
