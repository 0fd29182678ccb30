//! Real-time support: the monotonic clock and its absolute wait, SCHED_FIFO for the control
//! thread, locked memory. The crate's only module with `unsafe` (one call to the C library, with
//! its `SAFETY:` note); where the system refuses, the caller is told why and the rig runs anyway.
#![allow(unsafe_code)]

use nix::errno::Errno;
use nix::sys::time::TimeSpec;
use nix::time::{ClockId, ClockNanosleepFlags, clock_gettime, clock_nanosleep};

/// The rig's clock: `CLOCK_MONOTONIC`, in nanoseconds since the clock was made (the start of the
/// test). Every thread shares one, so their times compare.
#[derive(Debug, Clone, Copy)]
pub struct Clock {
    base_ns: i128,
}

fn ts_ns(ts: TimeSpec) -> i128 {
    i128::from(ts.tv_sec()) * 1_000_000_000 + i128::from(ts.tv_nsec())
}

fn monotonic_ns() -> i128 {
    // CLOCK_MONOTONIC cannot fail on Linux with a valid clock id; 0 keeps the rig going if it did.
    clock_gettime(ClockId::CLOCK_MONOTONIC).map_or(0, ts_ns)
}

impl Clock {
    /// A clock whose zero is now.
    #[must_use]
    pub fn start() -> Self {
        Self {
            base_ns: monotonic_ns(),
        }
    }

    /// Nanoseconds since the start (0 before it).
    #[must_use]
    pub fn now_ns(&self) -> u64 {
        u64::try_from(monotonic_ns() - self.base_ns).unwrap_or(0)
    }

    /// Sleeps until the absolute time `deadline_ns` (since the start): `clock_nanosleep` with
    /// `TIMER_ABSTIME`, so that a period driven by it does not drift. Returns at once if the
    /// deadline has passed; resumes after a signal. No allocation.
    pub fn sleep_until_ns(&self, deadline_ns: u64) {
        let abs = self.base_ns + i128::from(deadline_ns);
        let secs = i64::try_from(abs / 1_000_000_000).unwrap_or(i64::MAX);
        let nanos = i64::try_from(abs % 1_000_000_000).unwrap_or(0);
        let ts = TimeSpec::new(secs, nanos);
        loop {
            match clock_nanosleep(
                ClockId::CLOCK_MONOTONIC,
                ClockNanosleepFlags::TIMER_ABSTIME,
                &ts,
            ) {
                Err(Errno::EINTR) => continue,
                _ => return,
            }
        }
    }

    /// Sleeps until `deadline_ns − spin_ns` ([`Clock::sleep_until_ns`]), then spins on the clock
    /// until `deadline_ns`: the last stretch does not depend on the timer's wake-up latency
    /// (which on a virtual machine is tens of µs to ms). Costs `spin_ns` of CPU per wait.
    pub fn wait_until_ns(&self, deadline_ns: u64, spin_ns: u64) {
        self.sleep_until_ns(deadline_ns.saturating_sub(spin_ns));
        while self.now_ns() < deadline_ns {
            std::hint::spin_loop();
        }
    }
}

/// Priority of the control thread under SCHED_FIFO (1–99; below the kernel's own threads at 99
/// and above the usual IRQ threads at 50: a design choice).
pub const CONTROL_PRIORITY: i32 = 80;

/// Puts the calling thread under SCHED_FIFO at `priority`.
///
/// # Errors
///
/// The system's refusal, as a sentence (without the right to real-time scheduling: EPERM).
pub fn set_fifo(priority: i32) -> Result<(), String> {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: `pthread_self()` is the calling thread, alive for the call; `param` is a valid,
    // initialised `sched_param` that outlives the call, which only reads it.
    let rc = unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) };
    if rc == 0 {
        Ok(())
    } else {
        Err(format!(
            "SCHED_FIFO refused ({}): the control thread runs at normal priority",
            Errno::from_raw(rc).desc()
        ))
    }
}

/// Locks the process's memory (`mlockall(MCL_CURRENT | MCL_FUTURE)`) when the memory-lock limit
/// allows it without bound, or when running as root (whose `CAP_IPC_LOCK` lifts the limit); with
/// a finite limit and no privilege it does not try, since every later allocation past the limit
/// would then fail.
///
/// # Errors
///
/// Why the memory stays unlocked, as a sentence.
pub fn lock_memory() -> Result<(), String> {
    use nix::sys::mman::{MlockAllFlags, mlockall};
    use nix::sys::resource::{RLIM_INFINITY, Resource, getrlimit};
    let root = nix::unistd::geteuid().is_root();
    match getrlimit(Resource::RLIMIT_MEMLOCK) {
        Ok((soft, _)) if soft == RLIM_INFINITY || root => {
            mlockall(MlockAllFlags::MCL_CURRENT | MlockAllFlags::MCL_FUTURE)
                .map_err(|e| format!("memory not locked: mlockall failed ({})", e.desc()))
        }
        Ok((soft, _)) => Err(format!(
            "memory not locked: the memory-lock limit is {soft} bytes (RLIMIT_MEMLOCK), not unlimited"
        )),
        Err(e) => Err(format!(
            "memory not locked: reading RLIMIT_MEMLOCK failed ({})",
            e.desc()
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_absolute_wait_never_returns_before_its_deadline() {
        let c = Clock::start();
        let mut deadline = c.now_ns();
        for _ in 0..20 {
            deadline += 1_000_000;
            c.sleep_until_ns(deadline);
            assert!(c.now_ns() >= deadline);
        }
        // A deadline in the past returns at once.
        c.sleep_until_ns(0);
    }
}
