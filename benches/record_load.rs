//! The run writer's path: messages/s from `RunSender::record` to bytes in the file (zstd
//! chunks, closed at least every second of log time), for the full emulated mix.
//!
//! Input: real LMS111 frames (the 172 `sSN LMDscandata` frames of the LMS111 capture,
//! re-framed as CoLa-B as the recorder stores them) and real NMEA sentences (gpsd's
//! bu353s4 log), in the budget's proportions: per second 500 LMS400-sized (the LMS111 frames
//! stand in), 50 LMS111, 400 IMU-sized (48-byte slices), 10 GPS, 100 odometer lines.
//! Budget (DESIGN.md): the full mix is ≈ 1060 messages/s; the writer must do many times that.
//! Measured 2026-12-12 (shared 2-core machine): 119 k messages/s (100–134 k), ≈ 110× the
//! full-rate mix. `cargo bench --bench record_load`.

use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use roadscan::run::schema::{sensor_topic, Protocol};
use roadscan::run::{ChannelSpec, Envelope, RunSpec, RunWriter};
use roadscan::sensors::lms::framing::encode_frame;
use roadscan::sensors::lms::{Dialect, FrameDecoder};

fn data(path: &str) -> Vec<u8> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path);
    std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// One emulated second of messages: (channel index, bytes).
fn one_second() -> Vec<(usize, Vec<u8>)> {
    let mut dec = FrameDecoder::new();
    dec.push(&data("tests/data/sick/20210302_lms111.sensor2host.bin"));
    let scans: Vec<Vec<u8>> = dec
        .frames()
        .filter(|f| f.payload.starts_with(b"sSN LMDscandata "))
        .map(|f| encode_frame(Dialect::ColaB, &f.payload))
        .collect();
    let nmea = data("tests/data/gpsd-nmea/bu353s4.log");
    let lines: Vec<Vec<u8>> = nmea
        .split_inclusive(|&b| b == b'\n')
        .filter(|l| l.first() == Some(&b'$'))
        .map(<[u8]>::to_vec)
        .collect();
    let mut out = Vec::new();
    let pick = |v: &Vec<Vec<u8>>, i: usize| v[i % v.len()].clone();
    for i in 0..500 {
        out.push((0, pick(&scans, i)));
    }
    for i in 0..50 {
        out.push((1, pick(&scans, i + 7)));
    }
    for i in 0..400 {
        let s = pick(&scans, i);
        out.push((2, s[s.len() / 2..s.len() / 2 + 48].to_vec()));
    }
    for i in 0..10 {
        out.push((3, pick(&lines, i)));
    }
    for i in 0..100 {
        out.push((
            4,
            format!("$PRSODO,{},{},F*00\r\n", i * 10, i * 37).into_bytes(),
        ));
    }
    out
}

fn bench(c: &mut Criterion) {
    let second = one_second();
    let dir = std::env::temp_dir().join(format!("rs-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let names = ["lms400", "lms111", "imu", "gps", "odometer"];
    let spec = || RunSpec {
        channels: names
            .iter()
            .map(|n| ChannelSpec {
                topic: sensor_topic(n),
                encoding: Protocol::ColaB.encoding().into(),
                metadata: Default::default(),
            })
            .collect(),
        metadata: Vec::new(),
        max_bytes: None,
        sync: false,
        clock_chunks: true,
    };
    let seconds = 10u64;
    let mut group = c.benchmark_group("record_load");
    group.sample_size(10);
    group.throughput(Throughput::Elements(second.len() as u64 * seconds));
    let mut n = 0u64;
    group.bench_function("writer_full_mix_10s", |b| {
        b.iter(|| {
            n += 1;
            let path = dir.join(format!("run{n}.mcap"));
            let w = RunWriter::create(&path, spec()).unwrap();
            let ids: Vec<_> = names
                .iter()
                .map(|t| w.channel(&sensor_topic(t)).unwrap())
                .collect();
            let tx = w.sender();
            for s in 0..seconds {
                for (k, (ch, bytes)) in second.iter().enumerate() {
                    let t = s * 1_000_000_000 + k as u64 * 900_000;
                    tx.record(Envelope {
                        channel: ids[*ch],
                        log_time_ns: t,
                        publish_time_ns: t,
                        data: bytes.clone(),
                    })
                    .unwrap();
                }
            }
            w.finish().unwrap();
            std::fs::remove_file(&path).unwrap();
        })
    });
    group.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, bench);
criterion_main!(benches);
