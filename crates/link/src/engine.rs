//! The simulated bench behind a link: a plant [`Bench`] driven by command frames and read as
//! sensor frames. The in-process bench and the virtual bench (another process, over UDP) both step
//! this engine, so that they apply a command in the same way as the offline runner: setpoints to
//! the movement actuators, the valve voltage through the amplifier map
//! (`amplifier.pressure_for(voltage)`), held until the next command.

use absbench_plant::{Bench, BenchConfig, PlantError, StepOutcome};

use crate::{BenchDescription, CommandFrame, SensorFrame, Truth, status};

/// A plant bench driven by commands, read as sensor frames. No allocation after [`BenchEngine::new`].
#[derive(Debug, Clone)]
pub struct BenchEngine {
    bench: Bench,
    description: BenchDescription,
    valve_pa: f64,
    seq: u64,
    status: u32,
}

impl BenchEngine {
    /// Builds the bench (validating its configuration); the valve starts released.
    ///
    /// # Errors
    ///
    /// Everything [`Bench::new`] refuses.
    pub fn new(config: BenchConfig) -> Result<BenchEngine, PlantError> {
        let description = BenchDescription {
            limits: config.params.limits,
            amplifier: config.amplifier,
            dt_s: config.params.dt_s,
            sensor_period_s: 1e-3,
            rolling_radius_m: config.params.rolling_radius_m,
            initial_speed_mps: config.initial_speed_mps,
        };
        Ok(BenchEngine {
            bench: Bench::new(config)?,
            description,
            valve_pa: 0.0,
            seq: 0,
            status: 0,
        })
    }

    /// The bench's ranges and parameters, for the handshake.
    #[must_use]
    pub fn description(&self) -> &BenchDescription {
        &self.description
    }

    /// The plant bench (true state, for inspection).
    #[must_use]
    pub fn bench(&self) -> &Bench {
        &self.bench
    }

    /// Applies a command: the setpoints to the actuators, the valve voltage through the amplifier
    /// map. Held until the next command. Clears the watchdog bit.
    pub fn apply(&mut self, command: &CommandFrame) {
        self.bench.set_setpoints(&command.setpoints);
        self.valve_pa = self.bench.amplifier().pressure_for(command.valve_voltage_v);
        self.status &= !status::WATCHDOG;
    }

    /// Fail-safe of the bench itself (its watchdog, or the end of a test): zero valve command (the
    /// wheel rolls free) and the actuators hold where they are.
    pub fn release(&mut self, watchdog: bool) {
        self.valve_pa = 0.0;
        self.bench.hold_movements();
        if watchdog {
            self.status |= status::WATCHDOG;
        }
    }

    /// One plant tick with the held valve pressure.
    pub fn step(&mut self) -> StepOutcome {
        let outcome = self.bench.step(self.valve_pa);
        match outcome {
            StepOutcome::Running => {}
            StepOutcome::Stopped => self.status |= status::STOPPED,
            StepOutcome::NonFinite => self.status |= status::NON_FINITE,
        }
        outcome
    }

    /// The plant tick the bench is at.
    #[must_use]
    pub fn tick(&self) -> u64 {
        self.bench.tick()
    }

    /// [`status`] bits of the bench now.
    #[must_use]
    pub fn status(&self) -> u32 {
        self.status
    }

    /// Whether the bench's state went non-finite (stepping further is pointless).
    #[must_use]
    pub fn is_halted(&self) -> bool {
        self.status & status::NON_FINITE != 0
    }

    /// The simulated time of the current tick, ns (the timestamp of lockstep frames).
    #[must_use]
    pub fn sim_time_ns(&self) -> u64 {
        sim_time_ns(self.bench.tick(), self.description.dt_s)
    }

