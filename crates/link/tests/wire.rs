//! The wire protocol: every kind round-trips bit for bit; every truncation, a wrong magic or
//! version, and random bytes give an error, never a panic; decoding allocates nothing.

use std::time::Duration;

use absbench_link::wire::{self, BenchReport, Header, MAX_DATAGRAM, Message, WireError};
use absbench_link::{BenchDescription, BenchEngine, CommandFrame, Pace, SensorFrame, Truth};
use absbench_plant::{BenchConfig, BenchState, Setpoints};
use absbench_test_support::{CountingAlloc, allocations_during};
use proptest::prelude::*;

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

/// Any f64, NaNs and infinities included (from raw bits).
fn bits() -> impl Strategy<Value = f64> {
    any::<u64>().prop_map(f64::from_bits)
}

fn setpoints() -> impl Strategy<Value = Setpoints> {
    (bits(), bits(), bits(), bits()).prop_map(|(a, b, c, d)| Setpoints {
        camber_rad: a,
        slip_angle_rad: b,
        normal_load_n: c,
        lateral_position_m: d,
    })
}

fn truth() -> impl Strategy<Value = Truth> {
    (
        prop::collection::vec(bits(), 21),
        setpoints(),
        setpoints(),
        any::<u32>(),
        any::<bool>(),
    )
        .prop_map(|(v, m, ms, seg, locked)| Truth {
            state: BenchState {
                t_s: v[0],
                belt_speed_mps: v[1],
                belt_distance_m: v[2],
                wheel_omega_rad_s: v[3],
                wheel_angle_rad: v[4],
                slip: v[5],
                mu: v[6],
                peak_mu: v[7],
                peak_slip: v[8],
                commanded_pressure_pa: v[9],
                caliper_pressure_pa: v[10],
                brake_torque_nm: v[11],
                tire_force_n: v[12],
                belt_decel_mps2: v[13],
                normal_load_n: v[14],
                lateral_force_n: v[15],
                aligning_moment_nm: v[16],
                mu_y: v[17],
                movement: m,
                movement_setpoints: ms,
                pad_friction: v[18],
                segment: seg as usize,
                surface_weight: v[19],
                wheel_locked: locked,
            },
            free_rolling_lateral_force_n: v[20],
        })
}

fn sensor() -> impl Strategy<Value = SensorFrame> {
    (
        (any::<u64>(), any::<u64>(), any::<u64>(), any::<u32>()),
        prop::collection::vec(bits(), 5),
        setpoints(),
        prop::option::of(truth()),
    )
        .prop_map(
            |((seq, sent_ns, tick, status), v, positions, truth)| SensorFrame {
                seq,
                sent_ns,
                tick,
                wheel_omega_rad_s: v[0],
                brake_pressure_pa: v[1],
                belt_speed_mps: v[2],
                belt_distance_m: v[3],
                normal_load_n: v[4],
                positions,
                status,
                truth,
            },
        )
}

fn description() -> impl Strategy<Value = BenchDescription> {
    prop::collection::vec(bits(), 23).prop_map(|v| {
        let mut d = BenchEngine::new(BenchConfig::default())
            .unwrap()
            .description()
            .clone();
        let l = &mut d.limits;
        l.max_belt_speed_mps = v[0];
        l.normal_load_n.min = v[1];
        l.normal_load_n.max = v[2];
        l.pressure_pa.min = v[3];
        l.pressure_pa.max = v[4];
        l.dt_s.min = v[5];
        l.dt_s.max = v[6];
        l.camber_rad.min = v[7];
        l.camber_rad.max = v[8];
        l.slip_angle_rad.min = v[9];
        l.slip_angle_rad.max = v[10];
        l.lateral_position_m.min = v[11];
        l.lateral_position_m.max = v[12];
        l.camber_rate_rad_per_s = v[13];
        l.slip_angle_rate_rad_per_s = v[14];
        l.normal_load_rate_n_per_s = v[15];
        l.lateral_rate_m_per_s = v[16];
        d.amplifier.max_voltage_v = v[17];
        d.amplifier.pressure_per_volt_pa_per_v = v[18];
        d.dt_s = v[19];
        d.sensor_period_s = v[20];
        d.rolling_radius_m = v[21];
        d.initial_speed_mps = v[22];
        d
    })
}

fn pace() -> impl Strategy<Value = Pace> {
    prop_oneof![
        any::<u64>().prop_map(|ns| Pace::RealTime {
            control_period: Duration::from_nanos(ns)
        }),
        (any::<u64>(), any::<u64>()).prop_map(|(a, b)| Pace::Lockstep {
            ticks_per_command: a,
            ticks_per_frame: b
        }),
    ]
}

