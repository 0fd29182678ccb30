//! The closed-loop runner: the bench at its own fixed step, the controller every control period with
//! its command held in between (zero-order hold), and the trace recorded at the record rate.
//!
//! Per plant tick `k` (integer ticks, `t_s = k · dt_s`, never accumulated):
//!
//! ```text
//! if k % N_control == 0 { demand = schedule(t); bench.set_setpoints(movements(t, distance));
//!                         meas = bench.measure(demand);
//!                         meas.truth = Some(bench.truth()) only if ctrl.wants_truth();
//!                         cmd = ctrl.step(&meas, control_period_s, &mut signals); check finiteness;
//!                         valve = amplifier.pressure_for(amplifier.voltage_for(cmd)) }
//! if k % N_record == 0  { trace.push(..); every CHUNK_ROWS new rows: sink.write_rows(new rows) }
//! bench.step(valve)     // stops at standstill (belt speed < stop speed)
//! ```
//!
//! Every row goes into the in-memory [`Trace`] (for the metrics), and each [`CHUNK_ROWS`] new rows
//! also to a [`TraceSink`] (a file, written as the run goes). With the trace reserved up front
//! ([`Trace::reserved_for`]) the loop allocates nothing; past that room the trace grows fallibly. Once per
//! control period the runner also checks the stop flag of [`RunControl`] (SIGINT, SIGTERM) and
//! reports progress.

use std::sync::atomic::{AtomicBool, Ordering};

use absbench_control::ControlError;
use absbench_core::{BrakeCommand, Controller, Measurement, Signals};
use absbench_plant::{Bench, BenchState, MovementProgram, PlantError, Schedule, StepOutcome};

use crate::plan::RunPlan;
use crate::scenario::Scenario;
use crate::sink::{NullSink, TraceSink};
use crate::trace::{Trace, TrueRow};

/// Rows per chunk handed to the sink (≈ 340 kB of trace at 41 channels: 1 s at 1 kHz).
pub const CHUNK_ROWS: usize = 1024;

/// How often, in simulated seconds, [`RunControl::progress`] is called.
pub const PROGRESS_INTERVAL_S: f64 = 0.5;

/// What the caller lets the run know while it goes.
#[derive(Default)]
pub struct RunControl<'a> {
    /// When set (by a signal handler), the run stops at the next control instant with
    /// [`SimError::Interrupted`]; what was recorded is handed to the sink first.
    pub stop: Option<&'a AtomicBool>,
    /// Called with the simulated time every [`PROGRESS_INTERVAL_S`].
    pub progress: Option<&'a mut dyn FnMut(f64)>,
}

impl std::fmt::Debug for RunControl<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunControl")
            .field("stop", &self.stop)
            .field("progress", &self.progress.is_some())
            .finish()
    }
}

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
    /// The run was stopped from outside (SIGINT, SIGTERM) at `t_s`.
    #[error("interrupted at t = {t_s} s")]
    Interrupted {
        /// Simulated time, s.
        t_s: f64,
    },
    /// The trace could not be written (a full disk, a closed pipe).
    #[error("writing the trace at t = {t_s} s: {source}")]
    Sink {
        /// Simulated time, s.
        t_s: f64,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
}

impl SimError {
    /// The simulated time the run ended at, where the error has one.
    #[must_use]
    pub fn at_s(&self) -> Option<f64> {
        match self {
            Self::NonFinite { t_s, .. } | Self::Interrupted { t_s } | Self::Sink { t_s, .. } => {
                Some(*t_s)
            }
            Self::Plant(_) | Self::Control(_) => None,
        }
    }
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
    movements: MovementProgram,
    control_period_s: f64,
    ticks_per_control: u64,
    ticks_per_record: u64,
    total_ticks: u64,
    rolling_radius_m: f64,
    /// Rows of the trace already handed to the sink.
    handed: usize,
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

/// The trace's row of true bench state `s`, with the free-rolling reference Fy0 (evaluated once per
/// recorded row, not per plant step): as the runner records it; the real-time rig builds the same
/// row from a simulated bench's truth block.
#[must_use]
pub fn true_row(
    s: &BenchState,
    free_rolling_lateral_force_n: f64,
    rolling_radius_m: f64,
) -> TrueRow {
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
        lateral_force_n: s.lateral_force_n,
        aligning_moment_nm: s.aligning_moment_nm,
        mu_y: s.mu_y,
        free_rolling_lateral_force_n,
        camber_cmd_rad: s.movement_setpoints.camber_rad,
        camber_rad: s.movement.camber_rad,
        slip_angle_cmd_rad: s.movement_setpoints.slip_angle_rad,
        slip_angle_rad: s.movement.slip_angle_rad,
        normal_load_cmd_n: s.movement_setpoints.normal_load_n,
        lateral_position_cmd_m: s.movement_setpoints.lateral_position_m,
        lateral_position_m: s.movement.lateral_position_m,
    }
}

