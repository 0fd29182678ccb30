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
/// Errors are messages for the importer's logger; the C layer turns them into `fmiError` /
/// `fmi3Error` statuses and never lets a panic cross into the host.
pub trait Model: Send {
    /// Every variable, in value-reference order.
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

pub mod bench;
pub mod controller;
