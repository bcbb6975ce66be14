//! Budget (DESIGN.md): ≥ 300 000 LMS111 scans/s decoded on one core.
//!
//! Input: the 172 real `sSN LMDscandata` frames of the LMS111 capture (541 points each).
//! `payload` measures `ScanData::decode_into` on framed-off payloads (buffers reused, as the
//! recorder and console do); `stream` measures framing + decoding from the raw byte stream.

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use roadscan::sensors::lms::{Dialect, FrameDecoder, ScanData};

fn lms111_stream() -> Vec<u8> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/sick/20210302_lms111.sensor2host.bin");
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn scan_payloads(stream: &[u8]) -> Vec<Vec<u8>> {
    let mut dec = FrameDecoder::new();
    dec.push(stream);
    dec.frames()
        .map(|f| f.payload)
        .filter(|p| p.starts_with(b"sSN LMDscandata "))
        .collect()
}

fn bench(c: &mut Criterion) {
    let stream = lms111_stream();
    let payloads = scan_payloads(&stream);
    assert_eq!(payloads.len(), 172);
    let mut group = c.benchmark_group("cola_b_decode");
    group.throughput(Throughput::Elements(payloads.len() as u64));
    let mut scan = ScanData::default();
    group.bench_function("payload", |b| {
        b.iter(|| {
            for p in &payloads {
                scan.decode_into(black_box(p), Dialect::ColaB).unwrap();
                black_box(&scan);
            }
        })
    });
    group.bench_function("stream", |b| {
        b.iter(|| {
            let mut dec = FrameDecoder::new();
            dec.push(black_box(&stream));
            let mut n = 0;
            while let Some(f) = dec.next_frame() {
                if f.payload.starts_with(b"sSN LMDscandata ") {
                    scan.decode_into(&f.payload, Dialect::ColaB).unwrap();
                    n += 1;
                }
            }
            assert_eq!(n, 172);
            black_box(&scan);
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