/// Every kind of message, owned (reasons as strings).
#[derive(Debug, Clone)]
enum Owned {
    Hello(u64),
    Welcome(u64, BenchDescription),
    Busy(String),
    Start(Pace),
    Started(Pace),
    Refused(String),
    Command(CommandFrame),
    Sensor(SensorFrame),
    Stop,
    Stopped(BenchReport),
}

impl Owned {
    fn message(&self) -> Message<'_> {
        match self {
            Owned::Hello(n) => Message::Hello { nonce: *n },
            Owned::Welcome(n, d) => Message::Welcome {
                nonce: *n,
                description: d.clone(),
            },
            Owned::Busy(r) => Message::Busy { reason: r },
            Owned::Start(p) => Message::Start(*p),
            Owned::Started(p) => Message::Started(*p),
            Owned::Refused(r) => Message::Refused { reason: r },
            Owned::Command(c) => Message::Command(*c),
            Owned::Sensor(f) => Message::Sensor(*f),
            Owned::Stop => Message::Stop,
            Owned::Stopped(r) => Message::Stopped(*r),
        }
    }
}

fn message() -> impl Strategy<Value = Owned> {
    let command = (
        any::<u64>(),
        any::<u64>(),
        any::<u64>(),
        bits(),
        setpoints(),
    )
        .prop_map(|(seq, sent_ns, tick, v, sp)| {
            Owned::Command(CommandFrame {
                seq,
                sent_ns,
                tick,
                valve_voltage_v: v,
                setpoints: sp,
            })
        });
    let report =
        (any::<u64>(), any::<u64>(), any::<u64>(), any::<u64>()).prop_map(|(a, b, c, d)| {
            Owned::Stopped(BenchReport {
                commands_received: a,
                datagrams_malformed: b,
                frames_dropped: c,
                watchdog_trips: d,
            })
        });
    prop_oneof![
        any::<u64>().prop_map(Owned::Hello),
        (any::<u64>(), description()).prop_map(|(n, d)| Owned::Welcome(n, d)),
        "\\PC{0,60}".prop_map(Owned::Busy),
        pace().prop_map(Owned::Start),
        pace().prop_map(Owned::Started),
        "\\PC{0,60}".prop_map(Owned::Refused),
        command,
        sensor().prop_map(Owned::Sensor),
        Just(Owned::Stop),
        report,
    ]
}

fn header() -> impl Strategy<Value = Header> {
    (any::<u32>(), any::<u64>(), any::<u64>()).prop_map(|(session, seq, timestamp_ns)| Header {
        session,
        seq,
        timestamp_ns,
    })
}

fn encoded(h: &Header, m: &Owned) -> ([u8; MAX_DATAGRAM], usize) {
    let mut buf = [0u8; MAX_DATAGRAM];
    let n = wire::encode(h, &m.message(), &mut buf).unwrap();
    (buf, n)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn every_kind_round_trips_bit_for_bit(h in header(), m in message()) {
        let (buf, n) = encoded(&h, &m);
        let (h2, m2) = wire::decode(&buf[..n]).unwrap();
        prop_assert_eq!(h2.session, h.session);
        let mut again = [0u8; MAX_DATAGRAM];
        let n2 = wire::encode(&h2, &m2, &mut again).unwrap();
        prop_assert_eq!(&buf[..n], &again[..n2]);
        prop_assert_eq!(m2.kind(), m.message().kind());
        match (&m, &m2) {
            (Owned::Command(c), Message::Command(c2)) => {
                prop_assert_eq!(format!("{:?}", c), format!("{:?}", c2));
                prop_assert_eq!(c.seq, c2.seq);
                prop_assert_eq!(c.sent_ns, c2.sent_ns);
                prop_assert_eq!(c.valve_voltage_v.to_bits(), c2.valve_voltage_v.to_bits());
            }
            (Owned::Sensor(f), Message::Sensor(f2)) => {
                prop_assert_eq!(f.seq, f2.seq);
                prop_assert_eq!(f.truth.is_some(), f2.truth.is_some());
                prop_assert_eq!(f.status, f2.status);
                prop_assert_eq!(format!("{:?}", f), format!("{:?}", f2));
            }
            (Owned::Busy(r), Message::Busy { reason }) | (Owned::Refused(r), Message::Refused { reason }) => {
                prop_assert_eq!(r.as_str(), *reason);
            }
            (Owned::Start(p), Message::Start(p2)) => prop_assert_eq!(p, p2),
            (Owned::Welcome(n, d), Message::Welcome { nonce, description }) => {
                prop_assert_eq!(n, nonce);
                prop_assert_eq!(format!("{:?}", d), format!("{:?}", description));
            }

            _ => {}
        }
        if !matches!(m, Owned::Command(_) | Owned::Sensor(_)) {
            prop_assert_eq!(h2, h);
        }
    }

    #[test]
    fn every_truncation_and_extension_is_an_error(h in header(), m in message()) {
        let (buf, n) = encoded(&h, &m);
        for cut in 0..n {
            prop_assert!(wire::decode(&buf[..cut]).is_err(), "cut at {}", cut);
        }
        // One byte more (length field unchanged): refused too.
        let longer = matches!(wire::decode(&buf[..n + 1]), Err(WireError::Length { .. }));
        prop_assert!(longer);
    }

    #[test]
    fn a_wrong_magic_or_version_is_an_error(h in header(), m in message(), b in 0usize..6, x in 1u8..=255) {
        let (mut buf, n) = encoded(&h, &m);
        buf[b] ^= x;
        let e = wire::decode(&buf[..n]).unwrap_err();
        if b < 4 {
            prop_assert_eq!(e, WireError::Magic);
        } else {
            prop_assert!(matches!(e, WireError::Version { .. }), "{:?}", e);
        }
    }

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..600)) {
        // Almost always an error; never a panic.
        let _ = wire::decode(&bytes);
    }

    #[test]
    fn random_bytes_behind_a_valid_header_never_panic(
        h in header(), m in message(), body in prop::collection::vec(any::<u8>(), 0..400), flags in any::<u8>()
    ) {
        let (mut buf, n) = encoded(&h, &m);
        buf[7] = flags;
        let k = (n - 32).min(body.len());
        buf[32..32 + k].copy_from_slice(&body[..k]);
        let _ = wire::decode(&buf[..n]);
    }
}

