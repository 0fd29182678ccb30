//! The rig's timing figures (a custom harness: each figure is one long real-time run, which
//! criterion's repeated sampling does not fit). Run with
//!
//! ```text
//! RIG_JITTER_S=600 cargo bench -p absbench-rig --bench rig
//! ```
//!
//! 1. Control-thread wake-up jitter over a run of `RIG_JITTER_S` seconds (default 600), with and
//!    without SCHED_FIFO, against a virtual bench in another process over loopback UDP.
//! 2. `--lockstep`: the 10-s Fig. 14 test as two processes, wall time (best and median of 5).
//! 3. Sensor-to-command latency over loopback (Fig. 14 in real time).
//!
//! The bench process is this same program started again with `ABSBENCH_RIG_BENCH_CHILD` set.

use std::io::{BufRead, BufReader, Write};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use absbench_link::{ServerOptions, UdpLink, VirtualBench};
use absbench_rig::{End, Mode, Rig, RigOptions};
use absbench_sim::sink::NullSink;
use absbench_sim::{RunPlan, Scenario};

const CHILD: &str = "ABSBENCH_RIG_BENCH_CHILD";

fn fig14() -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper/fig14-dry-wet.toml");
    Scenario::from_path(&p).expect("fig14 scenario")
}

/// The jitter run's plan: Fig. 14's bench with no braking (the wheel rolls free) for `secs`.
fn long_plan(secs: f64) -> RunPlan {
    let mut s = fig14();
    s.duration_s = secs;
    let mut plan = RunPlan::new(&s).expect("plan");
    plan.demand = absbench_plant::Schedule::constant(0.0);
    plan
}

/// The bench process: serves one test on 127.0.0.1, printing its port first.
fn child(mode: &str) {
    let fifo = std::env::var("ABSBENCH_RIG_BENCH_FIFO").is_ok_and(|v| v == "1");
    if fifo {
        let _ = absbench_rig::rt::set_fifo(40);
    }
    let plan = RunPlan::new(&fig14()).expect("plan");
    let socket = std::net::UdpSocket::bind("127.0.0.1:0").expect("bind");
    let options = ServerOptions {
        lockstep: mode == "lockstep",
        once: true,
        ..ServerOptions::default()
    };
    let mut bench = VirtualBench::new(socket, plan.bench, options).expect("bench");
    let port = bench.local_addr().expect("addr").port();
    println!("{port}");
    let _ = std::io::stdout().flush();
    let stop = AtomicBool::new(false);
    let _ = bench.serve(&stop, &mut |_| {});
}

fn spawn_bench(mode: &str, fifo: bool) -> (Child, String) {
    let mut c = Command::new(std::env::current_exe().expect("exe"))
        .env(CHILD, mode)
        .env("ABSBENCH_RIG_BENCH_FIFO", if fifo { "1" } else { "0" })
        .stdout(Stdio::piped())
        .spawn()
        .expect("spawn the bench process");
    let mut line = String::new();
    BufReader::new(c.stdout.take().expect("stdout"))
        .read_line(&mut line)
        .expect("port");
    (c, format!("udp://127.0.0.1:{}", line.trim()))
}

fn run_rig(plan: RunPlan, addr: &str, options: RigOptions) -> absbench_rig::RigOutcome {
    let link = UdpLink::connect(addr, Duration::from_secs(2)).expect("connect");
    let rig = Rig::new(plan, Box::new(link), options).expect("rig");
    let (mut a, mut b) = (NullSink, NullSink);
    rig.run(&mut a, &mut b)
}

fn spin_us() -> u32 {
    std::env::var("RIG_SPIN_US")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(absbench_rig::DEFAULT_SPIN_US)
}

