//! `[load]`, `[camber]`, `[slip_angle]`, `[lateral]`: the setpoints of the bench's movement
//! actuators (paper Table I), each a function of time or of belt distance, and `[bench.movement]`,
//! the actuators' lags.
//!
//! Each table takes the same forms as `[demand]` (`points_*` with `interpolation` = `step` |
//! `linear`, or `constant_*`) and an `axis` = `time` (default: points are `[t s, value]`) |
//! `distance` (`[belt distance m, value]`). Angles are in degrees in the file, radians inside.
//!
//! Checks: every value within the bench's range (`BenchLimits`, set by the `[bench]` keys
//! `max_*`); for a linear schedule, the steepest segment no faster than the actuator's rate (on a
//! distance axis, at the run's largest belt speed, the initial one). A step schedule is a setpoint
//! jump: the actuator follows it at its rate, which is allowed.

use absbench_plant::movement::TIME_CONSTANT_RANGE_S;
use absbench_plant::{
    BenchParams, Interpolation, MovementAxis, MovementParams, MovementProgram, MovementSchedule,
    Schedule,
};

use super::bounds::{Bounds, num_or};
use super::error::Problems;
use super::raw::{Num, Points, RawScenario, Sp};
use super::schedule::{Form, ValueRange, schedule_of};
use super::sp;
use crate::fmt_num;

/// A bench limit converted to the file's unit, rounded to 12 significant digits (8° stays 8 and not
/// 7.999999999999999 after the round trip through radians).
fn file_units(si: f64, to_si: f64) -> f64 {
    let x = si / to_si;
    format!("{x:.11e}").parse().unwrap_or(x)
}

/// One movement table's description: keys, units, the bench's range and rate.
struct Spec<'a> {
    section: &'a str,
    /// What the actuator moves, for messages (`slip angle`).
    what: &'a str,
    interpolation: Option<&'a Sp<String>>,
    axis: Option<&'a Sp<String>>,
    points: (&'a Points, &'a str),
    constant: (&'a Num, &'a str),
    /// The file's unit (`deg`, `N`, `m`).
    unit: &'a str,
    /// Factor from the file's unit to SI.
    to_si: f64,
    /// The allowed values, SI.
    range_si: (f64, f64),
    /// Whether the lower end is allowed (the load must be > 0).
    min_inclusive: bool,
    /// The `[bench]` key that sets the range.
    range_key: &'a str,
    /// The actuator's largest rate, SI per second.
    rate_si: f64,
    /// The `[bench]` key that sets the rate.
    rate_key: &'a str,
}

fn axis_of(p: &mut Problems<'_>, section: &str, axis: Option<&Sp<String>>) -> MovementAxis {
    match axis.map(|a| (a, a.get_ref().as_str())) {
        None | Some((_, "time")) => MovementAxis::Time,
        Some((_, "distance")) => MovementAxis::Distance,
        Some((a, other)) => {
            p.at(
                sp(a),
                format!("`{section}.axis` = \"{other}\" is unknown (expected time or distance)"),
            );
            MovementAxis::Time
        }
    }
}

/// The schedule of one movement table, checked against the bench's range and rate.
fn movement(
    p: &mut Problems<'_>,
    span: std::ops::Range<usize>,
    spec: &Spec<'_>,
    initial_speed_mps: Option<f64>,
) -> MovementSchedule {
    let axis = axis_of(p, spec.section, spec.axis);
    let (lo, hi) = (
        file_units(spec.range_si.0, spec.to_si),
        file_units(spec.range_si.1, spec.to_si),
    );
    let bounds = if spec.min_inclusive {
        Bounds::within(lo, hi)
    } else {
        Bounds::above(lo, hi)
    };
    let form = Form {
        section: spec.section,
        span,
        interpolation: spec.interpolation,
        points: spec.points,
        constant: spec.constant,
        abscissa: match axis {
            MovementAxis::Time => "time_s",
            MovementAxis::Distance => "distance_m",
        },
    };
    let range = ValueRange::Bench {
        bounds,
        unit: spec.unit,
        key: spec.range_key,
    };
    let schedule = schedule_of(p, &form, range, spec.to_si);
    check_rate(p, spec, axis, &schedule, initial_speed_mps);
    MovementSchedule { axis, schedule }
}

