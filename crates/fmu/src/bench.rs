//! The bench unit: a scenario's plant (bench, surfaces, sensors, driver demand, movements) behind
//! the [`crate::Model`] trait.
//!
//! - [`BenchUnitConfig`]: what `absbench fmu export bench` writes into `resources/absbench-fmu.toml`
//!   (under `[bench]`) and the unit reads back at instantiation;
//! - [`BenchModel::new`]: builds the model from it and the FMU's resources folder.
//!
//! Per communication step (the scenario's control period, `N = control_period_s / dt_s` plant
//! steps), exactly as `absbench_sim::Runner` drives the bench:
//!
//! ```text
//! do_step:  valve = amplifier.through(pressure_cmd_pa)          // the command, held over the step
//!           N × bench.step(valve)                               // stops at standstill
//!           demand = schedule(t); bench.set_setpoints(movements(t, distance))
//!           outputs = bench.measure(demand) + the true row at t
//! ```
//!
//! The outputs after a step are what a controller reads at the next control instant, so that the
//! co-simulation order (bench outputs → controller inputs → controller step → bench input → bench
//! step) gives the runner's loop. At standstill (belt speed at or below the stop speed) the bench
//! stops integrating, as the runner ends its run there: the outputs hold the state at the stop and
//! `standstill` turns 1.
//!
//! Parameters (`bench.*`): the numeric fields of the scenario's `BenchParams` and the initial belt
//! speed, defaults from the scenario, ranges from the plant's `BenchLimits` and fixed bounds. A value
//! out of range is refused when it is set (the message names the field, the value and the range);
//! the cross-field checks (the plant step must divide the control period, …) run at the end of
//! initialisation.

use std::path::{Path, PathBuf};

use absbench_core::Measurement;
use absbench_plant::limits::bounds;
use absbench_plant::{
    Bench, BenchConfig, BenchParams, MovementProgram, Range, Schedule, StepOutcome, ValveAmplifier,
};
use absbench_sim::Scenario;
use absbench_sim::runner::true_row;
use serde::{Deserialize, Serialize};

use crate::{Causality, Model, VarType, Variable};

/// The bench unit's configuration in the FMU's resources.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BenchUnitConfig {
    /// The scenario file, relative to `resources/`.
    pub scenario: String,
}

/// Value reference of the one input, the pressure command (Pa).
pub const VR_PRESSURE_CMD: u32 = 0;

/// The outputs, in value-reference order after the input: (name, unit, description).
const OUTPUTS: &[(&str, &str, &str)] = &[
    (
        "t_s",
        "s",
        "Time of the outputs (the bench's own clock; holds at standstill)",
    ),
    (
        "belt_speed_mps",
        "m/s",
        "True belt speed (the vehicle speed)",
    ),
    (
        "belt_speed_meas_mps",
        "m/s",
        "Belt speed measured by the bench's speed sensor",
    ),
    (
        "wheel_speed_mps",
        "m/s",
        "True wheel circumferential speed omega * re",
    ),
    ("wheel_omega_rad_s", "rad/s", "True wheel angular speed"),
    (
        "wheel_omega_meas_rad_s",
        "rad/s",
        "Measured wheel angular speed (notched-disc sensor)",
    ),
    ("belt_distance_m", "m", "Belt travel since the start"),
    ("slip", "", "True longitudinal slip"),
    ("mu", "", "Friction coefficient used by the tyre model"),
    (
        "mu_peak",
        "",
        "Peak friction coefficient of the surface under the wheel",
    ),
    (
        "slip_peak",
        "",
        "Slip at the peak of the surface under the wheel",
    ),
    (
        "pressure_demand_pa",
        "Pa",
        "The driver's pressure demand (from the scenario)",
    ),
    ("pressure_caliper_pa", "Pa", "True caliper pressure"),
    ("pressure_meas_pa", "Pa", "Measured line pressure"),
    ("brake_torque_nm", "N.m", "Brake torque"),
    ("tire_force_n", "N", "Longitudinal tyre force"),
    ("normal_load_n", "N", "Vertical load"),
    (
        "pad_friction",
        "",
        "Pad-friction factor on the brake gain (1 = nominal)",
    ),
    (
        "segment",
        "",
        "Index of the surface segment under the wheel",
    ),
    ("lateral_force_n", "N", "Lateral tyre force"),
    ("aligning_moment_nm", "N.m", "Self-aligning moment"),
    ("mu_y", "", "Side-force coefficient"),
    (
        "free_rolling_lateral_force_n",
        "N",
        "Lateral force of the freely rolling wheel",
    ),
    ("camber_cmd_rad", "rad", "Camber setpoint"),
    ("camber_rad", "rad", "Camber actuator position"),
    ("slip_angle_cmd_rad", "rad", "Slip-angle setpoint"),
    ("slip_angle_rad", "rad", "Slip-angle actuator position"),
    ("normal_load_cmd_n", "N", "Vertical-load setpoint"),
    ("lateral_position_cmd_m", "m", "Lateral-position setpoint"),
    (
        "lateral_position_m",
        "m",
        "Lateral position of the wheel on the belt",
    ),
    (
        "standstill",
        "",
        "1 once the belt reached the stop speed (the bench then holds)",
    ),
];

