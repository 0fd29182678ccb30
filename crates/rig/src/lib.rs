//! The bench's real-time main application (the paper's Fig. 4): four threads around one
//! [`BenchLink`].
//!
//! ```text
//!            movements (5 ms) ──SeqCell: setpoints──┐
//!                  ▲ SeqCell: t, distance           ▼
//! BenchLink ◄──► control (10 ms, absolute deadlines + a 300-µs spin, SCHED_FIFO where allowed)
//!                  │ rtrb ring: one row per sensor frame (1 kHz)      │ SeqCell: readings,
//!                  ▼                                                  ▼ flags, overruns
//!            acquisition (non-RT: Trace in memory + sinks)      supervisor (2 ms) ──FaultCell──► control
//! ```
//!
//! The control thread runs the same [`absbench_core::Controller`] objects as `absbench run`; it
//! sees only what the bench's sensors give (plus a simulated bench's truth block, used only to
//! record the same trace, and by oracle controllers). Before the start the supervisor checks the
//! test against the ranges the bench reported ([`check::check_plan`]). In lockstep the control
//! thread follows the bench tick by tick in the offline runner's order, so that the trace is the
//! runner's bit for bit.

pub mod acquisition;
pub mod cell;
pub mod check;
pub mod control;
pub mod fault;
pub mod monitor;
pub mod rt;
mod shared;
pub mod supervisor;
pub mod timing;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use absbench_core::Controller;
use absbench_link::{BenchDescription, BenchLink, LinkStats};
use absbench_sim::{RunPlan, Trace, TraceSink};

pub use acquisition::{RIG_CHANNELS, RigTrace};
pub use check::{Refusal, check_plan};
pub use control::End;
pub use fault::{Fault, FaultKind};
pub use monitor::{MonitorSnapshot, RigMonitor, RigThread, SupervisorState, ThreadState};
pub use timing::Timing;

use crate::cell::SeqCell;
use crate::fault::FaultCell;
use crate::rt::Clock;
use crate::shared::{Shared, reading};

/// Period of the movements thread, s (a design choice: twice per control period).
pub const MOVEMENT_PERIOD_S: f64 = 5e-3;

/// Default of [`RigOptions::spin_us`] (a design choice: above this machine's typical timer
/// wake-up latency, 3 % of a core at a 10-ms period).
pub const DEFAULT_SPIN_US: u32 = 300;

/// Rows the acquisition ring holds: 16 s of frames at 1 kHz, so that a slow disk never stalls the
/// control thread.
pub const RING_ROWS: usize = 16_384;

/// How the rig paces the test.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Against the wall clock, the control thread at absolute deadlines.
    RealTime,
    /// Tick by tick with the bench, as fast as both can, reproducing `absbench run`.
    Lockstep,
}

/// Options of a test.
#[derive(Debug, Clone)]
pub struct RigOptions {
    /// Real time or lockstep.
    pub mode: Mode,
    /// Control steps in a row that may overrun their period before the supervisor's fault
    /// (default 3; one late step is counted, not a fault).
    pub max_overruns: u32,
    /// Try SCHED_FIFO for the control thread (real time only).
    pub realtime_priority: bool,
    /// Try to lock the process's memory.
    pub lock_memory: bool,
    /// The control thread sleeps until this long before each deadline and spins on the clock
    /// for the rest, µs (default 300: 3 % of a core at 10 ms; 0 = sleep only).
    pub spin_us: u32,
    /// The operator's stop (SIGINT, SIGTERM): checked at every control step.
    pub stop: Option<&'static AtomicBool>,
    /// Called on the control thread at the start and the end of the test: the difference is
    /// reported as [`RigOutcome::control_thread_allocations`] (a test passes a counting
    /// allocator's per-thread count).
    pub alloc_probe: Option<fn() -> u64>,
    /// The operator's fail-safe request (a console's stop button): checked at every control
    /// step; once set, the test goes fail-safe ([`FaultKind::Operator`]): the valve follows the
    /// driver's demand, the actuators hold, until standstill or the end time.
    pub fail_safe: Option<Arc<AtomicBool>>,
    /// A live view of the test (threads, supervisor, counters) for a console; the threads store
    /// into its atomics, without a lock or an allocation.
    pub monitor: Option<Arc<RigMonitor>>,
    /// Hand the acquired rows to the sinks at least this often (a console's live view tees the
    /// trace sink); default: in chunks of about 1 s of rows.
    pub hand_every: Option<std::time::Duration>,
}

impl Default for RigOptions {
    fn default() -> Self {
        Self {
            mode: Mode::RealTime,
            max_overruns: 3,
            realtime_priority: true,
            lock_memory: true,
            spin_us: DEFAULT_SPIN_US,
            stop: None,
            alloc_probe: None,
            fail_safe: None,
            monitor: None,
            hand_every: None,
        }
    }
}

