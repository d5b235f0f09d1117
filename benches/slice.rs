//! Benchmark `slice`: an exact slice at the default tolerance, one thread.
use cdpr_boundary::{
    builtin, compute_feasible_slice, compute_slice, FacetId, Facets, FeasibleSpec, Frame, Required,
    Robot, SliceSpec,
};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let cube10 =
        Robot::from_toml_str(include_str!("../examples/robots/cube10.toml"), "cube10").unwrap();
    let random = |text: &str, name: &str| Robot::from_toml_str(text, name).unwrap();
    let random8 = random(include_str!("data/random8.toml"), "random8");
    let random10 = random(include_str!("data/random10.toml"), "random10");
    let cases = [
        (
            "kntu8 z=-0.05",
            builtin("kntu8").unwrap(),
            SliceSpec::z(-0.05),
        ),
        (
            "ipanema1 z=1",
            builtin("ipanema1").unwrap(),
            SliceSpec::z(1.0),
        ),
        (
            "kntu-planar",
            builtin("kntu-planar").unwrap(),
            SliceSpec::planar(),
        ),
        ("cube10 z=-0.05 (210 minors)", cube10, SliceSpec::z(-0.05)),
        (
            "kntu8 z=-0.05 at (10, -5, 20) deg",
            builtin("kntu8").unwrap(),
            SliceSpec::z(-0.05).orientation([10.0, -5.0, 20.0]),
        ),
        ("random8 z=0 (28 minors)", random8, SliceSpec::z(0.0)),
        ("random10 z=0 (210 minors)", random10, SliceSpec::z(0.0)),
    ];
    let mut g = c.benchmark_group("slice");
    g.sample_size(30);
    for (name, robot, spec) in &cases {
        g.bench_function(*name, |b| {
            b.iter(|| compute_slice(black_box(robot), spec).unwrap())
        });
    }
    g.finish();
    // The wrench-feasible slice beside its controllable one (issue: within 10x).
    let mut g = c.benchmark_group("feasible");
    g.sample_size(10);
    let kntu8 = builtin("kntu8").unwrap();
    let payload = FeasibleSpec {
        force_min: Some(10.0),
        force_max: Some(500.0),
        payload: Some(10.0),
        ..FeasibleSpec::default()
    };
    let with_payload = SliceSpec::z(-0.05).feasible(payload.clone());
    g.bench_function("kntu8 z=-0.05, 10 kg, [10, 500] N", |b| {
        b.iter(|| compute_feasible_slice(black_box(&kntu8), &with_payload).unwrap())
    });
    // One margin evaluation (every facet) and one facet's, the unit of the feasible slice's cost.
    let required = Required::new(&kntu8, [0.0; 3], &payload).unwrap();
    let facets = Facets::new(kntu8.cable_count(), kntu8.dof());
    let a = Frame::new(&kntu8, [0.0; 3])
        .structure_matrix(&[0.05, 0.02, -0.05])
        .unwrap();
    g.bench_function("kntu8 margin at one pose (56 facets)", |b| {
        b.iter(|| facets.margin_value(black_box(a.as_slice()), &required))
    });
    let lanes = [a.as_slice(); 4];
    g.bench_function("kntu8 margin at four poses together (lanes)", |b| {
        b.iter(|| facets.margin_values(black_box(lanes), &required))
    });
    let one = FacetId {
        subset: 17,
        sign: 1,
    };
    g.bench_function("kntu8 one facet's function", |b| {
        b.iter(|| facets.facet_margin(black_box(a.as_slice()), one, &required))
    });
    let planar = builtin("kntu-planar").unwrap();
    let wbox = FeasibleSpec {
        force_min: Some(1.0),
        force_max: Some(100.0),
        wrench_box: Some(vec![[-5.0, 5.0], [-5.0, 5.0], [-0.5, 0.5]]),
        ..FeasibleSpec::default()
    };
    let with_box = SliceSpec::planar().feasible(wbox);
    g.bench_function("kntu-planar, wrench box", |b| {
        b.iter(|| compute_feasible_slice(black_box(&planar), &with_box).unwrap())
    });
    g.finish();
    // 12 and 14 cables: seconds a slice at most, so fewer samples.
    let large = [
        (
            "random12 z=0 (924 minors)",
            random(include_str!("data/random12.toml"), "random12"),
        ),
        (
            "random14 z=0 (3003 minors)",
            random(include_str!("data/random14.toml"), "random14"),
        ),
    ];
    let mut g = c.benchmark_group("slice-large");
    g.sample_size(10);
    for (name, robot) in &large {
        g.bench_function(*name, |b| {
            b.iter(|| compute_slice(black_box(robot), &SliceSpec::z(0.0)).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
