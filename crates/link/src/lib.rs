//! How the bench's main application reaches a bench.
//!
//! A bench is anything that moves a tire and reads its sensors: the simulated bench in the same
//! process, a virtual bench in another process over UDP, or (later) real I/O. The main application
//! sees it only through [`BenchLink`]: a handshake that reports the bench's ranges and parameters
//! ([`BenchDescription`]), command frames out ([`CommandFrame`]: the valve's amplifier voltage and the
//! movement setpoints) and sensor frames in ([`SensorFrame`]: what a real bench's sensors give).
//! Every frame carries a sequence number and a timestamp; a link counts what it lost, what came
//! late, twice or out of order ([`LinkStats`]).
//!
//! The links: [`SimLink`] (the simulated bench in the same process, lockstep or real time) and
//! [`UdpLink`] (a bench over UDP, `docs/wire-protocol.md`); [`VirtualBench`] is the bench's side of
//! the protocol. Both simulated benches step the same [`BenchEngine`], in real time through the
//! same [`RealTimeStepper`].

use std::time::Duration;

pub mod engine;
pub mod realtime;
pub mod seq;
pub mod server;
pub mod sim;
pub mod udp;
pub mod wire;

pub use engine::BenchEngine;
pub use realtime::RealTimeStepper;
pub use seq::SeqTracker;
pub use server::{ServerOptions, VirtualBench};
pub use sim::SimLink;
pub use udp::UdpLink;

use absbench_plant::{BenchLimits, BenchState, Setpoints, ValveAmplifier};

/// The wire protocol's version; a frame of another version is counted and ignored.
pub const PROTOCOL_VERSION: u16 = 1;

/// What a bench reports in the handshake, before a test: its ranges and parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchDescription {
    /// The bench's range table (belt speed, load, pressure, movement ranges and rates).
    pub limits: BenchLimits,
    /// The valve amplifier's voltage–pressure map.
    pub amplifier: ValveAmplifier,
    /// The bench's own plant step, s.
    pub dt_s: f64,
    /// Period of the bench's sensor frames in real time, s (1 kHz: 1e-3).
    pub sensor_period_s: f64,
    /// Rolling radius, m (for the supervisor's wheel-speed plausibility check).
    pub rolling_radius_m: f64,
    /// Belt speed at the start of the test, m/s.
    pub initial_speed_mps: f64,
}

/// How the bench advances during a test.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pace {
    /// The bench steps itself against the wall clock and streams sensor frames every
    /// `sensor_period_s`. Its watchdog releases the valve and holds the actuators when no command
    /// came for 3 control periods.
    RealTime {
        /// The main application's control period (the watchdog's unit).
        control_period: Duration,
    },
    /// The bench advances only when told: on each command frame it steps `ticks_per_command`
    /// plant ticks, sending a sensor frame every `ticks_per_frame` ticks, the last one at the end.
    Lockstep {
        /// Plant ticks per command (one control period).
        ticks_per_command: u64,
        /// Plant ticks per sensor frame (the record interval).
        ticks_per_frame: u64,
    },
}

/// Shortest control period a real-time test may ask for.
pub const MIN_CONTROL_PERIOD: Duration = Duration::from_millis(1);
/// Longest control period a real-time test may ask for.
pub const MAX_CONTROL_PERIOD: Duration = Duration::from_secs(1);
/// Most plant ticks per lockstep command or frame.
pub const MAX_LOCKSTEP_TICKS: u64 = 1_000_000;

impl Pace {
    /// Checks the pace's parameters: a control period in [`MIN_CONTROL_PERIOD`,
    /// `MAX_CONTROL_PERIOD`], lockstep ticks per command and per frame in [1,
    /// `MAX_LOCKSTEP_TICKS`].
    ///
    /// # Errors
    ///
    /// A sentence naming the parameter, its value and the range.
    pub fn validate(&self) -> Result<(), String> {
        match *self {
            Pace::RealTime { control_period } => {
                if (MIN_CONTROL_PERIOD..=MAX_CONTROL_PERIOD).contains(&control_period) {
                    Ok(())
                } else {
                    Err(format!(
                        "control period {control_period:?} is outside \
                         [{MIN_CONTROL_PERIOD:?}, {MAX_CONTROL_PERIOD:?}]"
                    ))
                }
            }
            Pace::Lockstep {
                ticks_per_command,
                ticks_per_frame,
            } => {
                let ok = |t: u64| (1..=MAX_LOCKSTEP_TICKS).contains(&t);
                if ok(ticks_per_command) && ok(ticks_per_frame) {
                    Ok(())
                } else {
                    Err(format!(
                        "lockstep needs ticks per command ({ticks_per_command}) and per frame \
                         ({ticks_per_frame}) in [1, {MAX_LOCKSTEP_TICKS}]"
                    ))
                }
            }
        }
    }
}

/// A command from the main application to the bench.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CommandFrame {
    /// Sequence number, from 0, +1 per command.
    pub seq: u64,
    /// The sender's monotonic clock when sent, ns since its test started.
    pub sent_ns: u64,
    /// The plant tick of the sensor frame this command was computed from.
    pub tick: u64,
    /// The valve's command as the amplifier voltage, V.
    pub valve_voltage_v: f64,
    /// The movement actuators' setpoints.
    pub setpoints: Setpoints,
}

