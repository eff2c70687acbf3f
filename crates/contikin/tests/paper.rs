//! The paper's golden numbers (docs/paper.md), each against an independent reference.

#![allow(clippy::needless_range_loop)]

use contikin::nalgebra::{Matrix4, Vector3};
use contikin::{Config, IkOptions, Robot, Solver};

const Q_PAPER: [f64; 4] = [5.8336, 0.3105, 5.7595, 1.4306];

/// Paper eq. (2), written out entry by entry.
fn eq2(phi: f64, theta: f64, length: f64) -> Matrix4<f64> {
    let (s, c) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let r = length / theta;
    Matrix4::new(
        c * ct,
        -s,
        c * st,
        r * c * (1.0 - ct),
        s * ct,
        c,
        s * st,
        r * s * (1.0 - ct),
        -st,
        0.0,
        ct,
        r * st,
        0.0,
        0.0,
        0.0,
        1.0,
    )
}

/// Paper eq. (10), written out as printed (r = L/θ per segment).
fn eq10(q: [f64; 4], length: f64) -> Vector3<f64> {
    let [p1, t1, p2, t2] = q;
    let (r1, r2) = (length / t1, length / t2);
    let x1 = r1 * p1.cos() * (1.0 - t1.cos());
    let y1 = r1 * p1.sin() * (1.0 - t1.cos());
    let z1 = r1 * t1.sin();
    let x2 = x1 + r2 * p1.cos() * t1.sin() * t2.sin() + r2 * p1.sin() * p2.sin() * (t2.cos() - 1.0)
        - r2 * p1.cos() * p2.cos() * t1.cos() * (t2.cos() - 1.0);
    let y2 = y1 + r2 * p1.sin() * t1.sin() * t2.sin()
        - r2 * p1.cos() * p2.sin() * (t2.cos() - 1.0)
        - r2 * p2.cos() * t1.cos() * p1.sin() * (t2.cos() - 1.0);
    let z2 = z1 + r2 * t1.cos() * t2.sin() + r2 * p2.cos() * t1.sin() * (t2.cos() - 1.0);
    Vector3::new(x2, y2, z2)
}

#[test]
fn tip_of_the_papers_configuration() {
    let robot = Robot::paper();
    let q = Config::<2>::from_flat(&Q_PAPER).unwrap();
    let tip = robot.tip_position(&q);
    let golden = Vector3::new(99.9818, -99.9985, 230.0131);
    assert!((tip - golden).norm() < 1e-4, "{tip:?}");
    // q is printed to 4 decimals, so the paper's target is met to about 0.02 mm.
    assert!((tip - Vector3::new(100.0, -100.0, 230.0)).norm() < 0.025);
}

#[test]
fn eq10_by_hand_equals_the_chained_transforms() {
    let robot = Robot::paper();
    for q in [
        Q_PAPER,
        [0.3, 1.2, 4.0, 0.2],
        [2.0, 0.01, 1.0, 1.5],
        [6.0, 1.5, 3.0, 0.7],
    ] {
        let chained = eq2(q[0], q[1], 155.0) * eq2(q[2], q[3], 155.0);
        let by_hand = eq10(q, 155.0);
        let ours = robot.tip_position(&Config::from_flat(&q).unwrap());
        let chained_tip = Vector3::new(chained[(0, 3)], chained[(1, 3)], chained[(2, 3)]);
        assert!((by_hand - chained_tip).norm() < 1e-9, "{q:?}");
        assert!((ours - chained_tip).norm() < 1e-9, "{q:?}");
        // The whole pose agrees with the chained eq. (2) matrices too.
        let pose = robot
            .tip_pose(&Config::from_flat(&q).unwrap())
            .to_homogeneous();
        assert!((pose - chained).norm() < 1e-9, "{q:?}");
    }
}

#[test]
fn servo_angles_of_the_papers_configuration() {
    let robot = Robot::paper();
    let q = Config::<2>::from_flat(&Q_PAPER).unwrap();
    let gamma = robot.servo_angles_deg(&q).unwrap();
    let rounded: Vec<f64> = gamma.iter().map(|g| g.round()).collect();
    assert_eq!(rounded, [83.0, 81.0, 105.0, 32.0, 85.0, 154.0]);
    let unrounded = [83.33, 81.36, 105.31, 31.54, 84.78, 153.69];
    for (g, u) in gamma.iter().zip(unrounded) {
        assert!((g - u).abs() < 0.006, "{g} vs {u}");
    }
}

