//! The live fan-out: one run's display rows (decimated to 200 Hz on the acquisition thread), its
//! status at 5 Hz from the rig's monitor, the control lease, and the WebSocket messages built
//! from them once per tick (20 Hz) and broadcast to every viewer.
//!
//! The rig never waits on a viewer: the acquisition thread appends to a short pending list under
//! a mutex that nobody holds for long; the ticker serialises each message once and hands it to a
//! bounded broadcast queue; a viewer that falls behind loses its place in the queue and is sent a
//! fresh `backlog` instead.

use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use absbench_rig::{RigMonitor, RigThread};
use absbench_sim::{Channel, TraceSink};
use axum::extract::ws::Utf8Bytes;
use serde::Serialize;
use serde_json::{Value, json};
use tokio::sync::broadcast;

use crate::util;

/// The live rows' columns, in order.
pub const LIVE_CHANNELS: [&str; 13] = [
    "t_s",
    "belt_speed_mps",
    "wheel_speed_mps",
    "belt_speed_est_mps",
    "pressure_cmd_pa",
    "pressure_caliper_pa",
    "pressure_meas_pa",
    "slip",
    "slip_ref",
    "slip_peak",
    "road_type",
    "mu",
    "mu_est",
];

/// Display rate of the live rows, Hz (storage keeps every row).
pub const DISPLAY_RATE_HZ: f64 = 200.0;

/// Most rows a `backlog` message carries (decimated by a stride beyond that).
pub const MAX_BACKLOG_ROWS: usize = 5000;

/// Period of the `rows` messages.
pub const TICK: Duration = Duration::from_millis(50);

/// `status` messages go out every this many ticks (5 Hz).
pub const STATUS_EVERY_TICKS: u64 = 4;

/// Messages a viewer may fall behind by before it is sent a fresh backlog (≈ 3 s of rows).
pub const VIEWER_QUEUE: usize = 64;

/// One display row.
pub type LiveRow = [f64; 13];

/// Real time or lockstep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RunMode {
    /// Paced by the wall clock (the default).
    Realtime,
    /// Tick by tick with the bench, as fast as it goes: `absbench run`'s trace exactly.
    Lockstep,
}

impl RunMode {
    /// `realtime` or `lockstep`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            RunMode::Realtime => "realtime",
            RunMode::Lockstep => "lockstep",
        }
    }
}

/// What a run's `hello`, `started` and `/api/info` say about it.
#[derive(Debug, Clone, Serialize)]
pub struct RunInfo {
    /// The run id (its folder under DATA/runs/).
    pub id: String,
    /// The scenario's name.
    pub name: String,
    /// `realtime` or `lockstep`.
    pub mode: RunMode,
    /// `starting`, `running`, then the summary's status.
    pub status: String,
    /// The scenario's duration, s.
    pub t_end_s: f64,
    /// The row columns.
    pub channels: [&'static str; 13],
}

/// How a run ended, as the runner reports it.
#[derive(Debug, Clone)]
pub struct RunEnd {
    /// `completed`, `failed`, `interrupted` or `fail-safe`.
    pub status: String,
    /// Why it did not complete.
    pub reason: Option<String>,
    /// Bench time it ended at when it did not complete, s.
    pub at_s: Option<f64>,
    /// The summary's metrics (`summary.json`).
    pub summary: Value,
}

/// What a run takes from the console: the operator's fail-safe request and the live monitor.
#[derive(Debug, Clone, Default)]
pub struct RunControls {
    /// Set by `POST /api/runs/{id}/stop`: the rig goes fail-safe at its next control step.
    pub fail_safe: Arc<AtomicBool>,
    /// The rig's threads store their state here; the console reads it at 5 Hz.
    pub monitor: Arc<RigMonitor>,
}

#[derive(Debug)]
struct Live {
    info: RunInfo,
    controls: RunControls,
    control_period_s: f64,
    backlog: Vec<LiveRow>,
    pending: Vec<LiveRow>,
    end: Option<RunEnd>,
}

/// The control lease as held.
#[derive(Debug, Clone)]
pub struct Lease {
    /// The secret the holder sends in `X-Absbench-Lease`.
    pub token: String,
    /// The holder's name, as it gave it.
    pub name: String,
    /// Unix time it was taken, s.
    pub since_s: f64,
    renewed: Instant,
}

#[derive(Debug, Default)]
struct State {
    run: Option<Live>,
    lease: Option<Lease>,
    /// The lease state last broadcast (held, since).
    lease_shown: Option<(bool, Option<u64>)>,
}

/// Why a lease request was refused.
#[derive(Debug, Clone, PartialEq)]
pub enum LeaseError {
    /// Someone else holds it: their name and since when (Unix s).
    Held {
        /// The holder's name.
        name: String,
        /// Unix time it was taken, s.
        since_s: f64,
    },
}

/// The hub: the live run, the lease and the broadcast queue.
#[derive(Debug)]
pub struct Hub {
    state: Mutex<State>,
    tx: broadcast::Sender<Utf8Bytes>,
    lease_for: Duration,
}

impl Hub {
    /// A hub whose lease lapses after `lease_for` without a renewal.
    #[must_use]
    pub fn new(lease_for: Duration) -> Hub {
        let (tx, _) = broadcast::channel(VIEWER_QUEUE);
        Hub {
            state: Mutex::new(State {
                lease_shown: Some((false, None)),
                ..State::default()
            }),
            tx,
            lease_for,
        }
    }

