//! Warm-started trajectories on the dense Fig. 8 line (10 000 points), and their servo angles:
//! `cargo bench -p contikin-benches --bench trajectory`.

use std::hint::black_box;

use contikin::{Robot, Solver, TrajectorySolver};
use contikin_benches::fig8_line;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

fn trajectory(c: &mut Criterion) {
    let robot = Robot::paper();
    let line = fig8_line(10_000);
    let mut group = c.benchmark_group("trajectory");
    group.throughput(Throughput::Elements(line.len() as u64));
    group.bench_function("dense_line_10000_points", |b| {
        b.iter(|| robot.solve_trajectory(black_box(line.iter().copied()), None, Solver::default()))
    });
    // What a binding does after solving: the servo angles of every point and the largest
    // steps (on rayon's pool, in chunks of points).
    let solution = robot.solve_trajectory(line.iter().copied(), None, Solver::default());
    let predicted = solution.points.iter().filter(|r| r.iterations == 0).count();
    println!(
        "dense line: {predicted} of {} points solved by the prediction alone (0 iterations), all converged: {}",
        line.len(),
        solution.all_converged()
    );
    let mut angles = vec![0.0; line.len() * robot.n_tendons()];
    group.bench_function("servo_angles_10000_points", |b| {
        b.iter(|| solution.servo_angles_into(&robot, black_box(&mut angles)))
    });
    group.throughput(Throughput::Elements(1));
    // One warm step: the solver walks the line back and forth, one point per iteration.
    let mut solver = TrajectorySolver::new(&robot, None, Solver::default());
    let (mut k, mut forward) = (0usize, true);
    group.bench_function("warm_step", |b| {
        b.iter(|| {
            if forward && k + 1 == line.len() || !forward && k == 0 {
                forward = !forward;
            }
            k = if forward { k + 1 } else { k - 1 };
            solver.step(black_box(&line[k]))
        })
    });
    group.finish();
}

criterion_group!(benches, trajectory);
criterion_main!(benches);
