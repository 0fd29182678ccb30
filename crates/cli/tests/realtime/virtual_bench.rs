//! `absbench virtual-bench`: the real binary as the bench, a `UdpLink` in the test as the rig.
//! Every test that runs a bench takes [`REAL_TIME`], so that two of them never share the cores;
//! every loop is bounded in count and time.

use std::path::PathBuf;
use std::process::Command;
use std::sync::Mutex;
use std::time::Duration;

use absbench_link::{
    BenchLink, CommandFrame, LinkError, Pace, SensorFrame, SimLink, UdpLink, status,
};
use absbench_plant::Setpoints;
use absbench_sim::Scenario;

use crate::bench::VirtualBench;
use crate::util::{absbench, repo_root, run};

/// Held by every test that runs a bench or a real-time loop.
pub static REAL_TIME: Mutex<()> = Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    REAL_TIME.lock().unwrap_or_else(|e| e.into_inner())
}

fn fig14() -> PathBuf {
    repo_root().join("scenarios/paper/fig14-dry-wet.toml")
}

/// What these tests do with a virtual bench beyond spawning it.
trait BenchProcess {
    fn connect(&self) -> UdpLink;
    fn wait(self) -> (Option<i32>, String);
    fn signal(&self, name: &str);
}

impl BenchProcess for VirtualBench {
    fn connect(&self) -> UdpLink {
        UdpLink::connect(&self.url(), Duration::from_secs(2)).unwrap()
    }

    /// Waits (at most 10 s) for the process to exit; its exit code and stdout.
    fn wait(mut self) -> (Option<i32>, String) {
        let mut child = self.take_child();
        for _ in 0..1000 {
            if child.try_wait().unwrap().is_some() {
                break;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        if child.try_wait().unwrap().is_none() {
            let _ = child.kill();
        }
        let out = child.wait_with_output().unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stdout).into_owned()
                + &String::from_utf8_lossy(&out.stderr),
        )
    }

    fn signal(&self, name: &str) {
        let pid = self.child().id().to_string();
        let ok = Command::new("kill")
            .args([&format!("-{name}"), &pid])
            .status()
            .unwrap();
        assert!(ok.success());
    }
}

const LOCKSTEP: Pace = Pace::Lockstep {
    ticks_per_command: 100,
    ticks_per_frame: 10,
};

/// Drives a link in lockstep with a toy slip law for at most `commands` commands; every frame.
fn drive_lockstep(link: &mut dyn BenchLink, commands: u64) -> Vec<SensorFrame> {
    let d = link.description().clone();
    link.start(LOCKSTEP).unwrap();
    let mut frames = Vec::with_capacity(8192);
    let mut last = link.recv_sensor(Duration::from_secs(2)).unwrap().unwrap();
    frames.push(last);
    for k in 0..commands {
        if last.status & status::STOPPED != 0 {
            break;
        }
        let v = last.belt_speed_mps.max(0.1);
        let slip = 1.0 - last.wheel_omega_rad_s * d.rolling_radius_m / v;
        let p = if slip > 0.1 { 1.0e6 } else { 8.0e6 };
        link.send_command(&CommandFrame {
            seq: k,
            sent_ns: 0,
            tick: last.tick,
            valve_voltage_v: d.amplifier.voltage_for(p),
            setpoints: Setpoints::straight(last.normal_load_n),
        })
        .unwrap();
        let end = last.tick + 100;
        for _ in 0..101 {
            let f = link.recv_sensor(Duration::from_secs(2)).unwrap().unwrap();
            frames.push(f);
            last = f;
            if f.tick >= end || f.status & status::STOPPED != 0 {
                break;
            }
        }
    }
    link.stop().unwrap();
    frames
}

#[test]
fn the_handshake_reports_the_scenarios_ranges_and_parameters() {
    let _s = serial();
    let bench = VirtualBench::spawn(&fig14(), &["--once"]);
    let mut link = bench.connect();
    let config = Scenario::from_path(&fig14())
        .unwrap()
        .bench_config()
        .unwrap();
    let d = link.description().clone();
    assert_eq!(d.limits, config.params.limits);
    assert_eq!(d.amplifier, config.amplifier);
    assert_eq!(d.dt_s, config.params.dt_s);
    assert_eq!(d.rolling_radius_m, config.params.rolling_radius_m);
    assert_eq!(d.initial_speed_mps, 27.2);
    assert_eq!(d.sensor_period_s, 1e-3);
    link.stop().unwrap();
    let (code, out) = bench.wait();
    assert_eq!(code, Some(0), "{out}");
    assert!(out.contains("listening on udp://127.0.0.1:"), "{out}");
    assert!(out.contains("ended (stopped by the rig)"), "{out}");
}