    fn lock(&self) -> MutexGuard<'_, State> {
        self.state
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    fn send(&self, v: &Value) {
        // No receiver is no error: nobody watches.
        let _ = self.tx.send(Utf8Bytes::from(v.to_string()));
    }

    /// The live run, if any.
    #[must_use]
    pub fn live_run(&self) -> Option<RunInfo> {
        self.lock().run.as_ref().map(|l| l.info.clone())
    }

    /// The live run's controls when `id` is the live run.
    #[must_use]
    pub fn controls_of(&self, id: &str) -> Option<RunControls> {
        let s = self.lock();
        s.run
            .as_ref()
            .filter(|l| l.info.id == id && l.end.is_none())
            .map(|l| l.controls.clone())
    }

    /// Claims the live slot for a new run; `Err` with the live run's id if one is live.
    ///
    /// # Errors
    /// The id of the run that is live.
    pub fn begin(&self, info: RunInfo, control_period_s: f64) -> Result<RunControls, String> {
        let mut s = self.lock();
        if let Some(l) = &s.run {
            return Err(l.info.id.clone());
        }
        let controls = RunControls::default();
        s.run = Some(Live {
            info,
            controls: controls.clone(),
            control_period_s,
            backlog: Vec::new(),
            pending: Vec::new(),
            end: None,
        });
        Ok(controls)
    }

    /// The run `id` did not start after all (refused): frees the slot.
    pub fn abort(&self, id: &str) {
        let mut s = self.lock();
        if s.run.as_ref().is_some_and(|l| l.info.id == id) {
            s.run = None;
        }
    }

    /// The run `id` started: tells the viewers.
    pub fn started(&self, id: &str) {
        let mut s = self.lock();
        if let Some(l) = s.run.as_mut().filter(|l| l.info.id == id) {
            l.info.status = "running".to_owned();
            let msg = json!({"type": "started", "run": l.info});
            self.send(&msg);
        }
    }

    fn push_rows(&self, id: &str, rows: &mut Vec<LiveRow>) {
        let mut s = self.lock();
        if let Some(l) = s.run.as_mut().filter(|l| l.info.id == id) {
            l.pending.append(rows);
        }
        rows.clear();
    }

    fn finish(&self, id: &str, end: RunEnd) {
        let mut s = self.lock();
        if let Some(l) = s.run.as_mut().filter(|l| l.info.id == id) {
            l.end = Some(end);
        }
    }

