//! Displacement-controlled statics of a new user's robot, cold, under gravity: three 100 mm
//! segments, four tendons each at 10 mm, a NiTi backbone (E = 60 GPa, ν = 0.3, r = 0.6 mm),
//! 20 g per segment and a 50 g tool, commanded with the shortenings of 24 random in-range
//! configurations. Prints each solve's time, status and iterations (benches/RESULTS.md).
//!
//! `cargo run --release -p contikin --example niti_three_segments`

use contikin::nalgebra::Vector3;
use contikin::{
    Actuator, BackboneDescription, Config, Convention, Coupling, Loads, Robot, Rod, Segment,
    StaticsOptions,
};

fn main() -> Result<(), contikin::Error> {
    let deg = std::f64::consts::PI / 180.0;
    let holes = [0.0, 90.0 * deg, 180.0 * deg, 270.0 * deg];
    let mut segment = Segment::new(100.0, 10.0, 2.5, &holes, Actuator::paper())?;
    segment.mass_g = 20.0;
    let mut last = segment.clone();
    last.end_mass_g = 50.0;
    let robot = Robot::new(
        [segment.clone(), segment, last],
        Convention::TorsionFree,
        Coupling::PassThrough,
    )?
    .with_backbone(BackboneDescription::round_rod(60e3, 0.3, 0.6))?;
    let rod = Rod::from_robot(&robot)?;
    let loads = Loads {
        gravity_mps2: Vector3::new(0.0, 0.0, -9.81),
        ..Loads::default()
    };
    // xorshift, seeded: the same 24 configurations every run.
    let mut seed = 1u64;
    let mut uniform = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut times_ms = Vec::new();
    for k in 0..24 {
        let mut q = [0.0; 6];
        for i in 0..3 {
            q[2 * i] = uniform() * 6.0 - 3.0;
            q[2 * i + 1] = uniform();
        }
        let d = robot.tendon_displacements_mm(&Config::<3>::from_flat(&q)?);
        let start = std::time::Instant::now();
        let r = rod.solve_displacements(&d, &loads, None, &StaticsOptions::default())?;
        let ms = start.elapsed().as_secs_f64() * 1e3;
        times_ms.push(ms);
        println!(
            "{k:2}: {ms:8.2} ms  {:<14} {:4} iterations  tip z {:6.1} mm",
            r.status.as_str(),
            r.iterations,
            r.tip_mm.z
        );
    }
    times_ms.sort_by(f64::total_cmp);
    println!(
        "median {:.1} ms, slowest {:.1} ms",
        (times_ms[11] + times_ms[12]) / 2.0,
        times_ms[23]
    );
    Ok(())
}
