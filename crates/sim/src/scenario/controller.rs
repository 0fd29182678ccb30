//! The `[controller]` section: `kind` plus that kind's parameters, flattened into the same table.

use std::collections::BTreeMap;
use std::path::Path;

use absbench_control::{
    BenchModel, ControllerConfig, ControllerKind, PaperFuzzyParams, RlsVariant, RoadInput,
};
use absbench_core::units::BAR_TO_PA;
use absbench_plant::BenchParams;

use super::error::Problems;
use super::raw::Sp;
use super::sp;

type Table = BTreeMap<Sp<String>, Sp<toml::Value>>;

/// The controller's model of the bench: the bench it runs on.
pub(crate) fn bench_model(bench: &BenchParams) -> BenchModel {
    BenchModel {
        normal_load_n: bench.normal_load_n,
        rolling_radius_m: bench.rolling_radius_m,
        wheel_inertia_kg_m2: bench.wheel_inertia_kg_m2,
        brake_gain_nm_per_pa: bench.brake_gain_nm_per_pa,
        drum_radius_m: bench.drum_radius_m,
        belt_inertia_kg_m2: bench.belt_inertia_kg_m2,
        max_pressure_pa: bench.max_pressure_pa,
    }
}

/// The default configuration of `kind` on `bench`.
pub(crate) fn default_config(
    kind: ControllerKind,
    bench: &BenchParams,
    control_period_s: f64,
    wheel_notches: u32,
) -> ControllerConfig {
    let model = bench_model(bench);
    let mut c = ControllerConfig::default_for(kind);
    // The controllers' estimators know the disc they read (an ECU knows its tone wheel): the
    // scenario's `sensors.wheel_notches`, unless `[controller]` sets `wheel_notches` itself.
    match &mut c {
        ControllerConfig::PaperFuzzy(p) => {
            p.model = model;
            p.sample_time_s = control_period_s;
            p.wheel_notches = wheel_notches;
        }
        ControllerConfig::BangBang(p) => {
            p.model = model;
            p.sample_time_s = control_period_s;
            p.estimator.wheel_notches = wheel_notches;
        }
        ControllerConfig::Pi(p) => {
            p.model = model;
            p.sample_time_s = control_period_s;
            p.estimator.wheel_notches = wheel_notches;
        }
        ControllerConfig::Bosch(p) => {
            p.model = model;
            p.sample_time_s = control_period_s;
            p.estimator.wheel_notches = wheel_notches;
        }
        ControllerConfig::Oracle(p) => {
            p.model = model;
            p.sample_time_s = control_period_s;
        }
        _ => {}
    }
    c
}

pub(crate) fn kind_of(c: &ControllerConfig) -> ControllerKind {
    match c {
        ControllerConfig::PaperFuzzy(_) => ControllerKind::PaperFuzzy,
        ControllerConfig::BangBang(_) => ControllerKind::BangBang,
        ControllerConfig::Pi(_) => ControllerKind::Pi,
        ControllerConfig::Bosch(_) => ControllerKind::Bosch,
        ControllerConfig::Oracle(_) => ControllerKind::Oracle,
        _ => ControllerKind::None,
    }
}

pub(crate) fn cutout_speed_mps(c: &ControllerConfig) -> f64 {
    match c {
        ControllerConfig::PaperFuzzy(p) => p.cutout_speed_mps,
        ControllerConfig::BangBang(p) => p.cutout_speed_mps,
        ControllerConfig::Pi(p) => p.cutout_speed_mps,
        ControllerConfig::Bosch(p) => p.cutout_speed_mps,
        ControllerConfig::Oracle(p) => p.cutout_speed_mps,
        _ => 3.0,
    }
}

/// Reads a number (TOML integer or float).
fn number(p: &mut Problems<'_>, key: &str, v: &Sp<toml::Value>, min: f64, max: f64) -> Option<f64> {
    let x = match v.get_ref() {
        toml::Value::Float(f) => *f,
        toml::Value::Integer(i) => *i as f64,
        other => {
            p.at(
                sp(v),
                format!(
                    "`controller.{key}` must be a number, not {}",
                    other.type_str()
                ),
            );
            return None;
        }
    };
    if x.is_finite() && x >= min && x <= max {
        Some(x)
    } else {
        p.at(
            sp(v),
            format!("`controller.{key}` = {x} is out of range: must be >= {min} and <= {max}"),
        );
        None
    }
}

