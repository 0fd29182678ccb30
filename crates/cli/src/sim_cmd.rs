//! `absbench run | compare | paper` (owned by the sim work).

use std::process::ExitCode;

use clap::Subcommand;

/// Simulation subcommands.
#[derive(Debug, Subcommand)]
pub enum SimCommand {}

/// Runs one simulation subcommand.
pub fn run(cmd: SimCommand) -> anyhow::Result<ExitCode> {
    match cmd {}
}
