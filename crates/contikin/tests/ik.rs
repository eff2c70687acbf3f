//! Inverse kinematics: the robust solver's success on seeded random targets, unreachable and
//! non-finite targets, the paper's solver, and determinism.

#![allow(clippy::needless_range_loop)]

mod common;

use contikin::nalgebra::Vector3;
use contikin::{Config, IkOptions, IkStatus, PaperOptions, Robot};

/// Checks an answer independently: FK of the returned q, and the bend limits.
fn assert_verified<const N: usize>(robot: &Robot<N>, target: &Vector3<f64>, q: &Config<N>) {
    let residual = (robot.tip_position(q) - target).norm();
    assert!(
        residual < 1e-6,
        "residual {residual} mm at target {target:?}"
    );
    robot.check_limits(q).expect("inside the bend limits");
    assert!(
        q.0.iter()
            .all(|b| (0.0..std::f64::consts::TAU).contains(&b.phi))
    );
}

#[test]
fn robust_solver_converges_on_2000_random_reachable_targets() {
    let robot = Robot::paper();
    let options = IkOptions::default();
    let mut restarts = 0;
    for (_, target) in common::reachable_targets(&robot, 2000, 7) {
        let r = robot.solve(&target, None, &options);
        assert_eq!(r.status, IkStatus::Converged, "target {target:?}: {r:?}");
        assert_verified(&robot, &target, &r.q);
        assert!((r.residual_mm - (robot.tip_position(&r.q) - target).norm()).abs() < 1e-9);
        restarts += r.restarts;
    }
    println!("restarts used over 2000 targets: {restarts}");
}

#[test]
fn robust_solver_works_in_the_torsion_free_convention_and_with_three_segments() {
    let robot = Robot::paper().with_convention(contikin::Convention::TorsionFree);
    for (_, target) in common::reachable_targets(&robot, 300, 11) {
        let r = robot.solve(&target, None, &IkOptions::default());
        assert!(r.converged(), "{r:?}");
        assert_verified(&robot, &target, &r.q);
    }
    let s = robot.segments()[0].clone();
    let three = Robot::new(
        [s.clone(), s.clone(), s],
        robot.convention(),
        robot.coupling(),
    )
    .unwrap();
    for (_, target) in common::reachable_targets(&three, 300, 12) {
        let r = three.solve(&target, None, &IkOptions::default());
        assert!(r.converged(), "{r:?}");
        assert_verified(&three, &target, &r.q);
    }
}

#[test]
fn the_papers_target_converges_inside_the_limits() {
    let robot = Robot::paper();
    let target = Vector3::new(100.0, -100.0, 230.0);
    let r = robot.solve(&target, None, &IkOptions::default());
    assert!(r.converged());
    assert_verified(&robot, &target, &r.q);
}

#[test]
fn unreachable_targets_are_reported_with_their_best_residual() {
    let robot = Robot::paper();
    let options = IkOptions::default();
    // about 24 mm outside the bend-limited workspace, and beyond the 310 mm reach.
    for (target, at_least) in [
        (Vector3::new(60.0, -40.0, 240.0), 10.0),
        (Vector3::new(0.0, 0.0, 400.0), 89.0),
        (Vector3::new(300.0, 200.0, 0.0), 50.0),
    ] {
        let r = robot.solve(&target, None, &options);
        assert_eq!(r.status, IkStatus::Unreachable, "{target:?}");
        assert!(r.residual_mm > at_least, "{target:?}: {}", r.residual_mm);
        assert!(r.q.is_finite());
        robot.check_limits(&r.q).unwrap();
        // The reported residual is the real distance of the returned configuration.
        assert!((r.residual_mm - (robot.tip_position(&r.q) - target).norm()).abs() < 1e-9);
    }
    // Straight up past the tip: the closest the robot gets is straight, 90 mm short.
    let r = robot.solve(&Vector3::new(0.0, 0.0, 400.0), None, &options);
    assert!((r.residual_mm - 90.0).abs() < 1e-6, "{}", r.residual_mm);
    assert_eq!(r.restarts, 0, "beyond reach needs no restarts");
}

