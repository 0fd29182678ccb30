//! Road classes read off a road-type fuzzy system: one place that says which output value means
//! ice, snow, wet or dry, and which surface (by its peak friction µ*) is truly which.
//!
//! The road-type block's output variable (`road`, [0 1]) has one term per class; a class's
//! **centre** is the centroid of its term's membership function over the output range (for the
//! shipped symmetric triangles, their peaks: ice 0.35, snow 0.45, wet 0.62, dry 0.70). An output
//! value belongs to the class of the nearest centre, so the **output boundaries** are the midpoints
//! between neighbouring centres.
//!
//! The **true class** of a surface follows the block's own adhesion input (`adhesion`, µ̂): a
//! surface of peak friction µ* is in the class whose adhesion term is the largest at µ*, so the
//! **µ* boundaries** are the crossings of neighbouring adhesion terms (shipped: ice < 0.11 ≤ snow
//! < 0.396 ≤ wet < 0.925 ≤ dry). A controller whose friction estimate were exact would therefore
//! answer with the true class.
//!
//! Both come from the `.fis` the controller loads, so a user's file with moved terms moves the
//! classes with it.
//!
//! ```
//! use absbench_control::road_class::{RoadClass, RoadClasses};
//! let classes = RoadClasses::shipped();
//! assert_eq!(classes.centre(RoadClass::Wet), 0.62);
//! assert_eq!(classes.of_road_type(0.60), RoadClass::Wet);
//! assert_eq!(classes.of_peak_mu(0.80), RoadClass::Wet);
//! ```

use std::path::{Path, PathBuf};

use absbench_fuzzy::{Fis, MembershipFn, Variable};

use crate::error::ControlError;
use crate::shipped;
use crate::{PaperFuzzyParams, RoadInput};

/// The four kinds of road the paper's road-type block tells apart, from low to high adherence.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum RoadClass {
    /// Ice.
    Ice,
    /// Snow.
    Snow,
    /// Wet asphalt.
    Wet,
    /// Dry asphalt.
    Dry,
}

impl RoadClass {
    /// Every class, from low to high adherence.
    pub const ALL: [RoadClass; 4] = [
        RoadClass::Ice,
        RoadClass::Snow,
        RoadClass::Wet,
        RoadClass::Dry,
    ];

    /// Lowercase name, as the terms of the road-type `.fis` are called.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            RoadClass::Ice => "ice",
            RoadClass::Snow => "snow",
            RoadClass::Wet => "wet",
            RoadClass::Dry => "dry",
        }
    }

    /// The class named `name` (case-insensitive).
    #[must_use]
    pub fn from_name(name: &str) -> Option<RoadClass> {
        RoadClass::ALL
            .into_iter()
            .find(|c| c.name().eq_ignore_ascii_case(name.trim()))
    }
}

/// The classes of one road-type fuzzy system (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct RoadClasses {
    /// Output-term centre of each class, indexed as [`RoadClass::ALL`].
    centres: [f64; 4],
    /// Classes in ascending order of their centres.
    order: [RoadClass; 4],
    /// Output boundaries between `order[i]` and `order[i + 1]`.
    output_bounds: [f64; 3],
    /// µ* boundaries between Ice|Snow, Snow|Wet, Wet|Dry.
    peak_mu_bounds: [f64; 3],
}

/// Samples used for a term's centroid and to find where two terms cross.
const SAMPLES: usize = 10_001;

fn shape_error(path: &Path, reason: String) -> ControlError {
    ControlError::FisShape {
        path: path.to_path_buf(),
        block: "road-type",
        reason,
    }
}

/// The membership function of each class in `var`, by term name.
fn class_terms<'a>(
    var: &'a Variable,
    path: &Path,
    what: &str,
) -> Result<[&'a MembershipFn; 4], ControlError> {
    let mut found: [Option<&MembershipFn>; 4] = [None; 4];
    for term in &var.terms {
        let Some(class) = RoadClass::from_name(&term.name) else {
            return Err(shape_error(
                path,
                format!(
                    "{what} `{}` has a term `{}`; the road classes need exactly the terms ice, snow, wet, dry",
                    var.name, term.name
                ),
            ));
        };
        let slot = &mut found[class as usize];
        if slot.is_some() {
            return Err(shape_error(
                path,
                format!("{what} `{}` has the term `{}` twice", var.name, term.name),
            ));
        }
        *slot = Some(&term.mf);
    }
    let mut out = Vec::with_capacity(4);
    for class in RoadClass::ALL {
        out.push(found[class as usize].ok_or_else(|| {
            shape_error(
                path,
                format!(
                    "{what} `{}` has no term `{}` (the road classes need ice, snow, wet, dry)",
                    var.name,
                    class.name()
                ),
            )
        })?);
    }
    Ok([out[0], out[1], out[2], out[3]])
}

