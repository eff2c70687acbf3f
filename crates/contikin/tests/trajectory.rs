//! Trajectory generators against their geometry, and sequential solving: warm starts, chord
//! steps, failed points flagged and not skipped, the paper solver on a path, servo schedules.

#![allow(clippy::needless_range_loop)]

use contikin::nalgebra::{Vector2, Vector3};
use contikin::{Config, Error, IkStatus, PaperOptions, Robot, Solver, TrajectorySolver};

/// The paper's Fig. 8 line A(201, 139, 104) → B(228, −68, 104) mm with `n` points.
fn fig8_line(n: usize) -> impl Iterator<Item = Vector3<f64>> {
    contikin::line(
        Vector3::new(201.0, 139.0, 104.0),
        Vector3::new(228.0, -68.0, 104.0),
        n,
    )
    .unwrap()
}

#[test]
fn line_is_evenly_spaced_from_end_to_end() {
    let (a, b) = (Vector3::new(1.0, 2.0, 3.0), Vector3::new(-4.0, 6.0, 9.0));
    let points: Vec<_> = contikin::line(a, b, 11).unwrap().collect();
    assert_eq!(points.first(), Some(&a));
    assert!((points[10] - b).norm() < 1e-12);
    for w in points.windows(2) {
        assert!(((w[1] - w[0]).norm() - (b - a).norm() / 10.0).abs() < 1e-12);
    }
    assert_eq!(
        contikin::line(a, b, 1).unwrap().collect::<Vec<_>>(),
        vec![a]
    );
}

#[test]
fn circle_lies_in_the_plane_normal_to_the_axis() {
    let center = Vector3::new(10.0, -5.0, 200.0);
    let normal = Vector3::new(1.0, 2.0, 2.0);
    let points: Vec<_> = contikin::circle(center, 50.0, normal, 36)
        .unwrap()
        .collect();
    for p in &points {
        assert!(((p - center).norm() - 50.0).abs() < 1e-9);
        assert!((p - center).dot(&normal).abs() < 1e-9);
    }
    // Evenly spaced: equal chords, counter-clockwise about the normal.
    let chord = (points[1] - points[0]).norm();
    assert!((chord - 2.0 * 50.0 * (std::f64::consts::PI / 36.0).sin()).abs() < 1e-9);
    assert!(
        (points[0] - center)
            .cross(&(points[1] - center))
            .dot(&normal)
            > 0.0
    );
}

#[test]
fn polyline_is_spaced_by_arc_length() {
    let w = [
        Vector3::zeros(),
        Vector3::new(30.0, 0.0, 0.0),
        Vector3::new(30.0, 10.0, 0.0),
    ];
    let points: Vec<_> = contikin::polyline(&w, 5).unwrap().collect();
    let expected = [
        (0.0, 0.0),
        (10.0, 0.0),
        (20.0, 0.0),
        (30.0, 0.0),
        (30.0, 10.0),
    ];
    for (p, (x, y)) in points.iter().zip(expected) {
        assert!((p - Vector3::new(x, y, 0.0)).norm() < 1e-12, "{p:?}");
    }
}

