//! Tyre–belt friction curves µ(s) (paper Fig. 1): Burckhardt, Pacejka's Magic Formula and tabulated
//! curves, plus the road presets of docs/model.md §2.
//!
//! Every curve is defined for braking slip `s ∈ [0, 1]` (see [`absbench_core::conventions`]). Outside
//! that range the curve is extended oddly, `µ(−s) = −µ(s)` (a wheel faster than the belt is driven
//! forward), and held constant beyond `|s| = 1`.
//!
//! With a slip angle, camber or a non-nominal load the bench uses the combined-slip model of
//! [`combined`] ([`FrictionCurve::combined`], [`crate::SurfaceSchedule::combined`]).

pub mod combined;
mod tabulated;

pub use combined::{TYRE, TyreError, TyreForces, TyreInputs, TyreParams};
pub use tabulated::TabulatedCurve;

use crate::error::{PlantError, in_range};
use crate::fmt::fmt_num;
use crate::limits::Range;
use std::sync::Arc;

/// Number of grid intervals of the dense scan used to locate peaks and maximum slopes.
const SCAN_INTERVALS: usize = 1000;

/// The largest friction coefficient any curve may reach on `s ∈ [0, 1]`: 3. Road tyres on dry
/// surfaces reach about 1.2, racing slicks on a prepared track about 2; anything above 3 describes
/// no tyre. Curves must also stay `≥ 0` there (a braked wheel's force never pushes the belt forward).
pub const MAX_MU: f64 = 3.0;

/// The physical range of µ on `s ∈ [0, 1]`: `[0, MAX_MU]`.
pub const MU_RANGE: Range = Range::new(0.0, MAX_MU);

/// Coefficient ranges. Inside them every curve is finite; whether it stays in [`MU_RANGE`] is then
/// checked on a grid of slips.
mod coeff {
    use crate::limits::Range;
    /// Burckhardt c1.
    pub const C1: Range = Range::new(1.0e-3, 100.0);
    /// Burckhardt c2 (the ice preset has 306).
    pub const C2: Range = Range::new(1.0e-3, 1.0e4);
    /// Burckhardt c3.
    pub const C3: Range = Range::new(0.0, 100.0);
    /// Pacejka B.
    pub const B: Range = Range::new(1.0e-3, 1.0e3);
    /// Pacejka C.
    pub const C: Range = Range::new(1.0e-3, 10.0);
    /// Pacejka D (|µ| ≤ D).
    pub const D: Range = Range::new(1.0e-3, super::MAX_MU);
    /// Pacejka E (≤ 1 keeps the curve's argument monotone in s).
    pub const E: Range = Range::new(-10.0, 1.0);
}

/// A µ–s friction curve.
///
/// # Model
///
/// - Burckhardt: `µ(s) = c1·(1 − e^(−c2·s)) − c3·s`; peak at `s* = ln(c1·c2/c3)/c2` (docs/model.md §2).
/// - Pacejka Magic Formula: `µ(s) = D·sin(C·atan(B·s − E·(B·s − atan(B·s))))`.
/// - Table: monotone piecewise-cubic (PCHIP, Fritsch–Carlson) interpolation of measured points, like the
///   curve the paper measured on the bench and "introduced in the model" (Section IV, Fig. 13).
///
/// The longitudinal force is `Fx = µ(s)·Fz` (paper eq. 2).
#[derive(Debug, Clone, PartialEq)]
pub enum FrictionCurve {
    /// Burckhardt's exponential model.
    Burckhardt {
        /// Maximum of the exponential term (dimensionless, > 0).
        c1: f64,
        /// Shape: how fast µ rises with slip (dimensionless, > 0).
        c2: f64,
        /// Linear fall-off after the peak (dimensionless, ≥ 0; 0 gives a monotone curve).
        c3: f64,
    },
    /// Pacejka's Magic Formula (longitudinal, normalised by Fz).
    Pacejka {
        /// Stiffness factor B (> 0).
        b: f64,
        /// Shape factor C (> 0).
        c: f64,
        /// Peak factor D (> 0): the peak µ when C > 1.
        d: f64,
        /// Curvature factor E (≤ 1).
        e: f64,
    },
    /// A tabulated curve (from a CSV file or points).
    Table(Arc<TabulatedCurve>),
}