/// Bits of [`SensorFrame::status`].
pub mod status {
    /// The bench's watchdog released the valve and holds the actuators (no command for 3 control
    /// periods).
    pub const WATCHDOG: u32 = 1 << 0;
    /// The belt has stopped: the test is over on the bench's side.
    pub const STOPPED: u32 = 1 << 1;
    /// A bench state quantity went non-finite.
    pub const NON_FINITE: u32 = 1 << 2;
}

/// What the bench's sensors read at one plant tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SensorFrame {
    /// Sequence number, from 0, +1 per frame.
    pub seq: u64,
    /// The bench's monotonic clock when sent, ns since its test started.
    pub sent_ns: u64,
    /// The plant tick the readings belong to.
    pub tick: u64,
    /// Measured wheel angular speed, rad/s.
    pub wheel_omega_rad_s: f64,
    /// Measured brake (line) pressure, Pa.
    pub brake_pressure_pa: f64,
    /// Measured belt speed, m/s.
    pub belt_speed_mps: f64,
    /// Belt travel since the start (drum encoder), m.
    pub belt_distance_m: f64,
    /// Measured vertical load, N.
    pub normal_load_n: f64,
    /// The movement actuators' measured positions.
    pub positions: Setpoints,
    /// [`status`] bits.
    pub status: u32,
    /// A simulated bench's true state at that tick (a real bench has none): lets the main
    /// application record the same trace as an offline run.
    pub truth: Option<Truth>,
}

/// A simulated bench's true state, sent along with its sensor readings.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Truth {
    /// The bench's state.
    pub state: BenchState,
    /// [`absbench_plant::Bench::free_rolling_lateral_force_n`] at that tick, N.
    pub free_rolling_lateral_force_n: f64,
}

/// What a link counted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LinkStats {
    /// Sensor frames received and used.
    pub frames_received: u64,
    /// Sensor frames never received (gaps in the sequence numbers).
    pub frames_lost: u64,
    /// Sensor frames that arrived after a newer one (out of order): counted, not used.
    pub frames_late: u64,
    /// Sensor frames received twice: counted, not used.
    pub frames_duplicated: u64,
    /// Datagrams of a wrong version, length or kind, or garbage: counted and ignored.
    pub datagrams_malformed: u64,
    /// Commands sent.
    pub commands_sent: u64,
}

/// Control periods without a command after which a bench's watchdog releases the valve.
pub const WATCHDOG_PERIODS: u32 = 3;

/// Errors of a link.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// No bench answered the handshake at `addr` within `waited`.
    #[error("no bench answers at {addr} (waited {waited:?})")]
    Unreachable {
        /// The bench's address.
        addr: String,
        /// How long the link waited.
        waited: Duration,
    },
    /// The bench's address does not parse or resolve.
    #[error("bench address `{addr}`: {reason}")]
    BadAddress {
        /// The address as given.
        addr: String,
        /// What is wrong.
        reason: String,
    },
    /// The bench is running another test.
    #[error("the bench at {addr} is busy with another test")]
    Busy {
        /// The bench's address.
        addr: String,
    },
    /// The bench refused the test, saying why.
    #[error("the bench refused the test: {0}")]
    Refused(String),
    /// An I/O error of the transport.
    #[error("link: {0}")]
    Io(#[from] std::io::Error),
    /// The bench itself failed (an in-process bench's plant error).
    #[error("bench: {0}")]
    Bench(String),
}

/// The main application's connection to a bench. One owner (the control thread) drives it:
/// read the sensors, compute, write the command (as ros2_control's read → update → write).
pub trait BenchLink: Send {
    /// The bench's ranges and parameters, from the handshake.
    fn description(&self) -> &BenchDescription;

    /// Starts the test at the given pace.
    ///
    /// # Errors
    ///
    /// [`LinkError`] when the bench cannot start.
    fn start(&mut self, pace: Pace) -> Result<(), LinkError>;

    /// Sends a command. Must not block and must not allocate.
    ///
    /// # Errors
    ///
    /// [`LinkError::Io`] when the transport fails.
    fn send_command(&mut self, command: &CommandFrame) -> Result<(), LinkError>;

    /// The next sensor frame in sequence, waiting at most `timeout`; `Ok(None)` when none came.
    /// Lost, late, duplicated and malformed frames are counted in [`BenchLink::stats`] and never
    /// returned. Must not allocate.
    ///
    /// # Errors
    ///
    /// [`LinkError::Io`] when the transport fails.
    fn recv_sensor(&mut self, timeout: Duration) -> Result<Option<SensorFrame>, LinkError>;

    /// Ends the test: the bench releases the valve (zero command) and holds the actuators.
    ///
    /// # Errors
    ///
    /// [`LinkError::Io`] when the transport fails.
    fn stop(&mut self) -> Result<(), LinkError>;

    /// What the link has counted so far.
    fn stats(&self) -> LinkStats;
}
