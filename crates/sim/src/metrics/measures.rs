//! One function per `summary.json` key (named as the key), over a [`Run`]: the trace with its
//! brake application, standstill, ABS window and settled window found once.
//!
//! To add a measure: a field in [`super::Summary`] (or [`super::SegmentSummary`]), its function
//! here, and its line in [`super::summarize`] (or [`segment`]).

use super::{MetricsConfig, R13H_HIGH_MPS, R13H_LOW_MPS, SegmentSummary, percentile};
use crate::trace::{Channel, Trace};

/// A trace prepared for the measures (see the module docs of [`super`] for the definitions).
pub struct Run<'a> {
    cfg: &'a MetricsConfig,
    t: &'a [f64],
    v: &'a [f64],
    dist: &'a [f64],
    slip: &'a [f64],
    mu: &'a [f64],
    mu_peak: &'a [f64],
    seg: &'a [f64],
    n: usize,
    app: Option<usize>,
    stop: Option<usize>,
    /// The ABS window: samples from the application to standstill with v ≥ cut-out speed.
    window: Vec<usize>,
    /// The window without the first `settle_s` on each segment.
    settled: Vec<usize>,
    /// First sample on each segment.
    entries: Vec<Option<usize>>,
    trace: &'a Trace,
}

/// First sample with demand > 0, and the first one after it with belt speed below `stop_speed_mps`.
pub(crate) fn application_and_stop(
    trace: &Trace,
    stop_speed_mps: f64,
) -> (Option<usize>, Option<usize>) {
    let demand = trace.get(Channel::PressureDemand);
    let v = trace.get(Channel::BeltSpeed);
    let app = demand.iter().position(|&p| p > 0.0);
    let stop = app.and_then(|a| (a..v.len()).find(|&k| v[k] < stop_speed_mps));
    (app, stop)
}