impl FrictionCurve {
    /// Checks the curve's coefficients and that µ is physical: finite and in `[0, MAX_MU]`
    /// ([`MAX_MU`] = 3) at every slip of a grid of 1001 points on [0, 1].
    ///
    /// Coefficient ranges: Burckhardt `c1 ∈ [1e-3, 100]`, `c2 ∈ [1e-3, 1e4]`, `c3 ∈ [0, 100]`;
    /// Pacejka `B ∈ [1e-3, 1e3]`, `C ∈ [1e-3, 10]`, `D ∈ [1e-3, 3]`, `E ∈ [−10, 1]`. Tables are checked when they are
    /// built ([`TabulatedCurve::from_points`]); their interpolant never leaves the knots' range.
    ///
    /// # Errors
    ///
    /// [`PlantError::OutOfRange`] naming the coefficient (prefixed with `prefix`), its value and
    /// range, or naming `{prefix}mu(s)` with the value of µ that leaves `[0, 3]`.
    pub fn validate(&self, prefix: &str) -> Result<(), PlantError> {
        match *self {
            Self::Burckhardt { c1, c2, c3 } => {
                in_range(&format!("{prefix}c1"), c1, coeff::C1, "")?;
                in_range(&format!("{prefix}c2"), c2, coeff::C2, "")?;
                in_range(&format!("{prefix}c3"), c3, coeff::C3, "")?;
            }
            Self::Pacejka { b, c, d, e } => {
                in_range(&format!("{prefix}b"), b, coeff::B, "")?;
                in_range(&format!("{prefix}c"), c, coeff::C, "")?;
                in_range(&format!("{prefix}d"), d, coeff::D, "")?;
                in_range(&format!("{prefix}e"), e, coeff::E, "")?;
            }
            // Tables are validated when they are built.
            Self::Table(_) => return Ok(()),
        }
        for i in 0..=SCAN_INTERVALS {
            let s = i as f64 / SCAN_INTERVALS as f64;
            let mu = self.mu(s);
            if !MU_RANGE.contains(mu) {
                return Err(PlantError::OutOfRange {
                    field: format!("{prefix}mu({})", fmt_num(s)),
                    value: mu,
                    range: MU_RANGE,
                    unit: "",
                });
            }
        }
        Ok(())
    }

    /// The friction coefficient at braking slip `slip` (dimensionless).
    #[must_use]
    pub fn mu(&self, slip: f64) -> f64 {
        self.mu_and_slope(slip).0
    }

    /// The friction coefficient and its slope dµ/ds at `slip`, in one evaluation (the semi-implicit
    /// integrator needs both). The slope is 0 beyond `|s| = 1`.
    #[must_use]
    pub fn mu_and_slope(&self, slip: f64) -> (f64, f64) {
        let a = slip.abs();
        let (s, clamped) = if a > 1.0 { (1.0, true) } else { (a, false) };
        let (mu, slope) = match *self {
            Self::Burckhardt { c1, c2, c3 } => {
                let ex = (-c2 * s).exp();
                (c1 * (1.0 - ex) - c3 * s, c1 * c2 * ex - c3)
            }
            Self::Pacejka { b, c, d, e } => {
                let x = b * s;
                let ax = x.atan();
                let phi = x - e * (x - ax);
                let dphi = b * (1.0 - e * (1.0 - 1.0 / (1.0 + x * x)));
                let arg = c * phi.atan();
                let (sn, cs) = arg.sin_cos();
                (d * sn, d * cs * c / (1.0 + phi * phi) * dphi)
            }
            Self::Table(ref t) => t.mu_and_slope(s),
        };
        let slope = if clamped { 0.0 } else { slope };
        // Odd extension: µ(−s) = −µ(s); the slope of an odd function is even.
        if slip < 0.0 {
            (-mu, slope)
        } else {
            (mu, slope)
        }
    }

    /// The peak of the curve on `s ∈ [0, 1]`: `(s*, µ*)`.
    ///
    /// Burckhardt is analytic (`s* = ln(c1·c2/c3)/c2`, clamped to [0, 1]; for `c3 = 0`, e.g. ice, the
    /// curve is monotone and the peak is at `s = 1`, `µ* = µ(1)`). Tables return the peak found when the
    /// table was built. Pacejka is located numerically (dense scan plus golden-section refinement,
    /// about 1100 evaluations): call it once and keep the result, not per step.
    #[must_use]
    pub fn peak(&self) -> (f64, f64) {
        match *self {
            Self::Burckhardt { c1, c2, c3 } => {
                let s = if c3 > 0.0 && c1 * c2 > c3 {
                    ((c1 * c2 / c3).ln() / c2).clamp(0.0, 1.0)
                } else if c3 > 0.0 {
                    0.0
                } else {
                    1.0
                };
                (s, self.mu(s))
            }
            Self::Pacejka { .. } => find_peak(|s| self.mu(s)),
            Self::Table(ref t) => t.peak(),
        }
    }

