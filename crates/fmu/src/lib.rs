//! The bench and the controllers as FMI Co-Simulation units (FMI 2.0 and 3.0).
//!
//! One shared library serves every unit: what it is (a controller of some kind, or a scenario's
//! bench) is read at instantiation from the FMU's `resources/` ([`RESOURCE_CONFIG`]). The C
//! interface is in one module (`ffi`); everything else is safe Rust around the [`Model`] trait.

/// The file in the FMU's `resources/` that says which unit this is and how it is configured.
pub const RESOURCE_CONFIG: &str = "absbench-fmu.toml";

/// The FMU's model identifier: the name of its shared library in `binaries/<platform>/`.
pub const MODEL_IDENTIFIER: &str = "absbench_fmu";

/// The FMI version of a unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiVersion {
    /// FMI 2.0 Co-Simulation.
    V2,
    /// FMI 3.0 Co-Simulation.
    V3,
}

/// A variable's causality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// Set by the importer before initialisation (fixed afterwards).
    Parameter,
    /// Set by the importer before each step.
    Input,
    /// Read by the importer after each step.
    Output,
}

/// A variable's type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarType {
    /// `Real` (FMI 2) / `Float64` (FMI 3).
    Real,
    /// `Integer` (FMI 2) / `Int32` (FMI 3).
    Integer,
    /// `Boolean`.
    Boolean,
}

/// One variable of a unit, as its model description lists it.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// The name (`wheel_speed_meas_mps`, `params.kp_pa`, …).
    pub name: String,
    /// The value reference.
    pub value_reference: u32,
    /// Parameter, input or output.
    pub causality: Causality,
    /// The type.
    pub var_type: VarType,
    /// The SI unit (`m/s`, `Pa`, …), empty for a dimensionless value.
    pub unit: String,
    /// The start value (a parameter's default).
    pub start: f64,
    /// The smallest allowed value, where there is one.
    pub min: Option<f64>,
    /// The largest allowed value, where there is one.
    pub max: Option<f64>,
    /// What it is.
    pub description: String,
}

/// A unit's behaviour behind the C interface: safe, allocation-free in [`Model::do_step`].
///
/// Errors are messages for the importer's logger; the C layer turns them into `fmi2Error` /
/// `fmi3Error` statuses and never lets a panic cross into the host.
///
/// The C layer does the bookkeeping common to every unit, so a model need not: it checks that a
/// value reference exists and has the type of the call (`Integer` variables are read and written
/// through [`Model::get_integer`] / [`Model::set_integer`], …), that outputs are never set, that
/// parameters are set only before [`Model::exit_initialization`], and that steps come in
/// [`FmiState::StepMode`] only. The typed accessors default to the `Real` ones (a model may store
/// every value as `f64`).
pub trait Model: Send {
    /// Every variable, in value-reference order: `variables()[i].value_reference == i`.
    fn variables(&self) -> &[Variable];
    /// Sets a variable (parameters before initialisation, inputs at any time).
    ///
    /// # Errors
    /// An unknown reference, a wrong causality for the phase, a value out of range.
    fn set_real(&mut self, value_reference: u32, value: f64) -> Result<(), String>;
    /// Reads a variable.
    ///
    /// # Errors
    /// An unknown reference.
    fn get_real(&self, value_reference: u32) -> Result<f64, String>;
    /// Sets an `Integer` variable; by default through [`Model::set_real`].
    ///
    /// # Errors
    /// As [`Model::set_real`].
    fn set_integer(&mut self, value_reference: u32, value: i32) -> Result<(), String> {
        self.set_real(value_reference, f64::from(value))
    }
    /// Reads an `Integer` variable; by default [`Model::get_real`] rounded (saturating).
    ///
    /// # Errors
    /// As [`Model::get_real`].
    #[allow(clippy::cast_possible_truncation)]
    fn get_integer(&self, value_reference: u32) -> Result<i32, String> {
        // `as` saturates (and maps NaN to 0): never undefined.
        self.get_real(value_reference).map(|v| v.round() as i32)
    }
    /// Sets a `Boolean` variable; by default [`Model::set_real`] with 1.0 / 0.0.
    ///
    /// # Errors
    /// As [`Model::set_real`].
    fn set_boolean(&mut self, value_reference: u32, value: bool) -> Result<(), String> {
        self.set_real(value_reference, if value { 1.0 } else { 0.0 })
    }
    /// Reads a `Boolean` variable; by default [`Model::get_real`] ≠ 0.
    ///
    /// # Errors
    /// As [`Model::get_real`].
    fn get_boolean(&self, value_reference: u32) -> Result<bool, String> {
        self.get_real(value_reference).map(|v| v != 0.0)
    }
    /// The start of initialisation (`fmi2EnterInitializationMode` / `fmi3EnterInitializationMode`),
    /// with the experiment's start time, s. Default: nothing to do.
    ///
    /// # Errors
    /// A start time the unit cannot start from.
    fn enter_initialization(&mut self, start_time_s: f64) -> Result<(), String> {
        let _ = start_time_s;
        Ok(())
    }
    /// The end of initialisation: the parameters are fixed and the model is built from them.
    ///
    /// # Errors
    /// Parameters that do not make a valid controller or bench.
    fn exit_initialization(&mut self) -> Result<(), String>;
    /// Advances from `t_s` by `h_s`.
    ///
    /// # Errors
    /// A step that is not the unit's communication step, or a model error.
    fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<(), String>;
    /// Back to the state after instantiation (parameters at their defaults).
    fn reset(&mut self);
}

/// The FMI state machine of an instance, as the C layer tracks it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiState {
    /// After instantiation (or reset): parameters and inputs may be set.
    Instantiated,
    /// Between enter and exit of initialisation mode.
    Initialization,
    /// Stepping.
    StepMode,
    /// After terminate: only reset or free.
    Terminated,
    /// After an error the instance cannot continue from: only reset or free.
    Error,
}

pub mod bench;
pub mod config;
pub mod controller;
pub mod description;
mod ffi;
pub mod pack;
pub mod param_docs;