fn string<'v>(p: &mut Problems<'_>, key: &str, v: &'v Sp<toml::Value>) -> Option<&'v str> {
    match v.get_ref() {
        toml::Value::String(s) => Some(s),
        other => {
            p.at(
                sp(v),
                format!(
                    "`controller.{key}` must be a string, not {}",
                    other.type_str()
                ),
            );
            None
        }
    }
}

fn boolean(p: &mut Problems<'_>, key: &str, v: &Sp<toml::Value>) -> Option<bool> {
    match v.get_ref() {
        toml::Value::Boolean(b) => Some(*b),
        other => {
            p.at(
                sp(v),
                format!(
                    "`controller.{key}` must be true or false, not {}",
                    other.type_str()
                ),
            );
            None
        }
    }
}

/// Sets `$field` from a number key when present.
macro_rules! num {
    ($p:expr, $key:expr, $v:expr, $field:expr, $min:expr, $max:expr) => {
        if let Some(x) = number($p, $key, $v, $min, $max) {
            $field = x;
        }
    };
}

/// Sets `$field` (SI) from a key given in `$scale` units (bar → Pa).
macro_rules! num_scaled {
    ($p:expr, $key:expr, $v:expr, $field:expr, $min:expr, $max:expr, $scale:expr) => {
        if let Some(x) = number($p, $key, $v, $min, $max) {
            $field = x * $scale;
        }
    };
}

/// The scenario keys of the slip-rate cap, shared by paper-fuzzy, bang-bang, pi and bosch.
const CAP_KEYS: [&str; 4] = [
    "slip_rate_limit_per_s",
    "cap_mu_decay_per_s",
    "cap_release_slip",
    "cap_engage_slip",
];

/// Sets one of the [`CAP_KEYS`] on a controller's four cap fields (limit, decay, release, engage).
fn cap_key(
    p: &mut Problems<'_>,
    key: &str,
    v: &Sp<toml::Value>,
    (limit, decay, release, engage): (&mut f64, &mut f64, &mut f64, &mut f64),
) {
    match key {
        "slip_rate_limit_per_s" => num!(p, key, v, *limit, 0.0, 1e4),
        "cap_mu_decay_per_s" => num!(p, key, v, *decay, 0.0, 1e4),
        "cap_release_slip" => num!(p, key, v, *release, 0.0, 1.0),
        _ => num!(p, key, v, *engage, 0.0, 1.0),
    }
}

