//! A two-input, one-output fuzzy block with its preallocated scratch, checked against its role
//! at load time and reporting a status with every evaluation.

use std::path::{Path, PathBuf};

use absbench_core::fault;
use absbench_fuzzy::{Fis, Scratch};

use crate::error::ControlError;
use crate::fis_role::Role;

/// What an evaluation of a [`FuzzyBlock`] gave, besides its value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum BlockStatus {
    /// Some rule fired and the output is finite and inside the block's range.
    Ok,
    /// No rule fired: the output is the midpoint of its range (MATLAB's convention), which
    /// says nothing about the inputs.
    NoRuleFired,
    /// The output is not finite (a `NaN` input, or a Sugeno `linear` output at infinite inputs).
    NonFinite,
    /// The output left the block's range (a Sugeno output can) and was clamped to it.
    Saturated,
}

impl BlockStatus {
    /// The fault flag of this status ([`fault::NONE`] for [`BlockStatus::Ok`]).
    pub(crate) fn fault(self) -> u32 {
        match self {
            Self::Ok => fault::NONE,
            Self::NoRuleFired => fault::FUZZY_NO_RULE_FIRED,
            Self::NonFinite => fault::FUZZY_NON_FINITE,
            Self::Saturated => fault::FUZZY_SATURATED,
        }
    }
}

/// A loaded `.fis` with the buffers its evaluation needs, so that [`FuzzyBlock::eval`] does not
/// allocate.
pub(crate) struct FuzzyBlock {
    fis: Fis,
    scratch: Scratch,
    out: [f64; 1],
    /// Range of the second input (used to clamp the slope variant's input).
    second_range: [f64; 2],
    /// The output's range (checked against the role at load time); outputs are clamped to it.
    out_range: [f64; 2],
    /// How far outside `out_range` an output may lie by rounding before it counts as saturated.
    out_slack: f64,
}

impl std::fmt::Debug for FuzzyBlock {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FuzzyBlock")
            .field("second_range", &self.second_range)
            .field("out_range", &self.out_range)
            .finish_non_exhaustive()
    }
}

impl FuzzyBlock {
    /// Wraps `fis`, checking that it fits `role` (two inputs, one output, ranges: see
    /// [`crate::fis_role`]).
    pub fn new(fis: Fis, path: &Path, role: Role) -> Result<Self, ControlError> {
        role.check(&fis).map_err(|reason| ControlError::FisShape {
            path: path.to_path_buf(),
            block: role.block(),
            reason,
        })?;
        let second_range = fis.inputs()[1].range;
        let out_range = fis.outputs()[0].range;
        let scratch = fis.scratch();
        Ok(Self {
            fis,
            scratch,
            out: [f64::NAN],
            second_range,
            out_range,
            out_slack: 1e-9 * (out_range[0].abs() + out_range[1].abs() + 1.0),
        })
    }

    /// Loads the user's file, or parses the shipped text when `path` is `None`.
    pub fn load(
        path: Option<&Path>,
        shipped_text: &str,
        shipped_name: &str,
        role: Role,
    ) -> Result<Self, ControlError> {
        match path {
            Some(p) => {
                let fis = Fis::from_path(p).map_err(|source| ControlError::FisLoad {
                    path: p.to_path_buf(),
                    source,
                })?;
                Self::new(fis, p, role)
            }
            None => {
                let name = PathBuf::from(format!("<shipped {shipped_name}>"));
                let fis = Fis::parse(shipped_text).map_err(|source| ControlError::FisLoad {
                    path: name.clone(),
                    source,
                })?;
                Self::new(fis, &name, role)
            }
        }
    }

