//! `[bench]`: the bench's parameters in the file's units, checked against the plant's own range
//! table, and the run's sizes (plant steps, trace rows) against the limits.

use absbench_core::units::{BAR_TO_PA, G_MPS2};
use absbench_plant::{BenchParams, PlantError};

use super::bounds::{Bounds, check_num, num_or};
use super::error::Problems;
use super::raw::{self, RawScenario};
use super::{MAX_PLANT_STEPS, MAX_TRACE_ROWS, Times, sp};

/// `[bench]`: the scenario's units (bar) converted, each value checked by the plant's own
/// validation afterwards (the ranges here only keep the numbers finite and positive).
pub(super) fn bench(raw: &RawScenario, p: &mut Problems<'_>) -> BenchParams {
    let mut bench = BenchParams::default();
    let Some(b) = &raw.bench else {
        return bench;
    };
    let positive = Bounds::above(0.0, 1e9);
    let load_given = b.normal_load_n.is_some() || b.drum_radius_m.is_some();
    bench.normal_load_n = num_or(
        p,
        &b.normal_load_n,
        "bench.normal_load_n",
        bench.normal_load_n,
        positive,
    );
    bench.rolling_radius_m = num_or(
        p,
        &b.rolling_radius_m,
        "bench.rolling_radius_m",
        bench.rolling_radius_m,
        Bounds::above(0.0, 2.0),
    );
    bench.wheel_inertia_kg_m2 = num_or(
        p,
        &b.wheel_inertia_kg_m2,
        "bench.wheel_inertia_kg_m2",
        bench.wheel_inertia_kg_m2,
        positive,
    );
    bench.brake_gain_nm_per_pa = num_or(
        p,
        &b.brake_gain_nm_per_bar,
        "bench.brake_gain_nm_per_bar",
        bench.brake_gain_nm_per_pa * BAR_TO_PA,
        positive,
    ) / BAR_TO_PA;
    bench.max_pressure_pa = num_or(
        p,
        &b.max_pressure_bar,
        "bench.max_pressure_bar",
        bench.max_pressure_pa / BAR_TO_PA,
        Bounds::above(0.0, 1000.0),
    ) * BAR_TO_PA;
    bench.drum_radius_m = num_or(
        p,
        &b.drum_radius_m,
        "bench.drum_radius_m",
        bench.drum_radius_m,
        Bounds::above(0.0, 5.0),
    );
    // The belt emulates a quarter car: IB = (Fz/g)·RT² unless given.
    let quarter_car = bench.normal_load_n / G_MPS2 * bench.drum_radius_m * bench.drum_radius_m;
    let default_ib = if load_given {
        quarter_car
    } else {
        bench.belt_inertia_kg_m2
    };
    bench.belt_inertia_kg_m2 = num_or(
        p,
        &b.belt_inertia_kg_m2,
        "bench.belt_inertia_kg_m2",
        default_ib,
        positive,
    );
    if let Some(v) = &b.dt_s
        && let Some(dt) = check_num(p, v, "bench.dt_s", Bounds::within(1e-6, 0.01))
    {
        bench.dt_s = dt;
    }
    if let Some(v) = &b.max_belt_speed_kph
        && let Some(kph) = check_num(p, v, "bench.max_belt_speed_kph", Bounds::above(0.0, 1000.0))
    {
        bench.limits = bench.limits.with_max_belt_speed_kph(kph);
    }
    limits(b, &mut bench.limits, p);
    if let Err(e) = bench.validate() {
        plant_problem(p, b, &e);
    }
    bench
}

/// The movement actuators' ranges and rates in `[bench]` (`max_camber_deg`, …): each sets the
/// bench's range table ([`absbench_plant::BenchLimits`]); the angle and lateral ranges are
/// symmetric, ±max; the load range is [0, max].
fn limits(b: &raw::RawBench, l: &mut absbench_plant::BenchLimits, p: &mut Problems<'_>) {
    use absbench_plant::Range;
    let deg = 1.0_f64.to_radians();
    let get = |p: &mut Problems<'_>, v: &raw::Num, key: &str, max: f64| {
        v.as_ref()
            .and_then(|v| check_num(p, v, &format!("bench.{key}"), Bounds::above(0.0, max)))
    };
    if let Some(x) = get(p, &b.max_normal_load_n, "max_normal_load_n", 1e6) {
        l.normal_load_n = Range::new(0.0, x);
    }
    if let Some(x) = get(p, &b.max_camber_deg, "max_camber_deg", 90.0) {
        l.camber_rad = Range::new(-x * deg, x * deg);
    }
    if let Some(x) = get(p, &b.max_slip_angle_deg, "max_slip_angle_deg", 90.0) {
        l.slip_angle_rad = Range::new(-x * deg, x * deg);
    }
    if let Some(x) = get(p, &b.max_lateral_position_m, "max_lateral_position_m", 10.0) {
        l.lateral_position_m = Range::new(-x, x);
    }
    if let Some(x) = get(
        p,
        &b.max_normal_load_rate_n_per_s,
        "max_normal_load_rate_n_per_s",
        1e9,
    ) {
        l.normal_load_rate_n_per_s = x;
    }
    if let Some(x) = get(
        p,
        &b.max_camber_rate_deg_per_s,
        "max_camber_rate_deg_per_s",
        1e6,
    ) {
        l.camber_rate_rad_per_s = x * deg;
    }
    if let Some(x) = get(
        p,
        &b.max_slip_angle_rate_deg_per_s,
        "max_slip_angle_rate_deg_per_s",
        1e6,
    ) {
        l.slip_angle_rate_rad_per_s = x * deg;
    }
    if let Some(x) = get(
        p,
        &b.max_lateral_rate_m_per_s,
        "max_lateral_rate_m_per_s",
        1e6,
    ) {
        l.lateral_rate_m_per_s = x;
    }
}