impl Runner {
    /// Builds the bench and the controller of `plan` (no file is read).
    ///
    /// # Errors
    ///
    /// [`SimError::Plant`] or [`SimError::Control`] if either cannot be built.
    pub fn new(plan: &RunPlan) -> Result<Runner, SimError> {
        let controller = plan.controller.build()?;
        Self::with_controller(plan, controller)
    }

    /// Builds the bench of `plan` around a given controller.
    ///
    /// # Errors
    ///
    /// [`SimError::Plant`] if the bench cannot be built.
    pub fn with_controller(
        plan: &RunPlan,
        controller: Box<dyn Controller>,
    ) -> Result<Runner, SimError> {
        let bench = Bench::new(plan.bench.clone())?;
        Ok(Runner {
            bench,
            controller,
            demand: plan.demand.clone(),
            movements: plan.movements.clone(),
            control_period_s: plan.control_period_s,
            ticks_per_control: plan.ticks_per_control,
            ticks_per_record: plan.ticks_per_record,
            total_ticks: plan.total_ticks,
            rolling_radius_m: plan.rolling_radius_m,
            handed: 0,
        })
    }

    /// The number of samples a full run records (an upper bound).
    #[must_use]
    pub fn trace_capacity(&self) -> usize {
        (self.total_ticks / self.ticks_per_record) as usize + 2
    }

    /// The bench (true state, for inspection).
    #[must_use]
    pub fn bench(&self) -> &Bench {
        &self.bench
    }

    /// Runs to the end time or standstill, appending samples to `trace` (which must have room for
    /// [`Runner::trace_capacity`] rows for the loop not to allocate).
    ///
    /// # Errors
    ///
    /// [`SimError::NonFinite`] if the command, the belt speed or the wheel speed goes non-finite
    /// (checked once per control period); `trace` keeps what was recorded before.
    pub fn run_into(&mut self, trace: &mut Trace) -> Result<StopReason, SimError> {
        self.run_recording(trace, &mut NullSink, &mut RunControl::default())
    }

    /// Runs to the end time or standstill, appending every row to `trace` and handing each
    /// [`CHUNK_ROWS`] new rows to `sink` (a file) as they are recorded: one copy of the trace, in
    /// memory, for the metrics, and the file written as the run goes. The trace grows by
    /// [`CHUNK_ROWS`] rows at a time with `try_reserve` once its room is used up (reserve it with
    /// [`Trace::reserved_for`] to keep the loop free of allocation); running out of memory ends
    /// the run with [`SimError::Sink`].
    ///
    /// # Errors
    ///
    /// [`SimError::NonFinite`], [`SimError::Interrupted`] (the stop flag), or [`SimError::Sink`];
    /// in every case the rows recorded before have been handed to the sink (and flushed).
    pub fn run_recording(
        &mut self,
        trace: &mut Trace,
        sink: &mut dyn TraceSink,
        control: &mut RunControl<'_>,
    ) -> Result<StopReason, SimError> {
        self.handed = trace.len();
        let result = self.run_loop(trace, sink, control);
        let t_s = self.bench.t_s();
        let handed = self.hand_over_new(trace, sink, t_s);
        end_run(result, handed, sink, t_s)
    }

    /// Hands the rows not yet handed over to the sink.
    fn hand_over_new(
        &mut self,
        trace: &Trace,
        sink: &mut dyn TraceSink,
        t_s: f64,
    ) -> Result<(), SimError> {
        let (from, to) = (self.handed, trace.len());
        if from >= to {
            return Ok(());
        }
        self.handed = to;
        sink.write_rows(&trace.columns_range(from..to))
            .map_err(|source| SimError::Sink { t_s, source })
    }

