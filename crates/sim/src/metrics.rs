//! Measures of braking quality computed from a [`Trace`] (MODEL.md §6), written as `summary.json`.
//!
//! # Definitions
//!
//! - **Brake application**: the first sample whose driver demand is > 0.
//! - **Standstill**: the first sample whose true belt speed is below the stop speed (default 0.1 m/s).
//! - **ABS window**: the samples from brake application on whose belt speed is at or above the
//!   controller's cut-out speed (default 3 m/s). Below it every controller hands the driver's demand back,
//!   as production ABS does, so the window is the same for every controller.
//! - **Adhesion utilisation** ε (MODEL.md §6, UN ECE R13-H Annex 6) = achieved velocity drop / ideal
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
//!   the true surface. Output classes: nearest centre of the road block's output terms (ice 0.35,
//!   snow 0.45, wet 0.55, dry 0.70: boundaries 0.40, 0.50, 0.625). True class from µ*: the crossing
//!   points of the adhesion input terms (ice < 0.11 ≤ snow < 0.396 ≤ wet < 0.925 ≤ dry).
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
//!
//! Each `segments` entry: `index`, `road` (preset or label), `road_class` (ice, snow, wet, dry: from µ*),
//! `from_s` (time the wheel entered it, null if never), `from_m` (belt distance then), `peak_mu` and
//! `peak_slip` (mean µ* and s* on it), `samples` (count used), `slip_p10`, `slip_p50`, `slip_p90`,
//! `mu_utilization` (mean µ used / mean µ*) and `road_type_accuracy` on that segment; the statistics are
//! null when the segment has no window samples.

use serde::Serialize;

use crate::trace::{Channel, Trace};

/// Road classes of the road-type block's output (MODEL.md Table III).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum RoadClass {
    /// µ* < 0.11.
    Ice,
    /// 0.11 ≤ µ* < 0.396.
    Snow,
    /// 0.396 ≤ µ* < 0.925.
    Wet,
    /// µ* ≥ 0.925.
    Dry,
}

impl RoadClass {
    /// The class a surface of peak friction `peak_mu` belongs to (crossings of the adhesion terms).
    #[must_use]
    pub fn of_peak_mu(peak_mu: f64) -> RoadClass {
        if peak_mu < 0.11 {
            RoadClass::Ice
        } else if peak_mu < 0.396 {
            RoadClass::Snow
        } else if peak_mu < 0.925 {
            RoadClass::Wet
        } else {
            RoadClass::Dry
        }
    }

    /// The class of a road-type block output (nearest output-term centre).
    #[must_use]
    pub fn of_road_type(road_type: f64) -> RoadClass {
        if road_type < 0.40 {
            RoadClass::Ice
        } else if road_type < 0.50 {
            RoadClass::Snow
        } else if road_type < 0.625 {
            RoadClass::Wet
        } else {
            RoadClass::Dry
        }
    }

    /// Lowercase name.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            RoadClass::Ice => "ice",
            RoadClass::Snow => "snow",
            RoadClass::Wet => "wet",
            RoadClass::Dry => "dry",
        }
    }
}

/// What the metrics need to know beyond the trace.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricsConfig {
    /// Standstill threshold, m/s (default 0.1).
    pub stop_speed_mps: f64,
    /// Controller cut-out speed: the lower end of the ABS window, m/s (default 3).
    pub cutout_speed_mps: f64,
    /// Slip above which the wheel counts as locked (default 0.5).
    pub lock_slip: f64,
    /// Speed above which a locked wheel counts, m/s (default 3).
    pub lock_min_speed_mps: f64,
    /// Time skipped after entering a segment for its statistics, s (default 0.3).
    pub settle_s: f64,
    /// Hysteresis for counting pressure cycles, Pa (default 2 bar).
    pub cycle_hysteresis_pa: f64,
    /// Drum radius RT, m (for the ideal deceleration µ*·Fz·RT²/IB).
    pub drum_radius_m: f64,
    /// Belt + drum inertia IB, kg·m².
    pub belt_inertia_kg_m2: f64,
    /// One entry per surface segment of the scenario, in order.
    pub segments: Vec<String>,
}

