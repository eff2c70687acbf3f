//! The reliability rules: a "converged" answer is a right answer (rule 1), calibration never
//! hands back a confident wrong parameter (rule 2), and "reached" means the robot is there
//! (rule 3, in `tests/control.rs` and servo-link's closed-loop tests). Each test is a case
//! that was seen to fail, with the inputs that showed it.

mod common;

use contikin::nalgebra::Vector3;
use contikin::{
    Actuator, Backbone, BackboneDescription, Convention, Coupling, Loads, Robot, Rod, Segment,
    StaticsOptions, StaticsResult, StaticsStatus,
};
use proptest::prelude::*;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// True when every number a caller would use from `r` is finite.
fn finite(r: &StaticsResult) -> bool {
    r.tip_mm
        .iter()
        .chain(r.tip_rotation.iter())
        .chain(r.base_force_n.iter())
        .chain(r.base_moment_nmm.iter())
        .chain(r.tensions_n.iter())
        .chain(r.tendon_displacements_mm.iter())
        .all(|v| v.is_finite())
        && r.residual_n.is_finite()
}

/// Rule 1: converged implies finite, and a solve that is not converged says why.
fn assert_honest(r: &StaticsResult, case: &str) {
    if r.converged() {
        assert!(
            finite(r),
            "{case}: converged with non-finite numbers: {r:?}"
        );
    } else {
        assert_ne!(r.status, StaticsStatus::Converged);
    }
    if !finite(r) {
        assert_eq!(r.status, StaticsStatus::NonFinite, "{case}: {r:?}");
    }
}

mod rule1_converged_is_finite {
    use super::*;

