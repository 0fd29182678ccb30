//! What each fuzzy block of the paper's controller needs from its `.fis` file, checked when the
//! file is loaded: a file of the wrong shape for its role (the road-type and pressure files
//! swapped, a slip file in the slope variant, a pressure in Pa or a slip in percent) is refused
//! with the file and the reason instead of running to a silent failure.
//!
//! The criteria (also in the crate README, section on user `.fis` files):
//!
//! | role | inputs, in file order | output |
//! |---|---|---|
//! | road type, slip variant | µ̂: range contains [0.1, 1] (ice to dry asphalt), max ≤ 10; ŝ: range contains [0, 0.3] (free rolling to the largest reference, 0.3·1), max ≤ 1.5 | road type: range inside [0, 1], min < max |
//! | road type, slope variant | µ̂ as above; dµ/ds: min < 0 < max (the µ–s peak, slope 0, is inside) | as above |
//! | pressure | e = s_ref − ŝ and de = e(t) − e(t−1): each min < 0 < max (the operating point e = de = 0 is inside, both signs occur), within [−2, 2] | pressure in bar: min ≤ 0 (a release can be commanded), max ≥ 10 bar (a brake application can), both within [−500, 500] bar (a range in Pa or kPa is refused) |
//!
//! Both blocks need exactly two inputs and one output.

use absbench_fuzzy::{Fis, Variable};

use crate::paper::RoadInput;

/// The role of a fuzzy block in the paper's controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Role {
    /// The road-type block (paper Fig. 7–8): µ̂ and ŝ (or dµ/ds) → road type in [0, 1].
    RoadType(RoadInput),
    /// The pressure block (paper Fig. 10–12): e and de → an absolute pressure command in bar.
    Pressure,
}

/// µ̂ range of the road-type block: must contain `[MU_LOW, MU_HIGH]` and stay below `MU_MAX`.
const MU_LOW: f64 = 0.1;
const MU_HIGH: f64 = 1.0;
const MU_MAX: f64 = 10.0;
/// Slip range of the road-type block: must contain `[0, SLIP_HIGH]` and stay below `SLIP_MAX`.
const SLIP_HIGH: f64 = 0.3;
const SLIP_MAX: f64 = 1.5;
/// e and de ranges of the pressure block lie within `[-ERROR_MAX, ERROR_MAX]`.
const ERROR_MAX: f64 = 2.0;
/// The pressure output's maximum must reach `PRESSURE_MIN_REACH_BAR`; both bounds lie within
/// `[-PRESSURE_MAX_BAR, PRESSURE_MAX_BAR]`.
const PRESSURE_MIN_REACH_BAR: f64 = 10.0;
const PRESSURE_MAX_BAR: f64 = 500.0;

impl Role {
    /// The block's name in messages: `road-type` or `pressure`.
    pub(crate) fn block(self) -> &'static str {
        match self {
            Self::RoadType(_) => "road-type",
            Self::Pressure => "pressure",
        }
    }

    /// Checks `fis` against the role; `Err` lists every reason, separated by `; `.
    pub(crate) fn check(self, fis: &Fis) -> Result<(), String> {
        let (n_in, n_out) = (fis.inputs().len(), fis.outputs().len());
        if n_in != 2 || n_out != 1 {
            return Err(format!(
                "expected 2 inputs and 1 output, found {n_in} and {n_out}"
            ));
        }
        let (a, b, y) = (&fis.inputs()[0], &fis.inputs()[1], &fis.outputs()[0]);
        let mut why = Vec::new();
        match self {
            Self::RoadType(input) => {
                contains(
                    &mut why,
                    "input 1 (µ̂)",
                    a,
                    MU_LOW,
                    MU_HIGH,
                    "ice to dry asphalt",
                );
                at_most(&mut why, "input 1 (µ̂)", a, MU_MAX, "a friction coefficient");
                match input {
                    RoadInput::Slip => {
                        contains(
                            &mut why,
                            "input 2 (slip)",
                            b,
                            0.0,
                            SLIP_HIGH,
                            "free rolling to the largest slip reference",
                        );
                        at_most(&mut why, "input 2 (slip)", b, SLIP_MAX, "a slip fraction");
                    }
                    RoadInput::Slope => straddles_zero(
                        &mut why,
                        "input 2 (slope dµ/ds)",
                        b,
                        "the µ–s peak, slope 0",
                    ),
                }
                let [lo, hi] = y.range;
                if !(lo >= 0.0 && hi <= 1.0 && lo < hi) {
                    why.push(format!(
                        "output '{}' range [{lo} {hi}] must lie inside [0 1] with min < max (a road type, 0 = low adherence, 1 = high)",
                        y.name
                    ));
                }
            }
            Self::Pressure => {
                for (what, v) in [("input 1 (e)", a), ("input 2 (de)", b)] {
                    straddles_zero(&mut why, what, v, "the operating point 0");
                    let [lo, hi] = v.range;
                    if lo < -ERROR_MAX || hi > ERROR_MAX {
                        why.push(format!(
                            "{what} '{}' range [{lo} {hi}] must lie within [-{ERROR_MAX} {ERROR_MAX}] (a slip error, not a percentage)",
                            v.name
                        ));
                    }
                }
                let [lo, hi] = y.range;
                if lo > 0.0 {
                    why.push(format!(
                        "output '{}' range [{lo} {hi}] must reach 0 bar or below, so that the block can release the brake",
                        y.name
                    ));
                }
                if hi < PRESSURE_MIN_REACH_BAR {
                    why.push(format!(
                        "output '{}' range [{lo} {hi}] must reach at least {PRESSURE_MIN_REACH_BAR} bar (the output is a pressure in bar)",
                        y.name
                    ));
                }
                if lo < -PRESSURE_MAX_BAR || hi > PRESSURE_MAX_BAR {
                    why.push(format!(
                        "output '{}' range [{lo} {hi}] must lie within [-{PRESSURE_MAX_BAR} {PRESSURE_MAX_BAR}] bar (a pressure in bar, not Pa)",
                        y.name
                    ));
                }
            }
        }
        if why.is_empty() {
            Ok(())
        } else {
            Err(why.join("; "))
        }
    }
}