impl<'a> Run<'a> {
    /// Finds the application, standstill, windows and segment entries of `trace`.
    #[must_use]
    pub fn new(trace: &'a Trace, cfg: &'a MetricsConfig) -> Run<'a> {
        let t = trace.get(Channel::Time);
        let v = trace.get(Channel::BeltSpeed);
        let seg = trace.get(Channel::Segment);
        let n = trace.len();
        let (app, stop) = application_and_stop(trace, cfg.stop_speed_mps);
        let end = stop.unwrap_or(n);
        let window: Vec<usize> = match app {
            Some(a) => (a..end).filter(|&k| v[k] >= cfg.cutout_speed_mps).collect(),
            None => Vec::new(),
        };
        let n_seg = seg
            .iter()
            .map(|&s| s as usize + 1)
            .max()
            .unwrap_or(0)
            .max(cfg.segments.len());
        let mut entries: Vec<Option<usize>> = vec![None; n_seg];
        for (k, &s) in seg.iter().enumerate() {
            let e = &mut entries[s as usize];
            if e.is_none() {
                *e = Some(k);
            }
        }
        let mut run = Run {
            cfg,
            t,
            v,
            dist: trace.get(Channel::BeltDistance),
            slip: trace.get(Channel::Slip),
            mu: trace.get(Channel::Mu),
            mu_peak: trace.get(Channel::MuPeak),
            seg,
            n,
            app,
            stop,
            window,
            settled: Vec::new(),
            entries,
            trace,
        };
        run.settled = run
            .window
            .iter()
            .copied()
            .filter(|&k| run.is_settled(k))
            .collect();
        run
    }

    /// The sample interval at `k` (to the next sample; the previous one for the last).
    fn interval(&self, k: usize) -> f64 {
        let t = self.t;
        if k + 1 < self.n {
            t[k + 1] - t[k]
        } else if k > 0 {
            t[k] - t[k - 1]
        } else {
            0.0
        }
    }

    /// Total time of the samples `k` in `0..n` for which `pred(k)`.
    fn time_where(&self, pred: impl Fn(usize) -> bool) -> f64 {
        (0..self.n)
            .filter(|&k| pred(k))
            .map(|k| self.interval(k))
            .fold(0.0, |a, b| a + b)
    }

    fn entered(&self, segment: usize) -> Option<usize> {
        self.entries.get(segment).copied().flatten()
    }

    /// Whether sample `k` is at least `settle_s` after its segment's entry (and the application).
    fn is_settled(&self, k: usize) -> bool {
        let t = self.t;
        let start = self.entered(self.seg[k] as usize).map_or(0.0, |e| t[e]);
        let start = start.max(self.app.map_or(0.0, |a| t[a]));
        t[k] >= start + self.cfg.settle_s
    }

    fn locked(&self, k: usize) -> bool {
        self.slip[k] > self.cfg.lock_slip && self.v[k] > self.cfg.lock_min_speed_mps
    }

    /// The controller decides its cut-out on its own estimate v̂: a wheel it has handed back to
    /// the driver because v̂ fell below the cut-out speed is not an ABS lock.
    fn cut_out(&self, k: usize) -> bool {
        self.trace.get(Channel::AbsActive)[k] == 0.0
            && self.trace.get(Channel::BeltSpeedEst)[k] < self.cfg.cutout_speed_mps
    }

    fn abs_lock(&self, k: usize) -> bool {
        self.locked(k) && !self.cut_out(k)
    }

    /// Whether the road-type output at `k` is in the true class (`None` without a road type).
    fn road_ok(&self, k: usize) -> Option<bool> {
        let road = self.trace.get(Channel::RoadType)[k];
        let classes = &self.cfg.road_classes;
        road.is_finite()
            .then(|| classes.of_road_type(road) == classes.of_peak_mu(self.mu_peak[k]))
    }

    /// Share of the samples `idx` with the right road class.
    fn accuracy(&self, idx: impl Iterator<Item = usize>) -> Option<f64> {
        let (ok, total) = idx
            .filter_map(|k| self.road_ok(k))
            .fold((0usize, 0usize), |(o, t), b| (o + usize::from(b), t + 1));
        (total > 0).then(|| ok as f64 / total as f64)
    }

    /// ε over the window samples with `pred(k)`: achieved over ideal velocity drop.
    fn utilization(&self, pred: impl Fn(usize) -> bool) -> Option<f64> {
        let (t, v) = (self.t, self.v);
        let load = self.trace.get(Channel::NormalLoad);
        let ratio = self.cfg.drum_radius_m * self.cfg.drum_radius_m / self.cfg.belt_inertia_kg_m2;
        let (mut num, mut den) = (0.0, 0.0);
        for &k in &self.window {
            if k + 1 < self.n && pred(k) {
                num += v[k] - v[k + 1];
                den += self.mu_peak[k] * load[k] * ratio * (t[k + 1] - t[k]);
            }
        }
        (den > 0.0 && num.is_finite()).then(|| num / den)
    }

    /// Side force kept over the ABS window: mean |Fy| / mean |Fy0| over the window rows where
    /// both are finite, or why there is none.
    fn side_force(&self) -> Result<f64, String> {
        if self.window.is_empty() {
            return Err("no ABS window (no braking above the cut-out speed)".to_owned());
        }
        let fy = self.trace.get(Channel::LateralForce);
        let fy0 = self.trace.get(Channel::FreeRollingLateralForce);
        let (mut kept, mut free, mut n) = (0.0, 0.0, 0usize);
        for &k in &self.window {
            if fy[k].is_finite() && fy0[k].is_finite() {
                kept += fy[k].abs();
                free += fy0[k].abs();
                n += 1;
            }
        }
        if n == 0 {
            return Err("no finite lateral force in the ABS window".to_owned());
        }
        let (kept, free) = (kept / n as f64, free / n as f64);
        if free < self.cfg.min_side_force_n {
            return Err(format!(
                "no side force to keep: the free-rolling side force |Fy0| averages {} N over the \
                 ABS window (below {} N; no slip angle)",
                crate::fmt_num((free * 1e3).round() / 1e3),
                crate::fmt_num(self.cfg.min_side_force_n)
            ));
        }
        Ok(kept / free)
    }

    /// RMS of `a − b` over the window samples where it is finite.
    fn window_rmse(&self, a: Channel, b: &[f64]) -> Option<f64> {
        let a = self.trace.get(a);
        let (mut sum, mut n) = (0.0, 0usize);
        for &k in &self.window {
            let d = a[k] - b[k];
            if d.is_finite() {
                sum += d * d;
                n += 1;
            }
        }
        (n > 0).then(|| (sum / n as f64).sqrt())
    }
}

