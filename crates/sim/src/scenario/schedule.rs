//! `[demand]`, `[load]`, `[pad_friction]`, `[camber]`, `[slip_angle]`, `[lateral]`: Table I
//! variables as functions of time (or, for the movements, of belt distance).

use std::ops::Range;

use absbench_plant::Schedule;

use super::bounds::Bounds;
use super::error::Problems;
use super::raw::{Num, Points, Sp};
use super::sp;
use crate::fmt_num;

/// The most points a schedule may have (a point every millisecond for 100 s).
pub const MAX_POINTS: usize = 100_000;

/// What a schedule's values must lie in.
#[derive(Debug, Clone, Copy)]
pub(crate) enum ValueRange<'a> {
    /// The scenario's own bounds (a plain "out of range" message).
    Scenario(Bounds),
    /// The bench's range, in the file's `unit`, set by the `[bench]` key `key`.
    Bench {
        bounds: Bounds,
        unit: &'a str,
        key: &'a str,
    },
}

impl ValueRange<'_> {
    fn bounds(&self) -> Bounds {
        match *self {
            Self::Scenario(b) | Self::Bench { bounds: b, .. } => b,
        }
    }

    /// The problem with `value` at `what` (`slip_angle.constant_deg`, …).
    fn message(&self, what: &str, value: f64) -> String {
        match *self {
            Self::Scenario(b) => {
                format!(
                    "`{what}`: value {} is out of range: {}",
                    fmt_num(value),
                    b.describe()
                )
            }
            Self::Bench { bounds, unit, key } => format!(
                "`{what}` = {} {unit} is outside the bench's range {}{}, {}] {unit} (`bench.{key}`)",
                fmt_num(value),
                if bounds.min_inclusive { "[" } else { "(" },
                fmt_num(bounds.min),
                fmt_num(bounds.max)
            ),
        }
    }
}

/// One schedule table as written: `[section]` with its `interpolation`, a points key and a
/// constant key; `abscissa` names the points' first number in messages (`time_s`, `distance_m`).
pub(crate) struct Form<'a> {
    pub section: &'a str,
    pub span: Range<usize>,
    pub interpolation: Option<&'a Sp<String>>,
    pub points: (&'a Points, &'a str),
    pub constant: (&'a Num, &'a str),
    pub abscissa: &'a str,
}

/// A schedule of time from `[section]`, its values within the scenario's own `bounds`, scaled by
/// `to_si`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn schedule(
    p: &mut Problems<'_>,
    section: &str,
    span: Range<usize>,
    interpolation: Option<&Sp<String>>,
    points: (&Points, &str),
    constant: (&Num, &str),
    bounds: Bounds,
    to_si: f64,
) -> Schedule {
    let form = Form {
        section,
        span,
        interpolation,
        points,
        constant,
        abscissa: "time_s",
    };
    schedule_of(p, &form, ValueRange::Scenario(bounds), to_si)
}

/// The schedule of `form`, its values within `range` (in the file's unit), scaled by `to_si`.
pub(crate) fn schedule_of(
    p: &mut Problems<'_>,
    form: &Form<'_>,
    range: ValueRange<'_>,
    to_si: f64,
) -> Schedule {
    let Form {
        section,
        ref span,
        interpolation,
        points: (points, points_key),
        constant: (constant, constant_key),
        abscissa,
    } = *form;
    let span = span.clone();
    let bounds = range.bounds();
    let fallback = Schedule::constant(bounds.max.min(1.0).max(bounds.min) * to_si);
    let linear = match interpolation.map(|i| (i, i.get_ref().as_str())) {
        None | Some((_, "step")) => false,
        Some((_, "linear")) => true,
        Some((i, other)) => {
            p.at(
                sp(i),
                format!(
                    "`{section}.interpolation` = \"{other}\" is unknown (expected step or linear)"
                ),
            );
            false
        }
    };
    match (points, constant) {
        (Some(_), Some(c)) => {
            p.at(
                sp(c),
                format!("[{section}]: give either `{points_key}` or `{constant_key}`, not both"),
            );
            fallback
        }
        (None, None) => {
            p.at(
                Some(span),
                format!("[{section}]: missing `{points_key}` (or `{constant_key}`)"),
            );
            fallback
        }
        (None, Some(c)) => {
            let v = *c.get_ref();
            if bounds.contains(v) {
                Schedule::constant(v * to_si)
            } else {
                let msg = match range {
                    ValueRange::Scenario(b) => format!(
                        "`{section}.{constant_key}` = {} is out of range: {}",
                        fmt_num(v),
                        b.describe()
                    ),
                    ValueRange::Bench { .. } => {
                        range.message(&format!("{section}.{constant_key}"), v)
                    }
                };
                p.at(sp(c), msg);
                fallback
            }
        }
        (Some(pts), None) => {
            if pts.get_ref().is_empty() {
                p.at(sp(pts), format!("`{section}.{points_key}` is empty"));
                return fallback;
            }
            if pts.get_ref().len() > MAX_POINTS {
                p.at(
                    sp(pts),
                    format!(
                        "`{section}.{points_key}` has {} points: at most {MAX_POINTS} are allowed",
                        pts.get_ref().len()
                    ),
                );
                return fallback;
            }
            let mut out = Vec::with_capacity(pts.get_ref().len());
            let mut ok = true;
            let mut prev_t = f64::NEG_INFINITY;
            for pt in pts.get_ref() {
                let &[t, v] = pt.get_ref().as_slice() else {
                    p.at(
                        sp(pt),
                        format!(
                            "`{section}.{points_key}`: a point is [{abscissa}, value], two numbers; \
                             this one has {}",
                            pt.get_ref().len()
                        ),
                    );
                    ok = false;
                    continue;
                };
                if !t.is_finite() || t < 0.0 {
                    p.at(
                        sp(pt),
                        format!(
                            "`{section}.{points_key}`: {} {} must be finite and >= 0",
                            abscissa_word(abscissa),
                            fmt_num(t)
                        ),
                    );
                    ok = false;
                } else if t <= prev_t {
                    p.at(
                        sp(pt),
                        format!(
                            "`{section}.{points_key}`: {}s must increase strictly ({} after {})",
                            abscissa_word(abscissa),
                            fmt_num(t),
                            fmt_num(prev_t)
                        ),
                    );
                    ok = false;
                }
                if !bounds.contains(v) {
                    p.at(sp(pt), range.message(&format!("{section}.{points_key}"), v));
                    ok = false;
                }
                prev_t = t;
                out.push((t, v * to_si));
            }
            if !ok {
                return fallback;
            }
            let built = if linear {
                Schedule::linear(out)
            } else {
                Schedule::steps(out)
            };
            built.unwrap_or_else(|e| {
                p.at(sp(pts), format!("`{section}.{points_key}`: {e}"));
                fallback
            })
        }
    }
}

/// `time` for `time_s`, `distance` for `distance_m`.
fn abscissa_word(abscissa: &str) -> &str {
    abscissa.split('_').next().unwrap_or(abscissa)
}
