//! Faults: what the supervisor (or the control thread itself) found, raised through one atomic so
//! that the control thread sees it at its next step without a lock. The first fault wins.

use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};

/// What went wrong during a test.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum FaultKind {
    /// No sensor frame for 3 control periods (the bench is silent).
    SilentBench = 1,
    /// A reading was not finite.
    NonFiniteReading = 2,
    /// The wheel turned faster than the belt allows (ω·re above the belt speed by more than 20 %).
    WheelTooFast = 3,
    /// The brake pressure reading is outside the sensor's range.
    PressureOutOfRange = 4,
    /// The controller raised fault flags.
    ControllerFault = 5,
    /// Control steps overran their period too many times in a row.
    Overruns = 6,
    /// The controller's command was not finite.
    NonFiniteCommand = 7,
    /// The bench reported a non-finite state.
    BenchNonFinite = 8,
    /// The link to the bench failed.
    Link = 9,
    /// The trace could not be written (a full disk) or the acquisition fell behind.
    Acquisition = 10,
    /// The bench's watchdog released the valve (it missed our commands).
    BenchWatchdog = 11,
    /// The operator asked for the fail-safe (the console's stop button).
    Operator = 12,
}

impl FaultKind {
    pub(crate) fn from_code(c: u32) -> Option<FaultKind> {
        use FaultKind::*;
        [
            SilentBench,
            NonFiniteReading,
            WheelTooFast,
            PressureOutOfRange,
            ControllerFault,
            Overruns,
            NonFiniteCommand,
            BenchNonFinite,
            Link,
            Acquisition,
            BenchWatchdog,
            Operator,
        ]
        .into_iter()
        .find(|k| *k as u32 == c)
    }
}

/// A raised fault: its kind, the value that tripped it, and when (bench time, s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fault {
    /// What went wrong.
    pub kind: FaultKind,
    /// The offending value (the silence in s, the reading, the flags, the overrun count).
    pub value: f64,
    /// Bench time of the fault, s.
    pub at_s: f64,
}

impl Fault {
    /// The fault as a sentence, for `summary.json`'s `reason`.
    #[must_use]
    pub fn reason(&self, control_period_s: f64, max_overruns: u32) -> String {
        let v = self.value;
        match self.kind {
            FaultKind::SilentBench => format!(
                "the bench is silent: no sensor frame for {:.1} ms (more than 3 control periods of {} ms)",
                v * 1e3,
                control_period_s * 1e3
            ),
            FaultKind::NonFiniteReading => {
                format!("implausible reading: a sensor value is not finite ({v})")
            }
            FaultKind::WheelTooFast => format!(
                "implausible reading: wheel speed {v:.2} rad/s is more than 20 % above the belt speed over the rolling radius"
            ),
            FaultKind::PressureOutOfRange => {
                format!(
                    "implausible reading: brake pressure {v:.0} Pa is outside the sensor's range"
                )
            }
            FaultKind::ControllerFault => {
                format!("the controller raised fault flags {:#x}", v as u32)
            }
            FaultKind::Overruns => format!(
                "{v} control steps in a row overran their period (at most {max_overruns} allowed)"
            ),
            FaultKind::NonFiniteCommand => "the controller's command is not finite".to_owned(),
            FaultKind::BenchNonFinite => "the bench's state went non-finite".to_owned(),
            FaultKind::Link => "the link to the bench failed".to_owned(),
            FaultKind::Acquisition => {
                "the acquisition failed: the trace could not be written or kept".to_owned()
            }
            FaultKind::BenchWatchdog => {
                "the bench's watchdog released the valve (no command for 3 control periods)"
                    .to_owned()
            }
            FaultKind::Operator => "stopped by the operator from the console".to_owned(),
        }
    }
}

/// The one place a fault is raised and read: lock-free, first fault wins.
#[derive(Debug, Default)]
pub struct FaultCell {
    claimed: AtomicU32,
    code: AtomicU32,
    value: AtomicU64,
    at_s: AtomicU64,
}

impl FaultCell {
    /// Raises `fault` unless one is already raised; returns whether this one won.
    pub fn raise(&self, fault: Fault) -> bool {
        // Claimed first; value and time, then the code: a reader that sees the code sees them.
        if self
            .claimed
            .compare_exchange(0, 1, Ordering::AcqRel, Ordering::Acquire)
            .is_err()
        {
            return false;
        }
        self.value.store(fault.value.to_bits(), Ordering::Relaxed);
        self.at_s.store(fault.at_s.to_bits(), Ordering::Relaxed);
        self.code.store(fault.kind as u32, Ordering::Release);
        true
    }

    /// The raised fault, if any.
    #[must_use]
    pub fn get(&self) -> Option<Fault> {
        let kind = FaultKind::from_code(self.code.load(Ordering::Acquire))?;
        Some(Fault {
            kind,
            value: f64::from_bits(self.value.load(Ordering::Relaxed)),
            at_s: f64::from_bits(self.at_s.load(Ordering::Relaxed)),
        })
    }

    /// Whether a fault is raised.
    #[must_use]
    pub fn is_raised(&self) -> bool {
        self.code.load(Ordering::Acquire) != 0
    }
}
