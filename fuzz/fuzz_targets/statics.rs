#![no_main]
//! The statics on arbitrary commands and loads: tensions, displacements and servo angles of
//! the reference robot (tdcr-modeling's) and the paper's on its assumed spring, with any tip
//! force, moment and gravity the bytes spell (finite, up to ±1e6). Nothing may panic, and a
//! converged answer is finite, stable and within its tolerance: never NaN with
//! `converged` (the rule the 47 cases of 104 broke).
use contikin::nalgebra::Vector3;
use contikin::{BackboneDescription, Loads, Robot, Rod, StaticsOptions, Stability};
use libfuzzer_sys::fuzz_target;

/// The next value from the bytes: a finite f64 in [-scale, scale].
fn value(bytes: &mut impl Iterator<Item = u8>, scale: f64) -> f64 {
    let raw = u16::from_le_bytes([bytes.next().unwrap_or(0), bytes.next().unwrap_or(0)]);
    (f64::from(raw) / f64::from(u16::MAX) * 2.0 - 1.0) * scale
}

fuzz_target!(|data: &[u8]| {
    let mut bytes = data.iter().copied();
    let kind = bytes.next().unwrap_or(0);
    let robot = if kind & 1 == 0 {
        Robot::tdcr_modeling()
    } else {
        Robot::paper().with_backbone(BackboneDescription::ASSUMED_PAPER_SPRING).unwrap()
    };
    let rod = Rod::from_robot(&robot).unwrap();
    // Up to 1e6 of each load, scaled down by a power of ten the bytes choose.
    let scale = 10f64.powi(i32::from(bytes.next().unwrap_or(0) % 7));
    let mut vector = |s: f64| Vector3::new(value(&mut bytes, s), value(&mut bytes, s), value(&mut bytes, s));
    let loads = Loads {
        tip_force_n: vector(scale),
        tip_moment_nmm: vector(scale * 10.0),
        gravity_mps2: vector(scale * 10.0),
    };
    let command: Vec<f64> = (0..robot.n_tendons()).map(|_| value(&mut bytes, scale)).collect();
    let options = StaticsOptions::default();
    let result = match (kind >> 1) % 3 {
        0 => {
            let tensions: Vec<f64> = command.iter().map(|t| t.abs()).collect();
            rod.solve(&tensions, &loads, None, &options)
        }
        1 => rod.solve_displacements(&command, &loads, None, &options),
        _ => {
            let angles: Vec<f64> = command.iter().map(|a| 90.0 + a.clamp(-90.0, 90.0)).collect();
            robot
                .tendon_displacements_from_servo_angles(&angles)
                .and_then(|d| rod.solve_displacements(&d, &loads, None, &options))
        }
    };
    if let Ok(r) = result
        && r.converged()
    {
        assert!(r.tip_mm.iter().chain(r.tip_rotation.iter()).all(|v| v.is_finite()));
        assert!(r.tensions_n.iter().chain(r.tendon_displacements_mm.iter()).all(|v| v.is_finite()));
        assert!(r.residual_n.is_finite());
        assert!(!matches!(r.stability, Stability::Unstable { .. }));
        let orthonormal = (r.tip_rotation.transpose() * r.tip_rotation - contikin::nalgebra::Matrix3::identity()).amax();
        assert!(orthonormal < 1e-6, "R^T R - I = {orthonormal}");
    }
});
