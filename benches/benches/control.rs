//! One cycle of the tip controller itself (no plant): the constant-curvature model's Jacobian
//! by differences, Broyden's update, or the load-aware Jacobian (the last cycle's
//! linearization moved along to the commanded angles and the rod linearized there, or reused
//! within 0.25 deg), then the damped
//! least-squares step with its limits, on the paper's robot (on the demo's assumed spring
//! under gravity for the load-aware one): `cargo bench -p contikin-benches --bench control`.
//! The closed-loop tests beside it are in `crates/contikin/tests/control.rs` and
//! `crates/servo-link/tests/closed_loop.rs`; the load-aware Jacobian's accuracy test is
//! `displacement_jacobian_matches_central_differences` in `crates/contikin/tests/statics.rs`.

use std::hint::black_box;

use contikin::nalgebra::Vector3;
use contikin::{
    BackboneDescription, Command, ControllerOptions, JacobianSource, Loads, Model, Robot,
    TipController,
};
use criterion::Criterion;

fn main() {
    let spring = BackboneDescription::ASSUMED_PAPER_SPRING;
    let robot = Robot::paper().with_backbone(spring).expect("valid spring");
    let gravity = Loads {
        gravity_mps2: Vector3::new(0.0, 0.0, -9.81),
        ..Loads::default()
    };
    let angles = [100.0, 85.0, 80.0, 95.0, 75.0, 110.0];
    let q = robot
        .config_from_servo_angles(&angles)
        .expect("in range")
        .config;
    let tip = robot.tip_position(&q);
    let target = tip + Vector3::new(1.0, -0.5, 0.3);
    let angles_now = |k: u32, step_deg: f64| {
        let mut a = angles;
        a[0] += f64::from(k % 2) * step_deg;
        a
    };
    let mut c = Criterion::default().configure_from_args();
    for (name, source, model) in [
        (
            "control/cycle_cc_model_jacobian",
            JacobianSource::Model,
            Model::ConstantCurvature,
        ),
        (
            "control/cycle_broyden",
            JacobianSource::Broyden,
            Model::ConstantCurvature,
        ),
        (
            "control/cycle_statics_reused_jacobian",
            JacobianSource::Model,
            Model::Statics(gravity),
        ),
        (
            "control/cycle_statics_fresh_jacobian",
            JacobianSource::Model,
            Model::Statics(gravity),
        ),
    ] {
        // The fresh case moves 0.5 deg a cycle, past the 0.25 deg after which the load-aware
        // Jacobian is recomputed (from the last one, moved along); the others 0.05 deg.
        let step_deg = if name.ends_with("fresh_jacobian") {
            0.5
        } else {
            0.05
        };
        let options = ControllerOptions {
            jacobian: source,
            model,
            ..ControllerOptions::default()
        };
        let mut controller = TipController::new(robot.clone(), options).expect("valid options");
        let mut k = 0u32;
        c.bench_function(name, |b| {
            b.iter(|| {
                // Alternate the measured tip a little, so that Broyden has a move to learn from
                // (and the angles, so that the statics' warm start has a step to take).
                k += 1;
                let measured = tip + Vector3::new(0.0, 0.0, f64::from(k % 2) * 1e-3);
                match controller
                    .step(
                        &target,
                        Some(&measured),
                        black_box(&angles_now(k, step_deg)),
                    )
                    .expect("valid input")
                {
                    Command::Move(next) => black_box(next[0]),
                    Command::Hold(_) => 0.0,
                }
            })
        });
    }
    c.final_summary();
}