/// Number of outputs.
const N_OUT: usize = OUTPUTS.len();

/// The parameters, in value-reference order after the outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Param {
    NormalLoad,
    RollingRadius,
    WheelInertia,
    BrakeGain,
    MaxPressure,
    DrumRadius,
    BeltInertia,
    Dt,
    StopSpeed,
    InitialSpeed,
}

const PARAMS: [Param; 10] = [
    Param::NormalLoad,
    Param::RollingRadius,
    Param::WheelInertia,
    Param::BrakeGain,
    Param::MaxPressure,
    Param::DrumRadius,
    Param::BeltInertia,
    Param::Dt,
    Param::StopSpeed,
    Param::InitialSpeed,
];

impl Param {
    fn name(self) -> &'static str {
        match self {
            Param::NormalLoad => "bench.normal_load_n",
            Param::RollingRadius => "bench.rolling_radius_m",
            Param::WheelInertia => "bench.wheel_inertia_kg_m2",
            Param::BrakeGain => "bench.brake_gain_nm_per_pa",
            Param::MaxPressure => "bench.max_pressure_pa",
            Param::DrumRadius => "bench.drum_radius_m",
            Param::BeltInertia => "bench.belt_inertia_kg_m2",
            Param::Dt => "bench.dt_s",
            Param::StopSpeed => "bench.stop_speed_mps",
            Param::InitialSpeed => "bench.initial_speed_mps",
        }
    }

    fn unit(self) -> &'static str {
        match self {
            Param::NormalLoad => "N",
            Param::RollingRadius | Param::DrumRadius => "m",
            Param::WheelInertia | Param::BeltInertia => "kg.m2",
            Param::BrakeGain => "N.m/Pa",
            Param::MaxPressure => "Pa",
            Param::Dt => "s",
            Param::StopSpeed | Param::InitialSpeed => "m/s",
        }
    }

    fn description(self) -> &'static str {
        match self {
            Param::NormalLoad => "Nominal vertical load (sets the default belt inertia)",
            Param::RollingRadius => "Effective rolling radius",
            Param::WheelInertia => "Wheel + hub + disc inertia",
            Param::BrakeGain => "Brake gain KB",
            Param::MaxPressure => {
                "Maximum caliper pressure (also the valve amplifier's full scale)"
            }
            Param::DrumRadius => "Drum radius",
            Param::BeltInertia => "Belt + drum inertia",
            Param::Dt => "Fixed plant step (must divide the communication step)",
            Param::StopSpeed => "Belt speed at which the bench stops (standstill)",
            Param::InitialSpeed => "Initial belt speed",
        }
    }

    /// The allowed range (the plant's limits for this bench, or its fixed bounds).
    fn range(self, p: &BenchParams) -> Range {
        let l = &p.limits;
        match self {
            Param::NormalLoad => l.normal_load_n,
            Param::RollingRadius => bounds::ROLLING_RADIUS_M,
            Param::WheelInertia => bounds::WHEEL_INERTIA_KG_M2,
            Param::BrakeGain => bounds::BRAKE_GAIN_NM_PER_PA,
            Param::MaxPressure => l.pressure_pa,
            Param::DrumRadius => bounds::DRUM_RADIUS_M,
            Param::BeltInertia => bounds::BELT_INERTIA_KG_M2,
            Param::Dt => l.dt_s,
            Param::StopSpeed => bounds::STOP_SPEED_MPS,
            Param::InitialSpeed => l.belt_speed_mps(),
        }
    }

    fn get(self, c: &BenchConfig) -> f64 {
        let p = &c.params;
        match self {
            Param::NormalLoad => p.normal_load_n,
            Param::RollingRadius => p.rolling_radius_m,
            Param::WheelInertia => p.wheel_inertia_kg_m2,
            Param::BrakeGain => p.brake_gain_nm_per_pa,
            Param::MaxPressure => p.max_pressure_pa,
            Param::DrumRadius => p.drum_radius_m,
            Param::BeltInertia => p.belt_inertia_kg_m2,
            Param::Dt => p.dt_s,
            Param::StopSpeed => p.stop_speed_mps,
            Param::InitialSpeed => c.initial_speed_mps,
        }
    }

    fn set(self, c: &mut BenchConfig, v: f64) {
        let p = &mut c.params;
        match self {
            Param::NormalLoad => p.normal_load_n = v,
            Param::RollingRadius => p.rolling_radius_m = v,
            Param::WheelInertia => p.wheel_inertia_kg_m2 = v,
            Param::BrakeGain => p.brake_gain_nm_per_pa = v,
            Param::MaxPressure => {
                p.max_pressure_pa = v;
                // The amplifier's full scale is the maximum pressure, as for a scenario.
                c.amplifier = ValveAmplifier::for_max_pressure(v);
            }
            Param::DrumRadius => p.drum_radius_m = v,
            Param::BeltInertia => p.belt_inertia_kg_m2 = v,
            Param::Dt => p.dt_s = v,
            Param::StopSpeed => p.stop_speed_mps = v,
            Param::InitialSpeed => c.initial_speed_mps = v,
        }
    }
}

