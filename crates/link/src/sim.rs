//! The simulated bench in the same process: [`SimLink`].

use std::collections::VecDeque;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use absbench_plant::BenchConfig;

use crate::{
    BenchDescription, BenchEngine, BenchLink, CommandFrame, LinkError, LinkStats, Pace,
    RealTimeStepper, SensorFrame, SeqTracker,
};

/// Sensor frames the real-time bench thread can queue ahead of the reader: 1 s at 1 kHz. When the
/// reader falls further behind, the newest frames are dropped and counted as lost.
pub const SENSOR_QUEUE_FRAMES: usize = 1024;
/// Commands the real-time bench thread can queue (it drains them at every wake-up).
pub const COMMAND_QUEUE_FRAMES: usize = 64;
/// Longest sleep of the bench thread between wake-ups: a command is applied at most this late.
pub const BENCH_WAKE_MAX: Duration = Duration::from_micros(500);
/// Slice of a reader's wait for a sensor frame.
pub const RECV_POLL: Duration = Duration::from_micros(50);

/// The simulated bench in the same process, behind [`BenchLink`].
///
/// - [`Pace::Lockstep`]: synchronous, no thread. [`BenchLink::send_command`] applies the command
///   and steps one control period ([`BenchEngine::step_lockstep`]); its frames queue in a ring
///   preallocated by [`BenchLink::start`] and [`BenchLink::recv_sensor`] pops them. After `start`
///   the frame of tick 0 is there.
/// - [`Pace::RealTime`]: a bench thread owns the engine and steps it against the wall clock
///   ([`RealTimeStepper`]), publishing a frame each sensor period, applying each command as it
///   arrives (the command queue wakes it) and running the watchdog. Both directions go through
///   lock-free single-producer single-consumer rings, allocated at `start`.
///
/// [`BenchLink::stop`] releases the valve, holds the actuators and (real time) joins the thread;
/// [`SimLink::engine`] then shows the bench's final state.
pub struct SimLink {
    description: BenchDescription,
    state: State,
    seq: SeqTracker,
    stats: LinkStats,
}

enum State {
    Idle(BenchEngine),
    Lockstep {
        engine: BenchEngine,
        ticks_per_command: u64,
        ticks_per_frame: u64,
        frames: VecDeque<SensorFrame>,
    },
    RealTime(RealTimeBench),
    Stopped(BenchEngine),
    /// The bench thread died; nothing left to give back.
    Lost,
}

struct RealTimeBench {
    commands: rtrb::Producer<CommandFrame>,
    frames: rtrb::Consumer<SensorFrame>,
    stop: Arc<AtomicBool>,
    thread: JoinHandle<BenchEngine>,
}

impl std::fmt::Debug for SimLink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let state = match &self.state {
            State::Idle(_) => "idle",
            State::Lockstep { .. } => "lockstep",
            State::RealTime(_) => "real time",
            State::Stopped(_) => "stopped",
            State::Lost => "lost",
        };
        f.debug_struct("SimLink")
            .field("state", &state)
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

impl SimLink {
    /// Builds the simulated bench (validating its configuration).
    ///
    /// # Errors
    ///
    /// [`LinkError::Bench`] with everything the plant refuses.
    pub fn new(config: BenchConfig) -> Result<SimLink, LinkError> {
        let engine = BenchEngine::new(config).map_err(|e| LinkError::Bench(e.to_string()))?;
        Ok(Self::from_engine(engine))
    }

    /// A link to an engine built elsewhere.
    #[must_use]
    pub fn from_engine(engine: BenchEngine) -> SimLink {
        SimLink {
            description: engine.description().clone(),
            state: State::Idle(engine),
            seq: SeqTracker::new(),
            stats: LinkStats::default(),
        }
    }

    /// The bench engine, when no bench thread holds it (before `start`, in lockstep, after
    /// `stop`).
    #[must_use]
    pub fn engine(&self) -> Option<&BenchEngine> {
        match &self.state {
            State::Idle(e) | State::Stopped(e) | State::Lockstep { engine: e, .. } => Some(e),
            State::RealTime(_) | State::Lost => None,
        }
    }
}

fn bench_thread(
    engine: BenchEngine,
    control_period: Duration,
    mut commands: rtrb::Consumer<CommandFrame>,
    mut frames: rtrb::Producer<SensorFrame>,
    stop: &AtomicBool,
) -> BenchEngine {
    let mut rt = RealTimeStepper::new(engine, control_period);
    let t0 = Instant::now();
    let ns = |t: Instant| u64::try_from(t.duration_since(t0).as_nanos()).unwrap_or(u64::MAX);
    while !stop.load(Ordering::Acquire) {
        let now = ns(Instant::now());
        // The held command until now, then the newest one that arrived.
        let next_frame_ns = rt.advance(now, |f| {
            // A full ring means the reader stopped reading: the frame is lost (the reader sees
            // the gap in the sequence numbers).
            let _ = frames.push(*f);
        });
        let mut newest = None;
        while let Ok(c) = commands.pop() {
            newest = Some(c);
        }
        if let Some(c) = newest {
            rt.command(&c, now);
        }
        rt.watchdog(now);
        let wait_ns = next_frame_ns.saturating_sub(ns(Instant::now()));
        let wait = Duration::from_nanos(wait_ns).min(BENCH_WAKE_MAX);
        if !wait.is_zero() {
            std::thread::park_timeout(wait);
        }
    }
    rt.release();
    rt.into_engine()
}