/// Evenly spaced samples of `[lo, hi]`.
fn grid(lo: f64, hi: f64) -> impl Iterator<Item = f64> {
    (0..SAMPLES).map(move |i| lo + (hi - lo) * i as f64 / (SAMPLES - 1) as f64)
}

/// Centroid of `mf` over `range`; `None` if it is zero everywhere there.
fn centroid(mf: &MembershipFn, range: [f64; 2]) -> Option<f64> {
    let (num, den) = grid(range[0], range[1]).fold((0.0, 0.0), |(n, d), x| {
        let m = mf.eval(x);
        (n + m * x, d + m)
    });
    (den > 0.0 && num.is_finite()).then(|| num / den)
}

/// Where `lower` stops dominating `upper` between their centroids `a` < `b`: the first x where
/// `lower(x) < upper(x)`, refined by bisection; the midpoint of `[a, b]` if they never cross there
/// (neither term covers the gap).
fn crossing(lower: &MembershipFn, upper: &MembershipFn, a: f64, b: f64) -> f64 {
    let d = |x: f64| lower.eval(x) - upper.eval(x);
    let mut prev = a;
    for x in grid(a, b) {
        if d(x) < 0.0 {
            if d(prev) < 0.0 {
                break;
            }
            let (mut lo, mut hi) = (prev, x);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if d(mid) < 0.0 { hi = mid } else { lo = mid }
            }
            // Both terms zero on a stretch: the middle of where neither dominates.
            return 0.5 * (lo + hi);
        }
        prev = x;
    }
    0.5 * (a + b)
}

impl RoadClasses {
    /// The classes of a road-type fuzzy system: centres from its output variable's terms, true
    /// classes from its input named `adhesion` (or its first input). `path` names the file in
    /// errors.
    ///
    /// # Errors
    ///
    /// [`ControlError::FisShape`] if the system has no output or no input, if either variable does
    /// not have exactly the terms `ice`, `snow`, `wet`, `dry` (any order, any case), if a term is
    /// zero over its variable's range, or if the adhesion terms are not in the order ice < snow <
    /// wet < dry.
    pub fn from_fis(fis: &Fis, path: &Path) -> Result<RoadClasses, ControlError> {
        let output = fis
            .outputs()
            .first()
            .ok_or_else(|| shape_error(path, "it has no output variable".into()))?;
        let adhesion = fis
            .inputs()
            .iter()
            .find(|v| v.name.eq_ignore_ascii_case("adhesion"))
            .or_else(|| fis.inputs().first())
            .ok_or_else(|| shape_error(path, "it has no input variable".into()))?;
        let centre_of = |var: &Variable, mfs: [&MembershipFn; 4], what: &str| {
            let mut c = [0.0; 4];
            for class in RoadClass::ALL {
                c[class as usize] = centroid(mfs[class as usize], var.range).ok_or_else(|| {
                    shape_error(
                        path,
                        format!(
                            "{what} `{}`: term `{}` is zero over the range [{} {}]",
                            var.name,
                            class.name(),
                            var.range[0],
                            var.range[1]
                        ),
                    )
                })?;
            }
            Ok::<_, ControlError>(c)
        };
        let out_mfs = class_terms(output, path, "output")?;
        let centres = centre_of(output, out_mfs, "output")?;
        let in_mfs = class_terms(adhesion, path, "input")?;
        let in_centres = centre_of(adhesion, in_mfs, "input")?;
        if !in_centres.is_sorted_by(|a, b| a < b) {
            return Err(shape_error(
                path,
                format!(
                    "input `{}`: the terms must rise from ice to snow, wet and dry (centroids {:?})",
                    adhesion.name, in_centres
                ),
            ));
        }
        let mut peak_mu_bounds = [0.0; 3];
        for i in 0..3 {
            peak_mu_bounds[i] =
                crossing(in_mfs[i], in_mfs[i + 1], in_centres[i], in_centres[i + 1]);
        }
        let mut order = RoadClass::ALL;
        order.sort_by(|a, b| centres[*a as usize].total_cmp(&centres[*b as usize]));
        let mut output_bounds = [0.0; 3];
        for i in 0..3 {
            output_bounds[i] = 0.5 * (centres[order[i] as usize] + centres[order[i + 1] as usize]);
        }
        Ok(RoadClasses {
            centres: centres.map(round_9),
            order,
            output_bounds: output_bounds.map(round_9),
            peak_mu_bounds,
        })
    }