fn jitter(secs: f64, fifo: bool) {
    let (mut c, addr) = spawn_bench("realtime", fifo);
    let o = run_rig(
        long_plan(secs),
        &addr,
        RigOptions {
            mode: Mode::RealTime,
            realtime_priority: fifo,
            lock_memory: fifo,
            spin_us: spin_us(),
            ..RigOptions::default()
        },
    );
    let _ = c.wait();
    let t = &o.timing;
    println!(
        "jitter {secs} s, spin {} µs, SCHED_FIFO {}: {} steps, wake-up jitter p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs, \
         deadline misses {}, overruns {}, frames lost {} ({:?}){}",
        spin_us(),
        if fifo { "requested" } else { "off" },
        t.control_steps,
        t.wakeup_jitter_p50_us.unwrap_or(f64::NAN),
        t.wakeup_jitter_p99_us.unwrap_or(f64::NAN),
        t.wakeup_jitter_max_us.unwrap_or(f64::NAN),
        t.deadline_misses,
        t.overruns,
        t.frames_lost,
        o.end,
        if o.warnings.is_empty() {
            String::new()
        } else {
            format!("; {}", o.warnings.join("; "))
        }
    );
}

fn lockstep() {
    let mut walls = Vec::new();
    for _ in 0..5 {
        let (mut c, addr) = spawn_bench("lockstep", false);
        let plan = RunPlan::new(&fig14()).expect("plan");
        let t0 = Instant::now();
        let o = run_rig(
            plan,
            &addr,
            RigOptions {
                mode: Mode::Lockstep,
                ..RigOptions::default()
            },
        );
        walls.push(t0.elapsed().as_secs_f64());
        let _ = c.wait();
        assert!(matches!(o.end, End::Completed(_)), "{:?}", o.end);
    }
    walls.sort_by(f64::total_cmp);
    println!(
        "lockstep fig14 (10-s test, stops at 3.57 s) as two processes: wall time best {:.3} s, median {:.3} s (5 runs, handshake included)",
        walls[0], walls[2]
    );
}

fn latency() {
    let (mut c, addr) = spawn_bench("realtime", true);
    let plan = RunPlan::new(&fig14()).expect("plan");
    let o = run_rig(plan, &addr, RigOptions::default());
    let _ = c.wait();
    let t = &o.timing;
    println!(
        "sensor-to-command latency over loopback (fig14 real time, {} steps): p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs",
        t.control_steps,
        t.latency_p50_us.unwrap_or(f64::NAN),
        t.latency_p99_us.unwrap_or(f64::NAN),
        t.latency_max_us.unwrap_or(f64::NAN)
    );
}

/// The machine's own floor: a bare thread waking at absolute 10-ms deadlines, doing nothing.
fn baseline(secs: f64, fifo: bool) {
    let h = std::thread::spawn(move || {
        let refused = fifo
            .then(|| absbench_rig::rt::set_fifo(absbench_rig::rt::CONTROL_PRIORITY).err())
            .flatten();
        let clock = absbench_rig::rt::Clock::start();
        let n = (secs * 100.0) as u64;
        let mut j = Vec::with_capacity(n as usize);
        for k in 1..=n {
            let d = k * 10_000_000;
            clock.sleep_until_ns(d);
            j.push(clock.now_ns().saturating_sub(d) as f64 * 1e-3);
        }
        (j, refused)
    });
    let (mut j, refused) = h.join().expect("baseline thread");
    j.sort_by(f64::total_cmp);
    let q = |p: f64| absbench_rig::timing::quantile(&j, p).unwrap_or(f64::NAN);
    println!(
        "baseline (bare thread, no rig) {secs} s, SCHED_FIFO {}: wake-up jitter p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs{}",
        if fifo { "requested" } else { "off" },
        q(0.5),
        q(0.99),
        j.last().copied().unwrap_or(f64::NAN),
        refused.map_or_else(String::new, |r| format!(" ({r})"))
    );
}

fn main() {
    if let Ok(mode) = std::env::var(CHILD) {
        child(&mode);
        return;
    }
    let secs: f64 = std::env::var("RIG_JITTER_S")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(600.0);
    baseline(secs.min(60.0), true);
    baseline(secs.min(60.0), false);
    lockstep();
    latency();
    jitter(secs, true);
    jitter(secs, false);
}
