//! Measures of braking quality computed from a [`Trace`], written as `summary.json`.
//!
//! Each measure is one function in [`measures`] (named as its `summary.json` key) over a [`measures::Run`],
//! the trace with its brake application, standstill and windows worked out once; [`summarize`] calls them.
//!
//! # Definitions
//!
//! - **Brake application**: the first sample whose driver demand is > 0.
//! - **Standstill**: the first sample whose true belt speed is below the stop speed (default 0.1 m/s).
//! - **ABS window**: the samples from brake application on whose belt speed is at or above the
//!   controller's cut-out speed (default 3 m/s). Below it every controller hands the driver's demand back,
//!   as production ABS does, so the window is the same for every controller.
//! - **Adhesion utilisation** ε (UN ECE R13-H Annex 6) = achieved velocity drop / ideal
//!   velocity drop over the window: `Σ (v_k − v_{k+1}) / Σ a*_k · (t_{k+1} − t_k)`, where the ideal
//!   deceleration `a*_k = µ*_k · Fz_k · RT² / IB` (= µ*·g with the default bench, whose belt emulates a
//!   quarter car) and µ* is the peak of the surface under the wheel at that moment. ε = 1 is the
//!   physical limit. `adhesion_utilization_r13h` restricts the sums to 12.5 ≥ v ≥ 4.17 m/s (45 → 15 km/h).
//! - **Segment statistics** use the window samples on that segment, skipping the first
//!   [`MetricsConfig::settle_s`] (0.3 s) after the wheel entered it (or after brake application, for the
//!   first), so that the transient after a µ jump does not count.
//! - **Wheel-lock time**: the time with slip > 0.5 while v > 3 m/s (or above the controller's cut-out
//!   speed, if that is higher). Samples where the controller has handed the wheel back to the driver
//!   by its own reading (`abs_active` = 0 and v̂ < cut-out speed) do not count: the cut-out is decided
//!   on v̂, which differs from v by the estimate error. `wheel_lock_time_raw_s` counts them too.
//! - **Estimate errors**: RMS of v̂ − v and µ̂ − µ(s) over the window samples where the estimate is finite.
//! - **Road-type accuracy**: the share of window samples whose road-type output falls in the class of
//!   the true surface, both from the controller's road-type `.fis` ([`MetricsConfig::road_classes`],
//!   see [`absbench_control::road_class`]). Output classes: nearest centre of the road block's output
//!   terms (shipped: ice 0.35, snow 0.45, wet 0.62, dry 0.70, so boundaries 0.40, 0.535, 0.66). True
//!   class from µ*: the crossings of the adhesion input terms (shipped: ice < 0.11 ≤ snow < 0.396 ≤ wet
//!   < 0.925 ≤ dry).
//! - **Side force kept**: mean |Fy| over mean |Fy0| over the ABS window's rows (the rows every
//!   other ABS measure uses), Fy0 being the free-rolling lateral force at the same slip angle,
//!   camber, load and surface, sampled with each row. 1: braking costs no side force; 0: none is
//!   left (a locked wheel). `null`, with `side_force_kept_reason`, when mean |Fy0| is below
//!   [`MetricsConfig::min_side_force_n`] (1 N: no slip angle) or there is no window.
//! - **Pressure cycles**: local maxima of the commanded pressure, each followed by a fall of at least
//!   the hysteresis (2 bar), per second of the window.
//!
//! # `summary.json` keys
//!
//! | key | unit | meaning |
//! |---|---|---|
//! | `scenario` | – | scenario name |
//! | `controller` | – | controller kind |
//! | `initial_speed_mps` | m/s | belt speed at t = 0 |
//! | `final_speed_mps` | m/s | belt speed at the last sample |
//! | `simulated_time_s` | s | time of the last sample |
//! | `stopped` | bool | whether standstill was reached |
//! | `brake_application_s` | s | first time the demand is > 0 (null if never) |
//! | `stopping_distance_m` | m | belt travel from application to standstill (null if not reached) |
//! | `stopping_time_s` | s | time from application to standstill (null if not reached) |
//! | `mean_deceleration_mps2` | m/s² | mean belt deceleration over the ABS window |
//! | `abs_window_s` | s | length of the ABS window |
//! | `adhesion_utilization` | – | ε over the ABS window |
//! | `adhesion_utilization_r13h` | – | ε over 12.5 → 4.17 m/s |
//! | `wheel_lock_time_s` | s | time with slip > 0.5 above 3 m/s, while ABS has not cut out |
//! | `wheel_lock_time_raw_s` | s | the same, also counting samples after the controller's cut-out |
//! | `longest_lock_s` | s | longest continuous lock episode counted in `wheel_lock_time_s` |
//! | `wheel_locked_above_cutout` | bool | `wheel_lock_time_s` > 0 |
//! | `max_slip_above_cutout` | – | largest slip in the window after the first settle time |
//! | `segments` | list | per surface segment, see below |
//! | `belt_speed_estimate_rmse_mps` | m/s | RMS of v̂ − v (null if the controller has no v̂) |
//! | `mu_estimate_rmse` | – | RMS of µ̂ − µ (null if no µ̂) |
//! | `road_type_accuracy` | – | share of samples with the right road class (null if no road type) |
//! | `pressure_cycles_per_s` | 1/s | command pressure cycles per second of the window |
//! | `fault_time_s` | s | time with a non-zero controller fault flag |
//! | `side_force_kept` | – | mean \|Fy\| / mean \|Fy0\| over the ABS window (null when \|Fy0\| ≈ 0) |
//! | `side_force_kept_reason` | – | why `side_force_kept` is null (absent otherwise) |
//!
//! Each `segments` entry: `index`, `road` (preset or label), `road_class` (ice, snow, wet, dry: from µ*),
//! `from_s` (time the wheel entered it, null if never), `from_m` (belt distance then), `peak_mu` and
//! `peak_slip` (mean µ* and s* on it), `samples` (count used), `slip_p10`, `slip_p50`, `slip_p90`,
//! `mu_utilization` (mean µ used / mean µ*) and `road_type_accuracy` on that segment; the statistics are
//! null when the segment has no window samples.