    #[test]
    fn a_100_mm_pull_on_the_tdcr_robot_is_never_a_nan_converged() {
        let rod = Rod::tdcr_modeling();
        let r = rod
            .solve_displacements(
                &[100.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                &Loads::default(),
                None,
                &StaticsOptions::default(),
            )
            .unwrap();
        assert_honest(&r, "tdcr, 100 mm");
    }

    #[test]
    fn a_10_n_tip_force_under_displacement_control_is_never_a_nan_converged() {
        let rod = Rod::tdcr_modeling();
        let loads = Loads {
            tip_force_n: Vector3::new(10.0, 0.0, 0.0),
            ..Loads::default()
        };
        let r = rod
            .solve_displacements(&[0.0; 6], &loads, None, &StaticsOptions::default())
            .unwrap();
        assert_honest(&r, "tdcr, 10 N");
    }

    #[test]
    fn a_short_segment_pulled_far_past_its_bend_is_never_a_nan_converged() {
        let holes = [90.0 * DEG, 210.0 * DEG, 330.0 * DEG];
        let s = Segment::new(30.0, 8.0, std::f64::consts::PI, &holes, Actuator::paper()).unwrap();
        let robot = Robot::new([s], Convention::TorsionFree, Coupling::Uncoupled).unwrap();
        let rod = Rod::new(
            &robot,
            [Backbone {
                stiffness: contikin::Stiffness::round_rod(60e3, 0.3, 0.5).unwrap(),
                mass_g: 0.0,
            }],
        )
        .unwrap();
        let d = robot
            .tendon_displacements_from_servo_angles(&[160.0, 90.0, 90.0])
            .unwrap();
        let r = rod
            .solve_displacements(&d, &Loads::default(), None, &StaticsOptions::default())
            .unwrap();
        assert_honest(&r, "30 mm segment at 160 deg");
    }

    #[test]
    fn a_thousand_g_sideways_on_the_paper_spring_is_never_a_nan_converged() {
        let stiffness = BackboneDescription::ASSUMED_PAPER_SPRING
            .stiffness(0)
            .unwrap();
        let robot = Robot::paper();
        let rod = Rod::new(
            &robot,
            [Backbone {
                stiffness,
                mass_g: 20.0,
            }; 2],
        )
        .unwrap();
        let loads = Loads {
            gravity_mps2: Vector3::new(1000.0, 0.0, 0.0),
            ..Loads::default()
        };
        let d = robot
            .tendon_displacements_from_servo_angles(&[90.0; 6])
            .unwrap();
        let r = rod
            .solve_displacements(&d, &loads, None, &StaticsOptions::default())
            .unwrap();
        assert_honest(&r, "paper spring, 1000 m/s^2");
        let r = rod
            .solve(&[0.0; 6], &loads, None, &StaticsOptions::default())
            .unwrap();
        assert_honest(&r, "paper spring, 1000 m/s^2, by tension");
    }

    /// Found by the `statics` fuzz target: every tendon let out 0.45 mm on the tdcr robot
    /// under 1 N of compression (5× Euler's load), a side force and 10 N·mm on each axis. Every failed trial step of the outer iteration used to restart load
    /// continuation from the unloaded rod: 15 805 iterations (5.6 s). Trial steps are now
    /// Newton from their warm start only (a failure shortens the step): a bounded amount of
    /// work, the same honest verdict.
    #[test]
    fn a_buckled_slack_rod_is_judged_in_bounded_work() {
        let robot = Robot::tdcr_modeling();
        let rod = Rod::from_robot(&robot).unwrap();
        let loads = Loads {
            tip_force_n: Vector3::new(10824.0 / 65535.0 * 2.0 - 1.0, -1.0, -1.0),
            tip_moment_nmm: Vector3::new(-10.0, -10.0, -10.0),
            gravity_mps2: Vector3::new(-10.0, -10.0, -10.0),
        };
        let d = robot
            .tendon_displacements_from_servo_angles(&[89.0; 6])
            .unwrap();
        let r = rod
            .solve_displacements(&d, &loads, None, &StaticsOptions::default())
            .unwrap();
        assert_honest(&r, "slack and buckled");
        assert!(r.iterations < 1500, "{} iterations", r.iterations);
        assert!(
            !r.converged() || r.stability == contikin::Stability::Stable,
            "{r:?}"
        );
    }

    #[test]
    fn huge_finite_inputs_say_non_finite_or_converge_finite() {
        let rod = Rod::tdcr_modeling();
        let o = StaticsOptions::default();
        let r = rod
            .solve(&[1e6, 0.0, 0.0, 0.0, 0.0, 0.0], &Loads::default(), None, &o)
            .unwrap();
        assert_honest(&r, "1e6 N tension");
        let loads = Loads {
            tip_force_n: Vector3::new(1e6, 0.0, 0.0),
            ..Loads::default()
        };
        let r = rod.solve(&[0.0; 6], &loads, None, &o).unwrap();
        assert_honest(&r, "1e6 N tip force");
        let r = rod
            .solve_displacements(&[0.0; 6], &loads, None, &o)
            .unwrap();
        assert_honest(&r, "1e6 N tip force, displacement control");
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]

        /// 24 random finite commands (up to ±60 mm) and loads (up to 20 N, 2000 N·mm, 200 m/s²)
        /// on the tdcr robot: whatever the solver says, a converged answer is finite.
        #[test]
        fn no_nan_is_ever_converged(
            d in prop::collection::vec(-60.0..60.0f64, 6),
            force in prop::array::uniform3(-20.0..20.0f64),
            moment in prop::array::uniform3(-2000.0..2000.0f64),
            gravity in prop::array::uniform3(-200.0..200.0f64),
        ) {
            let rod = Rod::tdcr_modeling();
            let loads = Loads {
                tip_force_n: Vector3::from(force),
                tip_moment_nmm: Vector3::from(moment),
                gravity_mps2: Vector3::from(gravity),
            };
            let r = rod.solve_displacements(&d, &loads, None, &StaticsOptions::default()).unwrap();
            prop_assert!(!r.converged() || finite(&r), "{:?}", r);
            prop_assert!(finite(&r) || r.status == StaticsStatus::NonFinite, "{:?}", r);
        }
    }
}

mod rule1_rotations_stay_rotations {
    use super::*;
    use contikin::Stiffness;
    use contikin::nalgebra::{Matrix3, Rotation3};

    /// One 200 mm segment of the tdcr-modeling NiTi rod (E = 60 GPa, ν = 0.3, r = 0.5 mm),
    /// weightless, its tendons slack.
    fn rod() -> (Rod<1>, Stiffness) {
        let holes = [90.0 * DEG, 210.0 * DEG, 330.0 * DEG];
        let (_, rod, k) = common::niti_segment(200.0, 8.0, &holes, 0.0);
        (rod, k)
    }