#[test]
fn generator_errors_name_the_problem() {
    let z = Vector3::zeros();
    let e = contikin::line(z, z, 0).err().unwrap();
    assert!(matches!(e, Error::PathInput { what: "n", .. }));
    assert_eq!(e.to_string(), "n: a path needs at least 1 point, got 0");
    assert!(matches!(
        contikin::line(Vector3::new(f64::NAN, 0.0, 0.0), z, 3),
        Err(Error::NonFiniteInput {
            what: "line start",
            index: 0
        })
    ));
    let e = contikin::circle(z, 0.0, Vector3::z(), 3).err().unwrap();
    assert_eq!(
        e.to_string(),
        "circle radius_mm: must be > 0 and at most 1e9 mm, got 0"
    );
    let e = contikin::circle(z, 1.0, z, 3).err().unwrap();
    assert_eq!(
        e.to_string(),
        "circle normal: must have a length of at least 1e-12, got 0"
    );
    // Rule 4: a huge but finite normal is scaled, not overflowed; huge coordinates are refused.
    let big = Vector3::new(1e308, 1e308, 0.0);
    let c = Vector3::new(0.0, 0.0, 250.0);
    assert!(
        contikin::circle(c, 140.0, big, 8)
            .unwrap()
            .all(|p| ((p - c).norm() - 140.0).abs() < 1e-9)
    );
    assert!(matches!(
        contikin::polyline(&[z, Vector3::new(1e308, 0.0, 0.0)], 3).err(),
        Some(Error::PathInput { value, .. }) if value == 1e308
    ));
    assert!(matches!(
        contikin::polyline(&[], 3),
        Err(Error::WrongLength {
            what: "waypoints",
            ..
        })
    ));
}

#[test]
fn an_unreachable_point_is_flagged_and_the_path_goes_on() {
    let robot = Robot::paper();
    let mut targets: Vec<_> = fig8_line(50).collect();
    targets[20] = Vector3::new(0.0, 0.0, 400.0);
    targets[30] = Vector3::new(f64::NAN, 0.0, 0.0);
    let solution = robot.solve_trajectory(targets.iter().copied(), None, Solver::default());
    assert_eq!(solution.points.len(), 50, "no point is skipped");
    assert_eq!(solution.failures().collect::<Vec<_>>(), vec![20, 30]);
    assert_eq!(solution.points[20].status, IkStatus::Unreachable);
    assert_eq!(solution.points[30].status, IkStatus::NonFiniteInput);
    for (i, (r, t)) in solution.points.iter().zip(&targets).enumerate() {
        assert!(r.q.is_finite());
        if i != 20 && i != 30 {
            assert!((robot.tip_position(&r.q) - t).norm() < 1e-6, "point {i}");
            robot.check_limits(&r.q).unwrap();
        }
    }
}

#[test]
fn jumps_and_reversals_fall_back_to_the_full_solver() {
    // Dense, then a jump across the workspace, then back: every answer still verified.
    let robot = Robot::paper();
    let mut solver = TrajectorySolver::new(&robot, None, Solver::default());
    // A dense path of reachable tips: FK along a straight line in configuration space.
    let (qa, qb) = ([0.3, 0.9, 0.5, 1.1], [0.6, 1.1, 0.2, 0.8]);
    let dense: Vec<_> = (0..200)
        .map(|k| {
            let t = k as f64 / 199.0;
            let q: Vec<f64> = qa.iter().zip(&qb).map(|(a, b)| a + (b - a) * t).collect();
            robot.tip_position(&Config::from_flat(&q).unwrap())
        })
        .collect();
    let far = robot.tip_position(&Config::from_flat(&[3.5, 1.2, 1.0, 1.4]).unwrap());
    let targets: Vec<_> = dense
        .iter()
        .copied()
        .chain([far])
        .chain(dense.iter().rev().copied())
        .collect();
    let mut chord_only = 0;
    for t in &targets {
        let r = solver.step(t);
        assert!(r.converged(), "{t:?}: {r:?}");
        assert!((robot.tip_position(&r.q) - t).norm() < 1e-6);
        robot.check_limits(&r.q).unwrap();
        chord_only += usize::from(r.iterations <= 3);
    }
    // Most dense points need at most three (chord) steps.
    assert!(chord_only > 350, "{chord_only}");
}

