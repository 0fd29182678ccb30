//! UdpLink against a VirtualBench in a thread of the test: handshake, lockstep frames equal to
//! SimLink's bit for bit, busy refusal, unreachable address, real-time streaming, drops counted,
//! watchdog. The tests take one global lock (never two benches at once on the 2 cores).

use std::net::UdpSocket;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use absbench_link::server::{ServeEnd, ServerEvent};
use absbench_link::{
    BenchLink, CommandFrame, LinkError, Pace, SensorFrame, ServerOptions, SimLink, UdpLink,
    VirtualBench, status,
};
use absbench_plant::{BenchConfig, Setpoints};
use absbench_test_support::{CountingAlloc, allocations_during};

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

static SERIAL: Mutex<()> = Mutex::new(());

struct Served {
    addr: String,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<(ServeEnd, Vec<String>)>>,
}

impl Served {
    fn new(options: ServerOptions) -> Served {
        let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
        let mut bench = VirtualBench::new(socket, BenchConfig::default(), options).unwrap();
        let addr = bench.local_addr().unwrap().to_string();
        let stop = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&stop);
        let thread = std::thread::spawn(move || {
            let mut log = Vec::new();
            let end = bench
                .serve(&flag, &mut |e: ServerEvent<'_>| log.push(format!("{e:?}")))
                .unwrap();
            (end, log)
        });
        Served {
            addr,
            stop,
            thread: Some(thread),
        }
    }

    fn finish(mut self) -> (ServeEnd, Vec<String>) {
        self.stop.store(true, Ordering::Relaxed);
        self.thread.take().unwrap().join().unwrap()
    }
}

