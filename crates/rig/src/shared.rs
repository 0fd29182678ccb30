//! What the four threads share: the clock, the fault, the newest readings and setpoints (each a
//! lock-free single-value buffer), and the flags that end the test.

use std::sync::atomic::{AtomicBool, AtomicU64};

use crate::cell::SeqCell;
use crate::fault::FaultCell;
use crate::rt::Clock;

/// Indices into [`Shared::readings`].
pub(crate) mod reading {
    /// Bench time of the newest frame, s.
    pub const T: usize = 0;
    /// Measured wheel speed, rad/s.
    pub const WHEEL: usize = 1;
    /// Measured brake pressure, Pa.
    pub const PRESSURE: usize = 2;
    /// Measured belt speed, m/s.
    pub const BELT: usize = 3;
    /// Belt travel, m.
    pub const DISTANCE: usize = 4;
    /// The controller's fault flags at its last step.
    pub const CONTROLLER_FAULT: usize = 5;
    /// Control steps in a row that overran their period.
    pub const OVERRUNS: usize = 6;
    /// Number of values.
    pub const N: usize = 7;
}

/// State shared by the rig's threads.
#[derive(Debug)]
pub(crate) struct Shared {
    pub clock: Clock,
    pub fault: FaultCell,
    /// Set when the test is over: the helper threads end.
    pub done: AtomicBool,
    /// Set once sensor frames flow: the supervisor watches from then on.
    pub watching: AtomicBool,
    /// The rig's clock when the newest sensor frame arrived, ns.
    pub last_frame_ns: AtomicU64,
    /// The newest readings and controller state (the control thread writes).
    pub readings: SeqCell<{ reading::N }>,
    /// The movement setpoints (the movements thread writes): camber, slip angle, load, lateral.
    pub setpoints: SeqCell<4>,
}
