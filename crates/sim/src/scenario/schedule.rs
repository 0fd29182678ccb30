//! `[demand]`, `[load]`, `[pad_friction]`: Table I variables as functions of time.

use std::ops::Range;

use absbench_plant::Schedule;

use super::bounds::Bounds;
use super::error::Problems;
use super::raw::{Num, Points, Sp};
use super::sp;
use crate::fmt_num;

/// The most points a schedule may have (a point every millisecond for 100 s).
pub const MAX_POINTS: usize = 100_000;

#[allow(clippy::too_many_arguments)]
pub(crate) fn schedule(
    p: &mut Problems<'_>,
    section: &str,
    span: Range<usize>,
    interpolation: Option<&Sp<String>>,
    (points, points_key): (&Points, &str),
    (constant, constant_key): (&Num, &str),
    bounds: Bounds,
    to_si: f64,
) -> Schedule {
    let fallback = Schedule::constant(bounds.max.min(1.0) * to_si);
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
            match super::bounds::check_num(p, c, &format!("{section}.{constant_key}"), bounds) {
                Some(v) => Schedule::constant(v * to_si),
                None => fallback,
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
                            "`{section}.{points_key}`: a point is [time_s, value], two numbers; \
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
                            "`{section}.{points_key}`: time {} must be finite and >= 0",
                            fmt_num(t)
                        ),
                    );
                    ok = false;
                } else if t <= prev_t {
                    p.at(
                        sp(pt),
                        format!(
                            "`{section}.{points_key}`: times must increase strictly ({} after {})",
                            fmt_num(t),
                            fmt_num(prev_t)
                        ),
                    );
                    ok = false;
                }
                if !bounds.contains(v) {
                    p.at(
                        sp(pt),
                        format!(
                            "`{section}.{points_key}`: value {} is out of range: {}",
                            fmt_num(v),
                            bounds.describe()
                        ),
                    );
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
