//! The paper's twisting chain and the torsion-free chain describe the same tips (docs/paper.md).

#![allow(clippy::needless_range_loop)]

use contikin::nalgebra::{Rotation3, Vector3};
use contikin::{Bend, Config, Convention, Robot};
use proptest::prelude::*;

fn bend() -> impl Strategy<Value = Bend> {
    (-10.0..10.0f64, 0.0..std::f64::consts::FRAC_PI_2).prop_map(|(p, t)| Bend::new(p, t))
}

proptest! {
    #[test]
    fn tips_agree_under_the_phi_conversion(b0 in bend(), b1 in bend()) {
        let paper = Robot::paper();
        let tf = Robot::paper().with_convention(Convention::TorsionFree);
        let q = Config([b0, b1]);
        let q_tf = q.to_torsion_free(Convention::Paper);
        let turns = (q_tf.0[1].phi - (b0.phi + b1.phi)) / std::f64::consts::TAU;
        prop_assert!((turns - turns.round()).abs() < 1e-12, "phi2 = phi1 + phi2 (mod 2 pi)");
        prop_assert!((paper.tip_position(&q) - tf.tip_position(&q_tf)).norm() < 1e-9);
        // Frames differ by the twist Rz(φ1 + φ2) about the tip axis.
        let twist = Rotation3::from_axis_angle(&Vector3::z_axis(), b0.phi + b1.phi);
        let lhs = paper.tip_pose(&q).rotation;
        let rhs = tf.tip_pose(&q_tf).rotation * twist;
        prop_assert!((lhs.matrix() - rhs.matrix()).norm() < 1e-9);
        // Round trip of the conversion (φ wrapped).
        let back = q_tf.from_torsion_free(Convention::Paper);
        prop_assert!((paper.tip_position(&back) - paper.tip_position(&q)).norm() < 1e-9);
    }

    #[test]
    fn fk_is_continuous_across_the_series_branch(phi in 0.0..6.3f64, t2 in 0.0..1.5f64) {
        // The series switch is at θ = 0.5 rad; neighbours 1e-9 rad apart must agree to ~1e-7 mm.
        let robot = Robot::paper();
        let below = Config([Bend::new(phi, 0.5 - 1e-9), Bend::new(1.0, t2)]);
        let above = Config([Bend::new(phi, 0.5 + 1e-9), Bend::new(1.0, t2)]);
        prop_assert!((robot.tip_position(&below) - robot.tip_position(&above)).norm() < 1e-6);
        let jb = robot.jacobian(&below);
        let ja = robot.jacobian(&above);
        for c in 0..4 { for r in 0..3 { prop_assert!((jb.get(r, c) - ja.get(r, c)).abs() < 1e-5); } }
    }

    #[test]
    fn fk_matches_eq3_with_r_equal_l_over_theta(phi in 0.0..6.3f64, theta in 1e-4..3.1f64) {
        // One segment against eq. (3) as printed.
        let robot = Robot::new([Robot::paper().segments()[0].clone()], Convention::Paper, Default::default()).unwrap();
        let r = 155.0 / theta;
        let eq3 = Vector3::new(r * phi.cos() * (1.0 - theta.cos()), r * phi.sin() * (1.0 - theta.cos()), r * theta.sin());
        let ours = robot.tip_position(&Config([Bend::new(phi, theta)]));
        prop_assert!((ours - eq3).norm() < 1e-8 * (1.0 + 1.0 / theta));
    }
}

#[test]
fn straight_robot_is_exactly_straight() {
    let robot = Robot::paper();
    let frames = robot.segment_frames(&Config::straight());
    assert_eq!(frames[0].translation.vector, Vector3::new(0.0, 0.0, 155.0));
    assert_eq!(frames[1].translation.vector, Vector3::new(0.0, 0.0, 310.0));
    let tiny = Config([Bend::new(0.4, 1e-300), Bend::new(0.0, 0.0)]);
    assert!(robot.tip_position(&tiny).iter().all(|v| v.is_finite()));
}

#[test]
fn backbone_ends_at_the_segment_frames_and_lies_on_the_arcs() {
    let robot = Robot::paper();
    let q = Config::<2>::from_flat(&[5.8336, 0.3105, 5.7595, 1.4306]).unwrap();
    let points: Vec<_> = robot.backbone(&q, 20).collect();
    let frames = robot.segment_frames(&q);
    assert_eq!(points.len(), 41);
    assert!((points[20] - frames[0].translation.vector).norm() < 1e-9);
    assert!((points[40] - frames[1].translation.vector).norm() < 1e-9);
    // Constant curvature: consecutive chords within a segment have equal length.
    let chord = |i: usize| (points[i + 1] - points[i]).norm();
    for i in 0..19 {
        assert!((chord(i) - chord(0)).abs() < 1e-9);
        assert!((chord(20 + i) - chord(20)).abs() < 1e-9);
    }
}

#[test]
fn disk_frames_end_at_the_torsion_free_segment_frames() {
    let paper = Robot::paper();
    let tf = Robot::paper().with_convention(Convention::TorsionFree);
    let q = Config::<2>::from_flat(&[5.8336, 0.3105, 5.7595, 1.4306]).unwrap();
    let q_tf = q.to_torsion_free(Convention::Paper);
    let disks: Vec<_> = paper.disk_frames(&q, 5).collect();
    let ends = tf.segment_frames(&q_tf);
    assert_eq!(disks.len(), 11);
    for (disk, end) in [(&disks[5], &ends[0]), (&disks[10], &ends[1])] {
        assert!((disk.to_homogeneous() - end.to_homogeneous()).norm() < 1e-9);
    }
    // Each disk's normal is the backbone tangent: perpendicular to no chord, but the chord
    // between neighbouring disk centres bisects their normals (constant curvature).
    for w in disks[..6].windows(2) {
        let chord = (w[1].translation.vector - w[0].translation.vector).normalize();
        let n0 = w[0].rotation * Vector3::z();
        let n1 = w[1].rotation * Vector3::z();
        assert!((chord.dot(&n0) - chord.dot(&n1)).abs() < 1e-12);
    }
}