    /// The closed form of a naturally straight rod of bending stiffness EI and torsional GJ
    /// under a tip moment M alone (no force, so no strain of the axis): the internal moment is
    /// M all along, R(s) = exp(s·[M/EI]×)·exp(s·c·[e3]×) with c = M_z (1/GJ − 1/EI), and the
    /// axis p(s) = ∫ exp(t·[M/EI]×)·e3 dt: a helix about M.
    fn helix(k: &Stiffness, moment: Vector3<f64>, length: f64) -> (Vector3<f64>, Matrix3<f64>) {
        let w = moment / k.bending_nmm2;
        let c = moment.z * (1.0 / k.torsional_nmm2 - 1.0 / k.bending_nmm2);
        let rotation = Rotation3::new(w * length) * Rotation3::new(Vector3::z() * c * length);
        let a = w.norm();
        let e3 = Vector3::z();
        let position = if a < 1e-12 {
            e3 * length
        } else {
            let n = w / a;
            let t = a * length;
            // ∫₀ᴸ exp(t ŵ) dt e3 by Rodrigues: L·e3 + (1 − cos)/a ·(n × e3) + (L − sin/a)·(n × (n × e3)).
            e3 * length
                + n.cross(&e3) * ((1.0 - t.cos()) / a)
                + n.cross(&n.cross(&e3)) * (length - t.sin() / a)
        };
        (position, *rotation.matrix())
    }

    /// Twisting tip moments: the tip rotation stays a rotation (det 8.5, entries of 3e17
    /// were returned converged) and the tip lies on the closed-form helix.
    #[test]
    fn a_twisted_rod_ends_on_the_closed_form_helix() {
        let (rod, k) = rod();
        for moment in [
            Vector3::new(5.0, 0.0, 500.0),
            Vector3::new(0.0, 0.0, 1000.0),
            Vector3::new(30.0, -20.0, 800.0),
            Vector3::new(200.0, 100.0, 0.0),
        ] {
            let loads = Loads {
                tip_moment_nmm: moment,
                ..Loads::default()
            };
            let r = rod
                .solve(&[0.0; 3], &loads, None, &StaticsOptions::default())
                .unwrap();
            assert!(r.converged(), "{moment}: {:?}", r.status);
            let (p, rotation) = helix(&k, moment, 200.0);
            let orthogonality =
                (r.tip_rotation.transpose() * r.tip_rotation - Matrix3::identity()).norm();
            assert!(
                orthogonality < 1e-9,
                "{moment}: RᵀR − I = {orthogonality:e}"
            );
            assert!((r.tip_rotation.determinant() - 1.0).abs() < 1e-9);
            assert!(
                (r.tip_mm - p).norm() < 1e-3,
                "{moment}: tip {} vs the helix's {p}",
                r.tip_mm
            );
            // Up to 88 rad of twist (1000 N·mm, 14 turns): its phase within 3e-6 rad per rad.
            assert!(
                (r.tip_rotation - rotation).norm() < 1e-3,
                "{moment}: rotation off by {}",
                (r.tip_rotation - rotation).norm()
            );
        }
    }
}

mod rule1_inverse_statics_converges_where_reachable {
    use super::*;
    use contikin::{Config, InverseStatics, InverseStaticsOptions, RobotDescription};

