//! The in-process simulated bench: lockstep reproduces a plain plant bench bit for bit, real time
//! streams frames at 1 kHz and its watchdog releases the valve. The real-time tests take one
//! global lock so that they never share the cores with each other.

use std::sync::Mutex;
use std::time::Duration;

use absbench_link::{BenchLink, CommandFrame, Pace, SensorFrame, SimLink, status};
use absbench_plant::{Bench, BenchConfig, Setpoints, StepOutcome, ValveAmplifier};
use absbench_test_support::{CountingAlloc, allocations_during};

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

static REAL_TIME: Mutex<()> = Mutex::new(());

const TICKS_PER_COMMAND: u64 = 100;
const TICKS_PER_FRAME: u64 = 10;

/// A toy control law on the sensor readings (deterministic, exercises the valve and movements).
fn law(k: u64, omega: f64, belt: f64, amp: &ValveAmplifier) -> (f64, Setpoints) {
    let slip = if belt > 0.1 {
        1.0 - omega * 0.3 / belt
    } else {
        0.0
    };
    let p_pa = if slip > 0.12 { 2.0e6 } else { 9.0e6 };
    let mut sp = Setpoints::straight(3000.0 + 10.0 * (k % 50) as f64);
    sp.camber_rad = 0.001 * (k % 7) as f64;
    (amp.through(p_pa), sp)
}

fn config() -> BenchConfig {
    BenchConfig::default()
}

#[test]
fn lockstep_reproduces_a_plain_bench_bit_for_bit() {
    let cfg = config();
    let amp = cfg.amplifier;
    // The reference: a plant bench driven as the offline runner drives it.
    let mut bench = Bench::new(cfg.clone()).unwrap();
    let mut reference = Vec::new();
    let mut k = 0;
    'outer: loop {
        let m = bench.measure(0.0);
        let (valve_pa, sp) = law(k, m.wheel_omega_rad_s, m.belt_speed_mps, &amp);
        if k == 0 {
            reference.push((bench.tick(), m, *bench.state()));
        }
        bench.set_setpoints(&sp);
        for _ in 0..TICKS_PER_COMMAND {
            let out = bench.step(valve_pa);
            let end = out != StepOutcome::Running;
            if bench.tick().is_multiple_of(TICKS_PER_FRAME) || end {
                reference.push((bench.tick(), bench.measure(0.0), *bench.state()));
            }
            if end {
                break 'outer;
            }
        }
        k += 1;
        assert!(k < 10_000);
    }

    let mut link = SimLink::new(cfg).unwrap();
    link.start(Pace::Lockstep {
        ticks_per_command: TICKS_PER_COMMAND,
        ticks_per_frame: TICKS_PER_FRAME,
    })
    .unwrap();
    let mut got: Vec<SensorFrame> = Vec::with_capacity(reference.len() + 16);
    let mut last = link.recv_sensor(Duration::ZERO).unwrap().unwrap();
    got.push(last);
    let mut k = 0;
    let mut allocs = 0;
    while last.status & status::STOPPED == 0 {
        let (valve_pa, sp) = law(k, last.wheel_omega_rad_s, last.belt_speed_mps, &amp);
        let cmd = CommandFrame {
            seq: k,
            sent_ns: 0,
            tick: last.tick,
            valve_voltage_v: amp.voltage_for(valve_pa),
            setpoints: sp,
        };
        allocs += allocations_during(|| {
            link.send_command(&cmd).unwrap();
            while let Some(f) = link.recv_sensor(Duration::ZERO).unwrap() {
                last = f;
                got.push(f);
            }
        });
        k += 1;
        assert!(k < 10_000);
    }
    link.stop().unwrap();
    assert_eq!(allocs, 0, "lockstep stepping allocated");
    assert_eq!(got.len(), reference.len());
    for (f, (tick, m, s)) in got.iter().zip(&reference) {
        assert_eq!(f.tick, *tick);
        assert_eq!(f.wheel_omega_rad_s.to_bits(), m.wheel_omega_rad_s.to_bits());
        assert_eq!(f.brake_pressure_pa.to_bits(), m.brake_pressure_pa.to_bits());
        assert_eq!(f.belt_speed_mps.to_bits(), m.belt_speed_mps.to_bits());
        assert_eq!(f.truth.unwrap().state, *s, "tick {tick}");
        assert_eq!(f.sent_ns, (*tick as f64 * 1e-4 * 1e9).round() as u64);
    }
    let stats = link.stats();
    assert_eq!(stats.frames_received, got.len() as u64);
    assert_eq!(stats.frames_lost + stats.frames_late, 0);
    assert_eq!(stats.commands_sent, k);
    assert!(link.engine().unwrap().bench().is_stopped());
}

