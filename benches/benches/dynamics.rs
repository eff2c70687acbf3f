//! The dynamics (Cosserat rod with tendons in time): Till, Aloi & Rucker's tendon robot over its
//! 25 s (500 BDF2 steps of 50 ms; his C++ built here takes about 15 ms a step), and the paper's
//! robot on the demo's spring and masses, displacement-controlled, 1 s at dt = 1 ms (the
//! target: ≤ 200 µs a step, 5× faster than real time):
//! `cargo bench -p contikin-benches --bench dynamics`. The accuracy tests beside it are in
//! `crates/contikin/tests/dynamics.rs` (Till's trajectory within 4.8 mm over the 25 s).

use std::hint::black_box;
use std::time::Instant;

use contikin::nalgebra::Vector3;
use contikin::{
    BackboneDescription, Config, Damping, DynamicsOptions, Loads, Robot, Rod, Simulation,
    TendonCommand, TendonValues, till_tendon_pull_mm,
};
use criterion::Criterion;

/// Till's tendon ramp ([`till_tendon_pull_mm`]); the two holes his robot lacks let out.
fn till_command(t: f64) -> TendonCommand {
    let pulled = till_tendon_pull_mm(t);
    TendonCommand::DisplacementsMm([pulled, -200.0, -200.0].as_slice().try_into().expect("3"))
}

/// Runs Till's example; returns the worst step's status count and the iterations.
fn till_run(rod: &Rod<1>) -> (usize, u32) {
    let gravity = Loads {
        gravity_mps2: Vector3::new(-9.81, 0.0, 0.0),
        ..Loads::default()
    };
    let options = DynamicsOptions {
        dt_s: 0.05,
        ..DynamicsOptions::default()
    };
    let mut sim = Simulation::new(
        rod,
        Damping::TILL_TENDON_ROBOT,
        options,
        &till_command(0.0),
        &gravity,
    )
    .expect("the first state");
    let (mut converged, mut iterations) = (0, 0);
    for i in 0..500 {
        let s = sim
            .step(&till_command(i as f64 * 0.05), &gravity)
            .expect("a step");
        converged += usize::from(s.converged());
        iterations += s.iterations;
    }
    (converged, iterations)
}

/// The paper's robot, its demo spring, 37.6 g a segment, gravity down, Bbt = 500 N·mm²·s:
/// the tendons ramped over 0.3 s to a bent configuration's shortenings, then held; 1000
/// steps of 1 ms.
fn paper_run(rod: &Rod<2>, robot: &Robot<2>, steps_per_segment: usize) -> (usize, u32) {
    let gravity = Loads {
        gravity_mps2: Vector3::new(0.0, 0.0, -9.81),
        ..Loads::default()
    };
    let target = robot.tendon_displacements_mm(
        &Config::<2>::from_flat(&[0.6, 0.3, 0.4, 2.0]).expect("a configuration"),
    );
    let damping = Damping {
        bending_torsion_nmm2s: 500.0,
        ..Damping::default()
    };
    let options = DynamicsOptions {
        dt_s: 1e-3,
        steps_per_segment,
        ..DynamicsOptions::default()
    };
    let at = |share: f64| -> TendonCommand {
        TendonCommand::DisplacementsMm(target.iter().map(|x| x * share).collect::<TendonValues>())
    };
    let mut sim =
        Simulation::new(rod, damping, options, &at(0.0), &gravity).expect("the first state");
    let (mut converged, mut iterations) = (0, 0);
    for i in 1..=1000 {
        let share = (i as f64 * 1e-3 / 0.3).min(1.0);
        let s = sim.step(&at(share), &gravity).expect("a step");
        converged += usize::from(s.converged());
        iterations += s.iterations;
    }
    (converged, iterations)
}

fn main() {
    let till = Rod::from_robot(&Robot::till_tendon_robot()).expect("a backbone");
    let paper = Robot::paper()
        .with_backbone(BackboneDescription::ASSUMED_PAPER_SPRING)
        .expect("a backbone");
    let paper_rod = Rod::from_robot(&paper).expect("a backbone");
    for (name, run) in [
        (
            "Till's tendon robot, 500 steps of 50 ms",
            &(|| till_run(&till)) as &dyn Fn() -> (usize, u32),
        ),
        (
            "the paper's robot, 1000 steps of 1 ms, 6 arc steps a segment",
            &|| paper_run(&paper_rod, &paper, 6),
        ),
        (
            "the paper's robot, 1000 steps of 1 ms, 12 arc steps a segment",
            &|| paper_run(&paper_rod, &paper, 12),
        ),
    ] {
        let start = Instant::now();
        let (converged, iterations) = black_box(run());
        println!(
            "{name}: {converged} steps converged, {iterations} iterations, {:.1} ms",
            start.elapsed().as_secs_f64() * 1e3
        );
    }
    let mut c = Criterion::default().configure_from_args().sample_size(10);
    c.bench_function("dynamics/till_tendon_robot_500_steps_of_50ms", |b| {
        b.iter(|| black_box(till_run(&till)))
    });
    c.bench_function("dynamics/paper_robot_1000_steps_of_1ms_6_arc_steps", |b| {
        b.iter(|| black_box(paper_run(&paper_rod, &paper, 6)))
    });
    c.bench_function("dynamics/paper_robot_1000_steps_of_1ms_12_arc_steps", |b| {
        b.iter(|| black_box(paper_run(&paper_rod, &paper, 12)))
    });
    c.final_summary();
}