/// Errors before the test starts: nothing has moved.
#[derive(Debug, thiserror::Error)]
pub enum RigError {
    /// The supervisor refused the test.
    #[error(transparent)]
    Refused(#[from] Refusal),
    /// The controller could not be built.
    #[error("controller: {0}")]
    Controller(String),
    /// An option is out of range.
    #[error("{0}")]
    Options(String),
}

/// A finished (or ended early) test.
#[derive(Debug)]
pub struct RigOutcome {
    /// Every row, as `absbench run` records it.
    pub trace: Trace,
    /// The rig's own channels, one row per trace row.
    pub rig: RigTrace,
    /// How it ended.
    pub end: End,
    /// The timing report.
    pub timing: Timing,
    /// What the link counted.
    pub link: LinkStats,
    /// What the rig had to say (real-time scheduling refused, rows lost, the sink failing).
    pub warnings: Vec<String>,
    /// Allocations on the control thread between its start and end (with `alloc_probe`).
    pub control_thread_allocations: Option<u64>,
    /// The first error of a sink: rows from then on are in memory only.
    pub sink_error: Option<String>,
}

impl RigOutcome {
    /// Bench time the test ended at when it did not complete, s.
    #[must_use]
    pub fn at_s(&self) -> Option<f64> {
        match &self.end {
            End::Completed(_) => None,
            End::FailSafe(f) => Some(f.at_s),
            End::Interrupted { at_s } | End::Failed { at_s, .. } => Some(*at_s),
        }
    }
}

/// A test ready to run: a plan, its controller and the bench it runs on.
pub struct Rig {
    plan: RunPlan,
    link: Box<dyn BenchLink>,
    controller: Box<dyn Controller>,
    options: RigOptions,
    description: BenchDescription,
}

impl std::fmt::Debug for Rig {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Rig")
            .field("controller", &self.controller.name())
            .field("options", &self.options)
            .finish_non_exhaustive()
    }
}

impl Rig {
    /// Builds the plan's controller and checks the test against the bench's description.
    ///
    /// # Errors
    ///
    /// [`RigError::Refused`] (naming the field, the value and the range), or the controller's
    /// error; the bench has received no command.
    pub fn new(
        plan: RunPlan,
        link: Box<dyn BenchLink>,
        options: RigOptions,
    ) -> Result<Rig, RigError> {
        let controller = plan
            .controller
            .build()
            .map_err(|e| RigError::Controller(e.to_string()))?;
        Self::with_controller(plan, link, controller, options)
    }

    /// [`Rig::new`] with a given controller.
    ///
    /// # Errors
    ///
    /// As [`Rig::new`].
    pub fn with_controller(
        plan: RunPlan,
        link: Box<dyn BenchLink>,
        controller: Box<dyn Controller>,
        options: RigOptions,
    ) -> Result<Rig, RigError> {
        if options.max_overruns == 0 {
            return Err(RigError::Options(
                "max_overruns must be at least 1".to_owned(),
            ));
        }
        let description = link.description().clone();
        check_plan(&plan, &description, options.mode == Mode::Lockstep)?;
        Ok(Rig {
            plan,
            link,
            controller,
            options,
            description,
        })
    }

    /// The test's options.
    #[must_use]
    pub fn options(&self) -> &RigOptions {
        &self.options
    }

    /// The bench's description from the handshake.
    #[must_use]
    pub fn description(&self) -> &BenchDescription {
        &self.description
    }

