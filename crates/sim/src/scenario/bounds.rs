//! Named ranges for the scenario's own numbers, and the check that reports a value outside one.

use super::error::Problems;
use super::raw::{Num, Sp};
use super::sp;
use crate::fmt_num;

/// The range a number must lie in: finite, `min < x` (or `min <= x` when `min_inclusive`) and
/// `x <= max`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Bounds {
    pub min: f64,
    pub min_inclusive: bool,
    pub max: f64,
}

impl Bounds {
    /// `(min, max]`.
    pub(crate) const fn above(min: f64, max: f64) -> Self {
        Self {
            min,
            min_inclusive: false,
            max,
        }
    }

    /// `[min, max]`.
    pub(crate) const fn within(min: f64, max: f64) -> Self {
        Self {
            min,
            min_inclusive: true,
            max,
        }
    }

    /// Whether `x` lies inside.
    pub(crate) fn contains(&self, x: f64) -> bool {
        x.is_finite()
            && (if self.min_inclusive {
                x >= self.min
            } else {
                x > self.min
            })
            && x <= self.max
    }

    /// "must be > 0 and <= 150", for messages.
    pub(crate) fn describe(&self) -> String {
        let lo = if self.min_inclusive { ">=" } else { ">" };
        format!(
            "must be {lo} {} and <= {}",
            fmt_num(self.min),
            fmt_num(self.max)
        )
    }
}

/// Checks a spanned number against `bounds`, reporting `key` when it is outside.
pub(crate) fn check_num(
    p: &mut Problems<'_>,
    v: &Sp<f64>,
    key: &str,
    bounds: Bounds,
) -> Option<f64> {
    let x = *v.get_ref();
    if bounds.contains(x) {
        Some(x)
    } else {
        p.at(
            sp(v),
            format!(
                "`{key}` = {} is out of range: {}",
                fmt_num(x),
                bounds.describe()
            ),
        );
        None
    }
}

/// An optional number: checked when given, `default` otherwise (and when out of range, after the
/// problem is reported).
pub(crate) fn num_or(
    p: &mut Problems<'_>,
    v: &Num,
    key: &str,
    default: f64,
    bounds: Bounds,
) -> f64 {
    match v {
        Some(v) => check_num(p, v, key, bounds).unwrap_or(default),
        None => default,
    }
}
