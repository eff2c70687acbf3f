//! The reliability rules: a "converged" answer is a right answer (rule 1), calibration never
//! hands back a confident wrong parameter (rule 2), and "reached" means the robot is there
//! (rule 3, in `tests/control.rs` and servo-link's closed-loop tests). Each test is a case
//! that was seen to fail, with the inputs that showed it.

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
        #![proptest_config(ProptestConfig::with_cases(48))]

        /// Random finite commands (up to ±60 mm) and loads (up to 20 N, 2000 N·mm, 200 m/s²)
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
