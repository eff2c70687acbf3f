//! Seeded random configurations inside the limits, for workspace sampling and benchmarks.

use core::f64::consts::TAU;

use rand_xoshiro::SplitMix64;
use rand_xoshiro::rand_core::{Rng, SeedableRng};

use crate::{Bend, Config, Robot};

/// Uniform numbers in [0, 1) from a SplitMix64 generator.
pub(crate) fn uniform(rng: &mut SplitMix64) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Iterator of seeded random configurations, from [`Robot::random_configs`].
#[derive(Clone, Debug)]
pub struct RandomConfigs<'a, const N: usize> {
    robot: &'a Robot<N>,
    rng: SplitMix64,
    near_straight_every: usize,
    index: usize,
}

impl<const N: usize> Iterator for RandomConfigs<'_, N> {
    type Item = Config<N>;

    fn next(&mut self) -> Option<Config<N>> {
        let near_straight =
            self.near_straight_every > 0 && self.index.is_multiple_of(self.near_straight_every);
        self.index += 1;
        Some(Config(core::array::from_fn(|i| {
            let max = if near_straight {
                1e-3
            } else {
                self.robot.segments()[i].bend_limit_rad
            };
            let phi = uniform(&mut self.rng) * TAU;
            Bend::new(phi, uniform(&mut self.rng) * max)
        })))
    }
}

impl<const N: usize> Robot<N> {
    /// An endless stream of configurations with φ uniform in [0, 2π) and θ uniform in
    /// [0, θmax]; every `near_straight_every`-th one (0: none), starting with the first, has
    /// every θ below 1e-3 rad instead. The same seed gives the same stream everywhere. Their
    /// tips are reachable targets (the benchmark method).
    ///
    /// # Examples
    /// ```
    /// let robot = contikin::Robot::paper();
    /// let qs: Vec<_> = robot.random_configs(42, 10).take(100).collect();
    /// assert!(qs.iter().all(|q| robot.check_limits(q).is_ok()));
    /// assert!(qs[0].0.iter().all(|b| b.theta < 1e-3));
    /// ```
    pub fn random_configs(&self, seed: u64, near_straight_every: usize) -> RandomConfigs<'_, N> {
        RandomConfigs {
            robot: self,
            rng: SplitMix64::seed_from_u64(seed),
            near_straight_every,
            index: 0,
        }
    }
}