/// The dense Fig. 8 line (10 000 points): once three points are known, the extrapolated start
/// already meets the tolerance (zero iterations) almost everywhere, and every answer is
/// verified by forward kinematics here, independently of the solver's own residual.
#[test]
fn dense_line_points_are_predicted_within_tolerance() {
    let robot = Robot::paper();
    let targets: Vec<_> = fig8_line(10_000).collect();
    let solution = robot.solve_trajectory(targets.iter().copied(), None, Solver::default());
    assert!(solution.all_converged());
    for (r, t) in solution.points.iter().zip(&targets) {
        let miss = (robot.tip_position(&r.q) - t).norm();
        assert!(miss < 1e-6 && (miss - r.residual_mm).abs() < 1e-9, "{r:?}");
    }
    let predicted = solution.points.iter().filter(|r| r.iterations == 0).count();
    assert!(predicted > 9_900, "{predicted} of 10 000 predicted");
}

/// Walking a dense line back and forth returns the redundant arm to (nearly) the same shape
/// at each end: the prediction carries no momentum in the null space of the Jacobian.
#[test]
fn back_and_forth_on_a_line_retraces_the_shape() {
    let robot = Robot::paper();
    let line: Vec<_> = fig8_line(2_000).collect();
    let mut solver = TrajectorySolver::new(&robot, None, Solver::default());
    let mut at_start = Vec::new();
    for _pass in 0..4 {
        for t in line.iter().chain(line.iter().rev()) {
            let r = solver.step(t);
            assert!(r.converged(), "{t:?}: {r:?}");
        }
        at_start.push(
            solver
                .step(&line[0])
                .q
                .to_bending_vectors(robot.convention()),
        );
    }
    for u in &at_start[1..] {
        let moved: f64 = u
            .iter()
            .zip(&at_start[0])
            .map(|(a, b)| (a - b).norm())
            .sum();
        assert!(moved < 1e-2, "the shape drifted by {moved} rad in one pass");
    }
}

/// A dense path whose first segment passes through the straight pose (its bending vector
/// crosses zero, so φ jumps by π there) and whose second segment runs up to its bend limit:
/// every point converges inside the limits, and the shape moves in steps of the path's size
/// (no jumps where φ is undefined or where the limit cuts the prediction).
#[test]
fn dense_path_through_straight_and_to_the_bend_limit() {
    let robot = Robot::paper();
    let limit = robot.segments()[1].bend_limit_rad;
    let n = 4_000;
    let bending = |t: f64| {
        [
            Vector2::new(0.4 * (2.0 * t - 1.0), 0.05),
            Vector2::new(0.3, (limit - 0.3) * t) * (limit / (0.3f64.hypot(limit - 0.3))),
        ]
    };
    let targets: Vec<_> = (0..n)
        .map(|k| robot.tip_position_u(&bending(k as f64 / (n - 1) as f64)))
        .collect();
    let spacing = targets
        .windows(2)
        .map(|w| (w[1] - w[0]).norm())
        .fold(0.0, f64::max);
    let solution = robot.solve_trajectory(targets.iter().copied(), None, Solver::default());
    assert!(solution.all_converged());
    for (r, t) in solution.points.iter().zip(&targets) {
        assert!((robot.tip_position(&r.q) - t).norm() < 1e-6, "{r:?}");
        robot.check_limits(&r.q).unwrap();
    }
    // No jump to another branch of solutions (those are ~1 rad apart; the path's own steps
    // are ~1e-3 rad, a few times more where segment 2 slides along its limit).
    let step = solution.max_joint_step_rad(&robot);
    assert!(
        step < 0.02,
        "joint step {step} rad for tip steps of {spacing} mm"
    );
}

#[test]
fn paper_solver_follows_the_fig8_line_from_a_good_start() {
    let robot = Robot::paper();
    let targets: Vec<_> = fig8_line(100).collect();
    // Start from the robust solver's answer at A, as the paper starts from a good guess.
    let first = robot.solve(&targets[0], None, &Default::default());
    let solution = robot.solve_trajectory(
        targets.iter().copied(),
        Some(&first.q),
        Solver::Paper(PaperOptions::default()),
    );
    for (r, t) in solution.points.iter().zip(&targets) {
        assert!(r.q.is_finite());
        if r.converged() {
            assert!((robot.tip_position(&r.q) - t).norm() < 1e-6);
        }
    }
    assert!(solution.points.iter().filter(|r| r.converged()).count() >= 90);
}