/// First value reference of the parameters.
const VR_FIRST_PARAM: u32 = 1 + N_OUT as u32;

/// The bench unit.
#[derive(Debug)]
pub struct BenchModel {
    /// The scenario file (for messages).
    scenario_path: PathBuf,
    /// The scenario's bench configuration: the parameters' defaults.
    default_config: BenchConfig,
    /// The configuration with the parameters set so far.
    config: BenchConfig,
    demand: Schedule,
    movements: MovementProgram,
    control_period_s: f64,
    ticks_per_control: u64,
    variables: Vec<Variable>,
    bench: Bench,
    /// Whether initialisation is over (parameters fixed, stepping allowed).
    initialized: bool,
    /// Communication steps taken.
    steps: u64,
    /// The input.
    pressure_cmd_pa: f64,
    /// The outputs at the current communication point.
    outputs: [f64; N_OUT],
    /// Whether the bench has reached standstill.
    stopped: bool,
}

impl BenchModel {
    /// Builds the unit from its configuration; `resources` is the FMU's `resources/` folder.
    ///
    /// # Errors
    /// A missing or invalid scenario in the resources (the message names the file and line).
    pub fn new(config: BenchUnitConfig, resources: &Path) -> Result<Self, String> {
        let rel = Path::new(&config.scenario);
        if config.scenario.is_empty() || rel.is_absolute() {
            return Err(format!(
                "[bench] scenario = {:?}: give the scenario's path relative to resources/",
                config.scenario
            ));
        }
        let path = resources.join(rel);
        let scenario = Scenario::from_path(&path).map_err(|e| e.to_string())?;
        Self::from_scenario(&scenario)
    }

    /// Builds the unit from a parsed scenario (the scenario's own file names the messages).
    ///
    /// # Errors
    /// A scenario whose bench cannot be built.
    pub fn from_scenario(scenario: &Scenario) -> Result<Self, String> {
        let name = scenario.path.display().to_string();
        let default_config = scenario
            .bench_config()
            .map_err(|e| format!("{name}: bench: {e}"))?;
        let control_period_s = scenario.control_period_s;
        let ticks_per_control = default_config
            .params
            .steps_per_control_period(control_period_s)
            .map_err(|e| format!("{name}: bench: {e}"))?;
        let bench =
            Bench::new(default_config.clone()).map_err(|e| format!("{name}: bench: {e}"))?;
        let variables = variables(&default_config);
        let mut model = BenchModel {
            scenario_path: scenario.path.clone(),
            config: default_config.clone(),
            default_config,
            demand: scenario.demand.clone(),
            movements: scenario.movement_program(),
            control_period_s,
            ticks_per_control,
            variables,
            bench,
            initialized: false,
            steps: 0,
            pressure_cmd_pa: 0.0,
            outputs: [0.0; N_OUT],
            stopped: false,
        };
        model.refresh_outputs();
        Ok(model)
    }

