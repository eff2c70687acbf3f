//! The closed loop against a robot that moves: the simulated robot's true rod integrated in
//! time (`PlantOptions::dynamics`), the servos' ramps driving its tendons, so that it
//! overshoots and rings after every command, and the controller's claims checked on it.

mod common;

use contikin::nalgebra::Vector3;
use contikin::{
    BackboneDescription, ControlledRobot, ControllerOptions, CycleState, Damping, DynamicsOptions,
    JacobianSource, Robot, RobotDescription, RunOptions, Stop, TipController,
};
use servo_link::plant::{PlantOptions, SimulatedRobot};

/// The paper's robot on the demo's assumed spring and damping, pulleys 4 % larger, servo
/// zeros off by up to 3° (the static plant's truth of `closed_loop.rs`, now with damping), and
/// tendons that stretch as Till's do (EA = 1e4 N). With inextensible tendons the servo zeros'
/// errors make the three tendons of a segment fight (kilonewtons of tension), where the
/// dynamics' steps can fail to converge (seen: one reach in four at EA = 1e5 N).
fn truth() -> Robot<2> {
    let spring = BackboneDescription::ASSUMED_PAPER_SPRING;
    let mut d = RobotDescription::from(
        Robot::paper()
            .with_backbone(spring)
            .and_then(|r| r.with_damping(Damping::ASSUMED_PAPER_SPRING))
            .unwrap(),
    )
    .with_actuator_errors(1.04, &[2.0, -3.0, 1.0, -1.5, 2.5, -1.0]);
    for s in d.segments.iter_mut() {
        for t in s.tendons.iter_mut() {
            t.stiffness_n = Some(1e4);
        }
    }
    Robot::try_from(d).unwrap()
}

/// The rod in 1 ms steps, 6 arc-length steps a segment.
fn moving() -> PlantOptions {
    PlantOptions {
        dynamics: Some(DynamicsOptions {
            dt_s: 1e-3,
            steps_per_segment: 6,
            ..DynamicsOptions::default()
        }),
        ..PlantOptions::default()
    }
}

fn broyden() -> TipController<2> {
    let o = ControllerOptions {
        jacobian: JacobianSource::Broyden,
        ..ControllerOptions::default()
    };
    TipController::new(Robot::paper(), o).unwrap()
}

/// A command's response: the moving robot lags the servos, overshoots, rings and comes to rest
/// where the static plant puts it at once. Its ringing period is printed (the first natural
/// frequency of the bent robot, which the controller's period is set against).
#[test]
fn the_moving_robot_overshoots_and_settles_where_the_static_one_does() {
    let angles = [120.0, 75.0, 75.0, 100.0, 90.0, 80.0];
    let mut still = SimulatedRobot::new(truth(), PlantOptions::default()).unwrap();
    still.command(&angles).unwrap();
    still.wait(1.0).unwrap();
    let at_rest = still.true_tip_mm();
    let mut robot = SimulatedRobot::new(truth(), moving()).unwrap();
    let start = robot.true_tip_mm();
    robot.command(&angles).unwrap();
    let toward = (at_rest - start).normalize();
    let mut along = Vec::new();
    for _ in 0..500 {
        robot.wait(0.002).unwrap();
        along.push((robot.true_tip_mm() - at_rest).dot(&toward));
    }
    let end = robot.true_tip_mm();
    let overshoot = along.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    // Upward zero crossings of the tip's place along its move, after it first passes its end.
    let crossings: Vec<f64> = (1..along.len())
        .filter(|&k| along[k - 1] < 0.0 && along[k] >= 0.0)
        .map(|k| 0.002 * k as f64)
        .collect();
    let ringing_s = crossings
        .windows(2)
        .map(|w| w[1] - w[0])
        .next()
        .unwrap_or(f64::NAN);
    eprintln!(
        "moved {:.1} mm; overshoot {overshoot:.2} mm; ringing period {ringing_s:.3} s ({:.1} Hz); end {:.2e} mm from the static plant",
        (at_rest - start).norm(),
        1.0 / ringing_s,
        (end - at_rest).norm()
    );
    assert!((end - at_rest).norm() < 1e-3, "{end} vs {at_rest}");
    assert!(overshoot > 1.0, "no overshoot: {overshoot} mm");
    // 20 ms in, the servos are still turning and the rod is behind them.
    assert!(along[9] < -10.0, "{}", along[9]);
}

