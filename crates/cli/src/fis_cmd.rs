//! `absbench fis …` (owned by the fuzzy-engine work).

use std::process::ExitCode;

use clap::Subcommand;

/// `absbench fis` subcommands.
#[derive(Debug, Subcommand)]
pub enum FisCommand {}

/// Runs one `fis` subcommand.
pub fn run(cmd: FisCommand) -> anyhow::Result<ExitCode> {
    match cmd {}
}
