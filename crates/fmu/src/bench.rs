//! The bench unit: a scenario's plant (bench, surfaces, sensors) behind the [`crate::Model`] trait.
//!
//! Interface fixed for the work in parallel (the bench engineer fills it in):
//! - [`BenchUnitConfig`]: what `absbench fmu export bench` writes into `resources/absbench-fmu.toml`
//!   (under `[bench]`) and the unit reads back at instantiation;
//! - [`BenchModel::new`]: builds the model from it and the FMU's resources folder.

use std::path::Path;

use serde::{Deserialize, Serialize};

/// The bench unit's configuration in the FMU's resources.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BenchUnitConfig {
    /// The scenario file, relative to `resources/`.
    pub scenario: String,
}

/// The bench unit.
#[derive(Debug)]
pub struct BenchModel {
    _config: BenchUnitConfig,
}

impl BenchModel {
    /// Builds the unit from its configuration; `resources` is the FMU's `resources/` folder.
    ///
    /// # Errors
    /// A missing or invalid scenario in the resources (the message names the file and line).
    pub fn new(config: BenchUnitConfig, resources: &Path) -> Result<Self, String> {
        let _ = resources;
        Err(format!(
            "the bench unit is not built yet (scenario {})",
            config.scenario
        ))
    }
}

// Placeholder until the bench unit lands (the bench engineer's file replaces this whole module):
// lets the FMI layer box a bench unit.
impl crate::Model for BenchModel {
    fn variables(&self) -> &[crate::Variable] {
        &[]
    }
    fn set_real(&mut self, value_reference: u32, _value: f64) -> Result<(), String> {
        Err(format!("no variable has value reference {value_reference}"))
    }
    fn get_real(&self, value_reference: u32) -> Result<f64, String> {
        Err(format!("no variable has value reference {value_reference}"))
    }
    fn exit_initialization(&mut self) -> Result<(), String> {
        Ok(())
    }
    fn do_step(&mut self, _t_s: f64, _h_s: f64) -> Result<(), String> {
        Ok(())
    }
    fn reset(&mut self) {}
}
