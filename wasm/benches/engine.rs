//! Engine benchmarks: `cargo bench -p talkface`. Inputs are made in memory, never read from disk.
use criterion::{criterion_group, criterion_main, Criterion};

fn bench_fit(c: &mut Criterion) {
    c.bench_function("points/fit_to_box", |b| b.iter(|| talkface::points::fit_to_box(100.0, 200.0, 180.0, 232.0)));
}

criterion_group!(benches, bench_fit);
criterion_main!(benches);
