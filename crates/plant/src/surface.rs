//! Belt surfaces that change with time or with belt distance: µ jumps and ramps.

use crate::error::PlantError;
use crate::fmt::fmt_num;
use crate::friction::{FrictionCurve, find_peak};

/// Number of blend-weight intervals over which the peak of a ramp's blended curve is precomputed.
const BLEND_PEAK_INTERVALS: usize = 64;

/// Where a surface segment starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SegmentStart {
    /// At a time since the start of the run, s.
    Time(f64),
    /// At a belt travel distance since the start of the run, m.
    Distance(f64),
}

impl SegmentStart {
    fn value(self) -> f64 {
        match self {
            Self::Time(x) | Self::Distance(x) => x,
        }
    }
    fn is_distance(self) -> bool {
        matches!(self, Self::Distance(_))
    }
}

/// One stretch of belt surface.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceSegment {
    /// Where it starts (time or belt distance; all segments of a schedule use the same kind, and the
    /// first starts at 0).
    pub start: SegmentStart,
    /// Its friction curve.
    pub curve: FrictionCurve,
    /// A label for traces and reports (`dry-asphalt`, `measured`, …).
    pub name: String,
    /// Length of the transition from the previous segment, in s or m like `start`; 0 is a jump.
    /// The transition starts at `start` and ends at `start + ramp`; during it µ blends linearly
    /// from the previous curve to this one. Must be 0 for the first segment.
    pub ramp: f64,
}

impl SurfaceSegment {
    /// A segment that starts with a jump.
    #[must_use]
    pub fn new(start: SegmentStart, curve: FrictionCurve, name: impl Into<String>) -> Self {
        Self {
            start,
            curve,
            name: name.into(),
            ramp: 0.0,
        }
    }
}

/// Where on a [`SurfaceSchedule`] the wheel is: the segment and, during a ramp, the blend weight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfacePoint {
    /// Index of the segment in effect (during a ramp: the segment being ramped into).
    pub index: usize,
    /// Weight of segment `index` in the blend, in [0, 1]; 1 outside ramps. The previous segment has
    /// weight `1 − weight`.
    pub weight: f64,
}

#[derive(Debug, Clone, PartialEq)]
struct Prepared {
    peak: (f64, f64),
    /// Peaks of the blend with the previous curve at weights `i / BLEND_PEAK_INTERVALS`; empty when the
    /// segment starts with a jump.
    blend_peaks: Vec<(f64, f64)>,
}

/// The belt surface over a run: segments that start at given times or belt distances, with jumps or
/// linear ramps between them. Peaks (s*, µ*) of every segment, and of the blended curves during ramps,
/// are precomputed at construction, so the step only evaluates µ.
///
/// # Examples
///
/// ```
/// use absbench_plant::{Road, SegmentStart, SurfaceSchedule, SurfaceSegment};
/// let sched = SurfaceSchedule::new(vec![
///     SurfaceSegment::new(SegmentStart::Time(0.0), Road::DryAsphalt.burckhardt(), "dry"),
///     SurfaceSegment::new(SegmentStart::Time(1.0), Road::Snow.burckhardt(), "snow"),
/// ])?;
/// assert_eq!(sched.segment_index(0.5, 13.0), 0);
/// assert_eq!(sched.segment_index(1.5, 30.0), 1);
/// # Ok::<(), absbench_plant::PlantError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceSchedule {
    segments: Vec<SurfaceSegment>,
    prepared: Vec<Prepared>,
    starts: Vec<f64>,
    by_distance: bool,
    max_slope: f64,
}

impl SurfaceSchedule {
    /// One surface for the whole run.
    #[must_use]
    pub fn constant(curve: FrictionCurve) -> Self {
        // A single segment at t = 0 is structurally valid; its curve's coefficients are checked by
        // `SurfaceSchedule::validate`, which `Bench::new` calls.
        Self::prepare(vec![SurfaceSegment::new(
            SegmentStart::Time(0.0),
            curve,
            "surface",
        )])
    }

