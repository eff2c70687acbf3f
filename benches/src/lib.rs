//! Shared, seeded inputs for the criterion benchmarks in `benches/`.

use contikin::nalgebra::Vector3;
use contikin::{Config, Loads, Robot};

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

/// (tensions in N, tip loads) of the 40 cases the published C++ statics reference was run on
/// (`crates/contikin/tests/data/tdcr_reference.csv`).
pub fn tdcr_reference_cases() -> Vec<([f64; 6], Loads)> {
    include_str!("../../crates/contikin/tests/data/tdcr_reference.csv")
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("tau1"))
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().expect("a number")).collect();
            let loads = Loads {
                tip_force_n: Vector3::new(v[6], v[7], v[8]),
                ..Loads::default()
            };
            ([v[0], v[1], v[2], v[3], v[4], v[5]], loads)
        })
        .collect()
}
