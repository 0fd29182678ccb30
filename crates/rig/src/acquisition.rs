//! Acquisition: the control thread pushes one row per sensor frame (1 kHz) into a lock-free
//! single-producer ring; this non-real-time thread drains it, keeps every row in memory (the
//! same [`Trace`] as `absbench run`, plus the rig's own channels) and streams both to their sinks
//! (files) in chunks while the test goes.

use std::sync::atomic::Ordering;

use absbench_core::{BrakeCommand, Measurement, Signals};
use absbench_sim::runner::CHUNK_ROWS;
use absbench_sim::trace::TrueRow;
use absbench_sim::{Trace, TraceSink};

use crate::fault::{Fault, FaultKind};
use crate::shared::Shared;

/// The rig's own channels, in column order (`rig.csv`).
pub const RIG_CHANNELS: [&str; RIG_N] = [
    "t_s",
    "frame_seq",
    "frame_tick",
    "bench_status",
    "frames_lost",
    "wake_jitter_us",
    "latency_raw_us",
    "valve_voltage_v",
    "camber_cmd_rad",
    "slip_angle_cmd_rad",
    "normal_load_cmd_n",
    "lateral_position_cmd_m",
    "camber_rad",
    "slip_angle_rad",
    "normal_load_meas_n",
    "lateral_position_m",
    "fault",
    "fail_safe",
];

/// Number of rig channels.
pub const RIG_N: usize = 18;

/// Indices into a rig row.
pub(crate) mod col {
    pub const T: usize = 0;
    pub const SEQ: usize = 1;
    pub const TICK: usize = 2;
    pub const STATUS: usize = 3;
    pub const LOST: usize = 4;
    pub const JITTER: usize = 5;
    pub const LATENCY: usize = 6;
    pub const VOLTAGE: usize = 7;
    pub const SETPOINTS: usize = 8;
    pub const POSITIONS: usize = 12;
    pub const FAULT: usize = 16;
    pub const FAIL_SAFE: usize = 17;
}

/// One acquired row: the trace's row and the rig's.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Row {
    pub true_row: TrueRow,
    pub meas: Measurement,
    pub demand_pa: f64,
    pub cmd: BrakeCommand,
    pub signals: Signals,
    pub rig: [f64; RIG_N],
}

/// The rig's channels, in memory: one column per [`RIG_CHANNELS`] entry.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RigTrace {
    columns: Vec<Vec<f64>>,
}

impl RigTrace {
    fn with_capacity(rows: usize) -> Self {
        Self {
            columns: (0..RIG_N).map(|_| Vec::with_capacity(rows)).collect(),
        }
    }

    fn push(&mut self, row: &[f64; RIG_N]) {
        for (c, v) in self.columns.iter_mut().zip(row) {
            c.push(*v);
        }
    }

    /// Number of rows.
    #[must_use]
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// Whether there is no row.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// One channel by its name in [`RIG_CHANNELS`].
    #[must_use]
    pub fn get(&self, name: &str) -> Option<&[f64]> {
        let i = RIG_CHANNELS.iter().position(|n| *n == name)?;
        self.columns.get(i).map(Vec::as_slice)
    }

    fn columns_range(&self, rows: std::ops::Range<usize>) -> Vec<&[f64]> {
        self.columns.iter().map(|c| &c[rows.clone()]).collect()
    }
}

/// What the acquisition kept.
pub(crate) struct Acquired {
    pub trace: Trace,
    pub rig: RigTrace,
    /// The first write error of a sink (the rows stay in memory).
    pub sink_error: Option<String>,
}

/// Drains `ring` until the test is done and the ring is empty.
pub(crate) fn run(
    shared: &Shared,
    mut ring: rtrb::Consumer<Row>,
    max_rows: usize,
    trace_sink: &mut dyn TraceSink,
    rig_sink: &mut dyn TraceSink,
    hand_every: Option<std::time::Duration>,
) -> Acquired {
    let mut out = Acquired {
        trace: Trace::reserved_for(max_rows),
        rig: RigTrace::with_capacity(max_rows.min(Trace::RESERVE_CAP_ROWS)),
        sink_error: None,
    };
    let mut handed = 0;
    let mut last_hand = std::time::Instant::now();
    loop {
        let done = shared.done.load(Ordering::Acquire);
        let mut got = 0;
        while let Ok(row) = ring.pop() {
            if out.trace.spare_capacity() == 0
                && let Err(e) = out.trace.try_grow(CHUNK_ROWS)
            {
                note_error(shared, &mut out.sink_error, &e, row.true_row.t_s);
                continue;
            }
            out.trace.push(
                &row.true_row,
                &row.meas,
                row.demand_pa,
                &row.cmd,
                &row.signals,
            );
            out.rig.push(&row.rig);
            got += 1;
        }
        let len = out.trace.len();
        // Every CHUNK_ROWS rows (about 1 s), or sooner for a live view (`hand_every`).
        let due = hand_every.is_some_and(|d| len > handed && last_hand.elapsed() >= d);
        if out.sink_error.is_none() && (len - handed >= CHUNK_ROWS || (done && len > handed) || due)
        {
            last_hand = std::time::Instant::now();
            let r = trace_sink
                .write_rows(&out.trace.columns_range(handed..len))
                .and_then(|()| rig_sink.write_rows(&out.rig.columns_range(handed..len)));
            match r {
                Ok(()) => handed = len,
                Err(e) => {
                    let t = out.trace.get(absbench_sim::Channel::Time).last().copied();
                    note_error(shared, &mut out.sink_error, &e, t.unwrap_or(0.0));
                }
            }
        }
        if done && got == 0 && ring.is_empty() {
            break;
        }
        if got == 0 {
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
    }
    if out.sink_error.is_none()
        && let Err(e) = trace_sink.flush().and_then(|()| rig_sink.flush())
    {
        out.sink_error = Some(e.to_string());
    }
    out
}

fn note_error(shared: &Shared, slot: &mut Option<String>, e: &std::io::Error, t_s: f64) {
    if slot.is_none() {
        *slot = Some(e.to_string());
        shared.fault.raise(Fault {
            kind: FaultKind::Acquisition,
            value: f64::NAN,
            at_s: t_s,
        });
    }
}
