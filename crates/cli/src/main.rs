//! `absbench`: a virtual tire test bench for antilock-braking control.
//!
//! Subcommands: `paper` (the paper's tests, figures and report), `run`, `compare`, `r13h` (the
//! R13-H Annex 6 suite), `sweep` (`run`, `merge`, `plot`), `tune`, `rig` (the main application in
//! real time), `virtual-bench` (a bench over UDP), `console` (the bench console, a web page),
//! `fmu export` (FMI Co-Simulation units) and `fis` (`eval`, `check`, `surface`, `bench`).
//! Every error is printed as one message that names the file, the line and the problem, and exits
//! with code 2.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod console_cmd;
mod fis_cmd;
mod fmu_cmd;
mod fonts;
// A little of its API is used only by the integration tests (tests/it/output.rs), which include
// this module by path.
#[allow(dead_code)]
mod output;
mod r13h_cmd;
mod rig_cmd;
// As `output`: the integration tests include it by path.
#[allow(dead_code)]
mod signals;
mod sim_cmd;
mod sweep_cmd;
mod tune_cmd;
mod virtual_bench_cmd;

/// A virtual tire test bench for ABS control (Cabrera et al., IEEE TVT 2005).
#[derive(Debug, Parser)]
#[command(name = "absbench", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Serves the bench console: a web page to program, run, watch and read tests.
    Console(console_cmd::ConsoleArgs),
    /// Fuzzy inference systems (MATLAB .fis files): evaluate, check, plot, benchmark.
    #[command(subcommand)]
    Fis(fis_cmd::FisCommand),
    /// Closed-loop runs, comparisons and the paper's tests.
    #[command(flatten)]
    Sim(sim_cmd::SimCommand),
    /// Runs a scenario's test program in real time against a bench (`sim` or `udp://HOST:PORT`).
    Rig(rig_cmd::RigArgs),
    /// Runs the UN ECE R13-H Annex 6 ABS tests per controller: verdicts, r13h.json, report.
    R13h(r13h_cmd::R13hArgs),
    /// Serves a scenario's bench (surfaces, bench parameters, sensors) over UDP for `rig`.
    VirtualBench(virtual_bench_cmd::VirtualBenchArgs),
    /// Parameter sweeps: run a spec's runs on all cores, merge shards, plot robustness maps.
    #[command(subcommand)]
    Sweep(sweep_cmd::SweepCommand),
    /// Tunes the paper controller's membership functions (CMA-ES) on a training set of scenarios.
    Tune(tune_cmd::TuneArgs),
    /// FMI 2.0 / 3.0 Co-Simulation units: export a controller or a scenario's bench as an FMU.
    #[command(subcommand)]
    Fmu(fmu_cmd::FmuCommand),
}

/// Exit code for bad input (and any other error).
const EXIT_ERROR: u8 = 2;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // clap prints help/version to stdout (exit 0) and usage errors to stderr (exit 2).
            let _ = e.print();
            return if e.use_stderr() {
                ExitCode::from(EXIT_ERROR)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            // Print the chain ourselves: RUST_BACKTRACE=1 is set on these machines and anyhow's Debug
            // form would dump a backtrace.
            eprintln!("error: {e:#}");
            ExitCode::from(EXIT_ERROR)
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Console(a) => console_cmd::run(&a),
        Command::Fis(cmd) => fis_cmd::run(cmd),
        Command::Sim(cmd) => sim_cmd::run(cmd),
        Command::Rig(a) => rig_cmd::run(&a),
        Command::R13h(a) => r13h_cmd::run(&a),
        Command::VirtualBench(a) => virtual_bench_cmd::run(&a),
        Command::Sweep(cmd) => sweep_cmd::run(cmd),
        Command::Tune(a) => tune_cmd::run(&a),
        Command::Fmu(cmd) => fmu_cmd::run(cmd),
    }
}
