//! Benchmark `pose`: the sign test and the LP closure margin at one pose.
use cdpr_boundary::{builtin, closure_margin, sign_test, structure_matrix, MinorSet, Pose, Robot};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn cube10() -> Robot {
    Robot::from_toml_str(include_str!("../examples/robots/cube10.toml"), "cube10").unwrap()
}

fn bench(c: &mut Criterion) {
    for (name, robot) in [("kntu8", builtin("kntu8").unwrap()), ("cube10", cube10())] {
        let pose = Pose::at([0.05, 0.02, -0.05]);
        let set = MinorSet::new(robot.cable_count(), robot.dof()).unwrap();
        let a = structure_matrix(&robot, &pose).unwrap();
        c.bench_function(&format!("pose/{name}/sign_test"), |b| {
            b.iter(|| sign_test(black_box(&a), &set).closed)
        });
        c.bench_function(&format!("pose/{name}/structure_matrix+sign_test"), |b| {
            b.iter(|| {
                let a = structure_matrix(&robot, black_box(&pose)).unwrap();
                sign_test(&a, &set).closed
            })
        });
        c.bench_function(&format!("pose/{name}/lp_margin"), |b| {
            b.iter(|| closure_margin(black_box(&a)).unwrap())
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
