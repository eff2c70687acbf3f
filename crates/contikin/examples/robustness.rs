//! Success rate and iterations of the robust solver on many seeded random targets:
//! `cargo run --release -p contikin --example robustness -- 50000`.

use contikin::{IkOptions, Robot};

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(50_000);
    let robot = Robot::paper();
    let mut failures = Vec::new();
    let (mut iterations, mut restarts) = (Vec::with_capacity(n), 0);
    let start = std::time::Instant::now();
    for (i, q) in robot.random_configs(99, 10).take(n).enumerate() {
        let target = robot.tip_position(&q);
        let r = robot.solve(&target, None, &IkOptions::default());
        let verified =
            (robot.tip_position(&r.q) - target).norm() < 1e-6 && robot.check_limits(&r.q).is_ok();
        if !(r.converged() && verified) {
            failures.push((i, r.status, r.residual_mm));
        }
        iterations.push(r.iterations);
        restarts += r.restarts;
    }
    let elapsed = start.elapsed();
    iterations.sort_unstable();
    println!(
        "{n} targets: {} failures {:?}, median iterations {}, p99 {}, restarts {restarts}, mean {:.0} ns per solve",
        failures.len(),
        &failures[..failures.len().min(5)],
        iterations[n / 2],
        iterations[n * 99 / 100],
        elapsed.as_nanos() as f64 / n as f64
    );
}
