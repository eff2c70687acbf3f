//! One IK solve at a time on 10 000 seeded reachable targets of the paper's robot, and a
//! success report for both solvers: `cargo bench -p contikin-benches --bench ik`.

use std::hint::black_box;
use std::time::Instant;

use contikin::nalgebra::Vector3;
use contikin::{Config, IkOptions, IkResult, PaperOptions, Robot};
use contikin_benches::reachable_targets;
use criterion::Criterion;

const TARGETS: usize = 10_000;

/// Success %, median iterations, restarts and median/p95 time of one solver over the set,
/// each answer checked by FK and the limits.
fn report(
    name: &str,
    robot: &Robot<2>,
    targets: &[Vector3<f64>],
    solve: impl Fn(&Vector3<f64>) -> IkResult<2>,
) {
    let mut times = Vec::with_capacity(targets.len());
    let mut iterations = Vec::with_capacity(targets.len());
    let (mut ok, mut restarts) = (0, 0);
    for t in targets {
        let start = Instant::now();
        let r = black_box(solve(black_box(t)));
        times.push(start.elapsed().as_nanos() as f64);
        let verified =
            (robot.tip_position(&r.q) - t).norm() < 1e-6 && robot.check_limits(&r.q).is_ok();
        if r.converged() && verified {
            ok += 1;
        }
        iterations.push(r.iterations);
        restarts += r.restarts;
    }
    times.sort_by(f64::total_cmp);
    iterations.sort_unstable();
    let pct = |p: f64| times[((times.len() - 1) as f64 * p) as usize];
    println!(
        "{name:<32} success {:6.2} %  median iterations {:3}  restarts {:5}  time per solve: median {:8.0} ns, p95 {:8.0} ns",
        100.0 * ok as f64 / targets.len() as f64,
        iterations[iterations.len() / 2],
        restarts,
        pct(0.5),
        pct(0.95)
    );
}

fn main() {
    let robot = Robot::paper();
    let targets = reachable_targets(&robot, TARGETS);
    let robust = IkOptions::default();
    let paper = PaperOptions::default();
    let q_paper = Config::<2>::from_flat(&[5.8336, 0.3105, 5.7595, 1.4306]).expect("finite");
    println!(
        "IK on {TARGETS} reachable targets of the paper's robot (seed {}), verified by FK:",
        contikin_benches::SEED
    );
    report("robust, from straight", &robot, &targets, |t| {
        robot.solve(t, None, &robust)
    });
    report("paper eq. (12), from straight", &robot, &targets, |t| {
        robot.solve_paper(t, &Config::straight(), &paper)
    });
    report("paper eq. (12), from paper's q", &robot, &targets, |t| {
        robot.solve_paper(t, &q_paper, &paper)
    });

    let mut c = Criterion::default().configure_from_args();
    let mut group = c.benchmark_group("ik");
    let mut k = 0;
    group.bench_function("robust_cold_solve", |b| {
        b.iter(|| {
            k = (k + 1) % targets.len();
            robot.solve(black_box(&targets[k]), None, &robust)
        })
    });
    group.bench_function("paper_solve_from_papers_q", |b| {
        b.iter(|| {
            k = (k + 1) % targets.len();
            robot.solve_paper(black_box(&targets[k]), &q_paper, &paper)
        })
    });
    group.finish();
    c.final_summary();
}