/// Reach on the moving robot, through the Maestro's bytes and 0.1 mm of sensor noise, 20 ms
/// periods: with `rest_mm` (each correction waits for the tip to be at rest) the true tip is
/// within 0.5 mm in at most 30 corrections, as on the static plant. Without it the controller
/// corrects a swinging tip, and the safety hold (error growing) stops it; it never says
/// "reached" with the true tip off.
#[test]
fn reach_on_the_moving_robot_gets_within_half_a_millimetre() {
    for (i, target) in common::reach_targets().into_iter().enumerate() {
        for rest_mm in [Some(0.3), None] {
            let mut robot = SimulatedRobot::new(
                truth(),
                PlantOptions {
                    seed: 3 + i as u64,
                    ..moving()
                },
            )
            .unwrap();
            let options = RunOptions {
                tolerance_mm: 0.3,
                rest_mm,
                ..RunOptions::default()
            };
            let run = broyden()
                .reach(&mut robot, &target, None, &options, |_| true)
                .unwrap();
            let truth = (robot.true_tip_mm() - target).norm();
            let corrections = run
                .cycles
                .iter()
                .filter(|c| c.state == CycleState::Moved)
                .count();
            eprintln!(
                "target {i}, rest_mm {rest_mm:?}: {:?} after {corrections} corrections in {:.2} s, the true tip {truth:.3} mm off",
                run.stop,
                robot.now_s()
            );
            if run.stop == Stop::Reached {
                assert!(
                    truth < 0.5,
                    "target {i}: reached, the true tip {truth} mm off"
                );
            }
            if rest_mm.is_some() {
                assert_eq!(run.stop, Stop::Reached, "target {i}");
                assert!(corrections <= 30, "target {i}: {corrections} corrections");
            } else {
                assert!(matches!(
                    run.stop,
                    Stop::Reached | Stop::Held(_) | Stop::CyclesUsedUp
                ));
            }
        }
    }
}

/// The Fig. 8 line tracked on the moving robot (100 points, 20 ms apart): reported beside the
/// static plant's, the same controller.
#[test]
fn tracking_the_fig8_line_on_the_moving_robot() {
    let points: Vec<Vector3<f64>> = contikin::line(
        Vector3::new(201.0, 139.0, 104.0),
        Vector3::new(228.0, -68.0, 104.0),
        100,
    )
    .unwrap()
    .collect();
    let mut rms = Vec::new();
    for plant in [PlantOptions::default(), moving()] {
        let mut robot = SimulatedRobot::new(truth(), plant).unwrap();
        let o = ControllerOptions {
            jacobian: JacobianSource::Broyden,
            growth_mm: 5.0,
            ..ControllerOptions::default()
        };
        let run = TipController::new(Robot::paper(), o)
            .unwrap()
            .track(
                &mut robot,
                &points,
                None,
                &RunOptions {
                    track_tolerance_mm: 6.0,
                    ..RunOptions::default()
                },
                |_| true,
            )
            .unwrap();
        rms.push((run.rms_error_mm().unwrap(), run.stop.clone()));
    }
    eprintln!(
        "Fig. 8 RMS: static plant {:?}, moving plant {:?}",
        rms[0], rms[1]
    );
    assert_eq!(rms[0].1, Stop::Tracked);
    // On the moving robot: tracked within the tolerance, or stopped by a hold; never
    // "tracked" off the path.
    match &rms[1].1 {
        Stop::Tracked => assert!(rms[1].0 < 6.0),
        Stop::Held(_) | Stop::OffPath { .. } => {}
        other => panic!("{other:?}"),
    }
}