impl Default for MetricsConfig {
    fn default() -> Self {
        let drum_radius_m = 0.25;
        Self {
            stop_speed_mps: 0.1,
            cutout_speed_mps: 3.0,
            lock_slip: 0.5,
            lock_min_speed_mps: 3.0,
            settle_s: 0.3,
            cycle_hysteresis_pa: 2.0e5,
            drum_radius_m,
            belt_inertia_kg_m2: 3200.0 / absbench_core::units::G_MPS2
                * drum_radius_m
                * drum_radius_m,
            segments: vec!["surface".to_owned()],
        }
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

fn rmse(a: &[f64], b: &[f64], idx: &[usize]) -> Option<f64> {
    let mut sum = 0.0;
    let mut n = 0usize;
    for &k in idx {
        let d = a[k] - b[k];
        if d.is_finite() {
            sum += d * d;
            n += 1;
        }
    }
    (n > 0).then(|| (sum / n as f64).sqrt())
}

fn mean(values: impl Iterator<Item = f64>) -> Option<f64> {
    let (s, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    (n > 0).then(|| s / n as f64)
}

/// The stopping distance from brake application to standstill, m; `None` if standstill is not reached.
#[must_use]
pub fn stopping_distance_m(trace: &Trace, stop_speed_mps: f64) -> Option<f64> {
    let (app, stop) = application_and_stop(trace, stop_speed_mps);
    let d = trace.get(Channel::BeltDistance);
    Some(d[stop?] - d[app?])
}

/// The stopping time from brake application to standstill, s; `None` if standstill is not reached.
#[must_use]
pub fn stopping_time_s(trace: &Trace, stop_speed_mps: f64) -> Option<f64> {
    let (app, stop) = application_and_stop(trace, stop_speed_mps);
    let t = trace.get(Channel::Time);
    Some(t[stop?] - t[app?])
}

fn application_and_stop(trace: &Trace, stop_speed_mps: f64) -> (Option<usize>, Option<usize>) {
    let demand = trace.get(Channel::PressureDemand);
    let v = trace.get(Channel::BeltSpeed);
    let app = demand.iter().position(|&p| p > 0.0);
    let stop = app.and_then(|a| (a..v.len()).find(|&k| v[k] < stop_speed_mps));
    (app, stop)
}

/// Counts local maxima of `p` followed by a fall of at least `hysteresis`.
fn count_cycles(p: impl Iterator<Item = f64>, hysteresis: f64) -> usize {
    let mut rising = true;
    let mut extreme = f64::NAN;
    let mut count = 0;
    for x in p.filter(|x| x.is_finite()) {
        if extreme.is_nan() {
            extreme = x;
            continue;
        }
        if rising {
            if x > extreme {
                extreme = x;
            } else if x < extreme - hysteresis {
                count += 1;
                rising = false;
                extreme = x;
            }
        } else if x < extreme {
            extreme = x;
        } else if x > extreme + hysteresis {
            rising = true;
            extreme = x;
        }
    }
    count
}

/// Computes every metric of one run.
#[must_use]
pub fn summarize(
    trace: &Trace,
    config: &MetricsConfig,
    scenario: &str,
    controller: &str,
) -> Summary {
    let t = trace.get(Channel::Time);
    let v = trace.get(Channel::BeltSpeed);
    let dist = trace.get(Channel::BeltDistance);
    let slip = trace.get(Channel::Slip);
    let mu = trace.get(Channel::Mu);
    let mu_peak = trace.get(Channel::MuPeak);
    let slip_peak = trace.get(Channel::SlipPeak);
    let load = trace.get(Channel::NormalLoad);
    let road = trace.get(Channel::RoadType);
    let seg = trace.get(Channel::Segment);
    let n = trace.len();
    let interval = |k: usize| -> f64 {
        if k + 1 < n {
            t[k + 1] - t[k]
        } else if k > 0 {
            t[k] - t[k - 1]
        } else {
            0.0
        }
    };

    let (app, stop) = application_and_stop(trace, config.stop_speed_mps);
    let end = stop.unwrap_or(n);
    let window: Vec<usize> = match app {
        Some(a) => (a..end)
            .filter(|&k| v[k] >= config.cutout_speed_mps)
            .collect(),
        None => Vec::new(),
    };
    let window_s: f64 = window.iter().map(|&k| interval(k)).fold(0.0, |a, b| a + b);

    let ratio_k = config.drum_radius_m * config.drum_radius_m / config.belt_inertia_kg_m2;
    let utilization = |pred: &dyn Fn(usize) -> bool| -> Option<f64> {
        let (mut num, mut den) = (0.0, 0.0);
        for &k in &window {
            if k + 1 < n && pred(k) {
                num += v[k] - v[k + 1];
                den += mu_peak[k] * load[k] * ratio_k * (t[k + 1] - t[k]);
            }
        }
        (den > 0.0 && num.is_finite()).then(|| num / den)
    };
    let adhesion_utilization = utilization(&|_| true);
    let adhesion_utilization_r13h = utilization(&|k| v[k] <= 12.5 && v[k] >= 4.17);
    let mean_deceleration_mps2 = match (window.first(), window.last()) {
        (Some(&a), Some(&b)) if b > a && t[b] > t[a] => Some((v[a] - v[b]) / (t[b] - t[a])),
        _ => None,
    };

    let abs_active = trace.get(Channel::AbsActive);
    let v_est = trace.get(Channel::BeltSpeedEst);
    let locked = |k: usize| slip[k] > config.lock_slip && v[k] > config.lock_min_speed_mps;
    // The controller decides its cut-out on its own estimate v̂: a wheel it has handed back to the
    // driver because v̂ fell below the cut-out speed is not an ABS lock.
    let cut_out = |k: usize| abs_active[k] == 0.0 && v_est[k] < config.cutout_speed_mps;
    let wheel_lock_time_raw_s: f64 = (0..n)
        .filter(|&k| locked(k))
        .map(interval)
        .fold(0.0, |a, b| a + b);
    let wheel_lock_time_s: f64 = (0..n)
        .filter(|&k| locked(k) && !cut_out(k))
        .map(interval)
        .fold(0.0, |a, b| a + b);
    let mut longest_lock_s: f64 = 0.0;
    let mut episode_s = 0.0;
    for k in 0..n {
        if locked(k) && !cut_out(k) {
            episode_s += interval(k);
            longest_lock_s = longest_lock_s.max(episode_s);
        } else {
            episode_s = 0.0;
        }
    }

    // Entry sample of each segment: the first sample on it.
    let n_seg = seg
        .iter()
        .map(|&s| s as usize + 1)
        .max()
        .unwrap_or(0)
        .max(config.segments.len());
    let mut entries: Vec<Option<usize>> = vec![None; n_seg];
    for (k, &s) in seg.iter().enumerate() {
        let e = &mut entries[s as usize];
        if e.is_none() {
            *e = Some(k);
        }
    }
    let entered = |i: usize| entries.get(i).copied().flatten();
    let app_t = app.map(|a| t[a]);
    let settled = |k: usize| -> bool {
        let s = seg[k] as usize;
        let start = entered(s).map(|e| t[e]).unwrap_or(0.0);
        let start = start.max(app_t.unwrap_or(0.0));
        t[k] >= start + config.settle_s
    };
    let settled_window: Vec<usize> = window.iter().copied().filter(|&k| settled(k)).collect();
    let max_slip_above_cutout = settled_window
        .iter()
        .map(|&k| slip[k])
        .filter(|s| s.is_finite())
        .reduce(f64::max);

    let road_ok = |k: usize| -> Option<bool> {
        road[k]
            .is_finite()
            .then(|| RoadClass::of_road_type(road[k]) == RoadClass::of_peak_mu(mu_peak[k]))
    };
    let accuracy = |idx: &mut dyn Iterator<Item = usize>| -> Option<f64> {
        let (ok, total) = idx
            .filter_map(road_ok)
            .fold((0usize, 0usize), |(o, t), b| (o + usize::from(b), t + 1));
        (total > 0).then(|| ok as f64 / total as f64)
    };

    let segments = config
        .segments
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let entry = entered(i);
            let idx: Vec<usize> = settled_window
                .iter()
                .copied()
                .filter(|&k| seg[k] as usize == i)
                .collect();
            let mut s: Vec<f64> = idx.iter().map(|&k| slip[k]).collect();
            let peak_mu = mean(idx.iter().map(|&k| mu_peak[k]));
            let mu_used = mean(idx.iter().map(|&k| mu[k]));
            SegmentSummary {
                index: i,
                road: name.clone(),
                road_class: peak_mu
                    .or_else(|| entry.map(|e| mu_peak[e]))
                    .map(RoadClass::of_peak_mu),
                from_s: entry.map(|e| t[e]),
                from_m: entry.map(|e| dist[e]),
                peak_mu,
                peak_slip: mean(idx.iter().map(|&k| slip_peak[k])),
                samples: idx.len(),
                slip_p10: percentile(&mut s, 0.10),
                slip_p50: percentile(&mut s, 0.50),
                slip_p90: percentile(&mut s, 0.90),
                mu_utilization: match (mu_used, peak_mu) {
                    (Some(u), Some(p)) if p > 0.0 => Some(u / p),
                    _ => None,
                },
                road_type_accuracy: accuracy(&mut idx.iter().copied()),
            }
        })
        .collect();

    let cmd = trace.get(Channel::PressureCmd);
    let cycles = count_cycles(window.iter().map(|&k| cmd[k]), config.cycle_hysteresis_pa);
    let fault = trace.get(Channel::Fault);

    Summary {
        scenario: scenario.to_owned(),
        controller: controller.to_owned(),
        initial_speed_mps: v.first().copied().unwrap_or(f64::NAN),
        final_speed_mps: v.last().copied().unwrap_or(f64::NAN),
        simulated_time_s: t.last().copied().unwrap_or(0.0),
        stopped: stop.is_some(),
        brake_application_s: app_t,
        stopping_distance_m: match (app, stop) {
            (Some(a), Some(s)) => Some(dist[s] - dist[a]),
            _ => None,
        },
        stopping_time_s: match (app, stop) {
            (Some(a), Some(s)) => Some(t[s] - t[a]),
            _ => None,
        },
        mean_deceleration_mps2,
        abs_window_s: window_s,
        adhesion_utilization,
        adhesion_utilization_r13h,
        wheel_lock_time_s,
        wheel_lock_time_raw_s,
        longest_lock_s,
        wheel_locked_above_cutout: wheel_lock_time_s > 0.0,
        max_slip_above_cutout,
        segments,
        belt_speed_estimate_rmse_mps: rmse(trace.get(Channel::BeltSpeedEst), v, &window),
        mu_estimate_rmse: rmse(trace.get(Channel::MuEst), mu, &window),
        road_type_accuracy: accuracy(&mut window.iter().copied()),
        pressure_cycles_per_s: (window_s > 0.0).then(|| cycles as f64 / window_s),
        fault_time_s: (0..n)
            .filter(|&k| fault[k] != 0.0)
            .map(interval)
            .fold(0.0, |a, b| a + b),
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
    fn classes_follow_the_term_crossings() {
        assert_eq!(RoadClass::of_peak_mu(0.05), RoadClass::Ice);
        assert_eq!(RoadClass::of_peak_mu(0.19), RoadClass::Snow);
        assert_eq!(RoadClass::of_peak_mu(0.80), RoadClass::Wet);
        assert_eq!(RoadClass::of_peak_mu(1.17), RoadClass::Dry);
        assert_eq!(RoadClass::of_road_type(0.35), RoadClass::Ice);
        assert_eq!(RoadClass::of_road_type(0.45), RoadClass::Snow);
        assert_eq!(RoadClass::of_road_type(0.55), RoadClass::Wet);
        assert_eq!(RoadClass::of_road_type(0.70), RoadClass::Dry);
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
        assert_eq!(count_cycles(p.iter().copied(), 0.3), 2);
    }
}