/// Builds the controller configuration (`None` when `[controller]` is absent: paper-fuzzy).
pub(crate) fn config(
    p: &mut Problems<'_>,
    raw: Option<&Sp<Table>>,
    bench: &BenchParams,
    control_period_s: f64,
    wheel_notches: u32,
    base_dir: &Path,
) -> Option<ControllerConfig> {
    let Some(table) = raw else {
        return Some(default_config(
            ControllerKind::PaperFuzzy,
            bench,
            control_period_s,
            wheel_notches,
        ));
    };
    let kind_entry = table.get_ref().iter().find(|(k, _)| k.get_ref() == "kind");
    let kind = match kind_entry {
        None => {
            p.at(sp(table), "[controller]: missing `kind`");
            return None;
        }
        Some((_, v)) => {
            let name = string(p, "kind", v)?;
            match ControllerKind::from_name(name) {
                Some(k) => k,
                None => {
                    let names: Vec<&str> = ControllerKind::ALL.iter().map(|k| k.name()).collect();
                    p.at(
                        sp(v),
                        format!(
                            "unknown controller `{name}` (expected one of {})",
                            names.join(", ")
                        ),
                    );
                    return None;
                }
            }
        }
    };
    let mut c = default_config(kind, bench, control_period_s, wheel_notches);
    for (k, v) in table.get_ref() {
        let key = k.get_ref().as_str();
        if key == "kind" {
            continue;
        }
        let known = match &mut c {
            ControllerConfig::PaperFuzzy(x) => paper_key(p, key, v, x, base_dir),
            ControllerConfig::BangBang(x) => 'k: {
                let b = BAR_TO_PA;
                match key {
                    "cutout_speed_mps" => num!(p, key, v, x.cutout_speed_mps, 0.0, 100.0),
                    "slip_ref" => num!(p, key, v, x.slip_ref, 0.0, 1.0),
                    "rate_bar_per_s" => num_scaled!(p, key, v, x.rate_pa_per_s, 1e-3, 1e6, b),
                    k if CAP_KEYS.contains(&k) => {
                        let cap = (
                            &mut x.slip_rate_limit_per_s,
                            &mut x.cap_mu_decay_per_s,
                            &mut x.cap_release_slip,
                            &mut x.cap_engage_slip,
                        );
                        cap_key(p, key, v, cap);
                    }
                    _ => break 'k false,
                }
                true
            }
            ControllerConfig::Pi(x) => 'k: {
                let b = BAR_TO_PA;
                match key {
                    "cutout_speed_mps" => num!(p, key, v, x.cutout_speed_mps, 0.0, 100.0),
                    "slip_ref" => num!(p, key, v, x.slip_ref, 0.0, 1.0),
                    "kp_bar" => num_scaled!(p, key, v, x.kp_pa, 0.0, 1e6, b),
                    "ki_bar_per_s" => num_scaled!(p, key, v, x.ki_pa_per_s, 0.0, 1e8, b),
                    "reset_slip" => num!(p, key, v, x.reset_slip, 0.0, 1.0),
                    k if CAP_KEYS.contains(&k) => {
                        let cap = (
                            &mut x.slip_rate_limit_per_s,
                            &mut x.cap_mu_decay_per_s,
                            &mut x.cap_release_slip,
                            &mut x.cap_engage_slip,
                        );
                        cap_key(p, key, v, cap);
                    }
                    "gain_speed_ref_mps" => num!(p, key, v, x.gain_speed_ref_mps, 0.0, 100.0),
                    _ => break 'k false,
                }
                true
            }
            ControllerConfig::Bosch(x) => 'k: {
                let b = BAR_TO_PA;
                match key {
                    "cutout_speed_mps" => num!(p, key, v, x.cutout_speed_mps, 0.0, 100.0),
                    "decel_threshold_mps2" => num!(p, key, v, x.decel_threshold_mps2, 0.0, 1e4),
                    "accel_threshold_mps2" => num!(p, key, v, x.accel_threshold_mps2, 0.0, 1e4),
                    "high_accel_threshold_mps2" => {
                        num!(p, key, v, x.high_accel_threshold_mps2, 0.0, 1e4)
                    }
                    "slip_threshold" => num!(p, key, v, x.slip_threshold, 0.0, 1.0),
                    "build_rate_bar_per_s" => {
                        num_scaled!(p, key, v, x.build_rate_pa_per_s, 1e-3, 1e6, b)
                    }
                    "dump_rate_bar_per_s" => {
                        num_scaled!(p, key, v, x.dump_rate_pa_per_s, 1e-3, 1e6, b)
                    }
                    "step_bar" => num_scaled!(p, key, v, x.step_pa, 0.0, 1000.0, b),
                    "step_interval_samples" => {
                        if let Some(n) = number(p, key, v, 1.0, 1000.0) {
                            x.step_interval_samples = n.round() as u32;
                        }
                    }
                    "step_lock_fraction" => num!(p, key, v, x.step_lock_fraction, 1e-6, 1.0),
                    "lock_memory_s" => num!(p, key, v, x.lock_memory_s, 1e-6, 1e4),
                    "above_lock_slowdown" => {
                        if let Some(n) = number(p, key, v, 1.0, 1000.0) {
                            x.above_lock_slowdown = n.round() as u32;
                        }
                    }
                    k if CAP_KEYS.contains(&k) => {
                        let cap = (
                            &mut x.slip_rate_limit_per_s,
                            &mut x.cap_mu_decay_per_s,
                            &mut x.cap_release_slip,
                            &mut x.cap_engage_slip,
                        );
                        cap_key(p, key, v, cap);
                    }
                    _ => break 'k false,
                }
                true
            }
            ControllerConfig::Oracle(x) => 'k: {
                match key {
                    "cutout_speed_mps" => num!(p, key, v, x.cutout_speed_mps, 0.0, 100.0),
                    "peak_slip_fraction" => num!(p, key, v, x.peak_slip_fraction, 0.0, 2.0),
                    "min_slip_ref" => num!(p, key, v, x.min_slip_ref, 0.0, 1.0),
                    "max_slip_ref" => num!(p, key, v, x.max_slip_ref, 0.0, 1.0),
                    "gain_speed_ref_mps" => num!(p, key, v, x.gain_speed_ref_mps, 0.0, 100.0),
                    "monotone_slip_ref" => num!(p, key, v, x.monotone_slip_ref, 0.0, 1.0),
                    _ => break 'k false,
                }
                true
            }
            _ => false,
        };
        if !known {
            p.at(
                sp(k),
                format!(
                    "unknown key `controller.{key}` for controller kind `{}`",
                    kind.name()
                ),
            );
        }
    }
    Some(c)
}

