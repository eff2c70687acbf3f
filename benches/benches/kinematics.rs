//! Forward kinematics and Jacobians of the paper's robot: `cargo bench -p contikin-benches --bench kinematics`.

use std::hint::black_box;

use contikin::Robot;
use contikin_benches::random_configs;
use criterion::{Criterion, criterion_group, criterion_main};

fn kinematics(c: &mut Criterion) {
    let robot = Robot::paper();
    let qs = random_configs(&robot, 1024);
    let us: Vec<_> = qs
        .iter()
        .map(|q| q.to_bending_vectors(robot.convention()))
        .collect();
    let mut group = c.benchmark_group("kinematics");
    let mut k = 0;
    group.bench_function("tip_position", |b| {
        b.iter(|| {
            k = (k + 1) % qs.len();
            robot.tip_position(black_box(&qs[k]))
        })
    });
    group.bench_function("tip_pose", |b| {
        b.iter(|| {
            k = (k + 1) % qs.len();
            robot.tip_pose(black_box(&qs[k]))
        })
    });
    group.bench_function("jacobian_phi_theta", |b| {
        b.iter(|| {
            k = (k + 1) % qs.len();
            robot.jacobian(black_box(&qs[k]))
        })
    });
    group.bench_function("tip_position_u", |b| {
        b.iter(|| {
            k = (k + 1) % us.len();
            robot.tip_position_u(black_box(&us[k]))
        })
    });
    group.bench_function("tip_and_jacobian_u", |b| {
        b.iter(|| {
            k = (k + 1) % us.len();
            robot.tip_position_and_jacobian_u(black_box(&us[k]))
        })
    });
    group.finish();
}

criterion_group!(benches, kinematics);
criterion_main!(benches);
