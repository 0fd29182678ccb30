//! `absbench console [--listen 127.0.0.1:8080] [--bench sim|udp://HOST:PORT] [--data DIR]
//! [--token TOKEN] [--port-file PATH]`: the bench console, a web page and its API
//! (`absbench_console`), whose tests run through the rig's main application and are written as
//! `absbench rig` writes them (`rig_cmd::record`), one folder per run under DATA/runs/.
//!
//! Exit codes: 0 never (the server runs until stopped); 2 bad flags, a --data that is a file, an
//! address that cannot be bound (in use: said so); 130 / 143 after SIGINT / SIGTERM (a live run
//! is stopped first: the valve released, its data written).

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Duration;

use absbench_console::{
    AppState, Job, LiveTap, ProblemOut, Refused, RunControls, RunEnd, RunMode, Store, TestRunner,
};
use absbench_link::{BenchDescription, BenchEngine};
use absbench_rig::{Mode, Rig, RigOptions, check_plan};
use absbench_sim::RunPlan;
use absbench_sim::sink::{ParquetSink, TraceSink, trace_channel_names};
use anyhow::{Context, bail};
use clap::Args;

use crate::output::OutputDir;
use crate::rig_cmd::{self, Recorded};
use crate::signals;

/// How often the rows reach the live view (the acquisition hands them on at least this often).
const LIVE_HAND_EVERY: Duration = Duration::from_millis(40);

/// How long a stop (SIGINT/SIGTERM) waits for a live run to end before the server exits.
const DRAIN: Duration = Duration::from_secs(30);

/// `absbench console`.
#[derive(Debug, Args)]
pub struct ConsoleArgs {
    /// Address to serve on (loopback by default; port 0 = any free port).
    #[arg(long, default_value = "127.0.0.1:8080", value_name = "ADDR:PORT")]
    pub listen: String,
    /// The bench: `sim` (simulated in this process) or `udp://HOST:PORT`.
    #[arg(long, default_value = "sim", value_name = "sim|udp://HOST:PORT")]
    pub bench: String,
    /// The data folder: saved scenarios and the runs (created if missing).
    #[arg(long, default_value = "console-data", value_name = "DIR")]
    pub data: PathBuf,
    /// Every /api/ request must carry this token (`Authorization: Bearer TOKEN` or `?token=`).
    #[arg(long, value_name = "TOKEN")]
    pub token: Option<String>,
    /// Write the port served on into this file once listening (for scripts and tests).
    #[arg(long, value_name = "PATH")]
    pub port_file: Option<PathBuf>,
}

/// The console's runner: a test through `absbench_rig::Rig`, recorded as `absbench rig` records.
struct RigRunner {
    bench: String,
    /// A UDP bench's description from a handshake at the start (the ranges to check against).
    remote: Option<BenchDescription>,
}

impl RigRunner {
    fn description(&self, plan: &RunPlan) -> Option<BenchDescription> {
        if self.bench == "sim" {
            BenchEngine::new(plan.bench.clone())
                .ok()
                .map(|e| e.description().clone())
        } else {
            self.remote.clone()
        }
    }
}

fn refused(message: String) -> Refused {
    Refused {
        problems: vec![ProblemOut::error(0, 0, message.clone())],
        message,
    }
}

impl TestRunner for RigRunner {
    fn bench(&self) -> String {
        self.bench.clone()
    }

    fn limits(&self) -> serde_json::Value {
        let d = match &self.remote {
            Some(d) => Some(d.clone()),
            None if self.bench == "sim" => BenchEngine::new(absbench_plant::BenchConfig::default())
                .ok()
                .map(|e| e.description().clone()),
            None => None,
        };
        d.as_ref()
            .map_or(serde_json::Value::Null, absbench_console::limits_json)
    }

    fn check(&self, plan: &RunPlan, mode: RunMode) -> Result<(), String> {
        match self.description(plan) {
            Some(d) => check_plan(plan, &d, mode == RunMode::Lockstep).map_err(|e| e.to_string()),
            None => Ok(()),
        }
    }

    fn start(&self, job: Job, live: LiveTap, controls: RunControls) -> Result<(), Refused> {
        let link =
            rig_cmd::connect(&self.bench, &job.plan).map_err(|e| refused(format!("{e:#}")))?;
        let options = RigOptions {
            mode: match job.mode {
                RunMode::Realtime => Mode::RealTime,
                RunMode::Lockstep => Mode::Lockstep,
            },
            stop: Some(signals::stop_flag()),
            fail_safe: Some(controls.fail_safe),
            monitor: Some(controls.monitor),
            hand_every: Some(LIVE_HAND_EVERY),
            ..RigOptions::default()
        };
        let rig = Rig::new(job.plan.clone(), link, options)
            .map_err(|e| refused(format!("the test was not started: {e}")))?;
        let dir = OutputDir::prepare(&job.dir, "console", false)
            .map_err(|e| refused(format!("{e:#}")))?;
        dir.write_atomic(Path::new("scenario.toml"), job.text.as_bytes())
            .map_err(|e| refused(format!("{e:#}")))?;
        let bench = self.bench.clone();
        std::thread::Builder::new()
            .name(format!("run {}", job.id))
            .spawn(move || run_job(rig, &job, &dir, &bench, live))
            .map_err(|e| refused(format!("starting the run's thread: {e}")))?;
        Ok(())
    }
}