    /// The communication step: the scenario's control period, s.
    #[must_use]
    pub fn communication_step_s(&self) -> f64 {
        self.control_period_s
    }

    /// The value reference of a variable by name.
    #[must_use]
    pub fn value_reference(&self, name: &str) -> Option<u32> {
        self.variables
            .iter()
            .find(|v| v.name == name)
            .map(|v| v.value_reference)
    }

    /// The bench (true state, for inspection and tests).
    #[must_use]
    pub fn bench(&self) -> &Bench {
        &self.bench
    }

    /// The outputs at the present time: the control instant's setpoints, demand and measurement,
    /// and the true row, as the runner records them. No allocation.
    fn refresh_outputs(&mut self) {
        if !self.stopped {
            let t_s = self.bench.t_s();
            let distance_m = self.bench.state().belt_distance_m;
            let setpoints = self.movements.at(t_s, distance_m);
            self.bench.set_setpoints(&setpoints);
        }
        let demand_pa = self.demand.at(self.bench.t_s());
        let meas: Measurement = self.bench.measure(demand_pa);
        let row = true_row(
            self.bench.state(),
            self.bench.free_rolling_lateral_force_n(),
            self.config.params.rolling_radius_m,
        );
        self.outputs = [
            row.t_s,
            row.belt_speed_mps,
            meas.belt_speed_mps,
            row.wheel_omega_rad_s * row.rolling_radius_m,
            row.wheel_omega_rad_s,
            meas.wheel_omega_rad_s,
            row.belt_distance_m,
            row.slip,
            row.mu,
            row.peak_mu,
            row.peak_slip,
            demand_pa,
            row.caliper_pressure_pa,
            meas.brake_pressure_pa,
            row.brake_torque_nm,
            row.tire_force_n,
            row.normal_load_n,
            row.pad_friction,
            row.segment as f64,
            row.lateral_force_n,
            row.aligning_moment_nm,
            row.mu_y,
            row.free_rolling_lateral_force_n,
            row.camber_cmd_rad,
            row.camber_rad,
            row.slip_angle_cmd_rad,
            row.slip_angle_rad,
            row.normal_load_cmd_n,
            row.lateral_position_cmd_m,
            row.lateral_position_m,
            if self.stopped { 1.0 } else { 0.0 },
        ];
    }

    fn param(vr: u32) -> Option<Param> {
        vr.checked_sub(VR_FIRST_PARAM)
            .and_then(|i| PARAMS.get(i as usize).copied())
    }

    fn unknown(&self, vr: u32) -> String {
        format!(
            "bench unit ({}): no variable with value reference {vr}",
            self.scenario_path.display()
        )
    }

    fn rebuild(&mut self) -> Result<(), String> {
        let name = self.scenario_path.display();
        let ticks = self
            .config
            .params
            .steps_per_control_period(self.control_period_s)
            .map_err(|e| format!("{name}: bench parameters: {e}"))?;
        let bench = Bench::new(self.config.clone())
            .map_err(|e| format!("{name}: bench parameters: {e}"))?;
        self.bench = bench;
        self.ticks_per_control = ticks;
        self.steps = 0;
        self.stopped = false;
        self.refresh_outputs();
        Ok(())
    }
}

/// The unit's variables: the input, the outputs, the parameters (defaults from `c`).
fn variables(c: &BenchConfig) -> Vec<Variable> {
    let mut v = vec![Variable {
        name: "pressure_cmd_pa".to_owned(),
        value_reference: VR_PRESSURE_CMD,
        causality: Causality::Input,
        var_type: VarType::Real,
        unit: "Pa".to_owned(),
        start: 0.0,
        min: None,
        max: None,
        description: "Pressure command to the valve amplifier (held over the step)".to_owned(),
    }];
    for (i, (name, unit, description)) in OUTPUTS.iter().enumerate() {
        v.push(Variable {
            name: (*name).to_owned(),
            value_reference: 1 + i as u32,
            causality: Causality::Output,
            var_type: VarType::Real,
            unit: (*unit).to_owned(),
            start: 0.0,
            min: None,
            max: None,
            description: (*description).to_owned(),
        });
    }
    for (i, p) in PARAMS.iter().enumerate() {
        let r = p.range(&c.params);
        v.push(Variable {
            name: p.name().to_owned(),
            value_reference: VR_FIRST_PARAM + i as u32,
            causality: Causality::Parameter,
            var_type: VarType::Real,
            unit: p.unit().to_owned(),
            start: p.get(c),
            min: Some(r.min),
            max: Some(r.max),
            description: p.description().to_owned(),
        });
    }
    v
}

