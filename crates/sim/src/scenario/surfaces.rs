//! `[[surface]]`: the µ–s curve under the wheel, by time or by belt distance.

use std::ops::Range;
use std::path::Path;
use std::sync::Arc;

use absbench_plant::{FrictionCurve, Road, SegmentStart, SurfaceSegment, TabulatedCurve};

use super::bounds::{Bounds, check_num};
use super::error::Problems;
use super::raw::{self, Sp};
use super::sp;

/// The most surface segments a scenario may have.
pub const MAX_SURFACES: usize = 1000;

pub(crate) fn surfaces(
    p: &mut Problems<'_>,
    raw: &[Sp<raw::RawSurface>],
    base_dir: &Path,
) -> Vec<SurfaceSegment> {
    if raw.is_empty() {
        p.at(
            None,
            "no `[[surface]]` given: at least one surface is needed",
        );
        return Vec::new();
    }
    if raw.len() > MAX_SURFACES {
        p.at(
            sp(&raw[MAX_SURFACES]),
            format!(
                "{} `[[surface]]` segments: at most {MAX_SURFACES} are allowed",
                raw.len()
            ),
        );
        return Vec::new();
    }
    let mut out = Vec::with_capacity(raw.len());
    // (start, end of ramp, by distance, span) of the previous segment.
    let mut prev: Option<(f64, f64, bool)> = None;
    for (i, s_sp) in raw.iter().enumerate() {
        let s = s_sp.get_ref();
        let here = format!("surface {}", i + 1);
        let (start, by_distance, start_span) = match (&s.from_s, &s.from_m) {
            (Some(t), None) => (
                check_num(p, t, "from_s", Bounds::within(0.0, 1e6)),
                false,
                t.span(),
            ),
            (None, Some(m)) => (
                check_num(p, m, "from_m", Bounds::within(0.0, 1e7)),
                true,
                m.span(),
            ),
            (Some(t), Some(_)) => {
                p.at(
                    sp(t),
                    format!("{here}: give either `from_s` or `from_m`, not both"),
                );
                (None, false, t.span())
            }
            (None, None) => {
                p.at(sp(s_sp), format!("{here}: missing `from_s` (or `from_m`)"));
                (None, false, s_sp.span())
            }
        };
        let ramp = match (&s.ramp_s, &s.ramp_m) {
            (Some(r), None) => {
                if by_distance {
                    p.at(sp(r), format!("{here}: use `ramp_m` with `from_m`"));
                }
                check_num(p, r, "ramp_s", Bounds::within(0.0, 1e6)).unwrap_or(0.0)
            }
            (None, Some(r)) => {
                if !by_distance {
                    p.at(sp(r), format!("{here}: use `ramp_s` with `from_s`"));
                }
                check_num(p, r, "ramp_m", Bounds::within(0.0, 1e7)).unwrap_or(0.0)
            }
            (Some(r), Some(_)) => {
                p.at(
                    sp(r),
                    format!("{here}: give either `ramp_s` or `ramp_m`, not both"),
                );
                0.0
            }
            (None, None) => 0.0,
        };
        if let Some(start) = start {
            match prev {
                None => {
                    if start != 0.0 {
                        p.at(
                            Some(start_span.clone()),
                            format!("{here}: the first surface must start at 0, not {start}"),
                        );
                    }
                    if ramp > 0.0 {
                        p.at(
                            Some(start_span.clone()),
                            format!("{here}: the first surface cannot have a ramp"),
                        );
                    }
                }
                Some((prev_start, prev_end, prev_dist)) => {
                    if prev_dist != by_distance {
                        p.at(
                            Some(start_span.clone()),
                            format!(
                                "{here}: mixes time and distance starts (all surfaces use from_s, or all from_m)"
                            ),
                        );
                    } else if start <= prev_start {
                        p.at(
                            Some(start_span.clone()),
                            format!(
                                "{here}: surface segments overlap or are out of order: starts at {start}, \
                                 not after the previous start {prev_start}"
                            ),
                        );
                    } else if start < prev_end {
                        p.at(
                            Some(start_span.clone()),
                            format!(
                                "{here}: surface segments overlap: starts at {start}, before the previous \
                                 ramp ends at {prev_end}"
                            ),
                        );
                    }
                }
            }
            prev = Some((start, start + ramp, by_distance));
        }
        let curve = surface_curve(p, s, s_sp.span(), &here, base_dir);
        if let (Some(start), Some((curve, label))) = (start, curve) {
            let seg_start = if by_distance {
                SegmentStart::Distance(start)
            } else {
                SegmentStart::Time(start)
            };
            let mut seg = SurfaceSegment::new(seg_start, curve, s.name.clone().unwrap_or(label));
            seg.ramp = ramp;
            out.push(seg);
        }
    }
    out
}

