//! A live view of a test for a console: each thread's state, the supervisor's state and latest
//! fault, frames lost, overruns and bench time, as atomics the rig's threads store into (no lock,
//! no allocation) and anyone may read at any rate.

use std::sync::atomic::{AtomicU8, AtomicU32, AtomicU64, Ordering};

use crate::fault::{Fault, FaultKind};

/// The state of one of the rig's threads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum ThreadState {
    /// Not started (the supervisor and movements threads in lockstep).
    Idle = 0,
    /// Started, not yet in its loop.
    Starting = 1,
    /// In its loop.
    Running = 2,
    /// Ended normally.
    Done = 3,
    /// Ended on an error (the link failed at the start, a panic).
    Failed = 4,
}

impl ThreadState {
    fn from_code(c: u8) -> ThreadState {
        match c {
            1 => ThreadState::Starting,
            2 => ThreadState::Running,
            3 => ThreadState::Done,
            4 => ThreadState::Failed,
            _ => ThreadState::Idle,
        }
    }

    /// `idle`, `starting`, `running`, `done` or `failed`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            ThreadState::Idle => "idle",
            ThreadState::Starting => "starting",
            ThreadState::Running => "running",
            ThreadState::Done => "done",
            ThreadState::Failed => "failed",
        }
    }
}

/// The supervisor's view of the test.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum SupervisorState {
    /// No fault.
    Ok = 0,
    /// A fault is raised; the control thread takes it at its next step.
    Fault = 1,
    /// The control thread is fail-safe: the valve follows the driver, the actuators hold.
    FailSafe = 2,
}

impl SupervisorState {
    /// `ok`, `fault` or `fail-safe`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            SupervisorState::Ok => "ok",
            SupervisorState::Fault => "fault",
            SupervisorState::FailSafe => "fail-safe",
        }
    }
}

/// Which thread, as an index into [`RigMonitor`]'s states.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RigThread {
    /// The control thread.
    Control = 0,
    /// The movements thread.
    Movements = 1,
    /// The supervisor thread.
    Supervisor = 2,
    /// The acquisition thread.
    Acquisition = 3,
}

/// What a console reads while a test runs (see [`RigOptions::monitor`](crate::RigOptions)).
#[derive(Debug, Default)]
pub struct RigMonitor {
    threads: [AtomicU8; 4],
    supervisor: AtomicU8,
    fault_code: AtomicU32,
    fault_value: AtomicU64,
    fault_at_s: AtomicU64,
    frames_lost: AtomicU64,
    overruns: AtomicU64,
    t_s: AtomicU64,
}

/// A consistent-enough copy of a [`RigMonitor`] (each value read on its own).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MonitorSnapshot {
    /// Control, movements, supervisor, acquisition.
    pub threads: [ThreadState; 4],
    /// The supervisor's state.
    pub supervisor: SupervisorState,
    /// The fault raised, if any.
    pub fault: Option<Fault>,
    /// Sensor frames lost so far (gaps in the sequence).
    pub frames_lost: u64,
    /// Control steps that overran their period so far.
    pub overruns: u64,
    /// Bench time of the newest frame, s.
    pub t_s: f64,
}

impl RigMonitor {
    /// A monitor of a test not started: every thread idle.
    #[must_use]
    pub fn new() -> RigMonitor {
        RigMonitor::default()
    }

    pub(crate) fn set_thread(&self, t: RigThread, s: ThreadState) {
        self.threads[t as usize].store(s as u8, Ordering::Release);
    }

    pub(crate) fn set_fault(&self, f: Fault, fail_safe: bool) {
        if self.fault_code.load(Ordering::Acquire) == 0 {
            self.fault_value.store(f.value.to_bits(), Ordering::Relaxed);
            self.fault_at_s.store(f.at_s.to_bits(), Ordering::Relaxed);
            self.fault_code.store(f.kind as u32, Ordering::Release);
        }
        let s = if fail_safe {
            SupervisorState::FailSafe
        } else {
            SupervisorState::Fault
        };
        self.supervisor.fetch_max(s as u8, Ordering::AcqRel);
    }

    pub(crate) fn add_frames_lost(&self, n: u64) {
        if n > 0 {
            self.frames_lost.fetch_add(n, Ordering::Relaxed);
        }
    }

    pub(crate) fn set_overruns(&self, n: u64) {
        self.overruns.store(n, Ordering::Relaxed);
    }

    pub(crate) fn set_t_s(&self, t_s: f64) {
        self.t_s.store(t_s.to_bits(), Ordering::Relaxed);
    }

    /// The values now.
    #[must_use]
    pub fn snapshot(&self) -> MonitorSnapshot {
        let code = self.fault_code.load(Ordering::Acquire);
        let fault = FaultKind::from_code(code).map(|kind| Fault {
            kind,
            value: f64::from_bits(self.fault_value.load(Ordering::Relaxed)),
            at_s: f64::from_bits(self.fault_at_s.load(Ordering::Relaxed)),
        });
        let sup = match self.supervisor.load(Ordering::Acquire) {
            2 => SupervisorState::FailSafe,
            1 => SupervisorState::Fault,
            _ => SupervisorState::Ok,
        };
        MonitorSnapshot {
            threads: std::array::from_fn(|i| {
                ThreadState::from_code(self.threads[i].load(Ordering::Acquire))
            }),
            supervisor: sup,
            fault,
            frames_lost: self.frames_lost.load(Ordering::Relaxed),
            overruns: self.overruns.load(Ordering::Relaxed),
            t_s: f64::from_bits(self.t_s.load(Ordering::Relaxed)),
        }
    }
}