use serde::{Serialize, Serializer};

use crate::trace::{Channel, Trace};

pub use absbench_control::road_class::{RoadClass, RoadClasses};

pub mod measures;
pub mod warnings;

use measures::Run;

/// What the metrics need to know beyond the trace.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricsConfig {
    /// Standstill threshold, m/s (default: the bench's, 0.1).
    pub stop_speed_mps: f64,
    /// Controller cut-out speed: the lower end of the ABS window, m/s (default: the paper
    /// controller's, 3).
    pub cutout_speed_mps: f64,
    /// Slip above which the wheel counts as locked (default 0.5).
    pub lock_slip: f64,
    /// Speed above which a locked wheel counts, m/s (default: the cut-out speed's default, 3).
    pub lock_min_speed_mps: f64,
    /// Time skipped after entering a segment for its statistics, s (default 0.3).
    pub settle_s: f64,
    /// Hysteresis for counting pressure cycles, Pa (default 2 bar).
    pub cycle_hysteresis_pa: f64,
    /// Drum radius RT, m (for the ideal deceleration µ*·Fz·RT²/IB; default: the bench's).
    pub drum_radius_m: f64,
    /// Belt + drum inertia IB, kg·m² (default: the bench's).
    pub belt_inertia_kg_m2: f64,
    /// One entry per surface segment of the scenario, in order.
    pub segments: Vec<String>,
    /// The road classes of the controller's road-type block (default: the shipped `.fis`).
    pub road_classes: RoadClasses,
    /// Mean |Fy0| below which there is no side force to keep, N (default 1 N, ≈ 0.03 % of the
    /// nominal load: a design choice for "no slip angle").
    pub min_side_force_n: f64,
}

