//! The timing report: wake-up jitter per control step (actual wake − deadline), deadline misses,
//! overruns, sensor-to-command latency, and the link's frame counts.

use absbench_link::LinkStats;
use serde::Serialize;

use crate::Mode;
use crate::control::Measured;

/// What `summary.json`'s `timing` holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Timing {
    /// `real-time` or `lockstep`.
    pub mode: &'static str,
    /// Control period, s.
    pub control_period_s: f64,
    /// Control steps run.
    pub control_steps: u64,
    /// Median wake-up jitter, µs (real time only).
    pub wakeup_jitter_p50_us: Option<f64>,
    /// 99th percentile of the wake-up jitter, µs.
    pub wakeup_jitter_p99_us: Option<f64>,
    /// Largest wake-up jitter, µs.
    pub wakeup_jitter_max_us: Option<f64>,
    /// Control steps whose command left more than half a period after its deadline.
    pub deadline_misses: u64,
    /// Control steps that ended after the next deadline.
    pub overruns: u64,
    /// Control steps without a new sensor frame (the held command was sent again).
    pub stale_steps: u64,
    /// Median sensor-to-command latency, µs: from the bench's sending of the frame to the
    /// command's sending, less the shortest transit seen (real time only).
    pub latency_p50_us: Option<f64>,
    /// 99th percentile of that latency, µs.
    pub latency_p99_us: Option<f64>,
    /// Largest latency, µs.
    pub latency_max_us: Option<f64>,
    /// Sensor frames received.
    pub frames_received: u64,
    /// Sensor frames lost (gaps in the sequence).
    pub frames_lost: u64,
    /// Sensor frames that came after a newer one.
    pub frames_late: u64,
    /// Sensor frames received twice.
    pub frames_duplicated: u64,
    /// Datagrams of a wrong version, length or kind, or garbage.
    pub datagrams_malformed: u64,
    /// Commands sent.
    pub commands_sent: u64,
}

/// The value at quantile `q` (nearest rank) of sorted `v`.
#[must_use]
pub fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let rank = (q * sorted.len() as f64).ceil() as usize;
    Some(sorted[rank.clamp(1, sorted.len()) - 1])
}

fn stats(mut v: Vec<f64>) -> (Option<f64>, Option<f64>, Option<f64>) {
    v.sort_by(f64::total_cmp);
    (quantile(&v, 0.5), quantile(&v, 0.99), v.last().copied())
}

impl Timing {
    pub(crate) fn from_measured(
        m: &Measured,
        control_period_s: f64,
        mode: Mode,
        link: &LinkStats,
    ) -> Timing {
        let realtime = mode == Mode::RealTime;
        let (j50, j99, jmax) = if realtime {
            stats(m.jitter_ns.iter().map(|&j| j as f64 * 1e-3).collect())
        } else {
            (None, None, None)
        };
        let (l50, l99, lmax) = match (realtime, m.min_offset_ns) {
            (true, Some(off)) => stats(
                m.raw_latency_ns
                    .iter()
                    .map(|&l| (l - off) as f64 * 1e-3)
                    .collect(),
            ),
            _ => (None, None, None),
        };
        Timing {
            mode: if realtime { "real-time" } else { "lockstep" },
            control_period_s,
            control_steps: m.steps,
            wakeup_jitter_p50_us: j50,
            wakeup_jitter_p99_us: j99,
            wakeup_jitter_max_us: jmax,
            deadline_misses: m.deadline_misses,
            overruns: m.overruns,
            stale_steps: m.stale_steps,
            latency_p50_us: l50,
            latency_p99_us: l99,
            latency_max_us: lmax,
            frames_received: link.frames_received,
            frames_lost: link.frames_lost,
            frames_late: link.frames_late,
            frames_duplicated: link.frames_duplicated,
            datagrams_malformed: link.datagrams_malformed,
            commands_sent: link.commands_sent,
        }
    }

    /// The report as a few lines for the terminal.
    #[must_use]
    pub fn text(&self) -> String {
        let us = |v: Option<f64>| v.map_or_else(|| "-".to_owned(), |x| format!("{x:.0}"));
        format!(
            "timing ({}): control period {} ms, {} steps; wake-up jitter p50 {} µs, p99 {} µs, max {} µs; \
             deadline misses {}, overruns {}; sensor-to-command latency p99 {} µs\n\
             frames: received {}, lost {}, late {}, duplicated {}, malformed {}; commands sent {}\n",
            self.mode,
            self.control_period_s * 1e3,
            self.control_steps,
            us(self.wakeup_jitter_p50_us),
            us(self.wakeup_jitter_p99_us),
            us(self.wakeup_jitter_max_us),
            self.deadline_misses,
            self.overruns,
            us(self.latency_p99_us),
            self.frames_received,
            self.frames_lost,
            self.frames_late,
            self.frames_duplicated,
            self.datagrams_malformed,
            self.commands_sent
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_quantiles() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(quantile(&v, 0.5), Some(50.0));
        assert_eq!(quantile(&v, 0.99), Some(99.0));
        assert_eq!(quantile(&v, 1.0), Some(100.0));
        assert_eq!(quantile(&[], 0.5), None);
    }
}
