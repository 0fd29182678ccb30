//! The bench's real-time pace, shared by the in-process bench ([`crate::SimLink`]) and the virtual
//! bench over UDP ([`crate::server`]): the plant steps against the wall clock, a sensor frame is
//! published every sensor period of plant time, the newest command is applied when it arrives, and
//! the watchdog releases the valve when commands stop.
//!
//! The caller owns the clock and the transport: it passes the nanoseconds elapsed since the test
//! started, hands over each command, and sends the frames `advance` emits. This keeps the stepping
//! code in one place and makes it testable without a clock.

use std::time::Duration;

use crate::{BenchEngine, CommandFrame, SensorFrame, WATCHDOG_PERIODS};

/// Most plant ticks stepped in one [`RealTimeStepper::advance`]: 50 ms of plant time at the
/// default 0.1 ms step. A bench further behind catches up over several calls (and its frames
/// come late, which the main application sees from their timestamps).
pub const MAX_BATCH_TICKS: u64 = 500;

/// A [`BenchEngine`] stepped against the wall clock. No allocation after [`RealTimeStepper::new`].
#[derive(Debug, Clone)]
pub struct RealTimeStepper {
    engine: BenchEngine,
    /// The plant step in ns (a whole number when the step is a whole number of ns).
    dt_ns: f64,
    ticks_per_frame: u64,
    next_frame_tick: u64,
    watchdog_ns: u64,
    last_command_ns: u64,
    watchdog_tripped: bool,
    watchdog_trips: u64,
    commands: u64,
}

impl RealTimeStepper {
    /// Starts the pace with the bench at its current tick (taken as wall-clock time 0); the
    /// watchdog fires after [`WATCHDOG_PERIODS`] × `control_period` without a command.
    #[must_use]
    pub fn new(engine: BenchEngine, control_period: Duration) -> Self {
        let d = engine.description();
        let dt_s = d.dt_s;
        let raw_ns = dt_s * 1e9;
        let dt_ns = if (raw_ns - raw_ns.round()).abs() < 1e-6 {
            raw_ns.round()
        } else {
            raw_ns
        };
        let ticks_per_frame = ((d.sensor_period_s / dt_s).round() as u64).max(1);
        let next_frame_tick = engine.tick();
        let watchdog_ns = u64::try_from(control_period.as_nanos()).unwrap_or(u64::MAX / 4)
            * WATCHDOG_PERIODS as u64;
        Self {
            engine,
            dt_ns,
            ticks_per_frame,
            next_frame_tick,
            watchdog_ns,
            last_command_ns: 0,
            watchdog_tripped: false,
            watchdog_trips: 0,
            commands: 0,
        }
    }

    /// The engine (true state, for inspection).
    #[must_use]
    pub fn engine(&self) -> &BenchEngine {
        &self.engine
    }

    /// Gives the engine back (at the end of a test).
    #[must_use]
    pub fn into_engine(self) -> BenchEngine {
        self.engine
    }

    /// Plant ticks per sensor frame.
    #[must_use]
    pub fn ticks_per_frame(&self) -> u64 {
        self.ticks_per_frame
    }

    /// How often the watchdog has released the valve in this test.
    #[must_use]
    pub fn watchdog_trips(&self) -> u64 {
        self.watchdog_trips
    }

    /// Commands applied in this test.
    #[must_use]
    pub fn commands(&self) -> u64 {
        self.commands
    }

    /// Applies a command that arrived at `now_ns`. Call [`RealTimeStepper::advance`] up to
    /// `now_ns` first, so that the previous command holds until then.
    pub fn command(&mut self, command: &CommandFrame, now_ns: u64) {
        self.engine.apply(command);
        self.last_command_ns = now_ns;
        self.watchdog_tripped = false;
        self.commands += 1;
    }

    /// The end of the test: releases the valve (zero command) and holds the actuators.
    pub fn release(&mut self) {
        self.engine.release(false);
    }

    /// The watchdog: releases the valve and holds the actuators when no command came for
    /// [`WATCHDOG_PERIODS`] control periods up to `now_ns`. Call it after the commands that
    /// queued have been handed over ([`RealTimeStepper::command`]), so that a bench that was
    /// itself late (a stall of its process) does not mistake its own lateness for a silent rig.
    pub fn watchdog(&mut self, now_ns: u64) {
        if !self.watchdog_tripped && now_ns.saturating_sub(self.last_command_ns) > self.watchdog_ns
        {
            self.engine.release(true);
            self.watchdog_tripped = true;
            self.watchdog_trips += 1;
        }
    }

