//! `absbench virtual-bench`: the physical world of a scenario (surfaces, bench parameters, sensor
//! models) served over UDP, one test at a time, for `absbench rig --bench udp://HOST:PORT`.
//!
//! Exit codes: 0 after one test with `--once`; 2 bad input or setup (the scenario's file, line
//! and reason named; an address that cannot be bound); 130 / 143 stopped by SIGINT / SIGTERM.

use std::fs;
use std::io::Write as _;
use std::net::{ToSocketAddrs, UdpSocket};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use absbench_link::server::{ServeEnd, ServerEvent};
use absbench_link::{Pace, ServerOptions, VirtualBench};
use absbench_sim::Scenario;
use anyhow::{Context, bail};
use clap::Args;

use crate::signals;

/// `absbench virtual-bench`.
#[derive(Debug, Args)]
pub struct VirtualBenchArgs {
    /// The scenario file (TOML): its surfaces, bench parameters and sensor models are served.
    pub scenario: PathBuf,
    /// The UDP address to listen on, HOST:PORT (port 0: any free port).
    #[arg(long, value_name = "HOST:PORT")]
    pub listen: String,
    /// Write the port listened on into this file (atomically, once bound).
    #[arg(long, value_name = "PATH")]
    pub port_file: Option<PathBuf>,
    /// Serve lockstep tests: the bench advances one control period per command, as fast as the
    /// rig sends them (give `--lockstep` to the rig too).
    #[arg(long)]
    pub lockstep: bool,
    /// Drop this fraction of the real-time sensor frames, in [0, 1) (seeded, reproducible).
    #[arg(long, value_name = "FRACTION", default_value_t = 0.0)]
    pub drop_frames: f64,
    /// Seed of the choice of dropped frames.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub drop_seed: u64,
    /// Exit after one test.
    #[arg(long)]
    pub once: bool,
}

fn say(text: &str) {
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{text}");
    let _ = out.flush();
}

/// Writes `text` to `path` through a temporary sibling and a rename: a reader sees the whole
/// file or none.
fn write_atomically(path: &Path, text: &str) -> anyhow::Result<()> {
    let name = path
        .file_name()
        .with_context(|| format!("port file `{}` has no file name", path.display()))?;
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(".tmp");
    let tmp = path.with_file_name(tmp_name);
    fs::write(&tmp, text).with_context(|| format!("writing the port file `{}`", tmp.display()))?;
    fs::rename(&tmp, path).with_context(|| format!("writing the port file `{}`", path.display()))
}

fn pace_text(pace: &Pace) -> String {
    match pace {
        Pace::RealTime { control_period } => format!(
            "real time, control period {} ms",
            control_period.as_secs_f64() * 1e3
        ),
        Pace::Lockstep {
            ticks_per_command,
            ticks_per_frame,
        } => format!(
            "lockstep, {ticks_per_command} ticks per command, a frame every {ticks_per_frame} ticks"
        ),
    }
}

fn log_event(e: ServerEvent<'_>) {
    match e {
        ServerEvent::Session { peer, session } => {
            say(&format!(
                "virtual bench: rig {peer} connected (session {session})"
            ));
        }
        ServerEvent::Busy { peer } => {
            say(&format!(
                "virtual bench: refused rig {peer}: busy with another test"
            ));
        }
        ServerEvent::Started { peer, pace } => {
            say(&format!(
                "virtual bench: test started for {peer} ({})",
                pace_text(&pace)
            ));
        }
        ServerEvent::Refused { peer, reason } => {
            say(&format!(
                "virtual bench: refused the start of {peer}: {reason}"
            ));
        }
        ServerEvent::Ended {
            peer,
            why,
            report,
            frames_sent,
            tick,
        } => say(&format!(
            "virtual bench: test of {peer} ended ({why}) at tick {tick}: {} commands, \
             {frames_sent} frames sent, {} dropped, {} malformed datagrams, {} watchdog trips; \
             free again",
            report.commands_received,
            report.frames_dropped,
            report.datagrams_malformed,
            report.watchdog_trips
        )),
    }
}

/// Runs `absbench virtual-bench`.
///
/// # Errors
///
/// A bad scenario, option or address (exit code 2).
pub fn run(a: &VirtualBenchArgs) -> anyhow::Result<ExitCode> {
    if !(0.0..1.0).contains(&a.drop_frames) {
        bail!(
            "--drop-frames {}: the fraction must lie in [0, 1)",
            a.drop_frames
        );
    }
    let scenario = Scenario::from_path(&a.scenario)?;
    let config = scenario
        .bench_config()
        .with_context(|| format!("{}: bench", a.scenario.display()))?;
    signals::install()?;
    let addr = a
        .listen
        .to_socket_addrs()
        .with_context(|| format!("--listen `{}`: expected HOST:PORT", a.listen))?
        .next()
        .with_context(|| format!("--listen `{}` resolves to no address", a.listen))?;
    let socket = UdpSocket::bind(addr).with_context(|| format!("--listen {addr}: cannot bind"))?;
    let options = ServerOptions {
        lockstep: a.lockstep,
        drop_frames: a.drop_frames,
        drop_seed: a.drop_seed,
        once: a.once,
        ..ServerOptions::default()
    };
    let mut bench = VirtualBench::new(socket, config, options)
        .with_context(|| format!("{}: bench", a.scenario.display()))?;
    let local = bench.local_addr()?;
    if let Some(p) = &a.port_file {
        write_atomically(p, &format!("{}\n", local.port()))?;
    }
    say(&format!(
        "virtual bench: listening on udp://{local} (scenario {}, {}{})",
        scenario.name,
        if a.lockstep { "lockstep" } else { "real time" },
        if a.drop_frames > 0.0 {
            format!(", dropping {} of the sensor frames", a.drop_frames)
        } else {
            String::new()
        }
    ));
    let end = bench.serve(signals::stop_flag(), &mut log_event)?;
    Ok(match end {
        ServeEnd::Once => ExitCode::SUCCESS,
        ServeEnd::Interrupted => {
            say("virtual bench: interrupted");
            ExitCode::from(signals::exit_code().unwrap_or(130))
        }
    })
}
