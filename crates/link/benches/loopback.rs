//! Loopback figures of the UDP link (a custom harness: prints its figures).
//!
//! - Round trip: a lockstep bench stepping 1 tick per command answers each COMMAND with one
//!   SENSOR frame; the time from sending the command to receiving the frame (p50, p99, max).
//!   A sensor-to-command latency is at most this round trip plus the control step.
//! - Lockstep throughput: a 10-s braking test (100 ticks per command, a frame every 10 ticks,
//!   a toy slip law) over UDP and in process (SimLink): wall time.
//! - Real time: the frames' arrival lateness against the 1 kHz grid (on the rig's clock, from
//!   the first frame) and their send lateness on the bench's clock (sent time minus the plant
//!   time of the frame's tick).
//!
//! The bench runs in a thread of this process (a virtual bench in another process behaves the
//! same over loopback). `ABSBENCH_LINK_BENCH_S` sets the real-time duration (default 5 s).

use std::net::UdpSocket;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use absbench_link::{
    BenchLink, CommandFrame, Pace, SensorFrame, ServerOptions, SimLink, UdpLink, VirtualBench,
    status,
};
use absbench_plant::{BenchConfig, Setpoints};

fn serve(lockstep: bool) -> (String, Arc<AtomicBool>, std::thread::JoinHandle<()>) {
    let socket = UdpSocket::bind("127.0.0.1:0").expect("bind");
    let options = ServerOptions {
        lockstep,
        ..ServerOptions::default()
    };
    let mut bench = VirtualBench::new(socket, BenchConfig::default(), options).expect("bench");
    let addr = bench.local_addr().expect("addr").to_string();
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    let t = std::thread::spawn(move || {
        let _ = bench.serve(&flag, &mut |_| {});
    });
    (addr, stop, t)
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

fn report(name: &str, mut us: Vec<f64>) {
    us.sort_by(f64::total_cmp);
    println!(
        "{name}: n = {}, p50 = {:.1} µs, p99 = {:.1} µs, max = {:.1} µs",
        us.len(),
        percentile(&us, 0.5),
        percentile(&us, 0.99),
        us.last().copied().unwrap_or(f64::NAN)
    );
}

fn command(k: u64, f: &SensorFrame, volts_per_pa: f64, r_m: f64) -> CommandFrame {
    let v = f.belt_speed_mps.max(0.1);
    let slip = 1.0 - f.wheel_omega_rad_s * r_m / v;
    let p = if slip > 0.1 { 1.0e6 } else { 8.0e6 };
    CommandFrame {
        seq: k,
        sent_ns: 0,
        tick: f.tick,
        valve_voltage_v: p * volts_per_pa,
        setpoints: Setpoints::straight(f.normal_load_n),
    }
}

/// A lockstep test of at most `commands` commands; (frames, wall time).
fn lockstep(link: &mut dyn BenchLink, commands: u64, tpc: u64, tpf: u64) -> (usize, Duration) {
    let d = link.description().clone();
    let vpp = 1.0 / d.amplifier.pressure_per_volt_pa_per_v;
    let t = Instant::now();
    link.start(Pace::Lockstep {
        ticks_per_command: tpc,
        ticks_per_frame: tpf,
    })
    .expect("start");
    let mut last = link
        .recv_sensor(Duration::from_secs(2))
        .expect("recv")
        .expect("first frame");
    let mut n = 1;
    for k in 0..commands {
        if last.status & status::STOPPED != 0 {
            break;
        }
        let end = last.tick + tpc;
        link.send_command(&command(k, &last, vpp, d.rolling_radius_m))
            .expect("send");
        for _ in 0..=tpc / tpf + 1 {
            let f = link
                .recv_sensor(Duration::from_secs(2))
                .expect("recv")
                .expect("a frame within 2 s");
            n += 1;
            last = f;
            if f.tick >= end || f.status & status::STOPPED != 0 {
                break;
            }
        }
    }
    let wall = t.elapsed();
    link.stop().expect("stop");
    (n, wall)
}

fn main() {
    // `cargo bench` passes `--bench`; nothing else to parse.
    let secs: f64 = std::env::var("ABSBENCH_LINK_BENCH_S")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5.0);

    // Round trip: 1 tick per command, 1 frame per tick.
    {
        let (addr, stop, t) = serve(true);
        let mut link = UdpLink::connect(&addr, Duration::from_secs(2)).expect("connect");
        let d = link.description().clone();
        let vpp = 1.0 / d.amplifier.pressure_per_volt_pa_per_v;
        link.start(Pace::Lockstep {
            ticks_per_command: 1,
            ticks_per_frame: 1,
        })
        .expect("start");
        let mut last = link
            .recv_sensor(Duration::from_secs(2))
            .expect("recv")
            .expect("frame");
        let mut rtt_us = Vec::with_capacity(20_000);
        for k in 0..20_000 {
            let t0 = Instant::now();
            link.send_command(&command(k, &last, vpp, d.rolling_radius_m))
                .expect("send");
            last = link
                .recv_sensor(Duration::from_secs(2))
                .expect("recv")
                .expect("frame");
            rtt_us.push(t0.elapsed().as_secs_f64() * 1e6);
            if last.status & status::STOPPED != 0 {
                break;
            }
        }
        link.stop().expect("stop");
        report(
            "udp loopback round trip (command -> 1 tick -> sensor frame)",
            rtt_us,
        );
        stop.store(true, Ordering::Relaxed);
        let _ = t.join();
    }

    // Lockstep throughput over UDP and in process: 10 s of plant time at most.
    {
        let (addr, stop, t) = serve(true);
        let mut link = UdpLink::connect(&addr, Duration::from_secs(2)).expect("connect");
        let (n, wall) = lockstep(&mut link, 1000, 100, 10);
        println!(
            "lockstep over udp: {n} frames, {:.3} s wall for a braking test to standstill (at most 10 s of plant time)",
            wall.as_secs_f64()
        );
        stop.store(true, Ordering::Relaxed);
        let _ = t.join();
        let mut sim = SimLink::new(BenchConfig::default()).expect("sim");
        let (n, wall) = lockstep(&mut sim, 1000, 100, 10);
        println!(
            "lockstep in process (SimLink): {n} frames, {:.3} s wall",
            wall.as_secs_f64()
        );
    }

    // Real time: frame arrivals against the 1 kHz grid.
    {
        let (addr, stop, t) = serve(false);
        let mut link = UdpLink::connect(&addr, Duration::from_secs(2)).expect("connect");
        let d = link.description().clone();
        let vpp = 1.0 / d.amplifier.pressure_per_volt_pa_per_v;
        link.start(Pace::RealTime {
            control_period: Duration::from_millis(10),
        })
        .expect("start");
        let t0 = Instant::now();
        let mut first: Option<(Instant, u64)> = None;
        let mut late_us = Vec::with_capacity((secs * 1100.0) as usize);
        let mut bench_late_us = Vec::with_capacity((secs * 1100.0) as usize);
        let mut k = 0;
        while t0.elapsed().as_secs_f64() < secs {
            let Some(f) = link.recv_sensor(Duration::from_millis(20)).expect("recv") else {
                continue;
            };
            let now = Instant::now();
            let (ta, seq0) = *first.get_or_insert((now, f.seq));
            let due = ta + Duration::from_micros(1000 * (f.seq - seq0));
            late_us.push(now.saturating_duration_since(due).as_secs_f64() * 1e6);
            // On the bench's clock: when the frame left against its tick's plant time.
            let plant_ns = f.tick as f64 * d.dt_s * 1e9;
            bench_late_us.push((f.sent_ns as f64 - plant_ns).max(0.0) * 1e-3);
            if f.seq % 10 == 0 {
                link.send_command(&command(k, &f, vpp, d.rolling_radius_m))
                    .expect("send");
                k += 1;
            }
        }
        let stats = link.stats();
        link.stop().expect("stop");
        report(
            &format!("real-time frame arrival lateness vs the 1 kHz grid over {secs} s"),
            late_us,
        );
        report(
            "real-time frame send lateness on the bench (sent - plant time of its tick)",
            bench_late_us,
        );
        println!(
            "real-time frames: received {}, lost {}, late {}, duplicated {}",
            stats.frames_received, stats.frames_lost, stats.frames_late, stats.frames_duplicated
        );
        stop.store(true, Ordering::Relaxed);
        let _ = t.join();
    }
}