#[test]
fn fig8_line_solves_smoothly_at_the_papers_times_and_densely() {
    let robot = Robot::paper();
    let a = Vector3::new(201.0, 139.0, 104.0);
    let b = Vector3::new(228.0, -68.0, 104.0);
    for (n, max_step) in [(6, 0.6), (10_000, 1e-3)] {
        let targets: Vec<_> = contikin::line(a, b, n).unwrap().collect();
        let solution = robot.solve_trajectory(targets.iter().copied(), None, Solver::default());
        assert!(solution.all_converged(), "n = {n}");
        for (r, t) in solution.points.iter().zip(&targets) {
            assert!((robot.tip_position(&r.q) - t).norm() < 1e-6);
            robot.check_limits(&r.q).unwrap();
        }
        let step = solution.max_joint_step_rad(&robot);
        assert!(step < max_step, "n = {n}: largest joint step {step} rad");
    }
}

#[test]
fn circle_trajectory_solves_smoothly() {
    // a horizontal circle of radius 140 mm at z = 250 mm is reachable.
    let robot = Robot::paper();
    let targets: Vec<_> =
        contikin::circle(Vector3::new(0.0, 0.0, 250.0), 140.0, Vector3::z(), 2000)
            .unwrap()
            .collect();
    let solution = robot.solve_trajectory(targets.iter().copied(), None, Solver::default());
    assert!(solution.all_converged());
    for (r, t) in solution.points.iter().zip(&targets) {
        assert!((robot.tip_position(&r.q) - t).norm() < 1e-6);
    }
    assert!(solution.max_joint_step_rad(&robot) < 0.02);
}

#[test]
fn paper_target_servo_schedule_is_within_mg996r_speed_at_the_papers_rate() {
    let robot = Robot::paper();
    let targets = contikin::line(
        Vector3::new(201.0, 139.0, 104.0),
        Vector3::new(228.0, -68.0, 104.0),
        6,
    )
    .unwrap();
    let solution = robot.solve_trajectory(targets, None, Solver::Robust(IkOptions::default()));
    let schedule = solution.servo_schedule(&robot, 0.2);
    assert_eq!(schedule.angles_deg.len(), 6);
    // Independent: the speed is the largest angle change over dt, from the angles themselves.
    let mut largest: f64 = 0.0;
    for w in schedule.angles_deg.windows(2) {
        for (x, y) in w[0].iter().zip(&w[1]) {
            largest = largest.max((x - y).abs() / 0.2);
        }
    }
    assert!((schedule.max_speed_deg_per_s - largest).abs() < 1e-9);
    // Each angle is eq. (8) of eq. (6) written out by hand: 90° + (180/π)·d·θ·cos(ψ − φ)/R,
    // with φ of segment 2 measured in its own base frame (φ1 + φ2 in the paper's chain).
    let holes = [90f64, 210.0, 330.0].map(f64::to_radians);
    for (r, angles) in solution.points.iter().zip(&schedule.angles_deg) {
        let [b1, b2] = r.q.0;
        let phis = [b1.phi, b1.phi + b2.phi];
        for (k, angle) in angles.iter().enumerate() {
            let (segment, psi) = (k / 3, holes[k % 3]);
            let theta = [b1.theta, b2.theta][segment];
            let dl = 22.0 * theta * (psi - phis[segment]).cos();
            assert!((angle - (90.0 + (dl / 25.5).to_degrees())).abs() < 1e-9);
        }
    }
    // The physical claim: at the paper's 0.2 s per point no servo outruns an MG996R
    // (60° in 0.17 s), with room to spare; ten times faster, some would.
    assert!(largest < 0.5 * 60.0 / 0.17, "{largest} deg/s");
    assert!(schedule.feasible());
    let fast = solution.servo_schedule(&robot, 0.02);
    assert!(fast.max_speed_deg_per_s > 60.0 / 0.17 && !fast.feasible());
}