    /// The classes of a road-type `.fis` text; `name` labels it in errors.
    ///
    /// # Errors
    ///
    /// [`ControlError::FisLoad`] if it does not parse, else as [`RoadClasses::from_fis`].
    pub fn from_fis_text(text: &str, name: &Path) -> Result<RoadClasses, ControlError> {
        let fis = Fis::parse(text).map_err(|source| ControlError::FisLoad {
            path: name.to_path_buf(),
            source,
        })?;
        RoadClasses::from_fis(&fis, name)
    }

    /// The classes of a road-type `.fis` file.
    ///
    /// # Errors
    ///
    /// [`ControlError::FisLoad`] if it cannot be read or parsed, else as [`RoadClasses::from_fis`].
    pub fn from_path(path: &Path) -> Result<RoadClasses, ControlError> {
        let fis = Fis::from_path(path).map_err(|source| ControlError::FisLoad {
            path: path.to_path_buf(),
            source,
        })?;
        RoadClasses::from_fis(&fis, path)
    }

    /// The classes of the shipped road-type block (slip variant; the slope variant has the same
    /// adhesion input and output terms).
    #[must_use]
    pub fn shipped() -> RoadClasses {
        static SHIPPED: std::sync::OnceLock<RoadClasses> = std::sync::OnceLock::new();
        SHIPPED
            .get_or_init(|| {
                let name = PathBuf::from(format!("<shipped {}>", shipped::ROAD_TYPE_FIS_NAME));
                // The shipped file is checked by this module's tests, so this cannot fail.
                RoadClasses::from_fis_text(shipped::ROAD_TYPE_FIS, &name)
                    .unwrap_or_else(|e| unreachable!("shipped road-type fis: {e}"))
            })
            .clone()
    }

    /// The classes of the road-type block the paper's controller with `params` loads: the user's
    /// `road_fis`, or the shipped file for its `road_input`.
    ///
    /// # Errors
    ///
    /// As [`RoadClasses::from_path`] for a user file.
    pub fn for_params(params: &PaperFuzzyParams) -> Result<RoadClasses, ControlError> {
        match (&params.road_fis, params.road_input) {
            (Some(p), _) => RoadClasses::from_path(p),
            (None, RoadInput::Slip) => Ok(RoadClasses::shipped()),
            (None, RoadInput::Slope) => RoadClasses::from_fis_text(
                shipped::ROAD_TYPE_SLOPE_FIS,
                &PathBuf::from(format!("<shipped {}>", shipped::ROAD_TYPE_SLOPE_FIS_NAME)),
            ),
        }
    }

    /// The output-term centre of `class`.
    #[must_use]
    pub fn centre(&self, class: RoadClass) -> f64 {
        self.centres[class as usize]
    }

    /// The output boundaries: the midpoints between neighbouring centres, ascending, with the
    /// classes below and above each.
    #[must_use]
    pub fn output_boundaries(&self) -> [(RoadClass, f64, RoadClass); 3] {
        [0, 1, 2].map(|i| (self.order[i], self.output_bounds[i], self.order[i + 1]))
    }

    /// The µ* boundaries Ice|Snow, Snow|Wet, Wet|Dry (crossings of the adhesion terms).
    #[must_use]
    pub fn peak_mu_boundaries(&self) -> [f64; 3] {
        self.peak_mu_bounds
    }

    /// The class of a road-type output value: the class of the nearest centre.
    #[must_use]
    pub fn of_road_type(&self, road_type: f64) -> RoadClass {
        let i = self
            .output_bounds
            .iter()
            .filter(|&&b| road_type >= b)
            .count();
        self.order[i]
    }

    /// The true class of a surface of peak friction `peak_mu`.
    #[must_use]
    pub fn of_peak_mu(&self, peak_mu: f64) -> RoadClass {
        let i = self
            .peak_mu_bounds
            .iter()
            .filter(|&&b| peak_mu >= b)
            .count();
        RoadClass::ALL[i]
    }
}

impl Default for RoadClasses {
    fn default() -> Self {
        RoadClasses::shipped()
    }
}