/// The `[bench]` key, and the factor from SI to the file's unit, of a plant parameter.
fn bench_key(field: &str) -> (&str, f64, &'static str) {
    match field {
        "brake_gain_nm_per_pa" => ("brake_gain_nm_per_bar", BAR_TO_PA, "N·m/bar"),
        "max_pressure_pa" => ("max_pressure_bar", 1.0 / BAR_TO_PA, "bar"),
        f => (f, 1.0, ""),
    }
}

/// A unit-converted number for a message: rounded to 12 significant digits, so that 5e7 Pa reads
/// as 500 bar and not 500.00000000000006.
fn round12(x: f64) -> String {
    crate::fmt_num(format!("{x:.11e}").parse().unwrap_or(x)).to_string()
}

/// Reports a plant validation error at the `[bench]` key it names.
fn plant_problem(p: &mut Problems<'_>, b: &raw::RawBench, e: &PlantError) {
    let field = match e {
        PlantError::OutOfRange { field, .. } | PlantError::InvalidParam { field, .. } => {
            field.as_str()
        }
        _ => "",
    };
    let (key, scale, file_unit) = bench_key(field);
    let span = match key {
        "normal_load_n" => b.normal_load_n.as_ref().or(b.max_normal_load_n.as_ref()),
        "rolling_radius_m" => b.rolling_radius_m.as_ref(),
        "wheel_inertia_kg_m2" => b.wheel_inertia_kg_m2.as_ref(),
        "brake_gain_nm_per_bar" => b.brake_gain_nm_per_bar.as_ref(),
        "max_pressure_bar" => b.max_pressure_bar.as_ref(),
        "drum_radius_m" => b.drum_radius_m.as_ref(),
        "belt_inertia_kg_m2" => b.belt_inertia_kg_m2.as_ref(),
        "dt_s" => b.dt_s.as_ref(),
        _ => None,
    }
    .map(|v| v.span());
    let msg = match e {
        PlantError::OutOfRange { value, range, .. } if scale != 1.0 => format!(
            "`bench.{key}` = {} is outside the bench's range [{}, {}] {file_unit}",
            round12(value * scale),
            round12(range.min * scale),
            round12(range.max * scale)
        ),
        _ if span.is_some() => format!("`bench.{key}`: {e}"),
        _ => format!("bench: {e}"),
    };
    p.at(span, msg);
}

/// Checks that the steps, the control period and the record rate fit together, and that the
/// run's sizes stay within [`MAX_PLANT_STEPS`] and [`MAX_TRACE_ROWS`].
pub(super) fn sizes(raw: &RawScenario, t: &Times, bench: &BenchParams, p: &mut Problems<'_>) {
    let dt_span = raw
        .bench
        .as_ref()
        .and_then(|b| b.dt_s.as_ref())
        .map(|v| v.span());
    let steps = t.control_period_s / bench.dt_s;
    if (steps - steps.round()).abs() > 1e-6 * steps.max(1.0) || steps.round() < 1.0 {
        let span = dt_span
            .clone()
            .or_else(|| raw.control_period_s.as_ref().map(|v| v.span()));
        p.at(
            span,
            format!(
                "the plant step `bench.dt_s` = {} s does not divide the control period \
                 `control_period_s` = {} s into whole steps",
                crate::fmt_num(bench.dt_s),
                crate::fmt_num(t.control_period_s)
            ),
        );
    }
    if 1.0 / t.record_rate_hz < bench.dt_s * 0.999
        && let Some(v) = &raw.record_rate_hz
    {
        p.at(
            sp(v),
            format!(
                "`record_rate_hz` = {} is faster than the plant step ({} s)",
                crate::fmt_num(t.record_rate_hz),
                crate::fmt_num(bench.dt_s)
            ),
        );
    }
    let Some(duration_s) = t.duration_s else {
        return;
    };
    let duration_span = raw.duration_s.as_ref().map(|v| v.span());
    let plant_steps = duration_s / bench.dt_s;
    if plant_steps > MAX_PLANT_STEPS {
        p.at(
            dt_span.or(duration_span.clone()),
            format!(
                "`duration_s` / `bench.dt_s` = {} plant steps: at most {} are allowed \
                 (shorten the run or take a longer step)",
                crate::fmt_num(plant_steps.round()),
                crate::fmt_num(MAX_PLANT_STEPS)
            ),
        );
    }
    let rows = duration_s * t.record_rate_hz.min(1.0 / bench.dt_s);
    if rows > MAX_TRACE_ROWS {
        let rate_span = raw.record_rate_hz.as_ref().map(|v| v.span());
        p.at(
            rate_span.or(duration_span),
            format!(
                "`duration_s` · `record_rate_hz` = {} trace rows: at most {} are allowed \
                 (lower `record_rate_hz` or shorten the run)",
                crate::fmt_num(rows.round()),
                crate::fmt_num(MAX_TRACE_ROWS)
            ),
        );
    }
}
