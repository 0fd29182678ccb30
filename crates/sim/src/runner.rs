//! The closed-loop runner: the bench at its own fixed step, the controller every control period with
//! its command held in between (zero-order hold), and the trace recorded at the record rate.
//!
//! Per plant tick `k` (integer ticks, `t_s = k · dt_s`, never accumulated):
//!
//! ```text
//! if k % N_control == 0 { demand = schedule(t); meas = bench.measure(demand);
//!                         meas.truth = Some(bench.truth()) only if ctrl.wants_truth();
//!                         cmd = ctrl.step(&meas, control_period_s, &mut signals); check finiteness }
//! if k % N_record == 0  { trace.push(..) }
//! bench.step(cmd)       // stops at standstill (belt speed < stop speed)
//! ```

use absbench_control::ControlError;
use absbench_core::{BrakeCommand, Controller, Measurement, Signals};
use absbench_plant::{Bench, BenchState, PlantError, Schedule, StepOutcome};

use crate::scenario::Scenario;
use crate::trace::{Trace, TrueRow};

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum StopReason {
    /// The scenario's duration elapsed.
    EndTime,
    /// The belt speed fell below the stop speed.
    Standstill,
}

/// Errors of the runner.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A simulated value went non-finite; the run stopped there.
    #[error("non-finite value in `{channel}` at t = {t_s} s")]
    NonFinite {
        /// Simulated time, s.
        t_s: f64,
        /// The channel that went non-finite.
        channel: &'static str,
    },
    /// The bench could not be built.
    #[error("bench: {0}")]
    Plant(#[from] PlantError),
    /// The controller could not be built.
    #[error("controller: {0}")]
    Control(#[from] ControlError),
}

/// A failed run: the error and everything recorded before it.
#[derive(Debug, thiserror::Error)]
#[error("{error}")]
pub struct RunError {
    /// The samples recorded up to the failure.
    pub trace: Trace,
    /// What went wrong.
    #[source]
    pub error: SimError,
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// Every recorded sample.
    pub trace: Trace,
    /// Why the run ended.
    pub stop: StopReason,
}

/// A bench, a controller and the driver's demand, ready to run.
pub struct Runner {
    bench: Bench,
    controller: Box<dyn Controller>,
    demand: Schedule,
    control_period_s: f64,
    ticks_per_control: u64,
    ticks_per_record: u64,
    total_ticks: u64,
    rolling_radius_m: f64,
}

impl std::fmt::Debug for Runner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Runner")
            .field("controller", &self.controller.name())
            .field("ticks_per_control", &self.ticks_per_control)
            .field("ticks_per_record", &self.ticks_per_record)
            .field("total_ticks", &self.total_ticks)
            .finish_non_exhaustive()
    }
}

fn row(s: &BenchState, rolling_radius_m: f64) -> TrueRow {
    TrueRow {
        t_s: s.t_s,
        belt_speed_mps: s.belt_speed_mps,
        belt_distance_m: s.belt_distance_m,
        wheel_omega_rad_s: s.wheel_omega_rad_s,
        rolling_radius_m,
        slip: s.slip,
        mu: s.mu,
        peak_mu: s.peak_mu,
        peak_slip: s.peak_slip,
        caliper_pressure_pa: s.caliper_pressure_pa,
        brake_torque_nm: s.brake_torque_nm,
        tire_force_n: s.tire_force_n,
        normal_load_n: s.normal_load_n,
        pad_friction: s.pad_friction,
        segment: s.segment,
    }
}

impl Runner {
    /// Builds the bench and the scenario's controller.
    ///
    /// # Errors
    ///
    /// [`SimError::Plant`] or [`SimError::Control`] if either cannot be built (e.g. a `.fis` file).
    pub fn new(scenario: &Scenario) -> Result<Runner, SimError> {
        let controller = absbench_control::build(&scenario.controller)?;
        Self::with_controller(scenario, controller)
    }