fn mean(values: impl Iterator<Item = f64>) -> Option<f64> {
    let (s, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    (n > 0).then(|| s / n as f64)
}

/// Counts local maxima of `p` followed by a fall of at least `hysteresis`.
pub(crate) fn count_cycles(p: impl Iterator<Item = f64>, hysteresis: f64) -> usize {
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

/// Belt speed at the first sample, m/s.
#[must_use]
pub fn initial_speed_mps(r: &Run) -> f64 {
    r.v.first().copied().unwrap_or(f64::NAN)
}

/// Belt speed at the last sample, m/s.
#[must_use]
pub fn final_speed_mps(r: &Run) -> f64 {
    r.v.last().copied().unwrap_or(f64::NAN)
}

/// Time of the last sample, s.
#[must_use]
pub fn simulated_time_s(r: &Run) -> f64 {
    r.t.last().copied().unwrap_or(0.0)
}

/// Whether standstill was reached.
#[must_use]
pub fn stopped(r: &Run) -> bool {
    r.stop.is_some()
}

/// First time the demand is > 0, s.
#[must_use]
pub fn brake_application_s(r: &Run) -> Option<f64> {
    r.app.map(|a| r.t[a])
}

/// Belt travel from application to standstill, m.
#[must_use]
pub fn stopping_distance_m(r: &Run) -> Option<f64> {
    Some(r.dist[r.stop?] - r.dist[r.app?])
}

/// Time from application to standstill, s.
#[must_use]
pub fn stopping_time_s(r: &Run) -> Option<f64> {
    Some(r.t[r.stop?] - r.t[r.app?])
}

/// Mean belt deceleration from the first to the last window sample, m/s².
#[must_use]
pub fn mean_deceleration_mps2(r: &Run) -> Option<f64> {
    match (r.window.first(), r.window.last()) {
        (Some(&a), Some(&b)) if b > a && r.t[b] > r.t[a] => {
            Some((r.v[a] - r.v[b]) / (r.t[b] - r.t[a]))
        }
        _ => None,
    }
}

/// Length of the ABS window, s.
#[must_use]
pub fn abs_window_s(r: &Run) -> f64 {
    r.window
        .iter()
        .map(|&k| r.interval(k))
        .fold(0.0, |a, b| a + b)
}

/// ε over the ABS window.
#[must_use]
pub fn adhesion_utilization(r: &Run) -> Option<f64> {
    r.utilization(|_| true)
}

/// ε over the R13-H window (12.5 ≥ v ≥ 4.17 m/s).
#[must_use]
pub fn adhesion_utilization_r13h(r: &Run) -> Option<f64> {
    r.utilization(|k| r.v[k] <= R13H_HIGH_MPS && r.v[k] >= R13H_LOW_MPS)
}

/// Locked-wheel time while ABS is in charge, s.
#[must_use]
pub fn wheel_lock_time_s(r: &Run) -> f64 {
    r.time_where(|k| r.abs_lock(k))
}

/// Locked-wheel time, also after the controller's own cut-out, s.
#[must_use]
pub fn wheel_lock_time_raw_s(r: &Run) -> f64 {
    r.time_where(|k| r.locked(k))
}

/// The longest continuous episode counted in [`wheel_lock_time_s`], s.
#[must_use]
pub fn longest_lock_s(r: &Run) -> f64 {
    let mut longest: f64 = 0.0;
    let mut episode = 0.0;
    for k in 0..r.n {
        if r.abs_lock(k) {
            episode += r.interval(k);
            longest = longest.max(episode);
        } else {
            episode = 0.0;
        }
    }
    longest
}

/// Whether the wheel locked while ABS was in charge.
#[must_use]
pub fn wheel_locked_above_cutout(r: &Run) -> bool {
    wheel_lock_time_s(r) > 0.0
}

/// Largest slip in the settled window.
#[must_use]
pub fn max_slip_above_cutout(r: &Run) -> Option<f64> {
    r.settled
        .iter()
        .map(|&k| r.slip[k])
        .filter(|s| s.is_finite())
        .reduce(f64::max)
}

/// RMS of v̂ − v over the window, m/s.
#[must_use]
pub fn belt_speed_estimate_rmse_mps(r: &Run) -> Option<f64> {
    r.window_rmse(Channel::BeltSpeedEst, r.v)
}

/// RMS of µ̂ − µ over the window.
#[must_use]
pub fn mu_estimate_rmse(r: &Run) -> Option<f64> {
    r.window_rmse(Channel::MuEst, r.mu)
}

/// Share of window samples with the right road class.
#[must_use]
pub fn road_type_accuracy(r: &Run) -> Option<f64> {
    r.accuracy(r.window.iter().copied())
}

/// Command pressure cycles per second of the window, 1/s.
#[must_use]
pub fn pressure_cycles_per_s(r: &Run) -> Option<f64> {
    let cmd = r.trace.get(Channel::PressureCmd);
    let cycles = count_cycles(r.window.iter().map(|&k| cmd[k]), r.cfg.cycle_hysteresis_pa);
    let window_s = abs_window_s(r);
    (window_s > 0.0).then(|| cycles as f64 / window_s)
}

/// Side force kept while ABS works: mean |Fy| over mean |Fy0| (the free-rolling lateral force
/// at the same slip angle, camber, load and surface) over the ABS window's rows; `None` when
/// there is no side force to keep (|Fy0| ≈ 0: no slip angle) or no window.
#[must_use]
pub fn side_force_kept(r: &Run) -> Option<f64> {
    r.side_force().ok()
}

/// Why [`side_force_kept`] is `None` (`None` when it has a value).
#[must_use]
pub fn side_force_kept_reason(r: &Run) -> Option<String> {
    r.side_force().err()
}

/// Time with a non-zero controller fault flag, s.
#[must_use]
pub fn fault_time_s(r: &Run) -> f64 {
    let fault = r.trace.get(Channel::Fault);
    r.time_where(|k| fault[k] != 0.0)
}

/// The statistics of every segment named in the config.
#[must_use]
pub fn segments(r: &Run) -> Vec<SegmentSummary> {
    (0..r.cfg.segments.len()).map(|i| segment(r, i)).collect()
}

/// The statistics of segment `i` (see the module docs of [`super`]).
#[must_use]
pub fn segment(r: &Run, i: usize) -> SegmentSummary {
    let entry = r.entered(i);
    let idx: Vec<usize> = r
        .settled
        .iter()
        .copied()
        .filter(|&k| r.seg[k] as usize == i)
        .collect();
    let mut slips: Vec<f64> = idx.iter().map(|&k| r.slip[k]).collect();
    let peak_mu = mean(idx.iter().map(|&k| r.mu_peak[k]));
    let mu_used = mean(idx.iter().map(|&k| r.mu[k]));
    let slip_peak = r.trace.get(Channel::SlipPeak);
    SegmentSummary {
        index: i,
        road: r.cfg.segments[i].clone(),
        road_class: peak_mu
            .or_else(|| entry.map(|e| r.mu_peak[e]))
            .map(|m| r.cfg.road_classes.of_peak_mu(m)),
        from_s: entry.map(|e| r.t[e]),
        from_m: entry.map(|e| r.dist[e]),
        peak_mu,
        peak_slip: mean(idx.iter().map(|&k| slip_peak[k])),
        samples: idx.len(),
        slip_p10: percentile(&mut slips, 0.10),
        slip_p50: percentile(&mut slips, 0.50),
        slip_p90: percentile(&mut slips, 0.90),
        mu_utilization: match (mu_used, peak_mu) {
            (Some(u), Some(p)) if p > 0.0 => Some(u / p),
            _ => None,
        },
        road_type_accuracy: r.accuracy(idx.iter().copied()),
    }
}