/// A linear schedule's steepest segment against the actuator's rate (on a distance axis, at the
/// initial belt speed, the fastest the belt runs in a braking test).
fn check_rate(
    p: &mut Problems<'_>,
    spec: &Spec<'_>,
    axis: MovementAxis,
    schedule: &Schedule,
    initial_speed_mps: Option<f64>,
) {
    if schedule.interpolation() != Interpolation::Linear || schedule.is_constant() {
        return;
    }
    let speed_mps = match axis {
        MovementAxis::Time => 1.0,
        MovementAxis::Distance => match initial_speed_mps {
            Some(v) => v,
            None => return,
        },
    };
    let pts: Vec<(f64, f64)> = schedule.points().collect();
    let steepest = pts
        .windows(2)
        .map(|w| ((w[1].1 - w[0].1) / (w[1].0 - w[0].0)).abs() * speed_mps)
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(&b.1));
    let Some((i, rate_si)) = steepest else {
        return;
    };
    if rate_si <= spec.rate_si * (1.0 + 1e-9) {
        return;
    }
    let (a, b) = (pts[i].0, pts[i + 1].0);
    let rate = file_units(rate_si, spec.to_si);
    let max = file_units(spec.rate_si, spec.to_si);
    let (u, key) = (spec.unit, spec.points.1);
    let section = spec.section;
    let segment = match axis {
        MovementAxis::Time => format!(
            "from {} s to {} s the setpoint moves at {} {u}/s",
            fmt_num(a),
            fmt_num(b),
            fmt_num(rate)
        ),
        MovementAxis::Distance => format!(
            "from {} m to {} m of belt distance the setpoint moves at {} {u}/m, {} {u}/s at the \
             initial belt speed of {} m/s",
            fmt_num(a),
            fmt_num(b),
            fmt_num(file_units(rate_si / speed_mps, spec.to_si)),
            fmt_num(rate),
            fmt_num(speed_mps)
        ),
    };
    p.at(
        spec.points.0.as_ref().map(|v| v.span()),
        format!(
            "`{section}.{key}`: {segment}, faster than the bench's {} rate of {} {u}/s \
             (`bench.{}`; a `step` schedule jumps instead, and the actuator follows at its rate)",
            spec.what,
            fmt_num(max),
            spec.rate_key
        ),
    );
}

/// The test program's four movements; a missing table holds that actuator at its default (the
/// bench's `normal_load_n`; no camber, no slip angle, centred on the belt).
pub(super) fn program(
    raw: &RawScenario,
    bench: &BenchParams,
    initial_speed_mps: Option<f64>,
    p: &mut Problems<'_>,
) -> MovementProgram {
    let l = &bench.limits;
    let deg = 1.0_f64.to_radians();
    let mut program =
        MovementProgram::constant(absbench_plant::Setpoints::straight(bench.normal_load_n));
    if let Some(t) = &raw.load {
        let r = t.get_ref();
        let spec = Spec {
            section: "load",
            what: "vertical load",
            interpolation: r.interpolation.as_ref(),
            axis: r.axis.as_ref(),
            points: (&r.points_n, "points_n"),
            constant: (&r.constant_n, "constant_n"),
            unit: "N",
            to_si: 1.0,
            range_si: (0.0, l.normal_load_n.max),
            min_inclusive: false,
            range_key: "max_normal_load_n",
            rate_si: l.normal_load_rate_n_per_s,
            rate_key: "max_normal_load_rate_n_per_s",
        };
        program.normal_load = movement(p, t.span(), &spec, initial_speed_mps);
    }
    for (table, is_camber) in [(&raw.camber, true), (&raw.slip_angle, false)] {
        let Some(t) = table else { continue };
        let r = t.get_ref();
        let (range, rate) = if is_camber {
            (l.camber_rad, l.camber_rate_rad_per_s)
        } else {
            (l.slip_angle_rad, l.slip_angle_rate_rad_per_s)
        };
        let spec = Spec {
            section: if is_camber { "camber" } else { "slip_angle" },
            what: if is_camber { "camber" } else { "slip-angle" },
            interpolation: r.interpolation.as_ref(),
            axis: r.axis.as_ref(),
            points: (&r.points_deg, "points_deg"),
            constant: (&r.constant_deg, "constant_deg"),
            unit: "deg",
            to_si: deg,
            range_si: (range.min, range.max),
            min_inclusive: true,
            range_key: if is_camber {
                "max_camber_deg"
            } else {
                "max_slip_angle_deg"
            },
            rate_si: rate,
            rate_key: if is_camber {
                "max_camber_rate_deg_per_s"
            } else {
                "max_slip_angle_rate_deg_per_s"
            },
        };
        let s = movement(p, t.span(), &spec, initial_speed_mps);
        if is_camber {
            program.camber = s;
        } else {
            program.slip_angle = s;
        }
    }
    if let Some(t) = &raw.lateral {
        let r = t.get_ref();
        let spec = Spec {
            section: "lateral",
            what: "lateral",
            interpolation: r.interpolation.as_ref(),
            axis: r.axis.as_ref(),
            points: (&r.points_m, "points_m"),
            constant: (&r.constant_m, "constant_m"),
            unit: "m",
            to_si: 1.0,
            range_si: (l.lateral_position_m.min, l.lateral_position_m.max),
            min_inclusive: true,
            range_key: "max_lateral_position_m",
            rate_si: l.lateral_rate_m_per_s,
            rate_key: "max_lateral_rate_m_per_s",
        };
        program.lateral_position = movement(p, t.span(), &spec, initial_speed_mps);
    }
    program
}