fn surface_curve(
    p: &mut Problems<'_>,
    s: &raw::RawSurface,
    span: Range<usize>,
    here: &str,
    base_dir: &Path,
) -> Option<(FrictionCurve, String)> {
    let given = usize::from(s.road.is_some())
        + usize::from(s.burckhardt.is_some())
        + usize::from(s.pacejka.is_some())
        + usize::from(s.csv.is_some());
    if given != 1 {
        p.at(
            Some(span),
            format!(
                "{here}: give exactly one of `road`, `burckhardt`, `pacejka` or `csv` (found {given})"
            ),
        );
        return None;
    }
    if let Some(m) = &s.model
        && s.road.is_none()
    {
        p.at(
            sp(m),
            format!("{here}: `model` only applies to a `road` preset"),
        );
    }
    let checked = |p: &mut Problems<'_>,
                   curve: FrictionCurve,
                   span: Range<usize>,
                   label: String| match curve.validate("") {
        Ok(()) => Some((curve, label)),
        Err(e) => {
            p.at(Some(span), format!("{here}: {e}"));
            None
        }
    };
    if let Some(r) = &s.road {
        let Some(road) = Road::from_name(r.get_ref()) else {
            let names: Vec<&str> = Road::ALL.iter().map(Road::name).collect();
            p.at(
                sp(r),
                format!(
                    "{here}: unknown road `{}` (expected one of {})",
                    r.get_ref(),
                    names.join(", ")
                ),
            );
            return None;
        };
        let curve = match s.model.as_ref().map(|m| (m, m.get_ref().as_str())) {
            None | Some((_, "burckhardt")) => road.burckhardt(),
            Some((m, "pacejka")) => match road.pacejka() {
                Some(c) => c,
                None => {
                    p.at(
                        sp(m),
                        format!("{here}: road `{}` has no pacejka preset", road.name()),
                    );
                    return None;
                }
            },
            Some((m, other)) => {
                p.at(
                    sp(m),
                    format!("{here}: unknown model `{other}` (expected burckhardt or pacejka)"),
                );
                return None;
            }
        };
        return Some((curve, road.name().to_owned()));
    }
    if let Some(b) = &s.burckhardt {
        let r = b.get_ref();
        let curve = FrictionCurve::Burckhardt {
            c1: r.c1,
            c2: r.c2,
            c3: r.c3,
        };
        return checked(p, curve, b.span(), "burckhardt".to_owned());
    }
    if let Some(m) = &s.pacejka {
        let r = m.get_ref();
        let curve = FrictionCurve::Pacejka {
            b: r.b,
            c: r.c,
            d: r.d,
            e: r.e,
        };
        return checked(p, curve, m.span(), "pacejka".to_owned());
    }
    if let Some(c) = &s.csv {
        let file = base_dir.join(c.get_ref());
        return match TabulatedCurve::from_csv_path(&file) {
            Ok(t) => {
                let label = Path::new(c.get_ref())
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_else(|| "csv".to_owned());
                Some((FrictionCurve::Table(Arc::new(t)), label))
            }
            Err(e) => {
                p.at(sp(c), format!("{here}: csv curve: {e}"));
                None
            }
        };
    }
    None
}