    /// A live-row tap for the run `id` (see [`LiveTap`]).
    #[must_use]
    pub fn tap(self: &Arc<Self>, id: &str) -> LiveTap {
        LiveTap {
            hub: Arc::clone(self),
            id: id.to_owned(),
            columns: LIVE_CHANNELS
                .map(|n| Channel::ALL.iter().position(|c| c.name() == n).unwrap_or(0)),
            next_t_s: f64::NEG_INFINITY,
            rows: Vec::with_capacity(64),
            ended: false,
        }
    }

    /// One tick of the ticker: new rows out, the status every [`STATUS_EVERY_TICKS`] ticks, the
    /// end, a lapsed lease.
    pub fn tick(&self, n: u64) {
        let mut s = self.lock();
        let lapsed = s
            .lease
            .as_ref()
            .is_some_and(|l| l.renewed.elapsed() > self.lease_for);
        if lapsed {
            s.lease = None;
        }
        self.show_lease(&mut s);
        let Some(l) = s.run.as_mut() else {
            return;
        };
        // Nothing goes out for a run whose start is not confirmed (a refused start is aborted,
        // and its viewers never hear of it).
        if l.info.status == "starting" {
            return;
        }
        if !l.pending.is_empty() {
            let rows = std::mem::take(&mut l.pending);
            let msg = json!({"type": "rows", "run_id": l.info.id, "rows": rows});
            l.backlog.extend_from_slice(&rows);
            self.send(&msg);
        }
        if n.is_multiple_of(STATUS_EVERY_TICKS) || l.end.is_some() {
            let msg = status_message(l);
            self.send(&msg);
        }
        if let Some(end) = l.end.take() {
            let msg = json!({
                "type": "end",
                "run_id": l.info.id,
                "status": end.status,
                "reason": end.reason,
                "at_s": end.at_s,
                "summary": end.summary,
            });
            self.send(&msg);
            s.run = None;
        }
    }

    /// Whether a run is live.
    #[must_use]
    pub fn is_idle(&self) -> bool {
        self.lock().run.is_none()
    }

    /// A new viewer: its receiver, and the `hello` (and `backlog` during a run) to send first.
    #[must_use]
    pub fn subscribe(&self) -> (broadcast::Receiver<Utf8Bytes>, Vec<Utf8Bytes>) {
        let s = self.lock();
        let rx = self.tx.subscribe();
        let hello = json!({
            "type": "hello",
            "run": s.run.as_ref().map(|l| &l.info),
            "control": control_json(&s),
        });
        let mut first = vec![Utf8Bytes::from(hello.to_string())];
        if let Some(l) = &s.run {
            first.push(backlog_message(l));
        }
        (rx, first)
    }

    /// A viewer that fell behind: a fresh receiver and the backlog to resume from.
    #[must_use]
    pub fn resume(
        &self,
        old: &broadcast::Receiver<Utf8Bytes>,
    ) -> (broadcast::Receiver<Utf8Bytes>, Option<Utf8Bytes>) {
        let s = self.lock();
        let rx = old.resubscribe();
        (rx, s.run.as_ref().map(backlog_message))
    }

    /// Viewers connected now.
    #[must_use]
    pub fn viewers(&self) -> usize {
        self.tx.receiver_count()
    }

    /// `{held, since_s}` of the lease now.
    #[must_use]
    pub fn control(&self) -> Value {
        control_json(&self.lock())
    }

    /// Takes or renews the lease: `lease` is the holder's token for a renewal.
    ///
    /// # Errors
    /// [`LeaseError::Held`] when another console holds it.
    pub fn acquire(&self, lease: Option<&str>, name: &str) -> Result<Lease, LeaseError> {
        let mut s = self.lock();
        if s.lease
            .as_ref()
            .is_some_and(|l| l.renewed.elapsed() > self.lease_for)
        {
            s.lease = None;
        }
        let out = match s.lease.as_mut() {
            Some(l) if lease.is_some_and(|t| util::same_secret(t, &l.token)) => {
                l.renewed = Instant::now();
                l.clone()
            }
            Some(l) => {
                return Err(LeaseError::Held {
                    name: l.name.clone(),
                    since_s: l.since_s,
                });
            }
            None => {
                let l = Lease {
                    token: util::random_token(),
                    name: name.to_owned(),
                    since_s: util::unix_now_s(),
                    renewed: Instant::now(),
                };
                s.lease = Some(l.clone());
                l
            }
        };
        self.show_lease(&mut s);
        Ok(out)
    }