/// Upper end of the R13-H window, m/s (45 km/h).
pub const R13H_HIGH_MPS: f64 = 12.5;
/// Lower end of the R13-H window, m/s (15 km/h).
pub const R13H_LOW_MPS: f64 = 4.17;

impl Default for MetricsConfig {
    fn default() -> Self {
        let bench = absbench_plant::BenchParams::default();
        let cutout_speed_mps = absbench_control::PaperFuzzyParams::default().cutout_speed_mps;
        Self {
            stop_speed_mps: bench.stop_speed_mps,
            cutout_speed_mps,
            lock_slip: 0.5,
            lock_min_speed_mps: cutout_speed_mps,
            settle_s: 0.3,
            cycle_hysteresis_pa: 2.0 * absbench_core::units::BAR_TO_PA,
            drum_radius_m: bench.drum_radius_m,
            belt_inertia_kg_m2: bench.belt_inertia_kg_m2,
            segments: vec!["surface".to_owned()],
            road_classes: RoadClasses::shipped(),
            min_side_force_n: 1.0,
        }
    }
}

/// The road classes of `controller`'s road-type block: the paper controller's `.fis` (the user's
/// `road_fis` or the shipped one for its `road_input`); the shipped classes for every other kind,
/// which has no road-type output (the classes then only name the true surface classes).
///
/// # Errors
///
/// If the paper controller's road-type file cannot be read or lacks the terms ice, snow, wet, dry
/// (the message names the file).
pub fn road_classes_for(
    controller: &absbench_control::ControllerPlan,
) -> Result<RoadClasses, absbench_control::ControlError> {
    match controller.paper_systems() {
        Some((road, _)) => RoadClasses::from_fis(&road.fis, &road.path),
        None => Ok(RoadClasses::shipped()),
    }
}

fn class_name<S: Serializer>(c: &Option<RoadClass>, s: S) -> Result<S::Ok, S::Error> {
    match c {
        Some(c) => s.serialize_str(c.name()),
        None => s.serialize_none(),
    }
}

/// Statistics of one surface segment (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SegmentSummary {
    /// Segment index in the scenario.
    pub index: usize,
    /// Road preset name or label.
    pub road: String,
    /// Class of the surface from its µ*.
    #[serde(serialize_with = "class_name")]
    pub road_class: Option<RoadClass>,
    /// Time the wheel entered the segment, s.
    pub from_s: Option<f64>,
    /// Belt distance when the wheel entered the segment, m.
    pub from_m: Option<f64>,
    /// Mean µ* on the segment.
    pub peak_mu: Option<f64>,
    /// Mean s* on the segment.
    pub peak_slip: Option<f64>,
    /// Number of samples used for the statistics.
    pub samples: usize,
    /// 10th percentile of the true slip.
    pub slip_p10: Option<f64>,
    /// Median true slip.
    pub slip_p50: Option<f64>,
    /// 90th percentile of the true slip.
    pub slip_p90: Option<f64>,
    /// Mean µ used / mean µ*.
    pub mu_utilization: Option<f64>,
    /// Share of the segment's samples with the right road class.
    pub road_type_accuracy: Option<f64>,
}

