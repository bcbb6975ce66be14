//! Decoder throughput on real logs: NMEA sentences/s (gpsd ZED-F9P log), UBX frames/s (gpsd
//! NEO-M8L log), MTData2 messages/s (an IMU-style message: counter, time, quaternion, ΔV, Δq).

use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use roadscan::sensors::gps::nmea::{self, NmeaFramer};
use roadscan::sensors::imu::mtdata2::{self, Mtdata2Packet};
use roadscan::sensors::imu::xbus::{self, XbusFramer, BUS_ID_MASTER, MID_MTDATA2};
use roadscan::sensors::odo::ubx::{self, UbxFramer};

fn log(rel: &str) -> Vec<u8> {
    std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)).expect("test log present")
}

fn nmea_bench(c: &mut Criterion) {
    let bytes = log("tests/data/gpsd-nmea/ublox-zed-f9p-nmea.log");
    let count = {
        let mut f = NmeaFramer::new();
        f.push(&bytes);
        std::iter::from_fn(|| f.try_read()).count() as u64
    };
    let mut g = c.benchmark_group("nmea_decode");
    g.throughput(Throughput::Elements(count));
    g.bench_function("zed_f9p_log", |b| {
        b.iter(|| {
            let mut f = NmeaFramer::new();
            f.push(&bytes);
            let mut n = 0;
            while let Some(r) = f.try_read() {
                n += r.ok().and_then(|fr| nmea::parse(&fr).ok()).is_some() as u32;
            }
            n
        })
    });
    g.finish();
}

fn ubx_bench(c: &mut Criterion) {
    let bytes = log("tests/data/gpsd-ubx-dr/ublox-neo-m8l.log");
    let count = {
        let mut f = UbxFramer::new();
        f.push(&bytes);
        std::iter::from_fn(|| f.try_read()).count() as u64
    };
    let mut g = c.benchmark_group("ubx_decode");
    g.throughput(Throughput::Elements(count));
    g.bench_function("neo_m8l_log", |b| {
        b.iter(|| {
            let mut f = UbxFramer::new();
            f.push(&bytes);
            let mut n = 0;
            while let Some(r) = f.try_read() {
                n += r.ok().and_then(|fr| ubx::decode(&fr).ok()).is_some() as u32;
            }
            n
        })
    });
    g.finish();
}

fn mtdata2_bench(c: &mut Criterion) {
    let message = vec![
        Mtdata2Packet::PacketCounter(7),
        Mtdata2Packet::SampleTimeFine(123_456),
        Mtdata2Packet::Vector {
            id: 0x2014,
            values: vec![1.0, 0.0, 0.0, 0.0],
        },
        Mtdata2Packet::Vector {
            id: 0x4014,
            values: vec![0.01, 0.0, -0.098],
        },
        Mtdata2Packet::Vector {
            id: 0x8034,
            values: vec![1.0, 1e-5, 0.0, 0.0],
        },
        Mtdata2Packet::StatusWord(0x0000_0003),
    ];
    let frame = xbus::encode(
        BUS_ID_MASTER,
        MID_MTDATA2,
        &mtdata2::encode(&message).unwrap(),
    )
    .unwrap();
    let stream: Vec<u8> = frame
        .iter()
        .copied()
        .cycle()
        .take(frame.len() * 400)
        .collect();
    let mut g = c.benchmark_group("mtdata2");
    g.throughput(Throughput::Elements(400));
    g.bench_function("decode_400_messages", |b| {
        b.iter(|| {
            let mut f = XbusFramer::new();
            f.push(&stream);
            let mut n = 0;
            while let Some(r) = f.try_read() {
                n += r
                    .ok()
                    .and_then(|fr| mtdata2::decode(&fr.data).ok())
                    .is_some() as u32;
            }
            n
        })
    });
    g.bench_function("encode_400_messages", |b| {
        b.iter(|| {
            (0..400)
                .map(|_| {
                    xbus::encode(
                        BUS_ID_MASTER,
                        MID_MTDATA2,
                        &mtdata2::encode(&message).unwrap(),
                    )
                    .unwrap()
                    .len()
                })
                .sum::<usize>()
        })
    });
    g.finish();
}

criterion_group!(benches, nmea_bench, ubx_bench, mtdata2_bench);
criterion_main!(benches);