    /// Whether `lease` is the lease held now: `Ok(true)`; `Ok(false)` when nobody holds one;
    /// `Err` with the holder when another does.
    ///
    /// # Errors
    /// [`LeaseError::Held`].
    pub fn check_lease(&self, lease: &str) -> Result<bool, LeaseError> {
        let s = self.lock();
        match &s.lease {
            Some(l) if l.renewed.elapsed() > self.lease_for => Ok(false),
            Some(l) if util::same_secret(lease, &l.token) => Ok(true),
            Some(l) => Err(LeaseError::Held {
                name: l.name.clone(),
                since_s: l.since_s,
            }),
            None => Ok(false),
        }
    }

    /// Gives the lease back; whether `lease` was the one held.
    pub fn release(&self, lease: &str) -> bool {
        let mut s = self.lock();
        let mine = s
            .lease
            .as_ref()
            .is_some_and(|l| util::same_secret(lease, &l.token));
        if mine {
            s.lease = None;
            self.show_lease(&mut s);
        }
        mine
    }

    fn show_lease(&self, s: &mut State) {
        let now = (
            s.lease.is_some(),
            s.lease.as_ref().map(|l| l.since_s.to_bits()),
        );
        if s.lease_shown != Some(now) {
            s.lease_shown = Some(now);
            let mut msg = control_json(s);
            msg["type"] = json!("control");
            self.send(&msg);
        }
    }
}

fn control_json(s: &State) -> Value {
    json!({
        "held": s.lease.is_some(),
        "since_s": s.lease.as_ref().map(|l| l.since_s),
        "name": s.lease.as_ref().map(|l| l.name.clone()),
    })
}

/// Every `stride`-th row (and the last) so that at most `max` remain; the stride.
#[must_use]
pub fn decimate<T: Clone>(rows: &[T], max: usize) -> (Vec<T>, usize) {
    let max = max.max(2);
    if rows.len() <= max {
        return (rows.to_vec(), 1);
    }
    let stride = rows.len().div_ceil(max - 1);
    let mut out: Vec<T> = rows.iter().step_by(stride).cloned().collect();
    if !(rows.len() - 1).is_multiple_of(stride)
        && let Some(last) = rows.last()
    {
        out.push(last.clone());
    }
    (out, stride)
}

fn backlog_message(l: &Live) -> Utf8Bytes {
    let (rows, _) = decimate(&l.backlog, MAX_BACKLOG_ROWS);
    let msg = json!({
        "type": "backlog",
        "run_id": l.info.id,
        "channels": LIVE_CHANNELS,
        "rows": rows,
    });
    Utf8Bytes::from(msg.to_string())
}

fn status_message(l: &Live) -> Value {
    let snap = l.controls.monitor.snapshot();
    let th = |t: RigThread| snap.threads[t as usize].name();
    let faults: Vec<Value> = snap
        .fault
        .iter()
        .map(|f| {
            json!({
                "kind": format!("{:?}", f.kind),
                "at_s": f.at_s,
                "message": f.reason(l.control_period_s, 3),
            })
        })
        .collect();
    json!({
        "type": "status",
        "run_id": l.info.id,
        "t_s": snap.t_s,
        "processes": {
            "control": th(RigThread::Control),
            "movements": th(RigThread::Movements),
            "supervisor": th(RigThread::Supervisor),
            "acquisition": th(RigThread::Acquisition),
        },
        "supervisor": {"state": snap.supervisor.name(), "faults": faults},
        "frames_lost": snap.frames_lost,
        "overruns": snap.overruns,
    })
}

/// The trace rows of one run, for the live view: a [`TraceSink`] that takes the trace's columns
/// ([`Channel::ALL`] order, as the rig hands them to its trace sink), keeps one row per 5 ms of
/// bench time (200 Hz) of the [`LIVE_CHANNELS`] and hands them to the hub. It never fails and
/// never blocks for long; call [`LiveTap::finish`] at the end (a tap dropped without it reports
/// the run failed).
#[derive(Debug)]
pub struct LiveTap {
    hub: Arc<Hub>,
    id: String,
    columns: [usize; 13],
    next_t_s: f64,
    rows: Vec<LiveRow>,
    ended: bool,
}

impl LiveTap {
    /// The run ended: the viewers get the `end` message after the last rows.
    pub fn finish(mut self, end: RunEnd) {
        self.ended = true;
        self.hub.finish(&self.id, end);
    }

