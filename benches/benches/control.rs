//! One cycle of the tip controller itself (no plant): the constant-curvature model's Jacobian
//! by differences, or Broyden's update, then the damped least-squares step with its limits, on
//! the paper's robot: `cargo bench -p contikin-benches --bench control`. The closed-loop tests
//! beside it are in `crates/contikin/tests/control.rs`.

use std::hint::black_box;

use contikin::nalgebra::Vector3;
use contikin::{Command, ControllerOptions, JacobianSource, Robot, TipController};
use criterion::Criterion;

fn main() {
    let robot = Robot::paper();
    let angles = [100.0, 85.0, 80.0, 95.0, 75.0, 110.0];
    let q = robot
        .config_from_servo_angles(&angles)
        .expect("in range")
        .config;
    let tip = robot.tip_position(&q);
    let target = tip + Vector3::new(1.0, -0.5, 0.3);
    let mut c = Criterion::default().configure_from_args();
    for (name, source) in [
        ("control/cycle_cc_model_jacobian", JacobianSource::Model),
        ("control/cycle_broyden", JacobianSource::Broyden),
    ] {
        let options = ControllerOptions {
            jacobian: source,
            ..ControllerOptions::default()
        };
        let mut controller = TipController::new(robot.clone(), options).expect("valid options");
        let mut k = 0u32;
        c.bench_function(name, |b| {
            b.iter(|| {
                // Alternate the measured tip a little, so that Broyden has a move to learn from.
                k += 1;
                let measured = tip + Vector3::new(0.0, 0.0, f64::from(k % 2) * 1e-3);
                match controller
                    .step(&target, Some(&measured), black_box(&angles))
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