#[test]
fn lockstep_over_udp_gives_the_frames_of_simlink_lockstep_bit_for_bit() {
    let _s = serial();
    let bench = VirtualBench::spawn(&fig14(), &["--lockstep", "--once"]);
    let mut udp = bench.connect();
    let config = Scenario::from_path(&fig14())
        .unwrap()
        .bench_config()
        .unwrap();
    let mut sim = SimLink::new(config).unwrap();
    let over_udp = drive_lockstep(&mut udp, 1000);
    let in_process = drive_lockstep(&mut sim, 1000);
    assert!(
        over_udp.last().unwrap().status & status::STOPPED != 0,
        "the test ran to standstill"
    );
    assert_eq!(over_udp.len(), in_process.len());
    for (a, b) in over_udp.iter().zip(&in_process) {
        assert_eq!(a, b, "tick {}", a.tick);
        assert_eq!(
            a.truth.unwrap().state.slip.to_bits(),
            b.truth.unwrap().state.slip.to_bits()
        );
    }
    let stats = udp.stats();
    assert_eq!(
        stats.frames_lost + stats.frames_late + stats.frames_duplicated,
        0
    );
    let (code, out) = bench.wait();
    assert_eq!(code, Some(0), "{out}");
}

#[test]
fn garbage_foreign_and_wrong_version_datagrams_are_counted_and_ignored() {
    let _s = serial();
    let bench = VirtualBench::spawn(&fig14(), &["--lockstep", "--once"]);
    let stranger = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    stranger.send_to(b"not a frame", &bench.addr).unwrap();
    let mut link = bench.connect();
    let mut wrong_version = [0u8; 32];
    wrong_version[..4].copy_from_slice(b"ABSB");
    wrong_version[4] = 2;
    wrong_version[6] = 9;
    wrong_version[8] = 32;
    stranger.send_to(&wrong_version, &bench.addr).unwrap();
    stranger.send_to(&[0u8; 0], &bench.addr).unwrap();
    stranger.send_to(&[0xa5; 600], &bench.addr).unwrap();
    // A well-formed command from a stranger: foreign, not applied.
    let mut buf = [0u8; absbench_link::wire::MAX_DATAGRAM];
    let n = absbench_link::wire::encode(
        &absbench_link::wire::Header::default(),
        &absbench_link::wire::Message::Command(CommandFrame {
            valve_voltage_v: 10.0,
            ..CommandFrame::default()
        }),
        &mut buf,
    )
    .unwrap();
    stranger.send_to(&buf[..n], &bench.addr).unwrap();
    std::thread::sleep(Duration::from_millis(100));
    let frames = drive_lockstep(&mut link, 5);
    assert_eq!(frames.len(), 1 + 5 * 10);
    let report = link.bench_report().expect("STOPPED");
    assert_eq!(report.datagrams_malformed, 5, "{report:?}");
    assert_eq!(report.commands_received, 5);
    let (code, out) = bench.wait();
    assert_eq!(code, Some(0), "{out}");
    assert!(out.contains("5 malformed datagrams"), "{out}");
}

#[test]
fn a_second_rig_gets_busy_and_an_unreachable_bench_is_reported_within_2_s() {
    let _s = serial();
    let bench = VirtualBench::spawn(&fig14(), &[]);
    let mut first = bench.connect();
    let e = UdpLink::connect(&bench.addr, Duration::from_secs(2)).unwrap_err();
    assert!(matches!(e, LinkError::Busy { .. }), "{e}");
    assert!(e.to_string().contains("busy"), "{e}");
    first.stop().unwrap();
    // Free again after the first rig's STOP.
    let mut again = bench.connect();
    again.stop().unwrap();
    bench.signal("TERM");
    let (code, out) = bench.wait();
    assert_eq!(code, Some(143), "{out}");
    assert!(out.contains("refused rig"), "{out}");

    let closed = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let addr = closed.local_addr().unwrap().to_string();
    drop(closed);
    let e = UdpLink::connect(
        &format!("udp://{addr}"),
        absbench_link::udp::CONNECT_TIMEOUT,
    )
    .unwrap_err();
    match &e {
        LinkError::Unreachable { addr: a, waited } => {
            assert!(a.contains(&addr), "{e}");
            assert!(*waited <= Duration::from_secs(2));
        }
        other => panic!("{other}"),
    }
    assert!(e.to_string().contains(&addr), "{e}");
}