    /// Checks the coefficients of every segment's curve.
    ///
    /// # Errors
    ///
    /// [`PlantError::InvalidParam`] naming the segment and coefficient (`surface[1].curve.c2`).
    pub fn validate(&self) -> Result<(), PlantError> {
        for (i, seg) in self.segments.iter().enumerate() {
            seg.curve.validate(&format!("surface[{i}].curve."))?;
        }
        Ok(())
    }

    /// Checks the segments and precomputes their peaks.
    ///
    /// # Errors
    ///
    /// [`PlantError::Surface`] naming the segment: no segments, a first segment that does not start
    /// at 0 or has a ramp, mixed time and distance starts, starts not strictly increasing, a negative
    /// or non-finite ramp, a ramp that runs past the next segment's start; [`PlantError::InvalidParam`]
    /// for bad curve coefficients.
    pub fn new(segments: Vec<SurfaceSegment>) -> Result<Self, PlantError> {
        let err = |i: usize, seg: &SurfaceSegment, msg: String| PlantError::Surface {
            index: i,
            name: seg.name.clone(),
            msg,
        };
        let Some(first) = segments.first() else {
            return Err(PlantError::Surface {
                index: 0,
                name: String::new(),
                msg: "a surface schedule needs at least one segment".into(),
            });
        };
        let by_distance = first.start.is_distance();
        for (i, seg) in segments.iter().enumerate() {
            seg.curve.validate(&format!("surface[{i}].curve."))?;
            let x = seg.start.value();
            if seg.start.is_distance() != by_distance {
                return Err(err(
                    i,
                    seg,
                    "all segments must start by time or all by distance".into(),
                ));
            }
            if !x.is_finite() || x < 0.0 {
                return Err(err(
                    i,
                    seg,
                    format!("start {} must be finite and >= 0", fmt_num(x)),
                ));
            }
            if !seg.ramp.is_finite() || seg.ramp < 0.0 {
                return Err(err(
                    i,
                    seg,
                    format!("ramp {} must be finite and >= 0", fmt_num(seg.ramp)),
                ));
            }
            if i == 0 {
                if x != 0.0 {
                    return Err(err(
                        i,
                        seg,
                        format!("the first segment must start at 0, not {}", fmt_num(x)),
                    ));
                }
                if seg.ramp != 0.0 {
                    return Err(err(
                        i,
                        seg,
                        "the first segment cannot ramp (there is no previous surface)".into(),
                    ));
                }
            } else {
                let prev = &segments[i - 1];
                let px = prev.start.value();
                if x <= px {
                    return Err(err(
                        i,
                        seg,
                        format!(
                            "starts must be strictly increasing: {} follows {}",
                            fmt_num(x),
                            fmt_num(px)
                        ),
                    ));
                }
                if px + prev.ramp > x {
                    return Err(err(
                        i,
                        seg,
                        format!(
                            "starts at {}, before the previous segment's ramp ends at {}",
                            fmt_num(x),
                            fmt_num(px + prev.ramp)
                        ),
                    ));
                }
            }
        }
        Ok(Self::prepare(segments))
    }