/// `x` rounded to 9 decimals (the sampled centroid of a symmetric term is its peak up to rounding;
/// dividing the integer by 1e9 gives the double nearest the decimal, e.g. exactly `0.62`).
fn round_9(x: f64) -> f64 {
    (x * 1e9).round() / 1e9
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_centres_are_the_output_peaks() {
        let c = RoadClasses::shipped();
        assert_eq!(c.centre(RoadClass::Ice), 0.35);
        assert_eq!(c.centre(RoadClass::Snow), 0.45);
        assert_eq!(c.centre(RoadClass::Wet), 0.62);
        assert_eq!(c.centre(RoadClass::Dry), 0.70);
        let b = c.output_boundaries().map(|(_, x, _)| x);
        assert!((b[0] - 0.40).abs() < 1e-12 && (b[1] - 0.535).abs() < 1e-12);
        assert!((b[2] - 0.66).abs() < 1e-12, "{b:?}");
    }

    #[test]
    fn shipped_true_classes_are_the_adhesion_crossings() {
        let b = RoadClasses::shipped().peak_mu_boundaries();
        assert!((b[0] - 0.11).abs() < 1e-9, "{b:?}");
        assert!((b[1] - 0.2775 / 0.7).abs() < 1e-9, "{b:?}");
        assert!((b[2] - 0.925).abs() < 1e-9, "{b:?}");
    }

    #[test]
    fn wet_output_is_wet_with_the_shipped_file() {
        let c = RoadClasses::shipped();
        // 0.60 and 0.64 are wet (centre 0.62); with the old centre 0.55 they were wet and dry.
        assert_eq!(c.of_road_type(0.60), RoadClass::Wet);
        assert_eq!(c.of_road_type(0.64), RoadClass::Wet);
        assert_eq!(c.of_road_type(0.52), RoadClass::Snow);
        assert_eq!(c.of_road_type(0.67), RoadClass::Dry);
        assert_eq!(c.of_road_type(0.30), RoadClass::Ice);
        for class in RoadClass::ALL {
            assert_eq!(c.of_road_type(c.centre(class)), class);
        }
        assert_eq!(c.of_peak_mu(0.05), RoadClass::Ice);
        assert_eq!(c.of_peak_mu(0.19), RoadClass::Snow);
        assert_eq!(c.of_peak_mu(0.80), RoadClass::Wet);
        assert_eq!(c.of_peak_mu(1.17), RoadClass::Dry);
    }

    #[test]
    fn slope_variant_has_the_same_classes() {
        let params = PaperFuzzyParams {
            road_input: RoadInput::Slope,
            ..PaperFuzzyParams::default()
        };
        assert_eq!(
            RoadClasses::for_params(&params).unwrap(),
            RoadClasses::shipped()
        );
    }

    #[test]
    fn a_user_file_moves_the_classes() {
        let text = shipped::ROAD_TYPE_FIS
            .replace(
                "'wet':'trimf',[0.52 0.62 0.72]",
                "'wet':'trimf',[0.45 0.55 0.65]",
            )
            .replace(
                "'dry':'trapmf',[0.85 1.1 1.5 1.5]",
                "'dry':'trapmf',[0.9 1.2 1.5 1.5]",
            );
        let c = RoadClasses::from_fis_text(&text, Path::new("user.fis")).unwrap();
        assert!((c.centre(RoadClass::Wet) - 0.55).abs() < 1e-12);
        assert_eq!(c.of_road_type(0.64), RoadClass::Dry);
        // Wet/dry adhesion crossing: (1 − x)/0.25 = (x − 0.9)/0.3 → x = 0.9545…
        assert!((c.peak_mu_boundaries()[2] - 1.05 / 1.1).abs() < 1e-9);
    }

    #[test]
    fn a_file_without_the_four_terms_is_an_error() {
        let text = shipped::ROAD_TYPE_FIS.replace("MF3='wet'", "MF3='damp'");
        let e = RoadClasses::from_fis_text(&text, Path::new("user.fis"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("user.fis") && e.contains("damp"), "{e}");
        let text = shipped::ROAD_TYPE_FIS.replace(
            "MF1='ice':'trapmf',[0 0 0.05 0.15]",
            "MF1='ice':'trapmf',[1.3 1.4 1.5 1.5]",
        );
        let e = RoadClasses::from_fis_text(&text, Path::new("user.fis"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("rise from ice"), "{e}");
    }
}
