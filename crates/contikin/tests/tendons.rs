//! Tendon and servo maps: against eqs. (6)–(8) written in the test, and round trips.

#![allow(clippy::needless_range_loop)]

use contikin::{Bend, Config, Convention, Coupling, Error, Robot};
use proptest::prelude::*;

fn bend() -> impl Strategy<Value = Bend> {
    (0.0..std::f64::consts::TAU, 0.0..std::f64::consts::FRAC_PI_2)
        .prop_map(|(p, t)| Bend::new(p, t))
}

fn coupling() -> impl Strategy<Value = Coupling> {
    prop_oneof![Just(Coupling::Uncoupled), Just(Coupling::PassThrough)]
}

/// Eqs. (6)–(7) per tendon: l − lᵢ = d·θ·cos(ψᵢ − φ), φ the segment's torsion-free direction;
/// with pass-through, also charged d·θⱼ·cos(ψᵢ − φⱼ) for every segment j before it.
fn eq6(q_paper: &Config<2>, coupling: Coupling) -> Vec<f64> {
    let psi = [90.0_f64, 210.0, 330.0].map(f64::to_radians);
    let (p1, t1) = (q_paper.0[0].phi, q_paper.0[0].theta);
    let (p2, t2) = (q_paper.0[0].phi + q_paper.0[1].phi, q_paper.0[1].theta);
    let mut out = Vec::new();
    for s in psi {
        out.push(22.0 * t1 * (s - p1).cos());
    }
    for s in psi {
        let own = 22.0 * t2 * (s - p2).cos();
        let through = 22.0 * t1 * (s - p1).cos();
        out.push(
            own + if coupling == Coupling::PassThrough {
                through
            } else {
                0.0
            },
        );
    }
    out
}

proptest! {
    #[test]
    fn displacements_match_eq6(b0 in bend(), b1 in bend(), c in coupling()) {
        let robot = Robot::paper().with_coupling(c);
        let q = Config([b0, b1]);
        let ours = robot.tendon_displacements_mm(&q);
        for (a, b) in ours.iter().zip(eq6(&q, c)) {
            prop_assert!((a - b).abs() < 1e-10);
        }
    }

    #[test]
    fn servo_angles_match_eq8(b0 in bend(), b1 in bend()) {
        let robot = Robot::paper();
        let q = Config([b0, b1]);
        let gamma = robot.servo_angles_unchecked_deg(&q);
        for (g, dl) in gamma.iter().zip(eq6(&q, Coupling::Uncoupled)) {
            prop_assert!((g - (90.0 + (dl / 25.5).to_degrees())).abs() < 1e-9);
        }
    }

    #[test]
    fn tendon_and_servo_maps_round_trip(b0 in bend(), b1 in bend(), c in coupling(), tf in any::<bool>()) {
        let convention = if tf { Convention::TorsionFree } else { Convention::Paper };
        let robot = Robot::paper().with_coupling(c).with_convention(convention);
        let q = Config([b0, b1]);
        let fit = robot.config_from_tendon_displacements(&robot.tendon_displacements_mm(&q)).unwrap();
        prop_assert!(fit.residual_mm < 1e-10);
        // Same shape: same bending vectors (φ of a straight segment is arbitrary).
        let (a, b) = (q.to_bending_vectors(convention), fit.config.to_bending_vectors(convention));
        for (x, y) in a.iter().zip(&b) { prop_assert!((x - y).norm() < 1e-10); }
        let angles = robot.servo_angles_unchecked_deg(&q);
        match robot.check_servo_angles(&angles) {
            Ok(()) => {
                let via_servo = robot.config_from_servo_angles(&angles).unwrap();
                let c2 = via_servo.config.to_bending_vectors(convention);
                for (x, y) in a.iter().zip(&c2) { prop_assert!((x - y).norm() < 1e-10); }
            }
            // Pass-through coupling can ask for angles no servo turns to: refused, not fitted.
            Err(e) => prop_assert_eq!(robot.config_from_servo_angles(&angles), Err(e)),
        }
    }

    #[test]
    fn closed_form_single_segment_inverse_round_trips(phi in 0.0..6.2f64, theta in 1e-9..3.1f64) {
        let one = Robot::new([Robot::paper().segments()[0].clone()], Convention::Paper, Coupling::Uncoupled).unwrap();
        let tip = one.tip_position(&Config([Bend::new(phi, theta)]));
        let bend = one.segments()[0].closed_form_inverse(tip, 1e-9).unwrap();
        prop_assert!((bend.theta - theta).abs() < 1e-7);
        prop_assert!((Bend::new(phi, theta).to_vector() - bend.to_vector()).norm() < 1e-7);
    }
}

#[test]
fn inconsistent_tendons_give_a_residual() {
    let robot = Robot::paper();
    // Three symmetric holes: an inextensible CC segment keeps Σ Δl = 0; all shortened by 1 mm
    // cannot happen, and the misfit is the whole 1 mm.
    let fit = robot
        .config_from_tendon_displacements(&[1.0, 1.0, 1.0, 0.0, 0.0, 0.0])
        .unwrap();
    assert!((fit.residual_mm - 1.0).abs() < 1e-12);
    assert!(fit.config.0[0].theta.abs() < 1e-12);
}

#[test]
fn out_of_range_servo_angles_are_reported_not_clamped() {
    let robot = Robot::paper();
    // θ = π/2 towards the 90° hole: Δl = 22·π/2 mm, γ = 90 + 77.6° — inside; the 210° tendon
    // gets 90 − 38.8°. With a 10 mm pulley γ would leave [0, 180].
    let q = Config([
        Bend::new(std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2),
        Bend::default(),
    ]);
    assert!(robot.servo_angles_deg(&q).is_ok());
    let mut segment = robot.segments()[0].clone();
    for t in &mut segment.tendons {
        t.actuator.pulley_radius_mm = 10.0;
    }
    let small = Robot::new(
        [segment.clone(), segment],
        Convention::Paper,
        Coupling::Uncoupled,
    )
    .unwrap();
    let err = small.servo_angles_deg(&q).unwrap_err();
    let expected = 90.0 + (22.0 * std::f64::consts::FRAC_PI_2 / 10.0).to_degrees();
    match err {
        Error::ServoOutOfRange {
            tendon: 0,
            angle_deg,
            min_deg: 0.0,
            max_deg: 180.0,
        } => {
            assert!((angle_deg - expected).abs() < 1e-9)
        }
        other => panic!("{other:?}"),
    }
    assert!(err.to_string().contains("tendon 0"));
}

#[test]
fn wrong_inputs_to_the_inverse_maps_are_errors() {
    let robot = Robot::paper();
    assert_eq!(
        robot
            .config_from_tendon_displacements(&[0.0; 5])
            .unwrap_err(),
        Error::WrongLength {
            what: "tendon displacements",
            expected: 6,
            found: 5
        }
    );
    assert_eq!(
        robot
            .config_from_servo_angles(&[90.0, 90.0, f64::NAN, 90.0, 90.0, 90.0])
            .unwrap_err(),
        Error::NonFiniteInput {
            what: "servo angles",
            index: 2
        }
    );
}
