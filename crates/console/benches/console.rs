//! "One run live and three viewers: the server uses at most 10 % of a core beyond the run
//! itself." The same 10-s real-time test on the in-process simulated bench is run
//!
//! - (a) through the console (HTTP start, the live tap, the 20-Hz fan-out, the 5-Hz status) with
//!   three WebSocket viewers, each a separate process (this binary re-run as `viewer PORT`), so
//!   that their own work is not counted;
//! - (b) with no server: the rig alone, its rows to a null sink.
//!
//! The process's CPU time (getrusage, user + system) is measured over each run; the figure is
//! (a − b) / wall time of (a), as a share of one core. Run it with
//! `cargo bench -p absbench-console --bench console`.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::time::{Duration, Instant};

use absbench_console::{
    AppState, Job, LiveTap, Refused, RunControls, RunEnd, RunMode, Store, TestRunner,
};
use absbench_link::SimLink;
use absbench_rig::{Rig, RigOptions};
use absbench_sim::sink::NullSink;
use absbench_sim::{RunPlan, Scenario};

const SCENARIO: &str = "schema_version = 2\nname = \"bench-10s\"\ninitial_speed_mps = 27.2\nduration_s = 10.0\n\
[demand]\ninterpolation = \"step\"\npoints_bar = [[0.0, 12.0]]\n[controller]\nkind = \"paper-fuzzy\"\n\
[[surface]]\nfrom_s = 0.0\nroad = \"dry-asphalt\"\n";

const VIEWERS: usize = 3;
const HAND_EVERY: Duration = Duration::from_millis(40);

fn options(controls: Option<RunControls>) -> RigOptions {
    RigOptions {
        hand_every: Some(HAND_EVERY),
        fail_safe: controls.as_ref().map(|c| Arc::clone(&c.fail_safe)),
        monitor: controls.map(|c| c.monitor),
        ..RigOptions::default()
    }
}

/// The rig on the in-process bench, its rows to the live tap only.
struct Runner;

impl TestRunner for Runner {
    fn bench(&self) -> String {
        "sim".into()
    }
    fn limits(&self) -> serde_json::Value {
        serde_json::Value::Null
    }
    fn check(&self, _: &RunPlan, _: RunMode) -> Result<(), String> {
        Ok(())
    }
    fn start(&self, job: Job, mut live: LiveTap, controls: RunControls) -> Result<(), Refused> {
        let link = SimLink::new(job.plan.bench.clone()).map_err(|e| Refused {
            message: e.to_string(),
            problems: vec![],
        })?;
        let rig =
            Rig::new(job.plan.clone(), Box::new(link), options(Some(controls))).map_err(|e| {
                Refused {
                    message: e.to_string(),
                    problems: vec![],
                }
            })?;
        std::thread::spawn(move || {
            let o = rig.run(&mut live, &mut NullSink);
            live.finish(RunEnd {
                status: "completed".into(),
                reason: None,
                at_s: o.at_s(),
                summary: serde_json::json!({"rows": o.trace.len()}),
            });
        });
        Ok(())
    }
}

fn cpu_s() -> f64 {
    let u = nix::sys::resource::getrusage(nix::sys::resource::UsageWho::RUSAGE_SELF)
        .expect("getrusage");
    let t = |tv: nix::sys::time::TimeVal| tv.tv_sec() as f64 + tv.tv_usec() as f64 * 1e-6;
    t(u.user_time()) + t(u.system_time())
}

fn http(port: u16, method: &str, path: &str, body: &str, headers: &str) -> String {
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    write!(
        s,
        "{method} {path} HTTP/1.1\r\nHost: x\r\nConnection: close\r\nContent-Length: {}\r\n{headers}\r\n{body}",
        body.len()
    )
    .unwrap();
    let mut out = String::new();
    s.read_to_string(&mut out).unwrap();
    out.split_once("\r\n\r\n")
        .map(|(_, b)| b.to_owned())
        .unwrap_or_default()
}

/// (b): the rig alone. CPU s, wall s.
fn without_server(plan: &RunPlan) -> (f64, f64) {
    let link = SimLink::new(plan.bench.clone()).unwrap();
    let rig = Rig::new(plan.clone(), Box::new(link), options(None)).unwrap();
    let (c0, t0) = (cpu_s(), Instant::now());
    let o = rig.run(&mut NullSink, &mut NullSink);
    let r = (cpu_s() - c0, t0.elapsed().as_secs_f64());
    eprintln!(
        "  (b) rig alone: {} rows, {:.2} s CPU over {:.2} s",
        o.trace.len(),
        r.0,
        r.1
    );
    r
}