/// The variable's range must contain `[lo, hi]`.
fn contains(why: &mut Vec<String>, what: &str, v: &Variable, lo: f64, hi: f64, meaning: &str) {
    let [a, b] = v.range;
    if !(a <= lo && b >= hi) {
        why.push(format!(
            "{what} '{}' range [{a} {b}] must contain [{lo} {hi}] ({meaning})",
            v.name
        ));
    }
}

/// The variable's range must not exceed `max`.
fn at_most(why: &mut Vec<String>, what: &str, v: &Variable, max: f64, meaning: &str) {
    let [a, b] = v.range;
    if b > max {
        why.push(format!(
            "{what} '{}' range [{a} {b}] must stay below {max} ({meaning}, not a percentage)",
            v.name
        ));
    }
}

/// The variable's range must have 0 strictly inside.
fn straddles_zero(why: &mut Vec<String>, what: &str, v: &Variable, meaning: &str) {
    let [a, b] = v.range;
    if !(a < 0.0 && b > 0.0) {
        why.push(format!(
            "{what} '{}' range [{a} {b}] must have 0 strictly inside ({meaning}; both signs occur)",
            v.name
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shipped;

    fn fis(text: &str) -> Fis {
        Fis::parse(text).unwrap()
    }

    #[test]
    fn the_shipped_files_fit_their_roles() {
        let road = fis(shipped::ROAD_TYPE_FIS);
        let slope = fis(shipped::ROAD_TYPE_SLOPE_FIS);
        let pressure = fis(shipped::PRESSURE_FIS);
        assert_eq!(Role::RoadType(RoadInput::Slip).check(&road), Ok(()));
        assert_eq!(Role::RoadType(RoadInput::Slope).check(&slope), Ok(()));
        assert_eq!(Role::Pressure.check(&pressure), Ok(()));
        // And each other file does not.
        assert!(Role::RoadType(RoadInput::Slip).check(&pressure).is_err());
        assert!(Role::RoadType(RoadInput::Slip).check(&slope).is_err());
        assert!(Role::RoadType(RoadInput::Slope).check(&road).is_err());
        assert!(Role::Pressure.check(&road).is_err());
        assert!(Role::Pressure.check(&slope).is_err());
    }

    #[test]
    fn each_criterion_is_reported() {
        let p = shipped::PRESSURE_FIS;
        let cases = [
            ("Range=[-5 120]", "Range=[-5 12000000]", "not Pa"),
            ("Range=[-5 120]", "Range=[5 120]", "release the brake"),
            ("Range=[-5 120]", "Range=[-1 1]", "at least 10 bar"),
            ("Range=[-1 0.3]", "Range=[-100 30]", "not a percentage"),
            ("Range=[-1 1]", "Range=[0 1]", "0 strictly inside"),
        ];
        for (from, to, needle) in cases {
            let text = p.replacen(from, to, 1);
            assert_ne!(text, p, "{from}");
            let err = Role::Pressure.check(&fis(&text)).unwrap_err();
            assert!(err.contains(needle), "{to}: {err}");
        }
        let r = shipped::ROAD_TYPE_FIS;
        let cases = [
            ("Range=[0 1.5]", "Range=[0 0.5]", "ice to dry asphalt"),
            ("Range=[0 1.5]", "Range=[0 150]", "not a percentage"),
            (
                "Range=[0 1]\nNumMFs=3",
                "Range=[0 100]\nNumMFs=3",
                "slip fraction",
            ),
            (
                "Range=[0 1]\nNumMFs=3",
                "Range=[0.1 1]\nNumMFs=3",
                "free rolling",
            ),
            (
                "Range=[0 1]\nNumMFs=4",
                "Range=[0 2]\nNumMFs=4",
                "inside [0 1]",
            ),
        ];
        for (from, to, needle) in cases {
            let text = r.replacen(from, to, 1);
            assert_ne!(text, r, "{from}");
            let err = Role::RoadType(RoadInput::Slip)
                .check(&fis(&text))
                .unwrap_err();
            assert!(err.contains(needle), "{to}: {err}");
        }
    }
}