/// The metrics of one run (`summary.json`; every key is documented in the module docs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Controller kind.
    pub controller: String,
    /// Belt speed at the first sample, m/s.
    pub initial_speed_mps: f64,
    /// Belt speed at the last sample, m/s.
    pub final_speed_mps: f64,
    /// Time of the last sample, s.
    pub simulated_time_s: f64,
    /// Whether standstill was reached.
    pub stopped: bool,
    /// First time the demand is > 0, s.
    pub brake_application_s: Option<f64>,
    /// Belt travel from application to standstill, m.
    pub stopping_distance_m: Option<f64>,
    /// Time from application to standstill, s.
    pub stopping_time_s: Option<f64>,
    /// Mean belt deceleration over the ABS window, m/s².
    pub mean_deceleration_mps2: Option<f64>,
    /// Length of the ABS window, s.
    pub abs_window_s: f64,
    /// Adhesion utilisation over the ABS window.
    pub adhesion_utilization: Option<f64>,
    /// Adhesion utilisation over 12.5 → 4.17 m/s.
    pub adhesion_utilization_r13h: Option<f64>,
    /// Time with slip > 0.5 above 3 m/s (or the cut-out speed if higher), not counting samples where
    /// the controller has cut out by its own speed estimate, s.
    pub wheel_lock_time_s: f64,
    /// The same without the cut-out exception: every sample with slip > 0.5 above that speed, s.
    pub wheel_lock_time_raw_s: f64,
    /// The longest continuous episode counted in `wheel_lock_time_s`, s.
    pub longest_lock_s: f64,
    /// Whether the wheel locked above the cut-out speed.
    pub wheel_locked_above_cutout: bool,
    /// Largest slip in the window after the first settle time.
    pub max_slip_above_cutout: Option<f64>,
    /// Per-segment statistics.
    pub segments: Vec<SegmentSummary>,
    /// RMS of v̂ − v, m/s.
    pub belt_speed_estimate_rmse_mps: Option<f64>,
    /// RMS of µ̂ − µ.
    pub mu_estimate_rmse: Option<f64>,
    /// Share of window samples with the right road class.
    pub road_type_accuracy: Option<f64>,
    /// Command pressure cycles per second of the window, 1/s.
    pub pressure_cycles_per_s: Option<f64>,
    /// Time with a non-zero controller fault flag, s.
    pub fault_time_s: f64,
    /// Side force kept while ABS works: mean |Fy| / mean |Fy0| over the ABS window (`null` when
    /// |Fy0| ≈ 0, see `side_force_kept_reason`).
    pub side_force_kept: Option<f64>,
    /// Why `side_force_kept` is `null` (absent when it has a value).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub side_force_kept_reason: Option<String>,
}

/// Percentile `p` ∈ [0, 1] of `values` by linear interpolation between order statistics (type 7).
/// `None` for an empty slice. Sorts `values` in place.
#[must_use]
pub fn percentile(values: &mut [f64], p: f64) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let h = (values.len() - 1) as f64 * p.clamp(0.0, 1.0);
    let lo = h.floor() as usize;
    let hi = h.ceil() as usize;
    Some(values[lo] + (h - lo as f64) * (values[hi] - values[lo]))
}

/// The stopping distance from brake application to standstill, m; `None` if standstill is not reached.
#[must_use]
pub fn stopping_distance_m(trace: &Trace, stop_speed_mps: f64) -> Option<f64> {
    let (app, stop) = measures::application_and_stop(trace, stop_speed_mps);
    let d = trace.get(Channel::BeltDistance);
    Some(d[stop?] - d[app?])
}

/// The stopping time from brake application to standstill, s; `None` if standstill is not reached.
#[must_use]
pub fn stopping_time_s(trace: &Trace, stop_speed_mps: f64) -> Option<f64> {
    let (app, stop) = measures::application_and_stop(trace, stop_speed_mps);
    let t = trace.get(Channel::Time);
    Some(t[stop?] - t[app?])
}

