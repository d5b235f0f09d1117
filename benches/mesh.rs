//! Benchmark `mesh`: the kntu8 workspace over its default box at the default tolerance, one
//! thread.
use cdpr_boundary::{builtin, compute_mesh, MeshSpec};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let robot = builtin("kntu8").unwrap();
    let mut g = c.benchmark_group("mesh");
    g.sample_size(10);
    g.bench_function("kntu8 default", |b| {
        b.iter(|| compute_mesh(black_box(&robot), &MeshSpec::default()).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