#[test]
fn non_finite_inputs_return_at_once() {
    let robot = Robot::paper();
    for target in [
        Vector3::new(f64::NAN, 0.0, 200.0),
        Vector3::new(0.0, f64::INFINITY, 200.0),
    ] {
        let r = robot.solve(&target, None, &IkOptions::default());
        assert_eq!(r.status, IkStatus::NonFiniteInput);
        assert!(r.q.is_finite());
        assert_eq!(r.iterations, 0);
        let p = robot.solve_paper(&target, &Config::straight(), &PaperOptions::default());
        assert_eq!(p.status, IkStatus::NonFiniteInput);
    }
    let bad_start = Config::<2>([contikin::Bend::new(f64::NAN, 0.1); 2]);
    let r = robot.solve(
        &Vector3::new(0.0, 0.0, 300.0),
        Some(&bad_start),
        &IkOptions::default(),
    );
    assert_eq!(r.status, IkStatus::NonFiniteInput);
    assert!(r.q.is_finite());
}

#[test]
fn paper_solver_reproduces_the_paper_from_its_own_neighbourhood() {
    let robot = Robot::paper();
    let target = Vector3::new(100.0, -100.0, 230.0);
    let q_paper = Config::<2>::from_flat(&[5.8336, 0.3105, 5.7595, 1.4306]).unwrap();
    let r = robot.solve_paper(&target, &q_paper, &PaperOptions::default());
    assert_eq!(r.status, IkStatus::Converged);
    assert!(r.iterations <= 5, "{r:?}");
    assert_verified(&robot, &target, &r.q);
    // It lands next to the printed q (the printed values are rounded to 4 decimals).
    let mut flat = [0.0; 4];
    r.q.write_flat(&mut flat).unwrap();
    for (got, printed) in flat.iter().zip([5.8336, 0.3105, 5.7595, 1.4306]) {
        assert!((got - printed).abs() < 2e-3, "{flat:?}");
    }
}

#[test]
fn paper_solver_from_the_straight_robot_fails_where_the_robust_one_succeeds() {
    // at θ = 0 the (φ, θ) Jacobian loses rank; started straight, the paper's
    // method does not reach these targets. Measured, not patched.
    let robot = Robot::paper();
    let targets = common::reachable_targets(&robot, 200, 3);
    let paper_ok = targets
        .iter()
        .filter(|(_, t)| {
            robot
                .solve_paper(t, &Config::straight(), &PaperOptions::default())
                .converged()
        })
        .count();
    let robust_ok = targets
        .iter()
        .filter(|(_, t)| robot.solve(t, None, &IkOptions::default()).converged())
        .count();
    println!("from straight: paper {paper_ok}/200, robust {robust_ok}/200");
    assert_eq!(robust_ok, 200);
    assert!(paper_ok < 200);
}

#[test]
fn paper_solver_never_returns_non_finite_values() {
    let robot = Robot::paper();
    for (_, t) in common::reachable_targets(&robot, 200, 5) {
        let r = robot.solve_paper(&t, &Config::straight(), &PaperOptions::default());
        assert!(r.q.is_finite(), "{r:?}");
        if r.converged() {
            assert_verified(&robot, &t, &r.q);
        }
    }
}

#[test]
fn answers_are_deterministic_and_independent_of_threads() {
    let robot = Robot::paper();
    let options = IkOptions::default();
    let targets: Vec<_> = common::reachable_targets(&robot, 500, 9)
        .into_iter()
        .map(|(_, t)| t)
        .collect();
    let sequential: Vec<_> = targets
        .iter()
        .map(|t| robot.solve(t, None, &options))
        .collect();
    let one = robot.solve_batch(&targets, None, &options, Some(1));
    let two = robot.solve_batch(&targets, None, &options, Some(2));
    assert_eq!(sequential, one);
    assert_eq!(sequential, two);
}

mod round_trip {
    use contikin::{Bend, Config, Coupling, IkOptions, Robot};
    use proptest::prelude::*;

    fn bend() -> impl Strategy<Value = Bend> {
        (0.0..std::f64::consts::TAU, 0.0..std::f64::consts::FRAC_PI_2)
            .prop_map(|(p, t)| Bend::new(p, t))
    }

    proptest! {
        /// FK ∘ IK = identity on reachable targets, for either convention and coupling.
        #[test]
        fn fk_of_ik_is_the_target(b0 in bend(), b1 in bend(), tf in any::<bool>(), coupled in any::<bool>()) {
            let mut robot = Robot::paper();
            if tf { robot = robot.with_convention(contikin::Convention::TorsionFree); }
            if coupled { robot = robot.with_coupling(Coupling::PassThrough); }
            let target = robot.tip_position(&Config([b0, b1]));
            let r = robot.solve(&target, None, &IkOptions::default());
            prop_assert!(r.converged(), "{:?}", r);
            prop_assert!((robot.tip_position(&r.q) - target).norm() < 1e-6);
            prop_assert!(robot.check_limits(&r.q).is_ok());
        }
    }
}

