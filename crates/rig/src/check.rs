//! The supervisor's check before the start: the test program against the ranges and parameters
//! the bench reported in the handshake. A test asking for more is refused before anything moves.

use absbench_link::BenchDescription;
use absbench_plant::{Interpolation, MovementSchedule, Range};
use absbench_sim::RunPlan;

/// A test the supervisor refused: the field, the value it asks for and what the bench allows.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("test refused by the supervisor: {field} = {value} {unit} is outside {allowed}")]
pub struct Refusal {
    /// The test program's field (`initial_speed_mps`, `demand`, `normal_load rate`, …).
    pub field: String,
    /// The value the test asks for, SI.
    pub value: f64,
    /// Its unit.
    pub unit: &'static str,
    /// What the bench allows, as words (`the bench's range [0, 55.6] m/s`).
    pub allowed: String,
}

fn range_text(r: Range, unit: &str) -> String {
    format!(
        "the bench's range [{}, {}] {unit}",
        absbench_sim::fmt_num(r.min),
        absbench_sim::fmt_num(r.max)
    )
}

fn in_range(field: &str, value: f64, r: Range, unit: &'static str) -> Result<(), Refusal> {
    if r.contains(value) {
        Ok(())
    } else {
        Err(Refusal {
            field: field.to_owned(),
            value,
            unit,
            allowed: range_text(r, unit),
        })
    }
}

/// The fastest change a schedule asks for, per second: the steepest slope of a linear schedule
/// over time, or over distance times the largest belt speed. A step schedule asks for no rate of
/// its own: the actuator takes the step at its rate limit (a design choice).
fn max_rate(s: &MovementSchedule, max_speed_mps: f64) -> f64 {
    if s.schedule.interpolation() != Interpolation::Linear {
        return 0.0;
    }
    let points: Vec<(f64, f64)> = s.schedule.points().collect();
    let slope = points
        .windows(2)
        .map(|w| ((w[1].1 - w[0].1) / (w[1].0 - w[0].0)).abs())
        .fold(0.0, f64::max);
    match s.axis {
        absbench_plant::MovementAxis::Time => slope,
        absbench_plant::MovementAxis::Distance => slope * max_speed_mps,
    }
}

fn check_axis(
    name: &str,
    s: &MovementSchedule,
    range: Range,
    max_rate_per_s: f64,
    unit: &'static str,
    rate_unit: &'static str,
    max_speed_mps: f64,
) -> Result<(), Refusal> {
    for (x, v) in s.schedule.points() {
        in_range(
            &format!("{name} (at {})", absbench_sim::fmt_num(x)),
            v,
            range,
            unit,
        )?;
    }
    let rate = max_rate(s, max_speed_mps);
    if rate > max_rate_per_s * (1.0 + 1e-12) {
        return Err(Refusal {
            field: format!("{name} rate"),
            value: rate,
            unit: rate_unit,
            allowed: format!(
                "the bench's fastest movement {} {rate_unit}",
                absbench_sim::fmt_num(max_rate_per_s)
            ),
        });
    }
    Ok(())
}

/// Checks the test of `plan` against the bench's `desc`: the initial speed against the belt range
/// and the bench's belt speed, the driver's demand against the pressure range and the amplifier's
/// full scale, every movement schedule's values and rates against the bench's ranges and rates,
/// the control period against the sensor period, and, in lockstep, the plant step.
///
/// # Errors
///
/// The first [`Refusal`].
pub fn check_plan(plan: &RunPlan, desc: &BenchDescription, lockstep: bool) -> Result<(), Refusal> {
    let lim = &desc.limits;
    let v0 = plan.bench.initial_speed_mps;
    in_range("initial_speed_mps", v0, lim.belt_speed_mps(), "m/s")?;
    if (v0 - desc.initial_speed_mps).abs() > 1e-9 * v0.abs().max(1.0) {
        return Err(Refusal {
            field: "initial_speed_mps".to_owned(),
            value: v0,
            unit: "m/s",
            allowed: format!(
                "the bench's belt speed at the start, {} m/s",
                absbench_sim::fmt_num(desc.initial_speed_mps)
            ),
        });
    }
    let amp = desc.amplifier;
    let full_scale_pa = amp.max_voltage_v * amp.pressure_per_volt_pa_per_v;
    let pressure = Range::new(lim.pressure_pa.min, lim.pressure_pa.max.min(full_scale_pa));
    for (t, p) in plan.demand.points() {
        in_range(
            &format!("demand (at t = {} s)", absbench_sim::fmt_num(t)),
            p,
            pressure,
            "Pa",
        )?;
    }
    let m = &plan.movements;
    // A brake test only slows the belt: the initial speed bounds the distance rates.
    let vmax = v0;
    check_axis(
        "camber",
        &m.camber,
        lim.camber_rad,
        lim.camber_rate_rad_per_s,
        "rad",
        "rad/s",
        vmax,
    )?;
    check_axis(
        "slip_angle",
        &m.slip_angle,
        lim.slip_angle_rad,
        lim.slip_angle_rate_rad_per_s,
        "rad",
        "rad/s",
        vmax,
    )?;
    check_axis(
        "normal_load",
        &m.normal_load,
        lim.normal_load_n,
        lim.normal_load_rate_n_per_s,
        "N",
        "N/s",
        vmax,
    )?;
    check_axis(
        "lateral_position",
        &m.lateral_position,
        lim.lateral_position_m,
        lim.lateral_rate_m_per_s,
        "m",
        "m/s",
        vmax,
    )?;
    in_range(
        "control_period_s",
        plan.control_period_s,
        Range::new(desc.sensor_period_s, 1.0),
        "s",
    )?;
    let dt = plan.bench.params.dt_s;
    if lockstep && dt.to_bits() != desc.dt_s.to_bits() {
        return Err(Refusal {
            field: "dt_s".to_owned(),
            value: dt,
            unit: "s",
            allowed: format!(
                "the bench's plant step {} s (lockstep needs the same step)",
                absbench_sim::fmt_num(desc.dt_s)
            ),
        });
    }
    Ok(())
}
