//! Seeded reachable targets shared by the integration tests.

use contikin::nalgebra::Vector3;
use contikin::{Config, Robot};

/// `count` random configurations inside the limits (a tenth of them with every θ < 1e-3 rad)
/// and their tips: the benchmark method of DESIGN §2.
pub fn reachable_targets<const N: usize>(
    robot: &Robot<N>,
    count: usize,
    seed: u64,
) -> Vec<(Config<N>, Vector3<f64>)> {
    robot
        .random_configs(seed, 10)
        .take(count)
        .map(|q| (q, robot.tip_position(&q)))
        .collect()
}
