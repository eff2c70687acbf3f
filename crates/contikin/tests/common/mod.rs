//! Seeded reachable targets, noise and robots shared by the integration tests.

use contikin::nalgebra::Vector3;
use contikin::{Config, Robot};

/// `count` random configurations inside the limits (a tenth of them with every θ < 1e-3 rad)
/// and their tips: the benchmark method.
#[allow(dead_code)] // not every test file uses it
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

/// A small deterministic generator (xorshift): uniform in [0, 1) and Gaussian (Box–Muller),
/// for synthetic measurements.
#[allow(dead_code)] // not every test file uses it
pub struct Noise(pub u64);

#[allow(dead_code)]
impl Noise {
    pub fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    pub fn gaussian(&mut self) -> f64 {
        let (a, b) = (self.uniform().max(1e-300), self.uniform());
        (-2.0 * a.ln()).sqrt() * (core::f64::consts::TAU * b).cos()
    }
}

/// One segment of `length_mm` of the tdcr-modeling NiTi rod (E = 60 GPa, ν = 0.3, r = 0.5 mm)
/// weighing `mass_g`, three tendons at `tendon_radius_mm` with holes at `holes_rad`: the
/// robot, its rod and the rod's stiffness.
#[allow(dead_code)]
pub fn niti_segment(
    length_mm: f64,
    tendon_radius_mm: f64,
    holes_rad: &[f64; 3],
    mass_g: f64,
) -> (Robot<1>, contikin::Rod<1>, contikin::Stiffness) {
    use contikin::{Actuator, Backbone, Convention, Coupling, Rod, Segment, Stiffness};
    let s = Segment::new(
        length_mm,
        tendon_radius_mm,
        std::f64::consts::PI,
        holes_rad,
        Actuator::paper(),
    )
    .unwrap();
    let robot = Robot::new([s], Convention::TorsionFree, Coupling::Uncoupled).unwrap();
    let k = Stiffness::round_rod(60e3, 0.3, 0.5).unwrap();
    let backbone = Backbone {
        stiffness: k,
        mass_g,
    };
    let rod = Rod::new(&robot, [backbone]).unwrap();
    (robot, rod, k)
}

/// The tdcr-modeling robot with friction coefficient `mu` on every tendon.
#[allow(dead_code)] // not every test file uses it
pub fn tdcr_with_friction(mu: f64) -> Robot<2> {
    let mut d = contikin::RobotDescription::from(Robot::tdcr_modeling());
    for t in d.segments.iter_mut().flat_map(|s| s.tendons.iter_mut()) {
        t.friction_coefficient = mu;
    }
    Robot::try_from(d).expect("a valid friction coefficient")
}
