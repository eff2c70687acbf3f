//! 100 000 independent cold solves in parallel, on 1 and on 2 threads:
//! `cargo bench -p contikin-benches --bench batch`.

use std::hint::black_box;

use contikin::{IkOptions, Robot};
use contikin_benches::reachable_targets;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

fn batch(c: &mut Criterion) {
    let robot = Robot::paper();
    let targets = reachable_targets(&robot, 100_000);
    let options = IkOptions::default();
    let mut group = c.benchmark_group("batch");
    group.sample_size(10);
    group.throughput(Throughput::Elements(targets.len() as u64));
    for threads in [1, 2] {
        group.bench_function(format!("solve_batch_100000_{threads}_threads"), |b| {
            b.iter(|| robot.solve_batch(black_box(&targets), None, &options, Some(threads)))
        });
    }
    group.finish();
}

criterion_group!(benches, batch);
criterion_main!(benches);