    /// The run's id.
    #[must_use]
    pub fn run_id(&self) -> &str {
        &self.id
    }
}

impl Drop for LiveTap {
    fn drop(&mut self) {
        if !self.ended {
            self.hub.finish(
                &self.id,
                RunEnd {
                    status: "failed".to_owned(),
                    reason: Some("the run ended without a summary".to_owned()),
                    at_s: None,
                    summary: Value::Null,
                },
            );
        }
    }
}

impl TraceSink for LiveTap {
    fn write_rows(&mut self, columns: &[&[f64]]) -> std::io::Result<()> {
        let Some(t) = columns.first() else {
            return Ok(());
        };
        let step = 1.0 / DISPLAY_RATE_HZ;
        for (i, &t_s) in t.iter().enumerate() {
            // A small slack so that rows at exactly 5-ms spacing are not skipped by rounding.
            if t_s + 1e-9 >= self.next_t_s {
                self.next_t_s = t_s + step;
                self.rows.push(self.columns.map(|c| {
                    columns
                        .get(c)
                        .and_then(|col| col.get(i))
                        .copied()
                        .unwrap_or(f64::NAN)
                }));
            }
        }
        if !self.rows.is_empty() {
            self.hub.push_rows(&self.id, &mut self.rows);
        }
        Ok(())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }

