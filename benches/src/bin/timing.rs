//! The Rust side of `benches/compare.py`: the same work as the Python calls, timed in Rust.
//!
//! `timing TARGETS.f64 LINE.f64 REPEATS` reads two files of little-endian f64 triples (mm):
//! random targets for cold batch solves and a dense line for a warm-started trajectory, and
//! prints one JSON object with the median seconds of each job over `REPEATS` runs, and the
//! 2-thread speed-up of the batch over interleaved 1- and 2-thread pairs (median of the
//! pairs', and best 1-thread run over best 2-thread run). Each job is what the Python binding
//! does, with its allocator (mimalloc): solve, servo angles at every point, largest joint step.

use std::time::Instant;

use contikin::nalgebra::Vector3;
use contikin::{IkOptions, Robot, Solver, TrajectorySolution};

/// The Python extension's allocator, so that the same work allocates the same way.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn read_points(path: &str) -> Vec<Vector3<f64>> {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("cannot read {path}: {e}"));
    bytes
        .chunks_exact(24)
        .map(|c| {
            let f = |i: usize| f64::from_le_bytes(c[8 * i..8 * i + 8].try_into().expect("8 bytes"));
            Vector3::new(f(0), f(1), f(2))
        })
        .collect()
}

fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

fn median_seconds(repeats: usize, mut job: impl FnMut() -> usize) -> (f64, usize) {
    let mut times = Vec::with_capacity(repeats);
    let mut converged = 0;
    for _ in 0..repeats {
        let start = Instant::now();
        converged = std::hint::black_box(job());
        times.push(start.elapsed().as_secs_f64());
    }
    (median(times), converged)
}

/// What the binding does after solving: servo angles of every point and the largest steps.
fn finish(robot: &Robot<2>, solution: &TrajectorySolution<2>) -> usize {
    let mut angles = vec![0.0; solution.points.len() * robot.n_tendons()];
    let steps = solution
        .servo_angles_into(robot, &mut angles)
        .expect("sized to fit");
    std::hint::black_box((steps, &angles));
    solution.points.iter().filter(|r| r.converged()).count()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 4 {
        eprintln!("usage: timing TARGETS.f64 LINE.f64 REPEATS");
        std::process::exit(2);
    }
    let targets = read_points(&args[1]);
    let line = read_points(&args[2]);
    let repeats: usize = args[3].parse().unwrap_or(5).max(1);
    let robot = Robot::paper();
    let options = IkOptions::default();
    let (trajectory_s, trajectory_ok) = median_seconds(repeats, || {
        contikin::on_threads(None, || {
            let s = robot.solve_trajectory(line.iter().copied(), None, Solver::default());
            finish(&robot, &s)
        })
    });
    // Every parallel part of the job on a pool of `threads` threads, as the binding does.
    let batch = |threads| {
        let start = Instant::now();
        let converged = contikin::on_threads(Some(threads), || {
            let points = robot.solve_batch(&targets, None, &options, None);
            finish(&robot, &TrajectorySolution { points })
        });
        (
            start.elapsed().as_secs_f64(),
            std::hint::black_box(converged),
        )
    };
    // 1 and 2 threads in interleaved pairs (the order alternating), so that both runs of a
    // pair see the same load on a shared machine: the speed-up is the median of the pairs'.
    let (mut one, mut two, mut speedups, mut batch_ok) = (vec![], vec![], vec![], 0);
    for k in 0..repeats {
        let (t1, t2) = if k % 2 == 0 {
            let t1 = batch(1);
            (t1, batch(2))
        } else {
            let t2 = batch(2);
            (batch(1), t2)
        };
        batch_ok = t1.1;
        one.push(t1.0);
        two.push(t2.0);
        speedups.push(t1.0 / t2.0);
    }
    // Best runs: what the code does when the machine gives it both cores.
    let best = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let batch_best_speedup = best(&one) / best(&two);
    let (batch1_s, batch2_s, batch_speedup) = (median(one), median(two), median(speedups));
    println!(
        "{{\"trajectory_points\": {}, \"trajectory_s\": {trajectory_s}, \"trajectory_converged\": {trajectory_ok}, \
         \"batch_points\": {}, \"batch_1_thread_s\": {batch1_s}, \"batch_2_threads_s\": {batch2_s}, \"batch_speedup\": {batch_speedup}, \"batch_best_speedup\": {batch_best_speedup}, \"batch_converged\": {batch_ok}}}",
        line.len(),
        targets.len()
    );
}