#[test]
fn a_lockstep_link_refuses_a_second_start_and_commands_before_start() {
    let mut link = SimLink::new(config()).unwrap();
    assert!(link.send_command(&CommandFrame::default()).is_err());
    let pace = Pace::Lockstep {
        ticks_per_command: 100,
        ticks_per_frame: 10,
    };
    link.start(pace).unwrap();
    let e = link.start(pace).unwrap_err();
    assert!(e.to_string().contains("already started"), "{e}");
    let zero = SimLink::new(config())
        .unwrap()
        .start(Pace::Lockstep {
            ticks_per_command: 0,
            ticks_per_frame: 10,
        })
        .unwrap_err();
    assert!(zero.to_string().contains("ticks per command (0)"), "{zero}");
    let fast = SimLink::new(config())
        .unwrap()
        .start(Pace::RealTime {
            control_period: Duration::ZERO,
        })
        .unwrap_err();
    assert!(fast.to_string().contains("control period"), "{fast}");
}

fn real_time() -> Pace {
    Pace::RealTime {
        control_period: Duration::from_millis(10),
    }
}

#[test]
fn real_time_streams_frames_at_1_khz_with_the_clock() {
    let _serial = REAL_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let cfg = config();
    let amp = cfg.amplifier;
    let mut link = SimLink::new(cfg).unwrap();
    link.start(real_time()).unwrap();
    let mut frames = Vec::with_capacity(4096);
    let mut allocs = 0;
    // 300 control periods at most, 0.3 s of frames.
    for k in 0..300u64 {
        let cmd = CommandFrame {
            seq: k,
            valve_voltage_v: amp.voltage_for(1.0e6),
            setpoints: Setpoints::straight(3000.0),
            ..CommandFrame::default()
        };
        allocs += allocations_during(|| {
            link.send_command(&cmd).unwrap();
            while let Some(f) = link.recv_sensor(Duration::from_millis(1)).unwrap() {
                frames.push(f);
                if frames.len() % 10 == 0 {
                    break;
                }
            }
        });
        if frames.len() >= 300 {
            break;
        }
    }
    link.stop().unwrap();
    assert_eq!(allocs, 0, "real-time send/recv allocated");
    assert!(frames.len() >= 300, "{} frames", frames.len());
    let (first, last) = (frames[0], frames[frames.len() - 1]);
    assert_eq!(first.seq, 0);
    assert_eq!(first.tick, 0);
    for w in frames.windows(2) {
        assert_eq!(w[1].seq, w[0].seq + 1);
        assert_eq!(
            w[1].tick,
            w[0].tick + 10,
            "one frame every 1 ms of plant time"
        );
        assert!(w[1].sent_ns >= w[0].sent_ns);
    }
    // Wall-clock rate from the frames' own timestamps: about 1 kHz (generous bounds).
    let mean_ns = (last.sent_ns - first.sent_ns) as f64 / (frames.len() - 1) as f64;
    assert!(
        (0.7e6..1.5e6).contains(&mean_ns),
        "mean frame interval {mean_ns} ns"
    );
    // Plant time follows the wall clock.
    let plant_ns = last.tick as f64 * 1e5;
    assert!(
        (plant_ns - last.sent_ns as f64).abs() < 20e6,
        "plant {plant_ns} ns, wall {} ns",
        last.sent_ns
    );
    assert_eq!(link.stats().frames_lost, 0);
    assert_ne!(
        link.engine().unwrap().bench().state().caliper_pressure_pa,
        0.0
    );
}

#[test]
fn the_real_time_watchdog_releases_the_valve_when_commands_stop() {
    let _serial = REAL_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let cfg = config();
    let amp = cfg.amplifier;
    let mut link = SimLink::new(cfg).unwrap();
    link.start(real_time()).unwrap();
    let mut pressured = false;
    let mut sent = 0u64;
    // Commands for up to 100 frames (about 0.1 s), then silence.
    for _ in 0..2000 {
        let Some(f) = link.recv_sensor(Duration::from_millis(20)).unwrap() else {
            continue;
        };
        if f.seq % 10 == 0 {
            link.send_command(&CommandFrame {
                seq: sent,
                valve_voltage_v: amp.voltage_for(3.0e6),
                setpoints: Setpoints::straight(3000.0),
                ..CommandFrame::default()
            })
            .unwrap();
            sent += 1;
        }
        assert_eq!(f.status & status::WATCHDOG, 0, "tripped while commanded");
        if f.truth.unwrap().state.caliper_pressure_pa > 1.0e6 {
            pressured = true;
        }
        if f.seq >= 100 {
            break;
        }
    }
    assert!(pressured, "the command reached the caliper");
    let mut tripped_at = None;
    let mut released = false;
    for _ in 0..2000 {
        let Some(f) = link.recv_sensor(Duration::from_millis(20)).unwrap() else {
            continue;
        };
        if f.status & status::WATCHDOG != 0 && tripped_at.is_none() {
            tripped_at = Some(f);
        }
        if tripped_at.is_some() && f.truth.unwrap().state.caliper_pressure_pa < 1.0e4 {
            released = true;
            break;
        }
    }
    link.stop().unwrap();
    let t = tripped_at.expect("the watchdog tripped");
    // Tripped after about 3 control periods of plant time without a command (generous bounds).
    let silent_ticks = t.tick.saturating_sub(100 * 10);
    assert!(
        (250..1000).contains(&silent_ticks),
        "tripped {silent_ticks} ticks after the last command"
    );
    assert!(released, "the caliper pressure fell after the watchdog");
    assert_eq!(t.positions, t.truth.unwrap().state.movement);
}