    /// Hidden targets: the tips forward statics gives for random commands under gravity
    /// (the paper's robot on the demo's spring, its 37.6 g segments), solved back by inverse
    /// statics asked for 1e-6 mm. Every one converges there (the issue saw one stop at
    /// 0.011 mm after 60 iterations, others just under 1e-3 mm), and tightening 1e-3 → 1e-6
    /// costs a few iterations, not dozens: the convergence is superlinear.
    #[test]
    fn hidden_targets_under_gravity_are_solved_to_a_micrometre_in_few_iterations() {
        let robot = Robot::paper()
            .with_backbone(BackboneDescription::ASSUMED_PAPER_SPRING)
            .unwrap()
            .with_coupling(Coupling::PassThrough);
        let rod = Rod::from_robot(&robot).unwrap();
        let loads = Loads {
            gravity_mps2: Vector3::new(0.0, 0.0, -9.81),
            ..Loads::default()
        };
        let solver = |tolerance_mm| {
            let o = InverseStaticsOptions {
                tolerance_mm,
                ..InverseStaticsOptions::default()
            };
            InverseStatics::new(&robot, o).unwrap()
        };
        let (coarse, fine) = (solver(1e-3), solver(1e-6));
        let mut noise = common::Noise(31);
        let mut extra = Vec::new();
        for k in 0..8 {
            let q: Vec<f64> = (0..2)
                .flat_map(|_| [noise.uniform() * 6.0 - 3.0, 0.1 + 1.1 * noise.uniform()])
                .collect();
            let d = robot.tendon_displacements_mm(&Config::<2>::from_flat(&q).unwrap());
            let hidden = rod
                .solve_displacements(&d, &loads, None, &StaticsOptions::default())
                .unwrap();
            assert!(hidden.converged(), "{k}: {:?}", hidden.status);
            let a = coarse.solve_target(&hidden.tip_mm, &loads, None).unwrap();
            let b = fine.solve_target(&hidden.tip_mm, &loads, None).unwrap();
            assert!(
                a.converged && a.residual_mm <= 1e-3,
                "{k}: {} mm",
                a.residual_mm
            );
            assert!(
                b.converged && b.residual_mm <= 1e-6,
                "{k}: {} mm after {} iterations",
                b.residual_mm,
                b.iterations
            );
            // The answer's tip, checked by an independent forward solve of its commands.
            let check = rod
                .solve_displacements(
                    &b.tendon_displacements_mm,
                    &loads,
                    None,
                    &StaticsOptions::default(),
                )
                .unwrap();
            assert!((check.tip_mm - hidden.tip_mm).norm() < 1e-5, "{k}");
            extra.push(b.iterations as i64 - a.iterations as i64);
        }
        assert!(
            extra.iter().all(|&e| e <= 4),
            "iterations added for 1e-3 → 1e-6: {extra:?}"
        );
    }

    /// The tdcr robot with 20 g segments under gravity (a thin NiTi rod that sags far), 40
    /// targets forward statics put its tip on. From the CC start, 10 did not converge (6 of
    /// them inside the CC workspace, stalled up to 99.6 mm off): with load continuation for a
    /// cold solve that fails, every target inside the CC workspace converges to 1e-6 mm. Of
    /// the 4 that the sag puts past the CC workspace (CC misses them by 0.4–1.9 mm), inverse
    /// statics had refused all as unreachable; now it solves them from CC's nearest answer
    /// where it can (1 of 4) and says honestly where it cannot (never converged far off).
    #[test]
    fn reachable_targets_under_gravity_converge() {
        let mut d = RobotDescription::from(Robot::tdcr_modeling());
        for s in d.segments.iter_mut() {
            s.mass_g = 20.0;
        }
        let robot: Robot<2> = Robot::try_from(d).unwrap();
        let rod = Rod::from_robot(&robot).unwrap();
        let loads = Loads {
            gravity_mps2: Vector3::new(0.0, 0.0, -9.81),
            ..Loads::default()
        };
        let inverse = InverseStatics::new(
            &robot,
            InverseStaticsOptions {
                tolerance_mm: 1e-6,
                ..InverseStaticsOptions::default()
            },
        )
        .unwrap();
        let cc = robot.clone().with_coupling(Coupling::PassThrough);
        let mut noise = common::Noise(5);
        let (mut past, mut past_solved) = (0, 0);
        for k in 0..40 {
            let q: Vec<f64> = (0..2)
                .flat_map(|_| [noise.uniform() * 6.0 - 3.0, 0.05 + 1.95 * noise.uniform()])
                .collect();
            let c = Config::<2>::from_flat(&q).unwrap();
            let hidden = rod
                .solve_displacements(
                    &robot.tendon_displacements_mm(&c),
                    &loads,
                    None,
                    &StaticsOptions::default(),
                )
                .unwrap();
            if !hidden.converged() {
                continue;
            }
            let inside = cc
                .solve(&hidden.tip_mm, None, &contikin::IkOptions::default())
                .converged();
            let r = inverse.solve_target(&hidden.tip_mm, &loads, None).unwrap();
            assert!(!r.converged || r.residual_mm <= 1e-6, "{k}: {r:?}");
            if inside {
                assert!(r.converged, "{k}: {:?} {} mm", r.status, r.residual_mm);
            } else {
                past += 1;
                past_solved += usize::from(r.converged);
            }
        }
        assert!(
            past >= 3 && past_solved >= 1,
            "{past_solved} of {past} past the CC workspace solved"
        );
    }
}