    /// Steps the plant up to the tick of wall-clock time `now_ns` (at most
    /// [`MAX_BATCH_TICKS`] ticks), handing `emit` the frame of every frame tick reached, stamped
    /// `now_ns`. A bench whose state went non-finite steps no more but still emits a frame per
    /// sensor period (its status says why). Returns the wall-clock time of the next frame, ns:
    /// when to call again at the latest.
    pub fn advance(&mut self, now_ns: u64, mut emit: impl FnMut(&SensorFrame)) -> u64 {
        let target_tick = (now_ns as f64 / self.dt_ns) as u64;
        let mut tick = self.engine.tick();
        let mut stepped = 0;
        loop {
            if tick >= self.next_frame_tick && self.next_frame_tick <= target_tick {
                let f = self.engine.sensor_frame(now_ns);
                emit(&f);
                self.next_frame_tick += self.ticks_per_frame;
            }
            if self.engine.is_halted() {
                // No more plant time: frames follow the wall clock.
                while self.next_frame_tick <= target_tick {
                    self.next_frame_tick += self.ticks_per_frame;
                }
                break;
            }
            if tick >= target_tick || stepped >= MAX_BATCH_TICKS {
                break;
            }
            self.engine.step();
            tick = self.engine.tick();
            stepped += 1;
        }
        (self.next_frame_tick as f64 * self.dt_ns) as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use absbench_plant::BenchConfig;

    fn stepper() -> RealTimeStepper {
        let engine = BenchEngine::new(BenchConfig::default()).unwrap();
        RealTimeStepper::new(engine, Duration::from_millis(10))
    }

    #[test]
    fn the_plant_follows_the_clock_and_frames_come_every_sensor_period() {
        let mut s = stepper();
        let mut ticks = Vec::new();
        let mut next = 0;
        for k in 0..=100u64 {
            // A caller waking every 0.25 ms, with a command each 10 ms.
            let now = k * 250_000;
            next = s.advance(now, |f| ticks.push(f.tick));
            if k % 40 == 0 {
                s.command(&CommandFrame::default(), now);
            }
        }
        assert_eq!(s.engine().tick(), 250);
        assert_eq!(ticks, (0..=25).map(|i| i * 10).collect::<Vec<_>>());
        assert_eq!(next, 26_000_000);
        assert_eq!(s.watchdog_trips(), 0);
    }

    #[test]
    fn catching_up_is_bounded_and_emits_every_frame_tick() {
        let mut s = stepper();
        let mut n = 0;
        s.advance(1_000_000_000, |_| n += 1);
        assert_eq!(s.engine().tick(), MAX_BATCH_TICKS);
        assert_eq!(n, MAX_BATCH_TICKS / 10 + 1);
    }

    #[test]
    fn the_watchdog_releases_after_three_control_periods_without_a_command() {
        let mut s = stepper();
        let mut status = 0;
        s.command(&CommandFrame::default(), 0);
        s.advance(30_000_000, |f| status = f.status);
        s.watchdog(30_000_000);
        assert_eq!(status & crate::status::WATCHDOG, 0);
        s.advance(31_000_000, |f| status = f.status);
        s.watchdog(31_000_000);
        s.advance(32_000_000, |f| status = f.status);
        assert_ne!(status & crate::status::WATCHDOG, 0);
        assert_eq!(s.watchdog_trips(), 1);
        s.command(&CommandFrame::default(), 32_500_000);
        s.advance(33_000_000, |f| status = f.status);
        assert_eq!(status & crate::status::WATCHDOG, 0);
    }

    #[test]
    fn a_stalled_bench_applies_the_queued_command_before_its_watchdog_looks() {
        let mut s = stepper();
        s.command(&CommandFrame::default(), 0);
        // The bench's own process stalls for 50 ms; the rig's command waited in the queue.
        s.advance(50_000_000, |_| {});
        s.command(&CommandFrame::default(), 50_000_000);
        s.watchdog(50_000_000);
        assert_eq!(s.watchdog_trips(), 0);
    }
}
