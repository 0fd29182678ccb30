//! Encode and decode of the wire protocol's hot frames (SENSOR with its truth block, COMMAND).

use std::hint::black_box;

use absbench_link::wire::{self, Header, MAX_DATAGRAM, Message};
use absbench_link::{BenchEngine, CommandFrame};
use absbench_plant::{BenchConfig, Setpoints};
use criterion::{Criterion, criterion_main};

fn benches(c: &mut Criterion) {
    let mut engine = BenchEngine::new(BenchConfig::default()).expect("valid config");
    for _ in 0..1000 {
        engine.step();
    }
    let frame = engine.sensor_frame(1_000_000);
    let command = CommandFrame {
        seq: 7,
        sent_ns: 9,
        tick: 1000,
        valve_voltage_v: 4.2,
        setpoints: Setpoints::straight(3000.0),
    };
    let header = Header::default();
    let mut buf = [0u8; MAX_DATAGRAM];
    c.bench_function("wire_encode_sensor_with_truth", |b| {
        b.iter(|| wire::encode(&header, black_box(&Message::Sensor(frame)), &mut buf))
    });
    let n = wire::encode(&header, &Message::Sensor(frame), &mut buf).expect("fits");
    let sensor = buf;
    c.bench_function("wire_decode_sensor_with_truth", |b| {
        b.iter(|| wire::decode(black_box(&sensor[..n])).is_ok())
    });
    c.bench_function("wire_encode_command", |b| {
        b.iter(|| wire::encode(&header, black_box(&Message::Command(command)), &mut buf))
    });
    let n = wire::encode(&header, &Message::Command(command), &mut buf).expect("fits");
    let cmd = buf;
    c.bench_function("wire_decode_command", |b| {
        b.iter(|| wire::decode(black_box(&cmd[..n])).is_ok())
    });
}

#[allow(missing_docs)]
mod group {
    criterion::criterion_group!(wire, super::benches);
}
criterion_main!(group::wire);