    /// Precomputes peaks and slopes of structurally valid segments.
    pub(crate) fn prepare(segments: Vec<SurfaceSegment>) -> Self {
        let mut prepared: Vec<Prepared> = Vec::with_capacity(segments.len());
        for (i, seg) in segments.iter().enumerate() {
            let peak = seg.curve.peak();
            let blend_peaks = if seg.ramp > 0.0 {
                let prev = &segments[i - 1].curve;
                let prev_peak = prepared[i - 1].peak;
                (0..=BLEND_PEAK_INTERVALS)
                    .map(|k| {
                        let w = k as f64 / BLEND_PEAK_INTERVALS as f64;
                        if k == 0 {
                            prev_peak
                        } else if k == BLEND_PEAK_INTERVALS {
                            peak
                        } else {
                            find_peak(|s| (1.0 - w) * prev.mu(s) + w * seg.curve.mu(s))
                        }
                    })
                    .collect()
            } else {
                Vec::new()
            };
            prepared.push(Prepared { peak, blend_peaks });
        }
        let max_slope = segments
            .iter()
            .map(|s| s.curve.max_slope())
            .fold(0.0, f64::max);
        let starts = segments.iter().map(|s| s.start.value()).collect();
        let by_distance = segments[0].start.is_distance();
        Self {
            segments,
            prepared,
            starts,
            by_distance,
            max_slope,
        }
    }

    /// The segments.
    #[must_use]
    pub fn segments(&self) -> &[SurfaceSegment] {
        &self.segments
    }

    /// Whether the segments start by belt distance (otherwise by time).
    #[must_use]
    pub fn by_distance(&self) -> bool {
        self.by_distance
    }

    /// The largest slope dµ/ds of any segment's curve on [0, 1] (a blend never exceeds it).
    #[must_use]
    pub fn max_slope(&self) -> f64 {
        self.max_slope
    }

    /// Index of the segment in effect at time `t_s` and belt distance `distance_m` (during a ramp, the
    /// segment being ramped into). No allocation.
    #[must_use]
    pub fn segment_index(&self, t_s: f64, distance_m: f64) -> usize {
        self.locate(t_s, distance_m).index
    }

    /// The segment and blend weight at time `t_s` and belt distance `distance_m`. No allocation.
    #[must_use]
    pub fn locate(&self, t_s: f64, distance_m: f64) -> SurfacePoint {
        if self.starts.len() == 1 {
            return SurfacePoint {
                index: 0,
                weight: 1.0,
            };
        }
        let x = if self.by_distance { distance_m } else { t_s };
        let index = self.starts.partition_point(|&s| s <= x).saturating_sub(1);
        let seg = &self.segments[index];
        let weight = if seg.ramp > 0.0 {
            ((x - self.starts[index]) / seg.ramp).clamp(0.0, 1.0)
        } else {
            1.0
        };
        SurfacePoint { index, weight }
    }

    /// µ and dµ/ds at `slip` on the surface at `at` (two curve evaluations during a ramp, one
    /// otherwise). No allocation.
    #[must_use]
    pub fn mu_and_slope(&self, at: SurfacePoint, slip: f64) -> (f64, f64) {
        let cur = self.segments[at.index].curve.mu_and_slope(slip);
        if at.weight >= 1.0 || at.index == 0 {
            return cur;
        }
        let prev = self.segments[at.index - 1].curve.mu_and_slope(slip);
        let w = at.weight;
        (
            (1.0 - w) * prev.0 + w * cur.0,
            (1.0 - w) * prev.1 + w * cur.1,
        )
    }