proptest! {
    /// Frames 0..n with some dropped, some duplicated and neighbours swapped: every number up to
    /// the newest is used, late or lost, exactly once; the used ones rise.
    #[test]
    fn sequence_tracking_accounts_for_every_frame(
        n in 1u64..300,
        ops in prop::collection::vec(0u8..8, 300),
    ) {
        use absbench_link::{LinkStats, SeqTracker};
        let mut seqs = Vec::new();
        for (i, op) in (0..n).zip(&ops) {
            match op {
                0 => {}                              // dropped
                1 => { seqs.push(i); seqs.push(i) }  // duplicated
                _ => seqs.push(i),
            }
        }
        for (k, op) in ops.iter().enumerate() {
            if *op == 2 && k + 1 < seqs.len() {
                seqs.swap(k, k + 1);                 // reordered
            }
        }
        let mut t = SeqTracker::new();
        let mut s = LinkStats::default();
        let mut used = Vec::new();
        for &q in &seqs {
            if t.observe(q, &mut s) {
                used.push(q);
            }
        }
        prop_assert!(used.windows(2).all(|w| w[0] < w[1]));
        let distinct = {
            let mut d = seqs.clone();
            d.sort_unstable();
            d.dedup();
            d.len() as u64
        };
        if let Some(newest) = t.newest() {
            prop_assert_eq!(s.frames_received + s.frames_late + s.frames_lost, newest + 1);
        }
        prop_assert_eq!(s.frames_received + s.frames_late, distinct);
        prop_assert_eq!(s.frames_duplicated, seqs.len() as u64 - distinct);
    }
}

#[test]
fn decoding_and_encoding_a_sensor_frame_allocate_nothing() {
    let f = SensorFrame {
        truth: Some(Truth::default()),
        ..SensorFrame::default()
    };
    let mut buf = [0u8; MAX_DATAGRAM];
    let mut out = None;
    let n = allocations_during(|| {
        let len = wire::encode(&Header::default(), &Message::Sensor(f), &mut buf).unwrap();
        if let Ok((_, Message::Sensor(g))) = wire::decode(&buf[..len]) {
            out = Some(g);
        }
        let _ = wire::decode(&buf[..len - 3]);
    });
    assert_eq!(n, 0);
    assert_eq!(out, Some(f));
    // The counter counts: a Vec allocates.
    assert!(allocations_during(|| drop(vec![1u8; 8])) > 0);
}

#[test]
fn wrong_flags_kinds_and_reserved_fields_are_named() {
    let mut buf = [0u8; MAX_DATAGRAM];
    let n = wire::encode(&Header::default(), &Message::Stop, &mut buf).unwrap();
    buf[6] = 99;
    assert_eq!(wire::decode(&buf[..n]), Err(WireError::Kind { found: 99 }));
    buf[6] = 9;
    buf[7] = 1;
    assert_eq!(wire::decode(&buf[..n]), Err(WireError::Flags { flags: 1 }));
    let n = wire::encode(
        &Header::default(),
        &Message::Sensor(SensorFrame::default()),
        &mut buf,
    )
    .unwrap();
    // A truth flag without the truth block: the length does not fit.
    buf[7] = 1;
    assert!(matches!(
        wire::decode(&buf[..n]),
        Err(WireError::Layout { .. })
    ));
    buf[7] = 0;
    buf[44] = 1;
    assert_eq!(
        wire::decode(&buf[..n]),
        Err(WireError::Field {
            field: "sensor.reserved"
        })
    );
}