impl Drop for Served {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

const LOCKSTEP: Pace = Pace::Lockstep {
    ticks_per_command: 100,
    ticks_per_frame: 10,
};

/// Drives a link in lockstep with a fixed toy law for `commands` commands; returns every frame.
/// Sending and receiving must not allocate.
fn drive_lockstep(link: &mut dyn BenchLink, commands: u64) -> Vec<SensorFrame> {
    let mut allocs = 0;
    let amp = link.description().amplifier;
    link.start(LOCKSTEP).unwrap();
    let mut frames = Vec::with_capacity(2048);
    let mut last = link.recv_sensor(Duration::from_secs(1)).unwrap().unwrap();
    frames.push(last);
    for k in 0..commands {
        if last.status & status::STOPPED != 0 {
            break;
        }
        let p = if k % 3 == 0 { 8.0e6 } else { 2.0e6 };
        let cmd = CommandFrame {
            seq: k,
            sent_ns: 0,
            tick: last.tick,
            valve_voltage_v: amp.voltage_for(p),
            setpoints: Setpoints::straight(3000.0),
        };
        allocs += allocations_during(|| link.send_command(&cmd).unwrap());
        // Frames up to the end of this command's period.
        let end = last.tick + 100;
        for _ in 0..100 {
            let mut got = None;
            allocs += allocations_during(|| {
                got = link.recv_sensor(Duration::from_secs(1)).unwrap();
            });
            let f = got.unwrap();
            frames.push(f);
            last = f;
            if f.tick >= end || f.status & status::STOPPED != 0 {
                break;
            }
        }
    }
    link.stop().unwrap();
    assert_eq!(allocs, 0, "lockstep send/recv allocated");
    frames
}

#[test]
fn lockstep_over_udp_gives_the_frames_of_simlink_bit_for_bit() {
    let _s = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let served = Served::new(ServerOptions {
        lockstep: true,
        ..ServerOptions::default()
    });
    let mut udp = UdpLink::connect(&served.addr, Duration::from_secs(2)).unwrap();
    let mut sim = SimLink::new(BenchConfig::default()).unwrap();
    assert_eq!(udp.description(), sim.description());
    let over_udp = drive_lockstep(&mut udp, 150);
    let in_process = drive_lockstep(&mut sim, 150);
    assert!(over_udp.len() > 100);
    assert_eq!(over_udp.len(), in_process.len());
    for (a, b) in over_udp.iter().zip(&in_process) {
        // Bit for bit: NaN-safe comparison through the encoding.
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
        assert_eq!(a, b);
    }
    let report = udp.bench_report().expect("the bench answered STOP");
    assert_eq!(report.commands_received, udp.stats().commands_sent);
    assert_eq!(udp.stats().frames_lost, 0);
    let (_, log) = served.finish();
    assert!(log.iter().any(|l| l.contains("Ended")), "{log:?}");
}

#[test]
fn a_second_rig_is_refused_as_busy_and_a_closed_port_is_unreachable() {
    let _s = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let served = Served::new(ServerOptions::default());
    let first = UdpLink::connect(&served.addr, Duration::from_secs(2)).unwrap();
    let e = UdpLink::connect(&served.addr, Duration::from_secs(2)).unwrap_err();
    assert!(matches!(e, LinkError::Busy { .. }), "{e}");
    assert!(e.to_string().contains(&served.addr), "{e}");
    drop(first);
    let (_, log) = served.finish();
    assert!(log.iter().any(|l| l.starts_with("Busy")), "{log:?}");

    // A port nobody listens on.
    let closed = UdpSocket::bind("127.0.0.1:0").unwrap();
    let addr = closed.local_addr().unwrap().to_string();
    drop(closed);
    let e = UdpLink::connect(&format!("udp://{addr}"), Duration::from_millis(300)).unwrap_err();
    match &e {
        LinkError::Unreachable { addr: a, waited } => {
            assert!(a.contains(&addr));
            assert_eq!(*waited, Duration::from_millis(300));
        }
        other => panic!("{other}"),
    }
    let bad = UdpLink::connect("udp://nowhere", Duration::from_millis(100)).unwrap_err();
    assert!(matches!(bad, LinkError::BadAddress { .. }), "{bad}");
}

#[test]
fn real_time_over_udp_streams_counts_drops_and_the_watchdog_releases() {
    let _s = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let served = Served::new(ServerOptions {
        drop_frames: 0.05,
        ..ServerOptions::default()
    });
    let mut link = UdpLink::connect(&served.addr, Duration::from_secs(2)).unwrap();
    let amp = link.description().amplifier;
    link.start(Pace::RealTime {
        control_period: Duration::from_millis(10),
    })
    .unwrap();
    let mut frames = Vec::with_capacity(4096);
    let mut allocs = 0;
    let mut k = 0;
    // About 0.4 s with commands.
    for _ in 0..5000 {
        let mut got = None;
        allocs += allocations_during(|| {
            got = link.recv_sensor(Duration::from_millis(20)).unwrap();
        });
        let Some(f) = got else { continue };
        frames.push(f);
        if f.seq % 10 == 0 {
            let cmd = CommandFrame {
                seq: k,
                tick: f.tick,
                valve_voltage_v: amp.voltage_for(3.0e6),
                setpoints: Setpoints::straight(3000.0),
                ..CommandFrame::default()
            };
            allocs += allocations_during(|| link.send_command(&cmd).unwrap());
            k += 1;
        }
        if f.seq >= 400 {
            break;
        }
    }
    assert_eq!(allocs, 0, "send/recv allocated");
    let commanded = frames.len();
    assert!(commanded > 300, "{commanded} frames");
    assert!(
        frames[..commanded]
            .iter()
            .all(|f| f.status & status::WATCHDOG == 0)
    );
    let pressured = frames
        .iter()
        .any(|f| f.truth.unwrap().state.caliper_pressure_pa > 1.0e6);
    assert!(pressured);
    // Silence: the bench's watchdog releases the valve.
    let mut released = None;
    for _ in 0..2000 {
        let Some(f) = link.recv_sensor(Duration::from_millis(20)).unwrap() else {
            continue;
        };
        frames.push(f);
        if f.status & status::WATCHDOG != 0 && f.truth.unwrap().state.caliper_pressure_pa < 1.0e4 {
            released = Some(f);
            break;
        }
    }
    let f = released.expect("the watchdog released the valve");
    assert!(f.seq < 1000, "released at frame {}", f.seq);
    let stats = link.stats();
    link.stop().unwrap();
    let report = link.bench_report().expect("STOPPED");
    assert!(report.watchdog_trips >= 1);
    // 5 % of about 500 frames: counted as lost by the client (generous bounds).
    assert!(report.frames_dropped >= 5, "{report:?}");
    assert!(
        stats.frames_lost >= 5 && stats.frames_lost <= report.frames_dropped,
        "{stats:?} {report:?}"
    );
    let mean_ns = (f.sent_ns - frames[0].sent_ns) as f64 / (f.seq - frames[0].seq) as f64;
    assert!((0.7e6..1.5e6).contains(&mean_ns), "{mean_ns}");
    served.finish();
}

#[test]
fn garbage_and_foreign_datagrams_are_counted_and_ignored() {
    let _s = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let served = Served::new(ServerOptions {
        lockstep: true,
        ..ServerOptions::default()
    });
    let stranger = UdpSocket::bind("127.0.0.1:0").unwrap();
    stranger.send_to(b"garbage", &served.addr).unwrap();
    let mut link = UdpLink::connect(&served.addr, Duration::from_secs(2)).unwrap();
    // Wrong version, wrong length, garbage, a command from a stranger.
    let mut wrong_version = [0u8; 32];
    wrong_version[..4].copy_from_slice(b"ABSB");
    wrong_version[4] = 9;
    stranger.send_to(&wrong_version, &served.addr).unwrap();
    stranger.send_to(&[0xff; 700], &served.addr).unwrap();
    let mut cmd = [0u8; 512];
    let n = absbench_link::wire::encode(
        &absbench_link::wire::Header::default(),
        &absbench_link::wire::Message::Command(CommandFrame::default()),
        &mut cmd,
    )
    .unwrap();
    stranger.send_to(&cmd[..n], &served.addr).unwrap();
    stranger.send_to(&cmd[..n - 1], &served.addr).unwrap();
    std::thread::sleep(Duration::from_millis(50));
    let frames = drive_lockstep(&mut link, 3);
    assert_eq!(frames.len(), 1 + 3 * 10);
    let report = link.bench_report().unwrap();
    assert_eq!(report.datagrams_malformed, 5, "{report:?}");
    served.finish();
}

#[test]
fn a_silent_rig_frees_the_bench_a_busy_bench_refuses_and_a_wrong_pace_is_refused() {
    let _s = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let served = Served::new(ServerOptions {
        idle_timeout: Duration::from_millis(300),
        ..ServerOptions::default()
    });
    let mut link = UdpLink::connect(&served.addr, Duration::from_secs(2)).unwrap();
    let e = link
        .start(Pace::Lockstep {
            ticks_per_command: 100,
            ticks_per_frame: 10,
        })
        .unwrap_err();
    assert!(
        matches!(&e, LinkError::Refused(r) if r.contains("real-time")),
        "{e}"
    );
    link.start(Pace::RealTime {
        control_period: Duration::from_millis(10),
    })
    .unwrap();
    let first = link.recv_sensor(Duration::from_secs(1)).unwrap().unwrap();
    assert_eq!(first.seq, 0);
    // Busy while the test runs.
    let e = UdpLink::connect(&served.addr, Duration::from_secs(2)).unwrap_err();
    assert!(matches!(e, LinkError::Busy { .. }), "{e}");
    // The rig goes silent (never commands): after the watchdog and the idle timeout the bench is
    // free again (at most 3 s of retries).
    drop(link);
    let mut again = None;
    for _ in 0..30 {
        match UdpLink::connect(&served.addr, Duration::from_millis(100)) {
            Ok(l) => {
                again = Some(l);
                break;
            }
            Err(LinkError::Busy { .. } | LinkError::Unreachable { .. }) => {
                std::thread::sleep(Duration::from_millis(100));
            }
            Err(e) => panic!("{e}"),
        }
    }
    let mut again = again.expect("the bench is free again");
    again.stop().unwrap();
    let (_, log) = served.finish();
    assert!(log.iter().any(|l| l.contains("Silent")), "{log:?}");
}

/// A hand-made bench: answers the handshake, then sends frames out of order, twice, with a gap,
/// plus garbage and a frame of another session.
#[test]
fn the_rig_counts_lost_late_duplicated_and_foreign_frames_and_never_returns_them() {
    use absbench_link::wire::{self, Header, MAX_DATAGRAM, Message};
    let _s = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let bench = UdpSocket::bind("127.0.0.1:0").unwrap();
    bench
        .set_read_timeout(Some(Duration::from_secs(2)))
        .unwrap();
    let addr = bench.local_addr().unwrap().to_string();
    let description = absbench_link::BenchEngine::new(BenchConfig::default())
        .unwrap()
        .description()
        .clone();
    let fake = std::thread::spawn(move || {
        let mut buf = [0u8; MAX_DATAGRAM];
        let mut out = [0u8; MAX_DATAGRAM];
        let session = 77;
        let h = Header {
            session,
            ..Header::default()
        };
        // HELLO → WELCOME, START → STARTED (bounded: 20 datagrams at most).
        let mut rig = None;
        for _ in 0..20 {
            let (n, from) = bench.recv_from(&mut buf).unwrap();
            let reply = match wire::decode(&buf[..n]).unwrap().1 {
                Message::Hello { nonce } => Message::Welcome {
                    nonce,
                    description: description.clone(),
                },
                Message::Start(p) => Message::Started(p),
                _ => continue,
            };
            let started = matches!(reply, Message::Started(_));
            let len = wire::encode(&h, &reply, &mut out).unwrap();
            bench.send_to(&out[..len], from).unwrap();
            if started {
                rig = Some(from);
                break;
            }
        }
        let rig = rig.unwrap();
        let frame = |seq: u64| SensorFrame {
            seq,
            tick: seq * 10,
            ..SensorFrame::default()
        };
        for seq in [0, 1, 3, 2, 3, 5] {
            let len = wire::encode(&h, &Message::Sensor(frame(seq)), &mut out).unwrap();
            bench.send_to(&out[..len], rig).unwrap();
        }
        bench.send_to(b"garbage", rig).unwrap();
        let other = Header { session: 78, ..h };
        let len = wire::encode(&other, &Message::Sensor(frame(9)), &mut out).unwrap();
        bench.send_to(&out[..len], rig).unwrap();
        let len = wire::encode(&h, &Message::Sensor(frame(6)), &mut out).unwrap();
        bench.send_to(&out[..len], rig).unwrap();
    });
    let mut link = UdpLink::connect(&addr, Duration::from_secs(2)).unwrap();
    link.start(Pace::RealTime {
        control_period: Duration::from_millis(10),
    })
    .unwrap();
    let mut used = Vec::new();
    for _ in 0..20 {
        match link.recv_sensor(Duration::from_millis(500)).unwrap() {
            Some(f) => used.push(f.seq),
            None => break,
        }
        if used.last() == Some(&6) {
            break;
        }
    }
    fake.join().unwrap();
    assert_eq!(used, [0, 1, 3, 5, 6]);
    let s = link.stats();
    assert_eq!(s.frames_received, 5);
    assert_eq!(s.frames_late, 1, "{s:?}");
    assert_eq!(s.frames_duplicated, 1, "{s:?}");
    assert_eq!(s.frames_lost, 1, "{s:?}");
    assert_eq!(s.datagrams_malformed, 2, "{s:?}");
}