#[test]
fn servo_schedule_flags_servos_faster_than_their_actuator() {
    let targets = fig8_line(6);
    let robot = Robot::paper();
    let solution = robot.solve_trajectory(targets, None, Solver::default());
    let schedule = solution.servo_schedule(&robot, 0.2);
    assert!(schedule.feasible(), "{:?}", schedule.too_fast);
    // The fastest servo, found from the angles themselves.
    let (fastest, speed) = (0..6)
        .map(|k| {
            let s = schedule
                .angles_deg
                .windows(2)
                .map(|w| (w[1][k] - w[0][k]).abs())
                .fold(0.0, f64::max);
            (k, s / 0.2)
        })
        .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
    assert!((schedule.max_speed_deg_per_s - speed).abs() < 1e-9);
    // Give only that servo an actuator just slower than it is asked to turn: it alone is named.
    let mut segments = robot.segments().clone();
    let tendon = &mut segments[fastest / 3].tendons[fastest % 3];
    tendon.actuator.speed_deg_per_s = 0.99 * speed;
    let slowed = Robot::new(segments, robot.convention(), robot.coupling()).unwrap();
    let schedule = solution.servo_schedule(&slowed, 0.2);
    assert!(!schedule.feasible());
    assert_eq!(
        schedule.too_fast,
        Some(contikin::Error::ServoTooFast {
            tendon: fastest,
            speed_deg_per_s: speed,
            limit_deg_per_s: 0.99 * speed
        })
    );
    // Straight robot, all servos at neutral: zero speed.
    let still = robot.solve_trajectory(
        [Vector3::new(0.0, 0.0, 310.0); 3],
        Some(&Config::straight()),
        Solver::default(),
    );
    assert_eq!(still.servo_schedule(&robot, 0.1).max_speed_deg_per_s, 0.0);
}

#[test]
fn servo_angles_and_steps_in_parallel_chunks_equal_the_plain_loop() {
    // 3000 points: several chunks, so the steps across chunk starts are covered.
    let robot = Robot::paper();
    let targets =
        contikin::circle(Vector3::new(0.0, 0.0, 250.0), 140.0, Vector3::z(), 3000).unwrap();
    let solution = robot.solve_trajectory(targets, None, Solver::default());
    let n = robot.n_tendons();
    let mut flat = vec![0.0; solution.points.len() * n];
    let steps = solution.servo_angles_into(&robot, &mut flat).unwrap();
    let (mut joint, mut servo) = (0.0_f64, 0.0_f64);
    for (k, r) in solution.points.iter().enumerate() {
        let angles = robot.servo_angles_unchecked_deg(&r.q);
        for (a, b) in angles.iter().zip(&flat[k * n..(k + 1) * n]) {
            assert!((a - b).abs() < 1e-9);
        }
        if k > 0 {
            let prev = &solution.points[k - 1];
            let (u0, u1) = (
                prev.q.to_bending_vectors(robot.convention()),
                r.q.to_bending_vectors(robot.convention()),
            );
            for (a, b) in u0.iter().zip(&u1) {
                joint = joint.max((a - b).norm());
            }
            for (a, b) in robot
                .servo_angles_unchecked_deg(&prev.q)
                .iter()
                .zip(&angles)
            {
                servo = servo.max((a - b).abs());
            }
        }
    }
    assert!((steps.max_joint_step_rad - joint).abs() < 1e-12);
    assert!((steps.max_servo_step_deg - servo).abs() < 1e-9);
    assert_eq!(
        solution.max_joint_step_rad(&robot),
        steps.max_joint_step_rad
    );
    assert!(matches!(
        solution.servo_angles_into(&robot, &mut flat[1..]),
        Err(Error::WrongLength { .. })
    ));
}