impl Model for BenchModel {
    fn variables(&self) -> &[Variable] {
        &self.variables
    }

    fn set_real(&mut self, value_reference: u32, value: f64) -> Result<(), String> {
        if value_reference == VR_PRESSURE_CMD {
            if !value.is_finite() {
                return Err(format!(
                    "pressure_cmd_pa = {value}: the command must be finite"
                ));
            }
            self.pressure_cmd_pa = value;
            return Ok(());
        }
        let Some(p) = Self::param(value_reference) else {
            if (value_reference as usize) <= N_OUT {
                let name = OUTPUTS[value_reference as usize - 1].0;
                return Err(format!("{name} is an output: it cannot be set"));
            }
            return Err(self.unknown(value_reference));
        };
        if self.initialized {
            return Err(format!(
                "{} is a parameter: set it before the end of initialisation",
                p.name()
            ));
        }
        let r = p.range(&self.config.params);
        if !r.contains(value) {
            return Err(format!(
                "{} = {} {} is outside its range [{}, {}] {}",
                p.name(),
                absbench_sim::fmt_num(value),
                p.unit(),
                absbench_sim::fmt_num(r.min),
                absbench_sim::fmt_num(r.max),
                p.unit()
            ));
        }
        let mut candidate = self.config.clone();
        p.set(&mut candidate, value);
        candidate
            .params
            .validate()
            .map_err(|e| format!("{}: {e}", p.name()))?;
        self.config = candidate;
        Ok(())
    }

    fn get_real(&self, value_reference: u32) -> Result<f64, String> {
        if value_reference == VR_PRESSURE_CMD {
            return Ok(self.pressure_cmd_pa);
        }
        if let Some(p) = Self::param(value_reference) {
            return Ok(p.get(&self.config));
        }
        self.outputs
            .get((value_reference as usize).wrapping_sub(1))
            .copied()
            .ok_or_else(|| self.unknown(value_reference))
    }

    fn enter_initialization(&mut self, start_time_s: f64) -> Result<(), String> {
        if start_time_s == 0.0 {
            Ok(())
        } else {
            Err(format!(
                "start time {start_time_s} s: the bench unit starts at t = 0 (the scenario's time)"
            ))
        }
    }

    fn exit_initialization(&mut self) -> Result<(), String> {
        if self.initialized {
            return Ok(());
        }
        self.rebuild()?;
        self.initialized = true;
        Ok(())
    }

    fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<(), String> {
        if !self.initialized {
            return Err("doStep before the end of initialisation".to_owned());
        }
        let cp = self.control_period_s;
        if !(h_s.is_finite() && (h_s - cp).abs() <= 1e-9 * cp) {
            return Err(format!(
                "communication step {h_s} s: the bench unit steps at the scenario's control period {} s only",
                absbench_sim::fmt_num(cp)
            ));
        }
        let expected_s = self.steps as f64 * cp;
        if !(t_s.is_finite() && (t_s - expected_s).abs() <= 1e-6 * cp.max(expected_s)) {
            return Err(format!(
                "doStep from t = {t_s} s: the bench unit is at t = {} s (steps are consecutive)",
                absbench_sim::fmt_num(expected_s)
            ));
        }
        if !self.stopped {
            // Through the amplifier card, as the runner and the main application drive the valve.
            let valve_pa = self.bench.amplifier().through(self.pressure_cmd_pa);
            for _ in 0..self.ticks_per_control {
                match self.bench.step(valve_pa) {
                    StepOutcome::Running => {}
                    StepOutcome::Stopped => {
                        self.stopped = true;
                        break;
                    }
                    StepOutcome::NonFinite => {
                        return Err(self.bench.non_finite().map_or_else(
                            || {
                                format!(
                                    "the bench state went non-finite at t = {} s",
                                    self.bench.t_s()
                                )
                            },
                            |nf| format!("the bench state: {nf}"),
                        ));
                    }
                }
            }
        }
        self.steps += 1;
        self.refresh_outputs();
        Ok(())
    }

    fn reset(&mut self) {
        self.config = self.default_config.clone();
        self.pressure_cmd_pa = 0.0;
        self.initialized = false;
        // The defaults built a bench in `new`, so they build the same one again (cannot fail).
        let rebuilt = self.rebuild();
        debug_assert!(rebuilt.is_ok(), "{rebuilt:?}");
    }
}