/// The solvers as objects: options checked when built (a tolerance past the band, no
/// iterations), the same answers as the methods they wrap, and the trajectory walker from them.
#[test]
fn solver_objects_check_their_options_once_and_solve_as_the_methods_do() {
    use contikin::{IkSolver, PaperIk, RobustIk, Solver};
    let robot = Robot::paper();
    let target = Vector3::new(100.0, -100.0, 230.0);
    let robust = RobustIk::new(&robot, IkOptions::default()).unwrap();
    assert_eq!(
        robust.solve(&robot, &target, None),
        robot.solve(&target, None, &IkOptions::default())
    );
    let q0 = Config::<2>::from_flat(&[5.8, 0.3, 5.8, 1.4]).unwrap();
    let paper = PaperIk::new(&robot, PaperOptions::default()).unwrap();
    let by_object = paper.solve(&robot, &target, Some(&q0));
    assert!(by_object.converged());
    assert_eq!(
        by_object,
        robot.solve_paper(&target, &q0, &PaperOptions::default())
    );
    for (o, name) in [
        (
            IkOptions {
                tolerance_mm: 10.0,
                ..IkOptions::default()
            },
            "tolerance_mm",
        ),
        (
            IkOptions {
                max_iterations: 0,
                ..IkOptions::default()
            },
            "max_iterations",
        ),
        (
            IkOptions {
                damping: f64::NAN,
                ..IkOptions::default()
            },
            "damping",
        ),
    ] {
        let e = RobustIk::new(&robot, o).unwrap_err();
        assert!(e.to_string().starts_with(name), "{e}");
        let by_check = Solver::Robust(o).check(&robot).unwrap_err();
        assert_eq!(by_check.to_string(), e.to_string());
    }
    let e = PaperIk::new(
        &robot,
        PaperOptions {
            tolerance_mm: 0.0,
            ..PaperOptions::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().starts_with("tolerance_mm"), "{e}");
    // The walker from the object solves the path as the one built from its options.
    let line: Vec<_> = contikin::line(
        Vector3::new(201.0, 139.0, 104.0),
        Vector3::new(228.0, -68.0, 104.0),
        50,
    )
    .unwrap()
    .collect();
    let mut from_object = robust.trajectory(&robot, None);
    let mut from_options = contikin::TrajectorySolver::new(&robot, None, Solver::default());
    for p in &line {
        assert_eq!(from_object.step(p), from_options.step(p));
    }
}

/// A solver that is neither of the crate's: the walker takes it as it is, starting each
/// point from the last converged answer, and a failed point leaves the start where it was.
#[test]
fn the_walker_takes_any_solver_and_starts_each_point_from_the_last_good_answer() {
    use contikin::{IkSolver, TrajectorySolver};
    use std::cell::RefCell;
    /// The robust solver, recording the start it is given.
    struct Recording(RefCell<Vec<Config<2>>>);
    impl IkSolver<2> for Recording {
        fn solve(
            &self,
            robot: &Robot<2>,
            target: &Vector3<f64>,
            q0: Option<&Config<2>>,
        ) -> contikin::IkResult<2> {
            self.0
                .borrow_mut()
                .push(*q0.expect("the walker gives a start"));
            robot.solve(target, q0, &IkOptions::default())
        }
    }
    let robot = Robot::paper();
    let q0 = Config::<2>::from_flat(&[0.3, 0.1, 0.2, 0.4]).unwrap();
    let mut walker = TrajectorySolver::new(&robot, Some(&q0), Recording(RefCell::new(vec![])));
    let a = walker.step(&Vector3::new(100.0, -100.0, 230.0));
    let bad = walker.step(&Vector3::new(f64::NAN, 0.0, 0.0));
    let b = walker.step(&Vector3::new(110.0, -90.0, 230.0));
    let c = walker.step(&Vector3::new(0.0, 0.0, 900.0)); // past the reach
    let d = walker.step(&Vector3::new(120.0, -80.0, 230.0));
    assert!(a.converged() && b.converged() && d.converged());
    assert!(!bad.converged() && !c.converged());
    let Recording(starts) = walker.into_solver();
    assert_eq!(starts.into_inner(), vec![q0, a.q, a.q, b.q, b.q]);
}