    /// The peak `(s*, µ*)` of the surface at `at`; during a ramp, of the blended curve (interpolated
    /// from a precomputed table over the blend weight). No allocation.
    #[must_use]
    pub fn peak(&self, at: SurfacePoint) -> (f64, f64) {
        let p = &self.prepared[at.index];
        if at.weight >= 1.0 || p.blend_peaks.is_empty() {
            return p.peak;
        }
        let x = at.weight * BLEND_PEAK_INTERVALS as f64;
        let k = (x.floor() as usize).min(BLEND_PEAK_INTERVALS - 1);
        let f = x - k as f64;
        let (a, b) = (p.blend_peaks[k], p.blend_peaks[k + 1]);
        (a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::friction::Road;
    use approx::assert_relative_eq;

    fn seg(start: SegmentStart, road: Road, ramp: f64) -> SurfaceSegment {
        SurfaceSegment {
            start,
            curve: road.burckhardt(),
            name: road.name().into(),
            ramp,
        }
    }

    #[test]
    fn jump_by_time() {
        let s = SurfaceSchedule::new(vec![
            seg(SegmentStart::Time(0.0), Road::DryAsphalt, 0.0),
            seg(SegmentStart::Time(1.0), Road::Ice, 0.0),
        ])
        .unwrap();
        let before = s.locate(0.9999, 100.0);
        let after = s.locate(1.0, 0.0);
        assert_eq!((before.index, after.index), (0, 1));
        assert_relative_eq!(s.peak(before).1, Road::DryAsphalt.burckhardt().peak().1);
        assert_relative_eq!(s.peak(after).1, 0.05, epsilon = 1e-6);
    }

    #[test]
    fn ramp_by_distance_blends_linearly() {
        let s = SurfaceSchedule::new(vec![
            seg(SegmentStart::Distance(0.0), Road::DryAsphalt, 0.0),
            seg(SegmentStart::Distance(10.0), Road::Snow, 4.0),
        ])
        .unwrap();
        assert!(s.by_distance());
        let mid = s.locate(1e6, 12.0);
        assert_eq!(mid.index, 1);
        assert_relative_eq!(mid.weight, 0.5);
        let dry = Road::DryAsphalt.burckhardt();
        let snow = Road::Snow.burckhardt();
        let (mu, _) = s.mu_and_slope(mid, 0.2);
        assert_relative_eq!(mu, 0.5 * dry.mu(0.2) + 0.5 * snow.mu(0.2), epsilon = 1e-12);
        // The interpolated blended peak is close to the exact one.
        let exact = find_peak(|x| 0.5 * dry.mu(x) + 0.5 * snow.mu(x));
        let (ps, pmu) = s.peak(mid);
        assert!((pmu - exact.1).abs() < 1e-3, "{pmu} vs {}", exact.1);
        assert!((ps - exact.0).abs() < 0.02, "{ps} vs {}", exact.0);
        assert_eq!(s.locate(0.0, 14.5).weight, 1.0);
    }

    #[test]
    fn constant_defers_curve_checks_to_validate() {
        let bad = SurfaceSchedule::constant(FrictionCurve::Burckhardt {
            c1: 1.0,
            c2: f64::NAN,
            c3: 0.1,
        });
        let msg = bad.validate().unwrap_err().to_string();
        assert!(
            msg.contains("surface[0].curve.c2") && msg.contains("NaN"),
            "{msg}"
        );
        assert!(
            SurfaceSchedule::constant(Road::Snow.burckhardt())
                .validate()
                .is_ok()
        );
    }

    #[test]
    fn validation_names_the_segment() {
        let e = |v: Vec<SurfaceSegment>| SurfaceSchedule::new(v).unwrap_err().to_string();
        assert!(e(vec![]).contains("at least one"));
        assert!(e(vec![seg(SegmentStart::Time(1.0), Road::Ice, 0.0)]).contains("start at 0"));
        let msg = e(vec![
            seg(SegmentStart::Time(0.0), Road::Ice, 0.0),
            seg(SegmentStart::Distance(5.0), Road::Snow, 0.0),
        ]);
        assert!(
            msg.contains("segment 1 (snow)") && msg.contains("all by distance"),
            "{msg}"
        );
        let msg = e(vec![
            seg(SegmentStart::Time(0.0), Road::Ice, 0.0),
            seg(SegmentStart::Time(2.0), Road::Snow, 1.5),
            seg(SegmentStart::Time(3.0), Road::DryAsphalt, 0.0),
        ]);
        assert!(
            msg.contains("segment 2") && msg.contains("ramp ends at 3.5"),
            "{msg}"
        );
        let msg = e(vec![
            seg(SegmentStart::Time(0.0), Road::Ice, 0.0),
            seg(SegmentStart::Time(0.0), Road::Snow, 0.0),
        ]);
        assert!(msg.contains("strictly increasing"), "{msg}");
    }
}