    fn run_loop(
        &mut self,
        trace: &mut Trace,
        sink: &mut dyn TraceSink,
        control: &mut RunControl<'_>,
    ) -> Result<StopReason, SimError> {
        let wants_truth = self.controller.wants_truth();
        let mut cmd = BrakeCommand::default();
        let mut meas = Measurement::default();
        let mut signals = Signals::default();
        let mut demand_pa = 0.0;
        let mut valve_pa = 0.0;
        let start = self.bench.tick();
        let mut k: u64 = 0;
        let mut next_progress_s = PROGRESS_INTERVAL_S;
        loop {
            if k.is_multiple_of(self.ticks_per_control) {
                let t_s = self.bench.t_s();
                if control.stop.is_some_and(|f| f.load(Ordering::Relaxed)) {
                    return Err(SimError::Interrupted { t_s });
                }
                if t_s >= next_progress_s {
                    next_progress_s += PROGRESS_INTERVAL_S;
                    if let Some(f) = control.progress.as_mut() {
                        f(t_s);
                    }
                }
                demand_pa = self.demand.at(t_s);
                let distance_m = self.bench.state().belt_distance_m;
                let setpoints = self.movements.at(t_s, distance_m);
                self.bench.set_setpoints(&setpoints);
                meas = self.bench.measure(demand_pa);
                if wants_truth {
                    meas.truth = Some(self.bench.truth());
                }
                cmd = self
                    .controller
                    .step(&meas, self.control_period_s, &mut signals);
                let s = self.bench.state();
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
                    self.record(trace, sink, &meas, demand_pa, &cmd, &signals)?;
                    return Err(SimError::NonFinite { t_s, channel });
                }
                // Through the amplifier card, as the main application drives the valve.
                valve_pa = self.bench.amplifier().through(cmd.pressure_pa);
            }
            if k.is_multiple_of(self.ticks_per_record) {
                self.record(trace, sink, &meas, demand_pa, &cmd, &signals)?;
            }
            if self.bench.tick() - start >= self.total_ticks {
                return Ok(StopReason::EndTime);
            }
            let outcome = self.bench.step(valve_pa);
            k += 1;
            if matches!(outcome, StepOutcome::NonFinite) {
                self.record(trace, sink, &meas, demand_pa, &cmd, &signals)?;
                let (t_s, channel) = self
                    .bench
                    .non_finite()
                    .map_or((self.bench.t_s(), "plant state"), |nf| {
                        (nf.t_s, nf.quantity)
                    });
                return Err(SimError::NonFinite { t_s, channel });
            }
            if matches!(outcome, StepOutcome::Stopped) {
                self.record(trace, sink, &meas, demand_pa, &cmd, &signals)?;
                return Ok(StopReason::Standstill);
            }
        }
    }

    /// Appends one row to the trace; hands each [`CHUNK_ROWS`] new rows to the sink, and grows the
    /// trace (fallibly) when its room is used up.
    #[inline(always)]
    fn record(
        &mut self,
        trace: &mut Trace,
        sink: &mut dyn TraceSink,
        meas: &Measurement,
        demand_pa: f64,
        cmd: &BrakeCommand,
        signals: &Signals,
    ) -> Result<(), SimError> {
        if trace.len() - self.handed >= CHUNK_ROWS {
            self.hand_over_new(trace, sink, self.bench.t_s())?;
        }
        if trace.spare_capacity() == 0 {
            let t_s = self.bench.t_s();
            trace
                .try_grow(CHUNK_ROWS)
                .map_err(|source| SimError::Sink { t_s, source })?;
        }
        trace.push(
            &true_row(
                self.bench.state(),
                self.bench.free_rolling_lateral_force_n(),
                self.rolling_radius_m,
            ),
            meas,
            demand_pa,
            cmd,
            signals,
        );
        Ok(())
    }

    /// Runs to the end and returns the trace.
    ///
    /// # Errors
    ///
    /// A [`RunError`] holding the error and the samples recorded before it.
    pub fn run(mut self) -> Result<RunOutput, RunError> {
        let mut trace = Trace::reserved_for(self.trace_capacity());
        match self.run_recording(&mut trace, &mut NullSink, &mut RunControl::default()) {
            Ok(stop) => Ok(RunOutput { trace, stop }),
            Err(error) => Err(RunError { trace, error }),
        }
    }
}

/// The end of a run: the last rows were handed over (`handed`); flushes the sink and returns the
/// run's own error first, else the sink's.
fn end_run(
    result: Result<StopReason, SimError>,
    handed: Result<(), SimError>,
    sink: &mut dyn TraceSink,
    t_s: f64,
) -> Result<StopReason, SimError> {
    let flushed = handed.and_then(|()| {
        sink.flush()
            .map_err(|source| SimError::Sink { t_s, source })
    });
    match (result, flushed) {
        (Err(e), _) | (Ok(_), Err(e)) => Err(e),
        (Ok(stop), Ok(())) => Ok(stop),
    }
}

/// Builds and runs a scenario with its own controller.
///
/// # Errors
///
/// A [`RunError`] (with an empty trace when the bench or controller could not be built).
pub fn run(scenario: &Scenario) -> Result<RunOutput, RunError> {
    RunPlan::new(scenario)
        .and_then(|plan| Runner::new(&plan))
        .map_err(|error| RunError {
            trace: Trace::default(),
            error,
        })?
        .run()
}
