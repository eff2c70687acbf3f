//! Shared, seeded inputs for the criterion benchmarks in `benches/`.

use contikin::nalgebra::Vector3;
use contikin::{
    Actuator, BackboneDescription, Config, Convention, Coupling, Loads, Robot, Rod, Segment,
};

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

/// Uniform draws in [0, 1) from xorshift64 started at `seed` (not 0): the same every run.
pub fn uniform_draws(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A new user's robot, displacement-controlled under gravity (issue 22): three 100 mm
/// segments, four tendons each at 10 mm, a NiTi backbone (E = 60 GPa, ν = 0.3, r = 0.6 mm),
/// 20 g per segment and a 50 g tool; and the tendon shortenings (mm) of 24 random in-range
/// configurations (θ in [0, 1] rad, φ in [−3, 3] rad a segment, seeded), its commands.
pub fn niti_three_segments() -> (Rod<3>, Loads, Vec<Vec<f64>>) {
    let deg = std::f64::consts::PI / 180.0;
    let holes = [0.0, 90.0 * deg, 180.0 * deg, 270.0 * deg];
    let mut segment = Segment::new(100.0, 10.0, 2.5, &holes, Actuator::paper()).expect("valid");
    segment.mass_g = 20.0;
    let mut last = segment.clone();
    last.end_mass_g = 50.0;
    let robot = Robot::new(
        [segment.clone(), segment, last],
        Convention::TorsionFree,
        Coupling::PassThrough,
    )
    .and_then(|r| r.with_backbone(BackboneDescription::round_rod(60e3, 0.3, 0.6)))
    .expect("valid");
    let rod = Rod::from_robot(&robot).expect("a backbone");
    let loads = Loads {
        gravity_mps2: Vector3::new(0.0, 0.0, -9.81),
        ..Loads::default()
    };
    // Seeded: the same 24 configurations every run.
    let mut uniform = uniform_draws(1);
    let commands = (0..24)
        .map(|_| {
            let mut q = [0.0; 6];
            for i in 0..3 {
                q[2 * i] = uniform() * 6.0 - 3.0;
                q[2 * i + 1] = uniform();
            }
            let q = Config::<3>::from_flat(&q).expect("six angles");
            robot.tendon_displacements_mm(&q).to_vec()
        })
        .collect();
    (rod, loads, commands)
}

#[cfg(test)]
mod tests {
    use super::*;
    use contikin::StaticsOptions;

    /// The accuracy beside `statics/cold_niti_three_segments_24_commands`: every command
    /// converges and is stable, each taut tendon meets its command and each slack one is no
    /// shorter than its own (to 1e-6 mm), and the whole robot is in balance, checked outside
    /// the solver: the base wrench against the weights (distributed along the answer's
    /// backbone, Simpson's rule over each segment's integration points; the tool at the tip)
    /// and the tendons' pull where they leave the base.
    #[test]
    fn every_niti_command_converges_to_an_equilibrium_that_meets_it() {
        let (rod, loads, commands) = niti_three_segments();
        let options = StaticsOptions::default();
        let steps = options.steps_per_segment;
        let g = loads.gravity_mps2 * 1e-3; // N per gram
        let hole = |i: usize| {
            let angle = (i % 4) as f64 * std::f64::consts::FRAC_PI_2;
            Vector3::new(10.0 * angle.cos(), 10.0 * angle.sin(), 0.0)
        };
        let mut worst = (0.0_f64, 0.0_f64);
        for (k, d) in commands.iter().enumerate() {
            let r = rod
                .solve_displacements(d, &loads, None, &options)
                .expect("valid");
            assert!(r.converged(), "{k}: {:?}", r.status);
            assert_eq!(r.stability, contikin::Stability::Stable, "{k}");
            for (i, (&s, &c)) in r.tendon_displacements_mm.iter().zip(d).enumerate() {
                if r.tensions_n[i] > 0.0 {
                    assert!(
                        (s - c).abs() < 1e-6,
                        "{k}: tendon {i} at {s} mm, commanded {c}"
                    );
                } else {
                    assert!(
                        s >= c - 1e-6,
                        "{k}: slack tendon {i} at {s} mm, commanded {c}"
                    );
                }
            }
            let mut points = Vec::new();
            rod.backbone(&r.tensions_n, &loads, &r, steps, |_, p| points.push(p))
                .expect("valid");
            assert_eq!(points.len(), 3 * steps + 1);
            // Each segment weighs 20 g along its 100 mm; Simpson's weights over its points.
            let h = 100.0 / steps as f64;
            let mut force = g * (3.0 * 20.0 + 50.0);
            let mut moment = points[3 * steps].cross(&(g * 50.0));
            for segment in 0..3 {
                for j in 0..=steps {
                    let w = if j == 0 || j == steps {
                        1.0
                    } else if j % 2 == 1 {
                        4.0
                    } else {
                        2.0
                    };
                    let p = points[segment * steps + j];
                    moment += p.cross(&(g * (0.2 * w * h / 3.0)));
                }
            }
            for (i, &tau) in r.tensions_n.iter().enumerate() {
                let pull = Vector3::new(0.0, 0.0, -tau);
                force += pull;
                moment += hole(i).cross(&pull);
            }
            let scale_n = 1.0 + r.tensions_n.iter().sum::<f64>();
            let force_error = (r.base_force_n - force).norm() / scale_n;
            let moment_error = (r.base_moment_nmm - moment).norm() / (scale_n * 300.0);
            worst = (worst.0.max(force_error), worst.1.max(moment_error));
        }
        // Measured 2026-12-18: 1.8e-10 (force, of the tensions' scale) and 1.0e-9 (moment, of
        // that scale times the length); leaving out the tool's moment alone would be ~1e-2.
        assert!(worst.0 < 1e-8 && worst.1 < 1e-7, "{worst:?}");
    }
}
