//! `[brake]` and `[sensors]`.

use absbench_core::units::BAR_TO_PA;
use absbench_plant::{BrakeModel, HydraulicParams, SensorParams};

use super::bounds::{Bounds, num_or};
use super::error::Problems;
use super::raw;
use super::sp;

pub(crate) fn brake_model(p: &mut Problems<'_>, raw: Option<&raw::RawBrake>) -> BrakeModel {
    let Some(b) = raw else {
        return BrakeModel::Hydraulic(HydraulicParams::default());
    };
    let ideal = match &b.model {
        None => false,
        Some(m) => match m.get_ref().as_str() {
            "hydraulic" => false,
            "ideal" => true,
            other => {
                p.at(
                    sp(m),
                    format!("unknown brake model `{other}` (expected hydraulic or ideal)"),
                );
                false
            }
        },
    };
    let mut h = HydraulicParams::default();
    h.dead_time_s = num_or(
        p,
        &b.dead_time_s,
        "brake.dead_time_s",
        h.dead_time_s,
        Bounds::within(0.0, 1.0),
    );
    h.time_constant_s = num_or(
        p,
        &b.time_constant_s,
        "brake.time_constant_s",
        h.time_constant_s,
        Bounds::within(0.0, 10.0),
    );
    h.rise_rate_pa_per_s = num_or(
        p,
        &b.rise_rate_bar_per_s,
        "brake.rise_rate_bar_per_s",
        h.rise_rate_pa_per_s / BAR_TO_PA,
        Bounds::above(0.0, 1e9),
    ) * BAR_TO_PA;
    h.fall_rate_pa_per_s = num_or(
        p,
        &b.fall_rate_bar_per_s,
        "brake.fall_rate_bar_per_s",
        h.fall_rate_pa_per_s / BAR_TO_PA,
        Bounds::above(0.0, 1e9),
    ) * BAR_TO_PA;
    if ideal {
        for (v, key) in [
            (&b.dead_time_s, "dead_time_s"),
            (&b.time_constant_s, "time_constant_s"),
            (&b.rise_rate_bar_per_s, "rise_rate_bar_per_s"),
            (&b.fall_rate_bar_per_s, "fall_rate_bar_per_s"),
        ] {
            if let Some(v) = v {
                p.at(
                    sp(v),
                    format!("`brake.{key}` has no effect with model = \"ideal\""),
                );
            }
        }
        BrakeModel::Ideal
    } else {
        BrakeModel::Hydraulic(h)
    }
}

pub(crate) fn sensors(p: &mut Problems<'_>, raw: Option<&raw::RawSensors>) -> SensorParams {
    let mut s = SensorParams::default();
    let Some(r) = raw else {
        return s;
    };
    if let Some(ideal) = r.ideal {
        s.ideal = ideal;
    }
    if let Some(n) = &r.wheel_notches {
        let v = *n.get_ref();
        if !(1..=10_000).contains(&v) {
            p.at(
                sp(n),
                format!("`sensors.wheel_notches` = {v} must be in 1..=10000"),
            );
        } else {
            s.wheel_notches = v as u32;
        }
    }
    s.notch_jitter_s = num_or(
        p,
        &r.notch_jitter_s,
        "sensors.notch_jitter_s",
        s.notch_jitter_s,
        Bounds::within(0.0, 0.01),
    );
    s.wheel_timeout_s = num_or(
        p,
        &r.wheel_timeout_s,
        "sensors.wheel_timeout_s",
        s.wheel_timeout_s,
        Bounds::above(0.0, 10.0),
    );
    s.pressure_noise_pa = num_or(
        p,
        &r.pressure_noise_bar,
        "sensors.pressure_noise_bar",
        s.pressure_noise_pa / BAR_TO_PA,
        Bounds::within(0.0, 100.0),
    ) * BAR_TO_PA;
    s.pressure_offset_pa = num_or(
        p,
        &r.pressure_offset_bar,
        "sensors.pressure_offset_bar",
        s.pressure_offset_pa / BAR_TO_PA,
        Bounds::within(-100.0, 100.0),
    ) * BAR_TO_PA;
    s.belt_speed_noise_mps = num_or(
        p,
        &r.belt_speed_noise_mps,
        "sensors.belt_speed_noise_mps",
        s.belt_speed_noise_mps,
        Bounds::within(0.0, 10.0),
    );
    s
}