/// Runs a real-time test: commands every 10 frames for `frames` frames, then `silent_frames` of
/// silence (stops at the first released frame); every frame received.
fn real_time(link: &mut UdpLink, frames: u64, pressure_pa: f64) -> Vec<SensorFrame> {
    let amp = link.description().amplifier;
    link.start(Pace::RealTime {
        control_period: Duration::from_millis(10),
    })
    .unwrap();
    let mut got = Vec::with_capacity(8192);
    let mut k = 0;
    for _ in 0..(frames * 4) {
        let Some(f) = link.recv_sensor(Duration::from_millis(30)).unwrap() else {
            continue;
        };
        got.push(f);
        if f.seq / 10 >= k {
            link.send_command(&CommandFrame {
                seq: k,
                tick: f.tick,
                valve_voltage_v: amp.voltage_for(pressure_pa),
                setpoints: Setpoints::straight(f.normal_load_n),
                ..CommandFrame::default()
            })
            .unwrap();
            k += 1;
        }
        if f.seq >= frames {
            break;
        }
    }
    got
}

#[test]
fn dropped_frames_are_counted_as_lost_by_the_rig() {
    let _s = serial();
    let bench = VirtualBench::spawn(&fig14(), &["--drop-frames", "0.05", "--once"]);
    let mut link = bench.connect();
    let frames = real_time(&mut link, 600, 1.0e6);
    let stats = link.stats();
    link.stop().unwrap();
    let report = link.bench_report().expect("STOPPED");
    assert!(frames.len() > 400, "{}", frames.len());
    assert!(
        (10..=60).contains(&report.frames_dropped),
        "{report:?} (5 % of about 600)"
    );
    // Every frame the bench dropped before the last one received is a gap the rig counted.
    assert!(stats.frames_lost >= 10, "{stats:?}");
    assert!(
        stats.frames_lost <= report.frames_dropped,
        "{stats:?} {report:?}"
    );
    assert_eq!(stats.frames_received, frames.len() as u64);
    let (code, out) = bench.wait();
    assert_eq!(code, Some(0), "{out}");
    assert!(out.contains("dropped"), "{out}");
}

#[test]
fn the_watchdog_releases_the_valve_when_the_rig_goes_silent() {
    let _s = serial();
    let bench = VirtualBench::spawn(&fig14(), &["--once"]);
    let mut link = bench.connect();
    let frames = real_time(&mut link, 200, 4.0e6);
    assert!(frames.iter().all(|f| f.status & status::WATCHDOG == 0));
    let last_commanded = *frames.last().unwrap();
    assert!(last_commanded.truth.unwrap().state.caliper_pressure_pa > 2.0e6);
    let mut tripped = None;
    let mut released = None;
    for _ in 0..1000 {
        let Some(f) = link.recv_sensor(Duration::from_millis(30)).unwrap() else {
            continue;
        };
        if f.status & status::WATCHDOG != 0 {
            tripped.get_or_insert(f);
            if f.truth.unwrap().state.caliper_pressure_pa < 1.0e4 {
                released = Some(f);
                break;
            }
        }
    }
    let t = tripped.expect("the watchdog tripped");
    // Within 3 control periods (30 frames) of the last command, plus generous slack.
    let after = t.seq - last_commanded.seq;
    assert!(
        (20..=80).contains(&after),
        "tripped {after} frames after the last command"
    );
    let r = released.expect("the valve was released");
    assert_eq!(r.positions, t.positions, "the actuators hold");
    link.stop().unwrap();
    assert_eq!(link.bench_report().unwrap().watchdog_trips, 1);
    let (code, out) = bench.wait();
    assert_eq!(code, Some(0), "{out}");
    assert!(out.contains("1 watchdog trips"), "{out}");
}

#[test]
fn sigint_stops_the_virtual_bench_with_130_and_a_bad_scenario_exits_2() {
    let _s = serial();
    let bench = VirtualBench::spawn(&fig14(), &[]);
    bench.signal("INT");
    let (code, out) = bench.wait();
    assert_eq!(code, Some(130), "{out}");

    let dir = tempfile::tempdir().unwrap();
    let bad = crate::util::write(dir.path(), "bad.toml", "schema_version = 2\nname = 3\n");
    let (out, _, stderr) = run(absbench()
        .arg("virtual-bench")
        .arg(&bad)
        .args(["--listen", "127.0.0.1:0"]));
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("bad.toml:2"), "{stderr}");
    let (out, _, stderr) = run(absbench().arg("virtual-bench").arg(fig14()).args([
        "--listen",
        "127.0.0.1:0",
        "--drop-frames",
        "1",
    ]));
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("--drop-frames"), "{stderr}");
    let (out, _, stderr) = run(absbench()
        .arg("virtual-bench")
        .arg(fig14())
        .args(["--listen", "not-an-address"]));
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("--listen"), "{stderr}");
}