/// `[bench.movement]`: the actuators' time constants, s (each in the plant's range, 0 … 10 s).
pub(super) fn params(raw: &RawScenario, p: &mut Problems<'_>) -> MovementParams {
    let mut m = MovementParams::default();
    let Some(r) = raw.bench.as_ref().and_then(|b| b.movement.as_ref()) else {
        return m;
    };
    let range = Bounds::within(TIME_CONSTANT_RANGE_S.min, TIME_CONSTANT_RANGE_S.max);
    for (v, key, field) in [
        (
            &r.camber_time_constant_s,
            "bench.movement.camber_time_constant_s",
            &mut m.camber_time_constant_s,
        ),
        (
            &r.slip_angle_time_constant_s,
            "bench.movement.slip_angle_time_constant_s",
            &mut m.slip_angle_time_constant_s,
        ),
        (
            &r.normal_load_time_constant_s,
            "bench.movement.normal_load_time_constant_s",
            &mut m.normal_load_time_constant_s,
        ),
        (
            &r.lateral_time_constant_s,
            "bench.movement.lateral_time_constant_s",
            &mut m.lateral_time_constant_s,
        ),
    ] {
        *field = num_or(p, v, key, *field, range);
    }
    m
}

/// Every key of the movement tables and of `[bench.movement]`, and the `[bench]` limit keys, as
/// the README lists them (a test checks the README against this).
#[must_use]
pub fn movement_keys() -> Vec<(&'static str, Vec<&'static str>)> {
    vec![
        (
            "load",
            vec!["points_n", "constant_n", "interpolation", "axis"],
        ),
        (
            "camber",
            vec!["points_deg", "constant_deg", "interpolation", "axis"],
        ),
        (
            "slip_angle",
            vec!["points_deg", "constant_deg", "interpolation", "axis"],
        ),
        (
            "lateral",
            vec!["points_m", "constant_m", "interpolation", "axis"],
        ),
        (
            "bench.movement",
            vec![
                "camber_time_constant_s",
                "slip_angle_time_constant_s",
                "normal_load_time_constant_s",
                "lateral_time_constant_s",
            ],
        ),
        (
            "bench limits",
            vec![
                "max_belt_speed_kph",
                "max_normal_load_n",
                "max_camber_deg",
                "max_slip_angle_deg",
                "max_lateral_position_m",
                "max_normal_load_rate_n_per_s",
                "max_camber_rate_deg_per_s",
                "max_slip_angle_rate_deg_per_s",
                "max_lateral_rate_m_per_s",
            ],
        ),
    ]
}