    /// Runs the test: the rows stream to `trace_sink` (the trace's channels) and `rig_sink`
    /// ([`RIG_CHANNELS`]) as they are acquired, flushed at the end (not finished: the caller
    /// closes its files).
    pub fn run(
        mut self,
        trace_sink: &mut (dyn TraceSink + Send),
        rig_sink: &mut (dyn TraceSink + Send),
    ) -> RigOutcome {
        let mut warnings = Vec::new();
        let realtime = self.options.mode == Mode::RealTime;
        if realtime
            && self.options.lock_memory
            && let Err(w) = rt::lock_memory()
        {
            warnings.push(w);
        }
        let shared = Shared {
            clock: Clock::start(),
            fault: FaultCell::default(),
            done: AtomicBool::new(false),
            watching: AtomicBool::new(false),
            last_frame_ns: AtomicU64::new(0),
            readings: SeqCell::new([0.0; reading::N]),
            setpoints: {
                let s = self.plan.movements.initial();
                SeqCell::new([
                    s.camber_rad,
                    s.slip_angle_rad,
                    s.normal_load_n,
                    s.lateral_position_m,
                ])
            },
        };
        let (producer, consumer) = rtrb::RingBuffer::new(RING_ROWS);
        let max_rows = self.plan.max_rows();
        let plan = &self.plan;
        let desc = self.description.clone();
        let options = self.options.clone();
        let monitor = options.monitor.as_deref();
        let fail_safe_req = options.fail_safe.as_deref();
        let (max_overruns, realtime_priority, stop, alloc_probe, spin_us) = (
            options.max_overruns,
            options.realtime_priority,
            options.stop,
            options.alloc_probe,
            options.spin_us,
        );
        let link: &mut dyn BenchLink = self.link.as_mut();
        let controller: &mut dyn Controller = self.controller.as_mut();
        let (end, measured, fifo, acquired) = std::thread::scope(|s| {
            let shared = &shared;
            let acq = s.spawn(move || {
                set_state(monitor, RigThread::Acquisition, ThreadState::Running);
                let a = acquisition::run(
                    shared,
                    consumer,
                    max_rows,
                    trace_sink,
                    rig_sink,
                    options.hand_every,
                );
                let st = if a.sink_error.is_some() {
                    ThreadState::Failed
                } else {
                    ThreadState::Done
                };
                set_state(monitor, RigThread::Acquisition, st);
                a
            });
            let helpers = realtime.then(|| {
                let sup_desc = desc.clone();
                let sup = s.spawn(move || {
                    set_state(monitor, RigThread::Supervisor, ThreadState::Running);
                    supervisor::run(shared, &sup_desc, plan.control_period_s, max_overruns);
                    set_state(monitor, RigThread::Supervisor, ThreadState::Done);
                });
                let mov = s.spawn(move || {
                    set_state(monitor, RigThread::Movements, ThreadState::Running);
                    movements(shared, plan);
                    set_state(monitor, RigThread::Movements, ThreadState::Done);
                });
                (sup, mov)
            });
            let ctl = s.spawn(move || {
                set_state(monitor, RigThread::Control, ThreadState::Starting);
                let fifo =
                    (realtime && realtime_priority).then(|| rt::set_fifo(rt::CONTROL_PRIORITY));
                let mut c = control::ControlLoop::new(
                    link,
                    controller,
                    plan,
                    desc,
                    shared,
                    producer,
                    control::Requests {
                        stop,
                        fail_safe: fail_safe_req,
                        monitor,
                    },
                    alloc_probe,
                    u64::from(spin_us) * 1000,
                );
                let end = if realtime {
                    c.run_realtime()
                } else {
                    c.run_lockstep()
                };
                let st = if matches!(end, End::Failed { .. }) {
                    ThreadState::Failed
                } else {
                    ThreadState::Done
                };
                set_state(monitor, RigThread::Control, st);
                (end, std::mem::take(&mut c.measured), fifo)
            });
            let (end, measured, fifo) = match ctl.join() {
                Ok(r) => r,
                Err(_) => {
                    set_state(monitor, RigThread::Control, ThreadState::Failed);
                    (
                        End::Failed {
                            reason: "the control thread panicked".to_owned(),
                            at_s: 0.0,
                        },
                        control::Measured::default(),
                        None,
                    )
                }
            };
            shared.done.store(true, Ordering::Release);
            if let Some((sup, mov)) = helpers {
                let _ = sup.join();
                let _ = mov.join();
            }
            let acquired = acq.join().ok();
            (end, measured, fifo, acquired)
        });
        if let Some(Err(w)) = fifo {
            warnings.push(w);
        }
        if measured.rows_dropped > 0 {
            warnings.push(format!(
                "{} rows lost: the acquisition ring was full",
                measured.rows_dropped
            ));
        }
        let acquired = acquired.unwrap_or_else(|| acquisition::Acquired {
            trace: Trace::default(),
            rig: RigTrace::default(),
            sink_error: Some("the acquisition thread panicked".to_owned()),
        });
        if let Some(e) = &acquired.sink_error {
            warnings.push(format!("writing the trace: {e}"));
        }
        let link_stats = self.link.stats();
        let timing = Timing::from_measured(
            &measured,
            self.plan.control_period_s,
            self.options.mode,
            &link_stats,
        );
        RigOutcome {
            trace: acquired.trace,
            rig: acquired.rig,
            end,
            timing,
            link: link_stats,
            warnings,
            control_thread_allocations: measured.allocations,
            sink_error: acquired.sink_error,
        }
    }
}

fn set_state(m: Option<&RigMonitor>, t: RigThread, s: ThreadState) {
    if let Some(m) = m {
        m.set_thread(t, s);
    }
}

/// The movements thread: the program's setpoints at the newest bench time and belt travel,
/// published at its own period.
fn movements(shared: &Shared, plan: &RunPlan) {
    let clock = shared.clock;
    let period_ns = (MOVEMENT_PERIOD_S * 1e9) as u64;
    let mut next = clock.now_ns();
    while !shared.done.load(Ordering::Acquire) {
        let r = shared.readings.read();
        let sp = plan.movements.at(r[reading::T], r[reading::DISTANCE]);
        shared.setpoints.publish(&[
            sp.camber_rad,
            sp.slip_angle_rad,
            sp.normal_load_n,
            sp.lateral_position_m,
        ]);
        next += period_ns;
        let now = clock.now_ns();
        if next < now {
            next = now;
        }
        clock.sleep_until_ns(next);
    }
}