    /// One lockstep command: applies `command`, then steps `ticks_per_command` plant ticks,
    /// handing `emit` a sensor frame at every tick that is a multiple of `ticks_per_frame` and
    /// one at the end (never two at one tick). Stops early at standstill or when the state goes
    /// non-finite (the last frame has [`status::STOPPED`] or [`status::NON_FINITE`]); a bench
    /// already stopped steps no more and emits the frame of its tick. Frames are stamped with the
    /// simulated time, so that a lockstep test is the same wherever it runs. No allocation.
    pub fn step_lockstep(
        &mut self,
        command: &CommandFrame,
        ticks_per_command: u64,
        ticks_per_frame: u64,
        mut emit: impl FnMut(&SensorFrame),
    ) {
        self.apply(command);
        let per_frame = ticks_per_frame.max(1);
        let mut emitted_at = None;
        if self.status & (status::STOPPED | status::NON_FINITE) == 0 {
            for _ in 0..ticks_per_command {
                let outcome = self.step();
                let tick = self.tick();
                let end = !matches!(outcome, StepOutcome::Running);
                if tick.is_multiple_of(per_frame) || end {
                    let f = self.sensor_frame(self.sim_time_ns());
                    emit(&f);
                    emitted_at = Some(tick);
                }
                if end {
                    break;
                }
            }
        }
        if emitted_at != Some(self.tick()) {
            let f = self.sensor_frame(self.sim_time_ns());
            emit(&f);
        }
    }

    /// The sensors' readings at the current tick, as the next frame in sequence (stamped
    /// `sent_ns`), with the true state. Reading twice at one tick reads the same values (the
    /// sensor noise is a function of the seed and the tick).
    pub fn sensor_frame(&mut self, sent_ns: u64) -> SensorFrame {
        let meas = self.bench.measure(0.0);
        let state = *self.bench.state();
        let frame = SensorFrame {
            seq: self.seq,
            sent_ns,
            tick: self.bench.tick(),
            wheel_omega_rad_s: meas.wheel_omega_rad_s,
            brake_pressure_pa: meas.brake_pressure_pa,
            belt_speed_mps: meas.belt_speed_mps,
            belt_distance_m: state.belt_distance_m,
            normal_load_n: state.normal_load_n,
            positions: self.bench.movement_positions(),
            status: self.status,
            truth: Some(Truth {
                state,
                free_rolling_lateral_force_n: self.bench.free_rolling_lateral_force_n(),
            }),
        };
        self.seq += 1;
        frame
    }
}

/// The simulated time of plant tick `tick` at step `dt_s`, ns.
#[must_use]
pub fn sim_time_ns(tick: u64, dt_s: f64) -> u64 {
    // Exact for the steps a bench uses; saturates (never panics) for absurd ones.
    (tick as f64 * dt_s * 1e9).round() as u64
}

#[cfg(test)]
mod tests {
    use super::*;
    use absbench_plant::Setpoints;

    #[test]
    fn a_command_reaches_the_valve_through_the_amplifier_and_release_zeroes_it() {
        let mut e = BenchEngine::new(BenchConfig::default()).unwrap();
        let amp = e.description().amplifier;
        e.apply(&CommandFrame {
            valve_voltage_v: amp.voltage_for(5.0e6),
            setpoints: Setpoints::straight(3300.0),
            ..CommandFrame::default()
        });
        for _ in 0..2000 {
            e.step();
        }
        let f = e.sensor_frame(0);
        assert_eq!(f.tick, 2000);
        let truth = f.truth.unwrap().state;
        assert!(
            truth.caliper_pressure_pa > 4.0e6,
            "{}",
            truth.caliper_pressure_pa
        );
        assert!(f.normal_load_n > 3299.0, "{}", f.normal_load_n);
        assert_eq!(e.sensor_frame(0).seq, 1);
        e.release(true);
        assert_ne!(e.sensor_frame(0).status & status::WATCHDOG, 0);
        for _ in 0..5000 {
            e.step();
        }
        assert!(e.bench().state().caliper_pressure_pa < 1.0e3);
    }
}
