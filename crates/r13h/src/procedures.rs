//! The test procedures, adapted to one wheel on a belt, and the measurements they take from a trace.
//!
//! Each procedure is a function of a [`Suite`] that builds ordinary scenarios from the suite's base
//! scenario (its bench, brake, sensors and controller parameters) and measures the trace with the
//! pure functions at the end of this module. Speeds are the belt's true speed (the vehicle speed).

use absbench_control::ControllerKind;
use absbench_plant::{BrakeModel, Road, Schedule, SegmentStart, SurfaceSegment};
use absbench_sim::{Channel, Scenario, Trace};

use crate::suite::{JumpSpec, Suite};

/// What one simulated run gives: its trace, or why it could not run.
pub(crate) type RunResult = Result<Trace, String>;

/// Most simulated seconds of any run: enough for 50 → 20 km/h at z = 0.03 or a stop from
/// 120 km/h on ice.
const MAX_RUN_S: f64 = 120.0;

/// A scenario for one run: `kind` on `surfaces` from `v0`, with `demand`, stopping at `stop_mps`
/// (or after [`MAX_RUN_S`]).
pub(crate) fn scenario(
    suite: &Suite,
    kind: ControllerKind,
    surfaces: Vec<SurfaceSegment>,
    initial_speed_mps: f64,
    demand_pa: f64,
    stop_mps: f64,
    seed: u64,
) -> Scenario {
    let mut s = suite.base.with_controller(kind);
    s.name = format!("r13h-{}", kind.name());
    s.surfaces = surfaces;
    s.initial_speed_mps = initial_speed_mps;
    s.demand = Schedule::constant(demand_pa);
    s.stop_speed_mps = stop_mps.clamp(0.05, 10.0);
    s.seed = seed;
    s.duration_s = MAX_RUN_S;
    s.warnings.clear();
    s
}

/// One surface from the start.
pub(crate) fn constant_surface(road: Road) -> Vec<SurfaceSegment> {
    vec![SurfaceSegment::new(
        SegmentStart::Distance(0.0),
        road.burckhardt(),
        road.name(),
    )]
}

/// `first` up to the belt distance `at_m`, then `second` (a jump at a place, as on the road).
pub(crate) fn jump_surfaces(first: Road, second: Road, at_m: f64) -> Vec<SurfaceSegment> {
    vec![
        SurfaceSegment::new(
            SegmentStart::Distance(0.0),
            first.burckhardt(),
            first.name(),
        ),
        SurfaceSegment::new(
            SegmentStart::Distance(at_m),
            second.burckhardt(),
            second.name(),
        ),
    ]
}

/// Runs a scenario to its end (standstill or duration).
pub(crate) fn run(s: &Scenario) -> RunResult {
    absbench_sim::run(s)
        .map(|o| o.trace)
        .map_err(|e| format!("run failed: {}", e.error))
}

/// The time the belt speed first falls to `speed_mps` (linear between rows), s.
#[must_use]
pub fn crossing_time_s(trace: &Trace, speed_mps: f64) -> Option<f64> {
    let t = trace.get(Channel::Time);
    let v = trace.get(Channel::BeltSpeed);
    if v.first().is_some_and(|&v0| v0 <= speed_mps) {
        return t.first().copied();
    }
    for k in 1..v.len() {
        if v[k] <= speed_mps && v[k - 1] > speed_mps {
            let f = (v[k - 1] - speed_mps) / (v[k - 1] - v[k]);
            return Some(t[k - 1] + f * (t[k] - t[k - 1]));
        }
    }
    None
}

/// The time from the belt speed `from_mps` to `to_mps`, s (`None` if the run does not pass both).
#[must_use]
pub fn time_between_s(trace: &Trace, from_mps: f64, to_mps: f64) -> Option<f64> {
    let a = crossing_time_s(trace, from_mps)?;
    let b = crossing_time_s(trace, to_mps)?;
    (b > a).then_some(b - a)
}