impl BenchLink for SimLink {
    fn description(&self) -> &BenchDescription {
        &self.description
    }

    fn start(&mut self, pace: Pace) -> Result<(), LinkError> {
        pace.validate().map_err(LinkError::Refused)?;
        let engine = match std::mem::replace(&mut self.state, State::Lost) {
            State::Idle(e) => e,
            other => {
                self.state = other;
                return Err(LinkError::Refused(
                    "the simulated bench has already started a test".into(),
                ));
            }
        };
        match pace {
            Pace::Lockstep {
                ticks_per_command,
                ticks_per_frame,
            } => {
                let cap = usize::try_from(ticks_per_command / ticks_per_frame + 2)
                    .unwrap_or(usize::MAX)
                    .min(1 << 20);
                let mut frames = VecDeque::with_capacity(cap);
                let mut engine = engine;
                frames.push_back(engine.sensor_frame(engine.sim_time_ns()));
                self.state = State::Lockstep {
                    engine,
                    ticks_per_command,
                    ticks_per_frame,
                    frames,
                };
            }
            Pace::RealTime { control_period } => {
                let (cmd_tx, cmd_rx) = rtrb::RingBuffer::new(COMMAND_QUEUE_FRAMES);
                let (frame_tx, frame_rx) = rtrb::RingBuffer::new(SENSOR_QUEUE_FRAMES);
                let stop = Arc::new(AtomicBool::new(false));
                let stop_thread = Arc::clone(&stop);
                let spawned = std::thread::Builder::new()
                    .name("absbench-simbench".into())
                    .spawn(move || {
                        bench_thread(engine, control_period, cmd_rx, frame_tx, &stop_thread)
                    });
                let thread = spawned.map_err(LinkError::Io)?;
                self.state = State::RealTime(RealTimeBench {
                    commands: cmd_tx,
                    frames: frame_rx,
                    stop,
                    thread,
                });
            }
        }
        Ok(())
    }

    fn send_command(&mut self, command: &CommandFrame) -> Result<(), LinkError> {
        match &mut self.state {
            State::Lockstep {
                engine,
                ticks_per_command,
                ticks_per_frame,
                frames,
            } => {
                engine.step_lockstep(command, *ticks_per_command, *ticks_per_frame, |f| {
                    if frames.len() == frames.capacity() {
                        // Never grows: the oldest unread frame goes (the reader sees the gap).
                        frames.pop_front();
                    }
                    frames.push_back(*f);
                });
            }
            State::RealTime(rt) => {
                if rt.commands.push(*command).is_err() {
                    return Err(LinkError::Bench(
                        "the simulated bench's thread does not take commands".into(),
                    ));
                }
                rt.thread.thread().unpark();
            }
            _ => {
                return Err(LinkError::Refused(
                    "no test is running on the simulated bench".into(),
                ));
            }
        }
        self.stats.commands_sent += 1;
        Ok(())
    }

    fn recv_sensor(&mut self, timeout: Duration) -> Result<Option<SensorFrame>, LinkError> {
        match &mut self.state {
            State::Lockstep { frames, .. } => {
                while let Some(f) = frames.pop_front() {
                    if self.seq.observe(f.seq, &mut self.stats) {
                        return Ok(Some(f));
                    }
                }
                Ok(None)
            }
            State::RealTime(rt) => {
                let deadline = Instant::now() + timeout;
                loop {
                    if let Ok(f) = rt.frames.pop() {
                        if self.seq.observe(f.seq, &mut self.stats) {
                            return Ok(Some(f));
                        }
                        continue;
                    }
                    if rt.thread.is_finished() {
                        return Err(LinkError::Bench(
                            "the simulated bench's thread ended".into(),
                        ));
                    }
                    let now = Instant::now();
                    if now >= deadline {
                        return Ok(None);
                    }
                    std::thread::sleep((deadline - now).min(RECV_POLL));
                }
            }
            _ => Ok(None),
        }
    }

    fn stop(&mut self) -> Result<(), LinkError> {
        match std::mem::replace(&mut self.state, State::Lost) {
            State::Idle(mut e) | State::Lockstep { engine: mut e, .. } | State::Stopped(mut e) => {
                e.release(false);
                self.state = State::Stopped(e);
                Ok(())
            }
            State::RealTime(rt) => {
                rt.stop.store(true, Ordering::Release);
                rt.thread.thread().unpark();
                match rt.thread.join() {
                    Ok(e) => {
                        self.state = State::Stopped(e);
                        Ok(())
                    }
                    Err(_) => Err(LinkError::Bench(
                        "the simulated bench's thread panicked".into(),
                    )),
                }
            }
            State::Lost => Ok(()),
        }
    }

    fn stats(&self) -> LinkStats {
        self.stats
    }
}

impl Drop for SimLink {
    fn drop(&mut self) {
        if let State::RealTime(rt) = &self.state {
            rt.stop.store(true, Ordering::Release);
            rt.thread.thread().unpark();
        }
    }
}
