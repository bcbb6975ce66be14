//! IRI throughput budget (DESIGN.md: ≥ 50 M profile samples/s): slope input, quarter-car
//! recursion and RS series for one wheel path, then 100 m segment means.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::hint::black_box;

use roadscan_workbench::iri::{self, IriConfig};

fn profile(n: usize, dx: f64) -> Vec<f64> {
    // A deterministic rough profile: a few sines plus a xorshift texture, heights in mm.
    let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
    (0..n)
        .map(|i| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let x = i as f64 * dx;
            3.0 * (x / 15.0).sin() + 1.5 * (x / 2.3).sin() + (s >> 11) as f64 / (1u64 << 53) as f64
        })
        .collect()
}

fn bench_iri(c: &mut Criterion) {
    let mut group = c.benchmark_group("iri");
    let cfg = IriConfig::default();
    for (dx, label) in [(0.025, "dx25mm"), (0.25, "dx250mm")] {
        let n = 1_000_000;
        let y = profile(n, dx);
        group.throughput(Throughput::Elements(n as u64));
        let mut rs = Vec::with_capacity(n);
        group.bench_with_input(BenchmarkId::new("simulate_into", label), &y, |b, y| {
            b.iter(|| {
                iri::simulate_into(black_box(y), dx, &cfg, &mut rs).ok();
                black_box(rs.len())
            })
        });
        group.bench_with_input(
            BenchmarkId::new("simulate_and_100m_segments", label),
            &y,
            |b, y| {
                b.iter(|| {
                    let run = iri::simulate(black_box(y), dx, &cfg).ok()?;
                    let seg = run.segments(100.0, 0.0, n as f64 * dx).ok()?;
                    Some(black_box(seg.len()))
                })
            },
        );
    }
    group.finish();
}

criterion_group!(benches, bench_iri);
criterion_main!(benches);