/// Computes every metric of one run: one call per `summary.json` key, each in [`measures`].
#[must_use]
pub fn summarize(
    trace: &Trace,
    config: &MetricsConfig,
    scenario: &str,
    controller: &str,
) -> Summary {
    use measures as m;
    let r = Run::new(trace, config);
    Summary {
        scenario: scenario.to_owned(),
        controller: controller.to_owned(),
        initial_speed_mps: m::initial_speed_mps(&r),
        final_speed_mps: m::final_speed_mps(&r),
        simulated_time_s: m::simulated_time_s(&r),
        stopped: m::stopped(&r),
        brake_application_s: m::brake_application_s(&r),
        stopping_distance_m: m::stopping_distance_m(&r),
        stopping_time_s: m::stopping_time_s(&r),
        mean_deceleration_mps2: m::mean_deceleration_mps2(&r),
        abs_window_s: m::abs_window_s(&r),
        adhesion_utilization: m::adhesion_utilization(&r),
        adhesion_utilization_r13h: m::adhesion_utilization_r13h(&r),
        wheel_lock_time_s: m::wheel_lock_time_s(&r),
        wheel_lock_time_raw_s: m::wheel_lock_time_raw_s(&r),
        longest_lock_s: m::longest_lock_s(&r),
        wheel_locked_above_cutout: m::wheel_locked_above_cutout(&r),
        max_slip_above_cutout: m::max_slip_above_cutout(&r),
        segments: m::segments(&r),
        belt_speed_estimate_rmse_mps: m::belt_speed_estimate_rmse_mps(&r),
        mu_estimate_rmse: m::mu_estimate_rmse(&r),
        road_type_accuracy: m::road_type_accuracy(&r),
        pressure_cycles_per_s: m::pressure_cycles_per_s(&r),
        fault_time_s: m::fault_time_s(&r),
        side_force_kept: m::side_force_kept(&r),
        side_force_kept_reason: m::side_force_kept_reason(&r),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trace::CHANNEL_COUNT;

    /// A synthetic stop: constant deceleration `decel` from `v0`, µ* constant, slip constant.
    fn synthetic(v0: f64, decel: f64, mu_peak: f64, slip: f64) -> Trace {
        let dt = 0.001;
        let mut tr = Trace::with_capacity(0);
        let mut k = 0usize;
        loop {
            let t = k as f64 * dt;
            let v = v0 - decel * t;
            let mut row = [f64::NAN; CHANNEL_COUNT];
            row[Channel::Time as usize] = t;
            row[Channel::BeltSpeed as usize] = v.max(0.0);
            row[Channel::BeltDistance as usize] = v0 * t - 0.5 * decel * t * t;
            row[Channel::Slip as usize] = slip;
            row[Channel::Mu as usize] = decel / absbench_core::units::G_MPS2;
            row[Channel::MuPeak as usize] = mu_peak;
            row[Channel::SlipPeak as usize] = 0.15;
            row[Channel::NormalLoad as usize] = 3200.0;
            row[Channel::PressureDemand as usize] = 1e7;
            row[Channel::PressureCmd as usize] = if k % 100 < 50 { 3e6 } else { 5e6 };
            row[Channel::Fault as usize] = 0.0;
            row[Channel::Segment as usize] = 0.0;
            row[Channel::BeltSpeedEst as usize] = v + 0.1;
            tr.push_values(&row);
            if v < 0.05 {
                break;
            }
            k += 1;
        }
        tr
    }

    /// `tr` with Fy and Fy0 set per row from the belt speed: `fy(v)`, `fy0(v)`.
    fn with_side_force(tr: &Trace, fy: impl Fn(f64) -> f64, fy0: impl Fn(f64) -> f64) -> Trace {
        let mut out = Trace::with_capacity(tr.len());
        for k in 0..tr.len() {
            let mut row: Vec<f64> = Channel::ALL.iter().map(|&c| tr.get(c)[k]).collect();
            let v = row[Channel::BeltSpeed as usize];
            row[Channel::LateralForce as usize] = fy(v);
            row[Channel::FreeRollingLateralForce as usize] = fy0(v);
            out.push_values(&row);
        }
        out
    }

    #[test]
    fn side_force_kept_is_mean_fy_over_mean_fy0_in_the_abs_window() {
        let g = absbench_core::units::G_MPS2;
        let base = synthetic(20.0, 0.5 * g, 0.8, 0.1);
        let cfg = MetricsConfig::default();
        // Fy = −1000 N (sign does not matter) against Fy0 = −2000 N above the cut-out speed;
        // below it (outside the window) a full side force that must not count.
        let tr = with_side_force(
            &base,
            |v| if v >= 3.0 { -1000.0 } else { -2000.0 },
            |_| -2000.0,
        );
        let s = summarize(&tr, &cfg, "x", "y");
        assert!((s.side_force_kept.unwrap() - 0.5).abs() < 1e-12, "{s:?}");
        assert_eq!(s.side_force_kept_reason, None);
        let json = serde_json::to_value(&s).unwrap();
        assert!(json.get("side_force_kept_reason").is_none());
        // No slip angle: Fy0 = 0, no value and a reason.
        let straight = with_side_force(&base, |_| 0.0, |_| 0.0);
        let s = summarize(&straight, &cfg, "x", "y");
        assert_eq!(s.side_force_kept, None);
        let why = s.side_force_kept_reason.unwrap();
        assert!(why.contains("no side force to keep"), "{why}");
        // No lateral channels at all (NaN): a reason too.
        let s = summarize(&base, &cfg, "x", "y");
        assert!(s.side_force_kept_reason.unwrap().contains("no finite"));
    }

    #[test]
    fn percentile_interpolates() {
        let mut v = [4.0, 1.0, 3.0, 2.0, 5.0];
        assert_eq!(percentile(&mut v, 0.5), Some(3.0));
        assert_eq!(percentile(&mut v, 0.0), Some(1.0));
        assert!((percentile(&mut v, 0.1).unwrap() - 1.4).abs() < 1e-12);
        assert_eq!(percentile(&mut [], 0.5), None);
    }

    #[test]
    fn ideal_stop_has_unit_utilization() {
        let g = absbench_core::units::G_MPS2;
        let tr = synthetic(27.2, 0.8 * g, 0.8, 0.13);
        let s = summarize(&tr, &MetricsConfig::default(), "x", "y");
        let u = s.adhesion_utilization.unwrap();
        assert!((u - 1.0).abs() < 1e-3, "{u}");
        assert!((s.adhesion_utilization_r13h.unwrap() - 1.0).abs() < 1e-3);
        let d = s.stopping_distance_m.unwrap();
        let expected = 27.2 * 27.2 / (2.0 * 0.8 * g);
        assert!((d - expected).abs() / expected < 1e-3, "{d} vs {expected}");
        assert!(s.stopped);
        assert_eq!(s.wheel_lock_time_s, 0.0);
        let seg = &s.segments[0];
        assert!((seg.slip_p50.unwrap() - 0.13).abs() < 1e-12);
        assert!((seg.mu_utilization.unwrap() - 1.0).abs() < 1e-9);
        assert_eq!(seg.road_class, Some(RoadClass::Wet));
        assert!((s.belt_speed_estimate_rmse_mps.unwrap() - 0.1).abs() < 1e-9);
        assert_eq!(s.mu_estimate_rmse, None);
        assert_eq!(s.road_type_accuracy, None);
        // Square wave of period 0.1 s: 10 cycles per second.
        let c = s.pressure_cycles_per_s.unwrap();
        assert!((c - 10.0).abs() < 0.5, "{c}");
    }

    #[test]
    fn half_deceleration_gives_half_utilization_and_lock_counts() {
        let g = absbench_core::units::G_MPS2;
        let tr = synthetic(20.0, 0.5 * g, 1.0, 1.0);
        let s = summarize(&tr, &MetricsConfig::default(), "x", "y");
        assert!((s.adhesion_utilization.unwrap() - 0.5).abs() < 1e-3);
        // Locked from 20 m/s down to 3 m/s: (20 − 3) / (0.5 g) seconds.
        let expected = 17.0 / (0.5 * g);
        assert!(
            (s.wheel_lock_time_s - expected).abs() < 0.01,
            "{}",
            s.wheel_lock_time_s
        );
        assert!(s.wheel_locked_above_cutout);
    }

    #[test]
    fn docs_trace_md_lists_every_column_and_key() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/trace.md");
        let doc = std::fs::read_to_string(path).expect("docs/trace.md");
        for ch in Channel::ALL {
            assert!(
                doc.contains(&format!("| `{}` |", ch.name())),
                "trace.md lacks {}",
                ch.name()
            );
        }
        let g = absbench_core::units::G_MPS2;
        let s = summarize(
            &synthetic(20.0, 0.5 * g, 0.8, 0.1),
            &MetricsConfig::default(),
            "x",
            "y",
        );
        let json = serde_json::to_value(&s).unwrap();
        let seg = json["segments"][0].as_object().unwrap().keys().cloned();
        for key in json.as_object().unwrap().keys().cloned().chain(seg) {
            assert!(doc.contains(&format!("`{key}`")), "trace.md lacks {key}");
        }
    }

    #[test]
    fn road_type_on_wet_is_judged_by_the_shipped_wet_term() {
        let g = absbench_core::units::G_MPS2;
        // A wet surface (µ* 0.8) and a controller answering 0.60 and then 0.64: both wet with the
        // shipped term (centre 0.62); the stale centre 0.55 called 0.64 dry.
        let tr = synthetic(20.0, 0.5 * g, 0.8, 0.1);
        let mut rebuilt = Trace::with_capacity(tr.len());
        for k in 0..tr.len() {
            let mut row: Vec<f64> = Channel::ALL.iter().map(|&c| tr.get(c)[k]).collect();
            row[Channel::RoadType as usize] = if k % 2 == 0 { 0.60 } else { 0.64 };
            rebuilt.push_values(&row);
        }
        let s = summarize(&rebuilt, &MetricsConfig::default(), "x", "y");
        assert_eq!(s.road_type_accuracy, Some(1.0));
        assert_eq!(s.segments[0].road_class, Some(RoadClass::Wet));
        let json = serde_json::to_value(&s.segments[0]).unwrap();
        assert_eq!(json["road_class"], "wet");
    }

    #[test]
    fn lock_after_the_controllers_own_cutout_does_not_count() {
        let g = absbench_core::units::G_MPS2;
        let mut tr = synthetic(20.0, 0.5 * g, 1.0, 1.0);
        // The controller is out (abs_active = 0) and reads 1 m/s low: it cuts out at v = 4 m/s.
        let mut rebuilt = Trace::with_capacity(tr.len());
        for k in 0..tr.len() {
            let mut row: Vec<f64> = Channel::ALL.iter().map(|&c| tr.get(c)[k]).collect();
            row[Channel::AbsActive as usize] = 0.0;
            row[Channel::BeltSpeedEst as usize] = row[Channel::BeltSpeed as usize] - 1.0;
            rebuilt.push_values(&row);
        }
        tr = rebuilt;
        let s = summarize(&tr, &MetricsConfig::default(), "x", "y");
        assert!((s.wheel_lock_time_raw_s - 17.0 / (0.5 * g)).abs() < 0.01);
        assert!((s.wheel_lock_time_s - 16.0 / (0.5 * g)).abs() < 0.01);
        assert!((s.longest_lock_s - s.wheel_lock_time_s).abs() < 1e-9);
    }

    #[test]
    fn no_lock_is_positive_zero() {
        let g = absbench_core::units::G_MPS2;
        let s = summarize(
            &synthetic(20.0, 0.5 * g, 1.0, 0.1),
            &MetricsConfig::default(),
            "x",
            "y",
        );
        assert!(s.wheel_lock_time_s == 0.0 && s.wheel_lock_time_s.is_sign_positive());
        assert!(s.fault_time_s.is_sign_positive());
    }

    #[test]
    fn cycles_ignore_small_ripple() {
        let p = [0.0, 1.0, 0.9, 1.1, 0.5, 2.0, 0.0];
        assert_eq!(measures::count_cycles(p.iter().copied(), 0.3), 2);
    }
}
