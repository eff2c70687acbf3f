//! Shared, seeded inputs for the criterion benchmarks in `benches/`.

use contikin::nalgebra::Vector3;
use contikin::{Config, Robot};

/// Seed of every benchmark's random set.
pub const SEED: u64 = 2026;

/// `count` reachable targets of `robot`: tips of random configurations inside the limits, a
/// tenth of them with every θ < 1e-3 rad.
pub fn reachable_targets<const N: usize>(robot: &Robot<N>, count: usize) -> Vec<Vector3<f64>> {
    random_configs(robot, count)
        .iter()
        .map(|q| robot.tip_position(q))
        .collect()
}

/// `count` random configurations inside the limits (the ones behind [`reachable_targets`]).
pub fn random_configs<const N: usize>(robot: &Robot<N>, count: usize) -> Vec<Config<N>> {
    robot.random_configs(SEED, 10).take(count).collect()
}

/// The paper's Fig. 8 line A(201, 139, 104) → B(228, −68, 104) mm with `n` points.
pub fn fig8_line(n: usize) -> Vec<Vector3<f64>> {
    contikin::line(
        Vector3::new(201.0, 139.0, 104.0),
        Vector3::new(228.0, -68.0, 104.0),
        n,
    )
    .expect("finite ends")
    .collect()
}