    fn finish(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_the_ends_and_the_bound() {
        let rows: Vec<usize> = (0..12_345).collect();
        let (d, stride) = decimate(&rows, 5000);
        assert!(d.len() <= 5000, "{}", d.len());
        assert_eq!(d[0], 0);
        assert_eq!(*d.last().unwrap(), 12_344);
        assert_eq!(stride, 3);
        let (d, s) = decimate(&rows[..10], 5000);
        assert_eq!((d.len(), s), (10, 1));
    }

    #[test]
    fn the_tap_keeps_200_hz_of_1_khz_rows() {
        let hub = Arc::new(Hub::new(Duration::from_secs(10)));
        let info = RunInfo {
            id: "r".into(),
            name: "n".into(),
            mode: RunMode::Realtime,
            status: "starting".into(),
            t_end_s: 1.0,
            channels: LIVE_CHANNELS,
        };
        hub.begin(info.clone(), 0.01).unwrap();
        // A start refused: its tap dropped, the slot freed; the viewers hear nothing of it.
        let (mut rx0, _) = hub.subscribe();
        drop(hub.tap("r"));
        hub.tick(4);
        hub.abort("r");
        hub.tick(8);
        assert!(
            rx0.try_recv().is_err(),
            "nothing of a refused start goes out"
        );
        assert!(hub.is_idle());
        hub.begin(info, 0.01).unwrap();
        let mut tap = hub.tap("r");
        hub.started("r");
        let n = absbench_sim::Channel::ALL.len();
        let t: Vec<f64> = (0..1000).map(|i| f64::from(i) * 1e-3).collect();
        let cols: Vec<Vec<f64>> = (0..n)
            .map(|c| {
                if c == 0 {
                    t.clone()
                } else {
                    vec![c as f64; 1000]
                }
            })
            .collect();
        let refs: Vec<&[f64]> = cols.iter().map(Vec::as_slice).collect();
        // Handed in uneven chunks, as the acquisition does.
        tap.write_rows(&refs.iter().map(|c| &c[..333]).collect::<Vec<_>>())
            .unwrap();
        tap.write_rows(&refs.iter().map(|c| &c[333..]).collect::<Vec<_>>())
            .unwrap();
        let (mut rx, first) = hub.subscribe();
        assert_eq!(first.len(), 2, "hello and backlog");
        hub.tick(1);
        let msg: Value = serde_json::from_str(rx.try_recv().unwrap().as_str()).unwrap();
        assert_eq!(msg["type"], "rows");
        let rows = msg["rows"].as_array().unwrap();
        assert_eq!(rows.len(), 200);
        assert!((rows[1][0].as_f64().unwrap() - 0.005).abs() < 1e-12);
        // The speed column is the trace's belt_speed_mps.
        let belt = Channel::ALL
            .iter()
            .position(|c| c.name() == "belt_speed_mps")
            .unwrap();
        assert_eq!(rows[0][1].as_f64().unwrap(), belt as f64);
        tap.finish(RunEnd {
            status: "completed".into(),
            reason: None,
            at_s: None,
            summary: json!({}),
        });
        hub.tick(2);
        let mut types = Vec::new();
        while let Ok(m) = rx.try_recv() {
            let v: Value = serde_json::from_str(m.as_str()).unwrap();
            types.push(v["type"].as_str().unwrap().to_owned());
        }
        assert_eq!(types, ["status", "end"]);
        assert!(hub.is_idle());
    }

    #[test]
    fn a_viewer_that_falls_behind_gets_a_fresh_backlog() {
        let hub = Arc::new(Hub::new(Duration::from_secs(10)));
        let info = RunInfo {
            id: "r".into(),
            name: "n".into(),
            mode: RunMode::Realtime,
            status: "running".into(),
            t_end_s: 100.0,
            channels: LIVE_CHANNELS,
        };
        hub.begin(info, 0.01).unwrap();
        let (mut rx, _) = hub.subscribe();
        let mut tap = hub.tap("r");
        let n = Channel::ALL.len();
        for k in 0..(VIEWER_QUEUE as u64 + 10) {
            let t = vec![k as f64];
            let cols: Vec<Vec<f64>> = (0..n)
                .map(|c| if c == 0 { t.clone() } else { vec![0.0] })
                .collect();
            let refs: Vec<&[f64]> = cols.iter().map(Vec::as_slice).collect();
            tap.write_rows(&refs).unwrap();
            hub.tick(k * STATUS_EVERY_TICKS + 1);
        }
        let Err(broadcast::error::TryRecvError::Lagged(_)) = rx.try_recv() else {
            panic!("the receiver should have lagged");
        };
        let (_rx2, backlog) = hub.resume(&rx);
        let v: Value = serde_json::from_str(backlog.unwrap().as_str()).unwrap();
        assert_eq!(v["type"], "backlog");
        assert_eq!(v["rows"].as_array().unwrap().len(), VIEWER_QUEUE + 10);
    }

    #[test]
    fn the_lease_is_exclusive_renewable_and_lapses() {
        let hub = Hub::new(Duration::from_millis(150));
        let a = hub.acquire(None, "alice").unwrap();
        let err = hub.acquire(None, "bob").unwrap_err();
        assert_eq!(
            err,
            LeaseError::Held {
                name: "alice".into(),
                since_s: a.since_s
            }
        );
        assert!(hub.acquire(Some("wrong"), "bob").is_err());
        let renewed = hub.acquire(Some(&a.token), "alice").unwrap();
        assert_eq!(renewed.token, a.token);
        assert_eq!(hub.check_lease(&a.token), Ok(true));
        assert!(hub.check_lease("other").is_err());
        std::thread::sleep(Duration::from_millis(250));
        assert_eq!(hub.check_lease(&a.token), Ok(false), "lapsed");
        let b = hub.acquire(None, "bob").unwrap();
        assert_ne!(b.token, a.token);
        assert!(!hub.release(&a.token));
        assert!(hub.release(&b.token));
        assert_eq!(hub.control()["held"], false);
    }
}
