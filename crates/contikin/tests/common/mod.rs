//! Seeded random configurations and targets shared by the integration tests.
#![allow(dead_code)]

use contikin::nalgebra::Vector3;
use contikin::{Bend, Config, Robot};
use rand_xoshiro::SplitMix64;
use rand_xoshiro::rand_core::{Rng, SeedableRng};

/// Uniform numbers in [0, 1) from a fixed seed.
pub struct Uniform(SplitMix64);

impl Uniform {
    pub fn new(seed: u64) -> Self {
        Self(SplitMix64::seed_from_u64(seed))
    }
    pub fn next(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Random configurations inside the limits, a tenth of them with every θ < 1e-3 rad, and their
/// tips: the benchmark method of DESIGN §2.
pub fn reachable_targets<const N: usize>(
    robot: &Robot<N>,
    count: usize,
    seed: u64,
) -> Vec<(Config<N>, Vector3<f64>)> {
    let mut rng = Uniform::new(seed);
    (0..count)
        .map(|k| {
            let near_straight = k % 10 == 0;
            let q = Config(core::array::from_fn(|i| {
                let max = if near_straight {
                    1e-3
                } else {
                    robot.segments()[i].bend_limit_rad
                };
                Bend::new(rng.next() * core::f64::consts::TAU, rng.next() * max)
            }));
            (q, robot.tip_position(&q))
        })
        .collect()
}
