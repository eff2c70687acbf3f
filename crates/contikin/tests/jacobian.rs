//! The analytic Jacobians against central finite differences (proptest), including θ in
//! [0, 1e-6] where the (φ, θ) form loses rank and the bending-vector form must not.

#![allow(clippy::needless_range_loop)]

use contikin::nalgebra::{Vector2, Vector3};
use contikin::{Bend, Config, Convention, Robot};
use proptest::prelude::*;

const H: f64 = 1e-6;

fn bend(max_theta: f64) -> impl Strategy<Value = Bend> {
    (0.0..std::f64::consts::TAU, 0.0..max_theta).prop_map(|(p, t)| Bend::new(p, t))
}

/// θ anywhere in the limits, or tiny.
fn any_bend() -> impl Strategy<Value = Bend> {
    prop_oneof![bend(std::f64::consts::FRAC_PI_2), bend(1e-6), bend(0.6)]
}

fn close(a: &Vector3<f64>, b: &Vector3<f64>, tol: f64) -> bool {
    (a - b).norm() <= tol * (1.0 + a.norm())
}

proptest! {
    #[test]
    fn phi_theta_jacobian_matches_finite_differences(
        b0 in any_bend(), b1 in any_bend(), torsion_free in any::<bool>()
    ) {
        let convention = if torsion_free { Convention::TorsionFree } else { Convention::Paper };
        let robot = Robot::paper().with_convention(convention);
        let q = Config([b0, b1]);
        let j = robot.jacobian(&q);
        let mut flat = [0.0; 4];
        q.write_flat(&mut flat).unwrap();
        for col in 0..4 {
            let (mut plus, mut minus) = (flat, flat);
            plus[col] += H;
            minus[col] -= H;
            let fd = (robot.tip_position(&Config::from_flat(&plus).unwrap())
                - robot.tip_position(&Config::from_flat(&minus).unwrap())) / (2.0 * H);
            let analytic = Vector3::new(j.get(0, col), j.get(1, col), j.get(2, col));
            prop_assert!(close(&analytic, &fd, 1e-6), "col {col}: {analytic:?} vs {fd:?}");
        }
    }

    #[test]
    fn bending_vector_jacobian_matches_finite_differences(
        b0 in any_bend(), b1 in any_bend(), b2 in any_bend()
    ) {
        let s = Robot::paper().segments()[0].clone();
        let robot = Robot::new([s.clone(), s.clone(), s], Convention::TorsionFree, Default::default()).unwrap();
        let u = [b0.to_vector(), b1.to_vector(), b2.to_vector()];
        let j = robot.jacobian_u(&u);
        for seg in 0..3 {
            for k in 0..2 {
                let mut plus = u;
                let mut minus = u;
                let e = if k == 0 { Vector2::new(H, 0.0) } else { Vector2::new(0.0, H) };
                plus[seg] += e;
                minus[seg] -= e;
                let fd = (robot.tip_position_u(&plus) - robot.tip_position_u(&minus)) / (2.0 * H);
                let analytic = j.0[seg].column(k).into_owned();
                prop_assert!(close(&analytic, &fd, 1e-6), "seg {seg} k {k}: {analytic:?} vs {fd:?}");
            }
        }
    }

    #[test]
    fn one_pass_tip_equals_plain_fk(b0 in any_bend(), b1 in any_bend()) {
        let robot = Robot::paper().with_convention(Convention::TorsionFree);
        let u = [b0.to_vector(), b1.to_vector()];
        let (tip, _) = robot.tip_position_and_jacobian_u(&u);
        prop_assert!((tip - robot.tip_position_u(&u)).norm() < 1e-12);
    }
}

#[test]
fn bending_vector_jacobian_at_the_straight_pose_is_the_closed_form() {
    // Straight: bending segment 1 by u swings its own tip by L/2 per rad and the whole of
    // segment 2 (L long) rigidly; segment 2 moves its tip by L/2 per rad. No z motion.
    let robot = Robot::paper();
    let j = robot.jacobian_u(&[Vector2::zeros(); 2]);
    let (l1, l2) = (155.0, 155.0);
    let expected = [[l1 / 2.0 + l2, 0.0, 0.0], [0.0, l1 / 2.0 + l2, 0.0]];
    for k in 0..2 {
        let col = j.0[0].column(k);
        for r in 0..3 {
            assert!((col[r] - expected[k][r]).abs() < 1e-12);
        }
        assert!((j.0[1][(k, k)] - l2 / 2.0).abs() < 1e-12);
    }
}