/// The belt distance at which the belt speed first falls to `speed_mps`, m.
#[must_use]
pub fn crossing_distance_m(trace: &Trace, speed_mps: f64) -> Option<f64> {
    let d = trace.get(Channel::BeltDistance);
    let v = trace.get(Channel::BeltSpeed);
    for k in 1..v.len() {
        if v[k] <= speed_mps && v[k - 1] > speed_mps {
            let f = (v[k - 1] - speed_mps) / (v[k - 1] - v[k]);
            return Some(d[k - 1] + f * (d[k] - d[k - 1]));
        }
    }
    None
}

/// A wheel lock found in a trace.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct LockFinding {
    /// The longest stretch with slip ≥ the lock slip while the belt is above the lock's speed, s.
    pub longest_s: f64,
    /// When that stretch starts, s (`None` if there is none).
    pub at_s: Option<f64>,
    /// The belt speed then, km/h.
    pub at_speed_kph: Option<f64>,
    /// The largest slip while the belt is above the lock's speed.
    pub max_slip: f64,
}

/// The longest stretch of slip ≥ `lock_slip` with the belt above `min_speed_mps`, from `from_s` on.
#[must_use]
pub fn find_lock(trace: &Trace, lock_slip: f64, min_speed_mps: f64, from_s: f64) -> LockFinding {
    let t = trace.get(Channel::Time);
    let v = trace.get(Channel::BeltSpeed);
    let s = trace.get(Channel::Slip);
    let mut out = LockFinding::default();
    let mut start: Option<usize> = None;
    let close = |a: usize, b: usize, out: &mut LockFinding| {
        let d = t[b] - t[a];
        if d > out.longest_s || out.at_s.is_none() {
            out.longest_s = d;
            out.at_s = Some(t[a]);
            out.at_speed_kph = Some(absbench_core::units::mps_to_kph(v[a]));
        }
    };
    for k in 0..t.len() {
        let counts = t[k] >= from_s && v[k] > min_speed_mps;
        if counts {
            out.max_slip = out.max_slip.max(s[k]);
        }
        let locked = counts && s[k] >= lock_slip;
        match (locked, start) {
            (true, None) => start = Some(k),
            (false, Some(a)) => {
                close(a, k, &mut out);
                start = None;
            }
            _ => {}
        }
    }
    if let Some(a) = start {
        close(a, t.len() - 1, &mut out);
    }
    out
}

/// The belt deceleration over a centred window of `window_s` at each row, m/s² (NaN near the ends).
#[must_use]
pub fn deceleration_mps2(trace: &Trace, window_s: f64) -> Vec<f64> {
    let t = trace.get(Channel::Time);
    let v = trace.get(Channel::BeltSpeed);
    let n = t.len();
    if n < 2 {
        return vec![f64::NAN; n];
    }
    let dt = (t[n - 1] - t[0]) / (n - 1) as f64;
    let h = ((window_s / 2.0 / dt).round() as usize).max(1);
    (0..n)
        .map(|k| {
            if k < h || k + h >= n {
                f64::NAN
            } else {
                (v[k - h] - v[k + h]) / (t[k + h] - t[k - h])
            }
        })
        .collect()
}

/// The first time at or after `from_s` at which the deceleration reaches `target_mps2`, s.
#[must_use]
pub fn rise_time_s(trace: &Trace, window_s: f64, from_s: f64, target_mps2: f64) -> Option<f64> {
    let t = trace.get(Channel::Time);
    let a = deceleration_mps2(trace, window_s);
    (0..t.len())
        .find(|&k| t[k] >= from_s && a[k] >= target_mps2)
        .map(|k| t[k] - from_s)
}

/// Whether the controller modulates (commands less than 95 % of the demand) at some instant in
/// the `window_s` before `at_s`: the ABS is cycling when the jump comes.
#[must_use]
pub fn cycling_before(trace: &Trace, at_s: f64, window_s: f64) -> bool {
    let t = trace.get(Channel::Time);
    let cmd = trace.get(Channel::PressureCmd);
    let dem = trace.get(Channel::PressureDemand);
    (0..t.len()).any(|k| t[k] >= at_s - window_s && t[k] <= at_s && cmd[k] < 0.95 * dem[k])
}