    /// Evaluates the block at `(a, b)`: the output and its status. A finite output outside the
    /// block's range (by more than rounding) is clamped to it and reported
    /// [`BlockStatus::Saturated`]; a non-finite one is returned as it is. No allocation.
    pub fn eval(&mut self, a: f64, b: f64) -> (f64, BlockStatus) {
        self.fis
            .eval_into(&[a, b], &mut self.scratch, &mut self.out);
        let y = self.out[0];
        let [lo, hi] = self.out_range;
        if !y.is_finite() {
            (y, BlockStatus::NonFinite)
        } else if !self.scratch.fired() {
            (y, BlockStatus::NoRuleFired)
        } else if y < lo - self.out_slack || y > hi + self.out_slack {
            (y.clamp(lo, hi), BlockStatus::Saturated)
        } else {
            (y, BlockStatus::Ok)
        }
    }

    /// The range of the second input.
    pub fn second_range(&self) -> [f64; 2] {
        self.second_range
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::paper::RoadInput;
    use crate::shipped;

    fn block(text: &str, role: Role) -> FuzzyBlock {
        FuzzyBlock::new(Fis::parse(text).unwrap(), Path::new("<test>"), role).unwrap()
    }

    #[test]
    fn statuses_and_their_flags() {
        let mut road = block(shipped::ROAD_TYPE_FIS, Role::RoadType(RoadInput::Slip));
        let (y, s) = road.eval(1.2, 0.1);
        assert_eq!(s, BlockStatus::Ok);
        assert!((0.0..=1.0).contains(&y));
        assert_eq!(road.eval(f64::NAN, 0.1).1, BlockStatus::NonFinite);
        // Below the slip range no slip term fires: the midpoint, flagged.
        assert_eq!(road.eval(1.2, -0.01), (0.5, BlockStatus::NoRuleFired));
        for (s, bit) in [
            (BlockStatus::Ok, fault::NONE),
            (BlockStatus::NoRuleFired, fault::FUZZY_NO_RULE_FIRED),
            (BlockStatus::NonFinite, fault::FUZZY_NON_FINITE),
            (BlockStatus::Saturated, fault::FUZZY_SATURATED),
        ] {
            assert_eq!(s.fault(), bit);
        }
        // Distinct bits, none shared with the older flags.
        let older = fault::WHEEL_SPEED_INVALID
            | fault::PRESSURE_INVALID
            | fault::DEMAND_INVALID
            | fault::DT_INVALID
            | fault::ESTIMATE_RESET
            | fault::IMPLAUSIBLE;
        let new = [
            fault::FUZZY_NO_RULE_FIRED,
            fault::FUZZY_NON_FINITE,
            fault::FUZZY_SATURATED,
        ];
        for (k, b) in new.iter().enumerate() {
            assert_eq!(b.count_ones(), 1);
            assert_eq!(b & older, 0);
            assert!(new[k + 1..].iter().all(|o| o & b == 0));
        }
    }

    #[test]
    fn a_sugeno_output_outside_the_range_is_clamped() {
        let text = shipped::PRESSURE_FIS
            .replace("Type='mamdani'", "Type='sugeno'")
            .replace("DefuzzMethod='centroid'", "DefuzzMethod='wtaver'");
        let mut text = text.split("[Output1]").next().unwrap().to_string();
        text += "[Output1]\nName='p'\nRange=[-5 120]\nNumMFs=2\nMF1='lo':'constant',[-50]\n\
                 MF2='hi':'constant',[300]\n[Rules]\n1 0, 1 (1) : 1\n5 0, 2 (1) : 1\n";
        let text = text.replace("NumRules=9", "NumRules=2");
        let mut p = block(&text, Role::Pressure);
        assert_eq!(p.eval(0.25, 0.0), (120.0, BlockStatus::Saturated));
        assert_eq!(p.eval(-0.5, 0.0), (-5.0, BlockStatus::Saturated));
        // A Mamdani output is a weighted mean of grid points: never flagged.
        let mut m = block(shipped::PRESSURE_FIS, Role::Pressure);
        for k in 0..=130 {
            let e = (-1.0 + f64::from(k) * 0.01).min(0.3);
            assert_eq!(m.eval(e, 0.0).1, BlockStatus::Ok, "e = {e}");
        }
        // Above its e range the shipped block fires no rule ('LP' ends at 0.3).
        assert_eq!(m.eval(0.31, 0.0).1, BlockStatus::NoRuleFired);
    }
}
