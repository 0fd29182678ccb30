//! The run plan: a validated scenario turned into what a runner needs, with the run's sizes fixed.

use absbench_control::ControllerPlan;
use absbench_plant::{BenchConfig, MovementProgram, Schedule};

use crate::runner::SimError;
use crate::scenario::Scenario;

/// Everything a [`crate::Runner`] builds from: the bench configuration, the controller plan (its
/// `.fis` systems already loaded), the driver's demand and the tick counts. Made once per run
/// from a [`Scenario`]; building a runner from it reads no file.
#[derive(Debug, Clone)]
pub struct RunPlan {
    /// The bench.
    pub bench: BenchConfig,
    /// The controller.
    pub controller: ControllerPlan,
    /// The driver's pressure demand, Pa.
    pub demand: Schedule,
    /// The test program's movements (camber, slip angle, vertical load, lateral position): the
    /// actuators' setpoints, set at each control instant.
    pub movements: MovementProgram,
    /// Control period, s.
    pub control_period_s: f64,
    /// Plant steps per control period.
    pub ticks_per_control: u64,
    /// Plant steps per recorded row.
    pub ticks_per_record: u64,
    /// Plant steps in the whole duration.
    pub total_ticks: u64,
    /// Rolling radius (for the wheel's circumferential speed in the trace), m.
    pub rolling_radius_m: f64,
}

impl RunPlan {
    /// The plan of `scenario`.
    ///
    /// # Errors
    ///
    /// [`SimError::Plant`] if the surfaces do not form a schedule (never for a scenario read by
    /// [`Scenario::parse`]).
    pub fn new(scenario: &Scenario) -> Result<RunPlan, SimError> {
        Ok(RunPlan {
            bench: scenario.bench_config()?,
            controller: scenario.controller.clone(),
            demand: scenario.demand.clone(),
            movements: scenario.movement_program(),
            control_period_s: scenario.control_period_s,
            ticks_per_control: scenario.ticks_per_control(),
            ticks_per_record: scenario.ticks_per_record(),
            total_ticks: scenario.total_ticks(),
            rolling_radius_m: scenario.bench.rolling_radius_m,
        })
    }

    /// The most rows a full run records (duration / record interval, plus the first and the last).
    #[must_use]
    pub fn max_rows(&self) -> usize {
        (self.total_ticks / self.ticks_per_record) as usize + 2
    }
}