    /// Builds the bench of `scenario` around a given controller.
    ///
    /// # Errors
    ///
    /// [`SimError::Plant`] if the bench cannot be built.
    pub fn with_controller(
        scenario: &Scenario,
        controller: Box<dyn Controller>,
    ) -> Result<Runner, SimError> {
        let bench = Bench::new(scenario.bench_config()?)?;
        Ok(Runner {
            bench,
            controller,
            demand: scenario.demand.clone(),
            control_period_s: scenario.control_period_s,
            ticks_per_control: scenario.ticks_per_control(),
            ticks_per_record: scenario.ticks_per_record(),
            total_ticks: scenario.total_ticks(),
            rolling_radius_m: scenario.bench.rolling_radius_m,
        })
    }

    /// The number of samples a full run records (an upper bound, for [`Trace::with_capacity`]).
    #[must_use]
    pub fn trace_capacity(&self) -> usize {
        (self.total_ticks / self.ticks_per_record) as usize + 2
    }

    /// The bench (true state, for inspection).
    #[must_use]
    pub fn bench(&self) -> &Bench {
        &self.bench
    }

    /// Runs to the end time or standstill, appending samples to `trace`. Does not allocate when `trace`
    /// has [`Runner::trace_capacity`] spare room.
    ///
    /// # Errors
    ///
    /// [`SimError::NonFinite`] if the command, the belt speed or the wheel speed goes non-finite
    /// (checked once per control period); `trace` keeps what was recorded before.
    pub fn run_into(&mut self, trace: &mut Trace) -> Result<StopReason, SimError> {
        let wants_truth = self.controller.wants_truth();
        let mut cmd = BrakeCommand::default();
        let mut meas = Measurement::default();
        let mut signals = Signals::default();
        let mut demand_pa = 0.0;
        let start = self.bench.tick();
        let mut k: u64 = 0;
        loop {
            if k.is_multiple_of(self.ticks_per_control) {
                demand_pa = self.demand.at(self.bench.t_s());
                meas = self.bench.measure(demand_pa);
                if wants_truth {
                    meas.truth = Some(self.bench.truth());
                }
                cmd = self
                    .controller
                    .step(&meas, self.control_period_s, &mut signals);
                let s = self.bench.state();
                let t_s = s.t_s;
                let bad = if !cmd.pressure_pa.is_finite() {
                    Some("pressure_cmd_pa")
                } else if !s.belt_speed_mps.is_finite() {
                    Some("belt_speed_mps")
                } else if !s.wheel_omega_rad_s.is_finite() {
                    Some("wheel_omega_rad_s")
                } else if !s.caliper_pressure_pa.is_finite() {
                    Some("pressure_caliper_pa")
                } else {
                    None
                };
                if let Some(channel) = bad {
                    trace.push(
                        &row(s, self.rolling_radius_m),
                        &meas,
                        demand_pa,
                        &cmd,
                        &signals,
                    );
                    return Err(SimError::NonFinite { t_s, channel });
                }
            }
            let recorded = k.is_multiple_of(self.ticks_per_record);
            if recorded {
                trace.push(
                    &row(self.bench.state(), self.rolling_radius_m),
                    &meas,
                    demand_pa,
                    &cmd,
                    &signals,
                );
            }
            if self.bench.tick() - start >= self.total_ticks {
                return Ok(StopReason::EndTime);
            }
            let outcome = self.bench.step(cmd.pressure_pa);
            k += 1;
            if matches!(outcome, StepOutcome::Stopped) {
                trace.push(
                    &row(self.bench.state(), self.rolling_radius_m),
                    &meas,
                    demand_pa,
                    &cmd,
                    &signals,
                );
                return Ok(StopReason::Standstill);
            }
        }
    }

    /// Runs to the end and returns the trace.
    ///
    /// # Errors
    ///
    /// A [`RunError`] holding the error and the samples recorded before it.
    pub fn run(mut self) -> Result<RunOutput, RunError> {
        let mut trace = Trace::with_capacity(self.trace_capacity());
        match self.run_into(&mut trace) {
            Ok(stop) => Ok(RunOutput { trace, stop }),
            Err(error) => Err(RunError { trace, error }),
        }
    }
}

/// Builds and runs a scenario with its own controller.
///
/// # Errors
///
/// A [`RunError`] (with an empty trace when the bench or controller could not be built).
pub fn run(scenario: &Scenario) -> Result<RunOutput, RunError> {
    Runner::new(scenario)
        .map_err(|error| RunError {
            trace: Trace::default(),
            error,
        })?
        .run()
}