    /// The largest slope `dµ/ds` on `[0, 1]` (dense scan). Used to size the RK4 sub-steps.
    #[must_use]
    pub fn max_slope(&self) -> f64 {
        (0..=SCAN_INTERVALS)
            .map(|i| self.mu_and_slope(i as f64 / SCAN_INTERVALS as f64).1)
            .fold(0.0, f64::max)
    }
}

/// Locates the maximum of `f` on `[0, 1]`: a dense scan on [`SCAN_INTERVALS`] intervals, then a
/// golden-section search in the bracket around the best grid point. Returns `(s*, f(s*))`.
pub(crate) fn find_peak(f: impl Fn(f64) -> f64) -> (f64, f64) {
    let n = SCAN_INTERVALS;
    let mut best_i = 0;
    let mut best = f64::NEG_INFINITY;
    for i in 0..=n {
        let v = f(i as f64 / n as f64);
        if v > best {
            best = v;
            best_i = i;
        }
    }
    let mut lo = best_i.saturating_sub(1) as f64 / n as f64;
    let mut hi = (best_i + 1).min(n) as f64 / n as f64;
    let inv_phi = (5.0_f64.sqrt() - 1.0) / 2.0;
    let mut x1 = hi - inv_phi * (hi - lo);
    let mut x2 = lo + inv_phi * (hi - lo);
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..60 {
        if f1 < f2 {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + inv_phi * (hi - lo);
            f2 = f(x2);
        } else {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - inv_phi * (hi - lo);
            f1 = f(x1);
        }
    }
    let s = 0.5 * (lo + hi);
    let v = f(s);
    // The grid point may beat the refined point at an end of the range (monotone curves).
    if best >= v {
        (best_i as f64 / n as f64, best)
    } else {
        (s, v)
    }
}

/// Road-surface presets (docs/model.md §2, standard literature values).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Road {
    /// Dry asphalt.
    DryAsphalt,
    /// Wet asphalt.
    WetAsphalt,
    /// Dry concrete.
    DryConcrete,
    /// Dry cobblestone.
    DryCobblestone,
    /// Wet cobblestone.
    WetCobblestone,
    /// Snow.
    Snow,
    /// Ice.
    Ice,
}

impl Road {
    /// Every preset, in the order of `docs/model.md` §2.
    pub const ALL: [Road; 7] = [
        Road::DryAsphalt,
        Road::WetAsphalt,
        Road::DryConcrete,
        Road::DryCobblestone,
        Road::WetCobblestone,
        Road::Snow,
        Road::Ice,
    ];

    /// Parses a kebab-case name (`dry-asphalt`, `wet-asphalt`, `dry-concrete`, `dry-cobblestone`,
    /// `wet-cobblestone`, `snow`, `ice`). Also accepts `dry` and `wet` for the asphalt presets.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Road> {
        let lower = name.trim().to_ascii_lowercase().replace('_', "-");
        match lower.as_str() {
            "dry" => return Some(Road::DryAsphalt),
            "wet" => return Some(Road::WetAsphalt),
            _ => {}
        }
        Self::ALL.into_iter().find(|r| r.name() == lower)
    }

    /// The kebab-case name.
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Road::DryAsphalt => "dry-asphalt",
            Road::WetAsphalt => "wet-asphalt",
            Road::DryConcrete => "dry-concrete",
            Road::DryCobblestone => "dry-cobblestone",
            Road::WetCobblestone => "wet-cobblestone",
            Road::Snow => "snow",
            Road::Ice => "ice",
        }
    }

    /// The Burckhardt curve of this road (docs/model.md §2 table).
    #[must_use]
    pub fn burckhardt(&self) -> FrictionCurve {
        let (c1, c2, c3) = match self {
            Road::DryAsphalt => (1.2801, 23.99, 0.52),
            Road::WetAsphalt => (0.857, 33.822, 0.347),
            Road::DryConcrete => (1.1973, 25.168, 0.5373),
            Road::DryCobblestone => (1.3713, 6.4565, 0.6691),
            Road::WetCobblestone => (0.4004, 33.708, 0.1204),
            Road::Snow => (0.1946, 94.129, 0.0646),
            Road::Ice => (0.05, 306.39, 0.0),
        };
        FrictionCurve::Burckhardt { c1, c2, c3 }
    }

    /// The Pacejka Magic-Formula curve of this road, where `docs/model.md` §2 gives one: dry (dry asphalt),
    /// wet (wet asphalt), snow and ice. `None` for concrete and cobblestone.
    #[must_use]
    pub fn pacejka(&self) -> Option<FrictionCurve> {
        let (b, c, d, e) = match self {
            Road::DryAsphalt => (11.7, 1.69, 1.20, 0.377),
            Road::WetAsphalt => (12.0, 1.80, 1.06, 0.313),
            Road::Snow => (10.2, 1.96, 0.407, 0.651),
            Road::Ice => (31.1, 1.77, 0.172, 0.710),
            _ => return None,
        };
        Some(FrictionCurve::Pacejka { b, c, d, e })
    }
}