/// The time the valve takes to raise the caliper pressure by `delta_pa`: dead time, the rate
/// limit's ramp and three time constants of the lag (95 % of a step), s. 0 for an ideal brake.
#[must_use]
pub fn valve_rise_time_s(brake: &BrakeModel, delta_pa: f64) -> f64 {
    match brake {
        BrakeModel::Hydraulic(h) => {
            h.dead_time_s + delta_pa.max(0.0) / h.rise_rate_pa_per_s + 3.0 * h.time_constant_s
        }
        BrakeModel::Ideal => 0.0,
    }
}

/// The belt speed at which a jump run is placed, and the pre-run that places it.
pub(crate) fn jump_distance(
    suite: &Suite,
    kind: ControllerKind,
    first: Road,
    j: &JumpSpec,
    seed: u64,
) -> Result<f64, String> {
    let s = scenario(
        suite,
        kind,
        constant_surface(first),
        j.start_speed_mps,
        suite.base.bench.max_pressure_pa,
        (j.jump_speed_mps * 0.9).min(10.0),
        seed,
    );
    let trace = run(&s)?;
    crossing_distance_m(&trace, j.jump_speed_mps).ok_or_else(|| {
        format!(
            "the run on {} alone never passed {} km/h",
            first.name(),
            absbench_sim::fmt_num(absbench_core::units::mps_to_kph(j.jump_speed_mps))
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trace(rows: &[(f64, f64, f64)]) -> Trace {
        let mut tr = Trace::with_capacity(rows.len());
        let n = absbench_sim::trace::CHANNEL_COUNT;
        for &(t, v, s) in rows {
            let mut row = vec![0.0; n];
            row[Channel::ALL
                .iter()
                .position(|&c| c == Channel::Time)
                .unwrap()] = t;
            row[Channel::ALL
                .iter()
                .position(|&c| c == Channel::BeltSpeed)
                .unwrap()] = v;
            row[Channel::ALL
                .iter()
                .position(|&c| c == Channel::Slip)
                .unwrap()] = s;
            tr.push_values(&row);
        }
        tr
    }

    #[test]
    fn crossings_interpolate() {
        let tr = trace(&[(0.0, 20.0, 0.0), (1.0, 10.0, 0.0), (2.0, 0.0, 0.0)]);
        assert!((crossing_time_s(&tr, 15.0).unwrap() - 0.5).abs() < 1e-12);
        assert!((time_between_s(&tr, 15.0, 5.0).unwrap() - 1.0).abs() < 1e-12);
        assert_eq!(time_between_s(&tr, 5.0, 15.0), None);
    }

    #[test]
    fn a_lock_counts_only_above_the_speed_and_is_timed() {
        let rows: Vec<(f64, f64, f64)> = (0..100)
            .map(|k| {
                let t = k as f64 * 0.01;
                let v = 10.0 - 8.0 * t;
                let s = if (20..50).contains(&k) || k >= 90 {
                    1.0
                } else {
                    0.1
                };
                (t, v, s)
            })
            .collect();
        let tr = trace(&rows);
        let l = find_lock(&tr, 0.9, 4.0, 0.0);
        assert!((l.longest_s - 0.3).abs() < 1e-9, "{l:?}");
        assert_eq!(l.at_s, Some(0.2));
        // The lock at the end is below 4 m/s: allowed.
        let l = find_lock(&tr, 0.9, 4.0, 0.6);
        assert_eq!(l.at_s, None);
    }

    #[test]
    fn the_valve_rise_time_adds_its_parts() {
        let h = absbench_plant::HydraulicParams::default();
        let t = valve_rise_time_s(&BrakeModel::Hydraulic(h), 3.0e6);
        assert!((t - (0.010 + 0.010 + 0.060)).abs() < 1e-12, "{t}");
        assert_eq!(valve_rise_time_s(&BrakeModel::Ideal, 3.0e6), 0.0);
    }
}