fn paper_key(
    p: &mut Problems<'_>,
    key: &str,
    v: &Sp<toml::Value>,
    x: &mut PaperFuzzyParams,
    base_dir: &Path,
) -> bool {
    match key {
        "cutout_speed_mps" => num!(p, key, v, x.cutout_speed_mps, 0.0, 100.0),
        "forgetting" => num!(p, key, v, x.forgetting, 1e-6, 1.0),
        "initial_covariance" => num!(p, key, v, x.initial_covariance, 0.0, 1e12),
        "covariance_boost" => num!(p, key, v, x.covariance_boost, 0.0, 1e12),
        "freeze_slip" => num!(p, key, v, x.freeze_slip, 0.0, 1.0),
        "mu_max" => num!(p, key, v, x.mu_max, 1e-3, 10.0),
        "slip_ref_gain" => num!(p, key, v, x.slip_ref_gain, 0.0, 1.0),
        "engage_slip" => num!(p, key, v, x.engage_slip, 0.0, 1.0),
        "engage_decel_mps2" => num!(p, key, v, x.engage_decel_mps2, 0.0, 1e4),
        "slope_min_slip_delta" => num!(p, key, v, x.slope_min_slip_delta, 0.0, 1.0),
        "freeze_wheel_speed_mps" => num!(p, key, v, x.freeze_wheel_speed_mps, 0.0, 100.0),
        k if CAP_KEYS.contains(&k) => {
            let cap = (
                &mut x.slip_rate_limit_per_s,
                &mut x.cap_mu_decay_per_s,
                &mut x.cap_release_slip,
                &mut x.cap_engage_slip,
            );
            cap_key(p, key, v, cap);
        }
        "wheel_notches" => {
            if let Some(n) = number(p, key, v, 0.0, 10000.0) {
                x.wheel_notches = n.round() as u32;
            }
        }
        "pressure_zero_settle_samples" => {
            if let Some(n) = number(p, key, v, 0.0, 1e6) {
                x.pressure_zero_settle_samples = n.round() as u32;
            }
        }
        "free_rolling_samples" => {
            if let Some(n) = number(p, key, v, 0.0, 1e6) {
                x.free_rolling_samples = n.round() as u32;
            }
        }
        "wheel_speed_floor" | "skip_stale_readings" | "pressure_average" => {
            if let Some(b) = boolean(p, key, v) {
                match key {
                    "wheel_speed_floor" => x.wheel_speed_floor = b,
                    "skip_stale_readings" => x.skip_stale_readings = b,
                    _ => x.pressure_average = b,
                }
            }
        }
        "rls" => {
            if let Some(s) = string(p, key, v) {
                match s {
                    "paper" => x.rls = RlsVariant::Paper,
                    "standard" => x.rls = RlsVariant::Standard,
                    other => p.at(
                        sp(v),
                        format!(
                            "unknown `controller.rls` = \"{other}\" (expected paper or standard)"
                        ),
                    ),
                }
            }
        }
        "road_input" => {
            if let Some(s) = string(p, key, v) {
                match RoadInput::from_name(s) {
                    Some(r) => x.road_input = r,
                    None => p.at(
                        sp(v),
                        format!(
                            "unknown `controller.road_input` = \"{s}\" (expected slip or slope)"
                        ),
                    ),
                }
            }
        }
        "road_fis" | "pressure_fis" => {
            if let Some(s) = string(p, key, v) {
                let path = base_dir.join(s);
                match absbench_fuzzy::Fis::from_path(&path) {
                    Ok(_) => {
                        if key == "road_fis" {
                            x.road_fis = Some(path);
                        } else {
                            x.pressure_fis = Some(path);
                        }
                    }
                    Err(e) => p.at(sp(v), format!("`controller.{key}`: {e}")),
                }
            }
        }
        _ => return false,
    }
    true
}
