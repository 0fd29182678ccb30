//! The scenario file as written (TOML, serde with `deny_unknown_fields`), before validation.
//!
//! Every value that validation checks is a [`Spanned`] so that its problems can name the line.

use std::collections::BTreeMap;

use serde::Deserialize;
use toml::Spanned;

pub(crate) type Sp<T> = Spanned<T>;
pub(crate) type Num = Option<Sp<f64>>;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawScenario {
    pub schema_version: Option<Sp<i64>>,
    pub name: Option<Sp<String>>,
    pub description: Option<String>,
    pub initial_speed_mps: Num,
    pub initial_speed_kph: Num,
    pub duration_s: Num,
    pub seed: Option<Sp<i64>>,
    pub record_rate_hz: Num,
    pub stop_speed_mps: Num,
    pub control_period_s: Num,
    pub bench: Option<RawBench>,
    pub brake: Option<RawBrake>,
    #[serde(default)]
    pub surface: Vec<Sp<RawSurface>>,
    pub demand: Option<Sp<RawDemand>>,
    pub load: Option<Sp<RawLoad>>,
    pub camber: Option<Sp<RawAngle>>,
    pub slip_angle: Option<Sp<RawAngle>>,
    pub lateral: Option<Sp<RawLateral>>,
    pub pad_friction: Option<Sp<RawPad>>,
    pub sensors: Option<RawSensors>,
    pub controller: Option<Sp<BTreeMap<Sp<String>, Sp<toml::Value>>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawBench {
    pub normal_load_n: Num,
    pub rolling_radius_m: Num,
    pub wheel_inertia_kg_m2: Num,
    pub brake_gain_nm_per_bar: Num,
    pub max_pressure_bar: Num,
    pub drum_radius_m: Num,
    pub belt_inertia_kg_m2: Num,
    pub dt_s: Num,
    pub max_belt_speed_kph: Num,
    pub max_normal_load_n: Num,
    pub max_camber_deg: Num,
    pub max_slip_angle_deg: Num,
    pub max_lateral_position_m: Num,
    pub max_normal_load_rate_n_per_s: Num,
    pub max_camber_rate_deg_per_s: Num,
    pub max_slip_angle_rate_deg_per_s: Num,
    pub max_lateral_rate_m_per_s: Num,
    pub movement: Option<RawBenchMovement>,
}

/// `[bench.movement]`: the movement actuators' lags.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawBenchMovement {
    pub camber_time_constant_s: Num,
    pub slip_angle_time_constant_s: Num,
    pub normal_load_time_constant_s: Num,
    pub lateral_time_constant_s: Num,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawBrake {
    pub model: Option<Sp<String>>,
    pub dead_time_s: Num,
    pub time_constant_s: Num,
    pub rise_rate_bar_per_s: Num,
    pub fall_rate_bar_per_s: Num,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawBurckhardt {
    pub c1: f64,
    pub c2: f64,
    pub c3: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawPacejka {
    pub b: f64,
    pub c: f64,
    pub d: f64,
    pub e: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSurface {
    pub from_s: Num,
    pub from_m: Num,
    pub ramp_s: Num,
    pub ramp_m: Num,
    pub name: Option<String>,
    pub road: Option<Sp<String>>,
    pub model: Option<Sp<String>>,
    pub burckhardt: Option<Sp<RawBurckhardt>>,
    pub pacejka: Option<Sp<RawPacejka>>,
    pub csv: Option<Sp<String>>,
}

/// `[[t, value], …]`: each point read as a list, so that a point of the wrong length is an error.
pub(crate) type Points = Option<Sp<Vec<Sp<Vec<f64>>>>>;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawDemand {
    pub interpolation: Option<Sp<String>>,
    pub points_bar: Points,
    pub constant_bar: Num,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawLoad {
    pub interpolation: Option<Sp<String>>,
    pub axis: Option<Sp<String>>,
    pub points_n: Points,
    pub constant_n: Num,
}

/// `[camber]`, `[slip_angle]`: an angle in degrees over time or belt distance.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawAngle {
    pub interpolation: Option<Sp<String>>,
    pub axis: Option<Sp<String>>,
    pub points_deg: Points,
    pub constant_deg: Num,
}

/// `[lateral]`: the wheel's lateral position on the belt, m, over time or belt distance.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawLateral {
    pub interpolation: Option<Sp<String>>,
    pub axis: Option<Sp<String>>,
    pub points_m: Points,
    pub constant_m: Num,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawPad {
    pub interpolation: Option<Sp<String>>,
    pub points: Points,
    pub constant: Num,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSensors {
    pub ideal: Option<bool>,
    pub wheel_notches: Option<Sp<i64>>,
    pub notch_jitter_s: Num,
    pub wheel_timeout_s: Num,
    pub pressure_noise_bar: Num,
    pub pressure_offset_bar: Num,
    pub belt_speed_noise_mps: Num,
}