/// The run's thread: the test, its folder, `trace.parquet` after the end, the live view's end.
fn run_job(rig: Rig, job: &Job, dir: &OutputDir, bench: &str, mut live: LiveTap) {
    let recorded = rig_cmd::record(rig, &job.scenario, dir, bench, Some(&mut live));
    let end = match recorded {
        Ok(Recorded { outcome: o, .. }) => {
            let mut reason = o.error.clone();
            if !o.trace.is_empty()
                && let Err(e) = write_parquet(dir, &o.trace)
            {
                // The run itself is recorded; say what is missing.
                eprintln!("warning: run {}: trace.parquet: {e:#}", job.id);
                reason.get_or_insert_with(|| format!("trace.parquet not written: {e:#}"));
            }
            let summary = std::fs::read(dir.path().join("summary.json"))
                .ok()
                .and_then(|b| serde_json::from_slice(&b).ok())
                .unwrap_or(serde_json::Value::Null);
            RunEnd {
                status: serde_json::to_value(o.status)
                    .ok()
                    .and_then(|v| v.as_str().map(str::to_owned))
                    .unwrap_or_else(|| "failed".to_owned()),
                reason,
                at_s: o.at_s,
                summary,
            }
        }
        Err(e) => {
            eprintln!("error: run {}: {e:#}", job.id);
            RunEnd {
                status: "failed".to_owned(),
                reason: Some(format!("{e:#}")),
                at_s: None,
                summary: serde_json::Value::Null,
            }
        }
    };
    live.finish(end);
}

fn write_parquet(dir: &OutputDir, trace: &absbench_sim::Trace) -> anyhow::Result<()> {
    let file = dir.create_streaming(Path::new("trace.parquet"))?;
    let mut sink = ParquetSink::new(file, &trace_channel_names())?;
    absbench_sim::sink::write_trace_rows(&mut sink, trace, 0..trace.len())?;
    sink.finish()?;
    sink.into_inner()?.commit()?;
    Ok(())
}

/// Runs `absbench console`.
pub fn run(a: &ConsoleArgs) -> anyhow::Result<ExitCode> {
    let addr: SocketAddr = a.listen.parse().with_context(|| {
        format!(
            "--listen `{}`: expected ADDRESS:PORT, e.g. 127.0.0.1:8080",
            a.listen
        )
    })?;
    if let Some(t) = &a.token
        && (t.len() < 8 || t.chars().any(|c| c.is_whitespace() || c.is_control()))
    {
        bail!("--token: give at least 8 characters, without spaces");
    }
    if a.bench != "sim" && !a.bench.starts_with("udp://") {
        bail!("--bench `{}`: expected `sim` or `udp://HOST:PORT`", a.bench);
    }
    let store = Store::open(&a.data).map_err(anyhow::Error::msg)?;
    signals::install()?;
    let remote = if a.bench == "sim" {
        None
    } else {
        // The bench's ranges, for the checks before a test (the link is dropped again).
        match absbench_link::UdpLink::connect(&a.bench, rig_cmd::CONNECT_TIMEOUT) {
            Ok(mut link) => {
                let d = absbench_link::BenchLink::description(&link).clone();
                // Ends the session at once, so that the bench is free for the first test.
                let _ = absbench_link::BenchLink::stop(&mut link);
                Some(d)
            }
            Err(e) => {
                eprintln!(
                    "warning: --bench {}: {e}; tests are checked against its ranges when they start",
                    a.bench
                );
                None
            }
        }
    };
    let runner = Arc::new(RigRunner {
        bench: a.bench.clone(),
        remote,
    });
    let state = AppState::new(runner, store, a.token.clone(), absbench_console::LEASE_FOR);
    let data = state.store.root().display().to_string();
    let port_file = a.port_file.clone();
    let r = absbench_console::serve_blocking(addr, state, signals::stop_flag(), DRAIN, |bound| {
        // Named with the port actually bound (`--listen 0.0.0.0:0` binds some port).
        if !bound.ip().is_loopback() && a.token.is_none() {
            eprintln!(
                "warning: no authentication: anyone who can reach {bound} can drive the bench; give --token"
            );
        }
        if let Some(p) = &port_file {
            let tmp = p.with_extension("tmp");
            std::fs::write(&tmp, format!("{}\n", bound.port()))
                .and_then(|()| std::fs::rename(&tmp, p))
                .map_err(|e| {
                    std::io::Error::new(e.kind(), format!("--port-file {}: {e}", p.display()))
                })?;
        }
        println!(
            "absbench console: serving http://{bound}/ (bench {}, data {data})",
            a.bench
        );
        Ok(())
    });
    match r {
        Ok(()) => Ok(ExitCode::from(signals::exit_code().unwrap_or(130))),
        Err(e) => Err(anyhow::Error::from(e)),
    }
}