impl std::fmt::Display for Road {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn burckhardt_presets_match_model_md_peaks() {
        // (road, s*, µ*) from docs/model.md §2, rounded there to 2 decimals.
        let expected = [
            (Road::DryAsphalt, 0.17, 1.17),
            (Road::WetAsphalt, 0.13, 0.80),
            (Road::DryConcrete, 0.16, 1.09),
            (Road::DryCobblestone, 0.40, 1.00),
            (Road::WetCobblestone, 0.14, 0.38),
            (Road::Snow, 0.06, 0.19),
        ];
        for (road, s, mu) in expected {
            let (ps, pmu) = road.burckhardt().peak();
            assert!((ps - s).abs() < 0.006, "{road}: s* {ps}");
            assert!((pmu - mu).abs() < 0.006, "{road}: mu* {pmu}");
        }
        let (s, mu) = Road::Ice.burckhardt().peak();
        assert_eq!(s, 1.0);
        assert_relative_eq!(mu, 0.05, epsilon = 1e-6);
    }

    #[test]
    fn analytic_and_numeric_peaks_agree() {
        for road in Road::ALL {
            let c = road.burckhardt();
            let (s, mu) = c.peak();
            let (ns, nmu) = find_peak(|x| c.mu(x));
            // Ice (c3 = 0) is flat to machine precision beyond s ≈ 0.12: only µ* is defined.
            if road != Road::Ice {
                assert!((s - ns).abs() < 1e-5, "{road}: {s} vs {ns}");
            }
            assert_relative_eq!(mu, nmu, epsilon = 1e-9);
        }
    }

    #[test]
    fn pacejka_peaks_are_plausible() {
        let (s, mu) = Road::DryAsphalt.pacejka().unwrap().peak();
        assert!(s > 0.05 && s < 0.3, "{s}");
        assert_relative_eq!(mu, 1.2, epsilon = 1e-6);
        let (s, mu) = Road::Ice.pacejka().unwrap().peak();
        assert!(s > 0.0 && s < 0.2, "{s}");
        assert_relative_eq!(mu, 0.172, epsilon = 1e-6);
        assert!(Road::DryCobblestone.pacejka().is_none());
    }

    #[test]
    fn slopes_match_finite_differences() {
        let mut curves: Vec<FrictionCurve> = Road::ALL.iter().map(|r| r.burckhardt()).collect();
        curves.extend(Road::ALL.iter().filter_map(|r| r.pacejka()));
        for c in curves {
            for i in 1..99 {
                let s = i as f64 / 100.0;
                let h = 1e-6;
                let fd = (c.mu(s + h) - c.mu(s - h)) / (2.0 * h);
                let (_, slope) = c.mu_and_slope(s);
                assert!(
                    (fd - slope).abs() < 1e-4 * (1.0 + slope.abs()),
                    "{c:?} at {s}"
                );
            }
        }
    }

    #[test]
    fn odd_extension_and_clamp() {
        let c = Road::DryAsphalt.burckhardt();
        assert_relative_eq!(c.mu(-0.1), -c.mu(0.1), epsilon = 1e-15);
        assert_eq!(c.mu(1.5), c.mu(1.0));
        assert_eq!(c.mu_and_slope(1.5).1, 0.0);
        assert_eq!(c.mu(0.0), 0.0);
    }

    #[test]
    fn names_round_trip() {
        for road in Road::ALL {
            assert_eq!(Road::from_name(road.name()), Some(road));
        }
        assert_eq!(Road::from_name("Dry_Asphalt"), Some(Road::DryAsphalt));
        assert_eq!(Road::from_name("lava"), None);
    }

    #[test]
    fn validate_names_the_coefficient() {
        let c = FrictionCurve::Burckhardt {
            c1: 1.0,
            c2: -3.0,
            c3: 0.1,
        };
        let msg = c.validate("surface.").unwrap_err().to_string();
        assert!(msg.contains("surface.c2") && msg.contains("-3"), "{msg}");
        let p = FrictionCurve::Pacejka {
            b: 10.0,
            c: 1.9,
            d: 1.0,
            e: 1.5,
        };
        assert!(p.validate("").unwrap_err().to_string().contains("`e`"));
    }
}