/// (a): through the console with three viewer processes. CPU s, wall s.
fn with_console(state: &Arc<AppState>, port: u16) -> (f64, f64) {
    let exe = std::env::current_exe().unwrap();
    let mut viewers: Vec<_> = (0..VIEWERS)
        .map(|_| {
            Command::new(&exe)
                .args(["viewer", &port.to_string()])
                .stdout(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    let t = Instant::now();
    while state.hub.viewers() < VIEWERS {
        assert!(
            t.elapsed() < Duration::from_secs(20),
            "the viewers did not connect"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let lease: serde_json::Value =
        serde_json::from_str(&http(port, "POST", "/api/control", "{}", "")).unwrap();
    let lease = lease["lease"].as_str().unwrap().to_owned();
    let body = serde_json::json!({"text": SCENARIO, "mode": "realtime"}).to_string();
    let (c0, t0) = (cpu_s(), Instant::now());
    let r = http(
        port,
        "POST",
        "/api/runs",
        &body,
        &format!("X-Absbench-Lease: {lease}\r\n"),
    );
    assert!(r.contains("\"id\""), "{r}");
    while state.hub.live_run().is_some() {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the run did not end"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    let res = (cpu_s() - c0, t0.elapsed().as_secs_f64());
    for v in &mut viewers {
        let _ = v.wait();
    }
    let mut rows = Vec::new();
    for v in viewers {
        let mut s = String::new();
        if let Some(mut o) = v.stdout {
            let _ = o.read_to_string(&mut s);
        }
        rows.push(s.trim().to_owned());
    }
    eprintln!(
        "  (a) console + {VIEWERS} viewers: {:.2} s CPU over {:.2} s; rows per viewer: {}",
        res.0,
        res.1,
        rows.join(", ")
    );
    http(
        port,
        "DELETE",
        "/api/control",
        "",
        &format!("X-Absbench-Lease: {lease}\r\n"),
    );
    res
}

/// A viewer process: reads the live messages until `end`; prints the rows it got.
fn viewer(port: &str) {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    rt.block_on(async {
        use futures_util::StreamExt;
        let (mut ws, _) =
            tokio_tungstenite::connect_async(format!("ws://127.0.0.1:{port}/api/live"))
                .await
                .unwrap();
        let mut rows = 0usize;
        let t = Instant::now();
        while t.elapsed() < Duration::from_secs(90) {
            let Ok(Some(Ok(m))) = tokio::time::timeout(Duration::from_secs(30), ws.next()).await
            else {
                break;
            };
            if let tokio_tungstenite::tungstenite::Message::Text(t) = m {
                let v: serde_json::Value = serde_json::from_str(t.as_str()).unwrap();
                if v["type"] == "rows" {
                    rows += v["rows"].as_array().map_or(0, Vec::len);
                }
                if v["type"] == "end" {
                    break;
                }
            }
        }
        println!("{rows}");
    });
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).map(String::as_str) == Some("viewer") {
        viewer(&args[2]);
        return;
    }
    // `cargo test --benches` runs this binary too: only `cargo bench` (which passes --bench) measures.
    if !args.iter().any(|a| a == "--bench") {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let store = Store::open(&tmp.path().join("data")).unwrap();
    let state = AppState::new(Arc::new(Runner), store, None, absbench_console::LEASE_FOR);
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port();
    drop(listener);
    let st = Arc::clone(&state);
    static STOP: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
    let server = std::thread::spawn(move || {
        absbench_console::serve_blocking(
            format!("127.0.0.1:{port}").parse().unwrap(),
            st,
            &STOP,
            Duration::from_secs(5),
            |_| Ok(()),
        )
    });
    std::thread::sleep(Duration::from_millis(300));
    let scenario = Scenario::parse(SCENARIO, std::path::Path::new("bench-10s.toml")).unwrap();
    let plan = RunPlan::new(&scenario).unwrap();
    let mut shares = Vec::new();
    for round in 1..=2 {
        eprintln!("round {round}:");
        let (cb, _) = without_server(&plan);
        let (ca, wa) = with_console(&state, port);
        let share = (ca - cb) / wa * 100.0;
        eprintln!("  server beyond the run: {share:.2} % of a core");
        shares.push(share);
    }
    STOP.store(true, std::sync::atomic::Ordering::SeqCst);
    let _ = server.join();
    shares.sort_by(f64::total_cmp);
    println!(
        "console, 1 live run + {VIEWERS} viewers: the server uses {:.2} % of a core beyond the run (rounds: {})",
        shares[shares.len() - 1],
        shares
            .iter()
            .map(|s| format!("{s:.2} %"))
            .collect::<Vec<_>>()
            .join(", ")
    );
}
