//! Calibration against synthetic data from a perturbed robot, with the perturbations known.

mod common;

use common::{Noise, tdcr_with_friction};
use contikin::nalgebra::{Rotation3, Vector3};
use contikin::{CalibrationOptions, Group, Loss, Robot, RobotDescription, calibrate};
use proptest::prelude::*;

/// The paper's robot with its pulleys 4 % larger, servo offsets of a few degrees (summing to
/// zero per segment: a common offset of a segment's three servos moves its tendons alike,
/// which the constant-curvature model cannot see) and both lengths off by millimetres.
fn perturbed() -> (Robot<2>, [f64; 6]) {
    let offsets = [2.0, -3.0, 1.0, -1.5, 2.5, -1.0];
    let mut d = RobotDescription::from(Robot::paper()).with_actuator_errors(1.04, &offsets);
    d.segments[0].length_mm += 2.0;
    d.segments[1].length_mm -= 1.5;
    (Robot::try_from(d).unwrap(), offsets)
}

/// `count` samples of servo angles within 30° of neutral and the tips `truth` puts through
/// the base pose (rotation vector, translation), with Gaussian noise of `sigma` mm per axis.
fn samples(
    truth: &Robot<2>,
    count: usize,
    pose: (Vector3<f64>, Vector3<f64>),
    sigma: f64,
    noise: &mut Noise,
) -> (Vec<f64>, Vec<Vector3<f64>>) {
    let rotation = Rotation3::new(pose.0);
    let mut angles = Vec::new();
    let mut tips = Vec::new();
    for _ in 0..count {
        let row: Vec<f64> = (0..6).map(|_| 60.0 + 60.0 * noise.uniform()).collect();
        let q = truth.config_from_servo_angles(&row).unwrap().config;
        let tip = rotation * truth.tip_position(&q) + pose.1;
        let measured =
            tip + Vector3::new(noise.gaussian(), noise.gaussian(), noise.gaussian()) * sigma;
        angles.extend(row);
        tips.push(measured);
    }
    (angles, tips)
}

/// Every fitted parameter within 3 of its reported deviations of `truth`, and the held-out
/// RMS error within 20 % of the noise's (σ√3 for σ per axis).
fn assert_recovered<const N: usize>(fit: &contikin::Calibration<N>, truth: &[f64], sigma: f64) {
    assert_eq!(fit.parameters.len(), truth.len());
    for (p, truth) in fit.parameters.iter().zip(truth) {
        assert!(
            (p.value - truth).abs() <= 3.0 * p.std,
            "{}: {} vs the truth {truth}, σ {}",
            p.name(),
            p.value,
            p.std
        );
    }
    let noise_rms = sigma * 3f64.sqrt();
    let held = fit.holdout_rms_mm.unwrap();
    assert!(
        (held - noise_rms).abs() < 0.2 * noise_rms,
        "held-out RMS {held} mm against the noise's {noise_rms}"
    );
}

/// 500 samples, σ = 0.1 mm, 5 gross outliers (20 mm), a base pose, 20 % held out: every
/// fitted parameter lands within 3 of its reported standard deviations of the truth, the
/// held-out error falls to the noise (within 20 % of σ√3, the RMS of 3-D noise), the outliers
/// are the ones flagged, and the common offset of each segment's servos (which the model
/// cannot see) is named.
#[test]
fn a_perturbed_robot_is_recovered_within_three_reported_deviations() {
    let (truth, offsets) = perturbed();
    let sigma = 0.1;
    let pose = (
        Vector3::new(0.02, -0.03, 0.05),
        Vector3::new(5.0, -3.0, 10.0),
    );
    let mut noise = Noise(0x9e37_79b9_7f4a_7c15);
    let (angles, mut tips) = samples(&truth, 500, pose, sigma, &mut noise);
    let gross = [17, 123, 250, 333, 480];
    for &g in &gross {
        tips[g] += Vector3::new(20.0, -20.0, 10.0);
    }
    let options = CalibrationOptions {
        groups: vec![
            Group::ServoOffsetDeg,
            Group::PulleyRadiusMm,
            Group::LengthMm,
            Group::BasePose,
        ],
        loss: Loss::SoftL1,
        loss_scale_mm: 0.3,
        holdout: 0.2,
        ..CalibrationOptions::default()
    };
    let fit = calibrate(&Robot::paper(), &angles, &tips, &options).unwrap();
    let rotation = pose.0;
    let mut expected = Vec::new();
    expected.extend(offsets);
    expected.push(25.5 * 1.04);
    expected.extend([157.0, 153.5]);
    expected.extend([
        rotation.x, rotation.y, rotation.z, pose.1.x, pose.1.y, pose.1.z,
    ]);
    assert_recovered(&fit, &expected, sigma);
    assert!(fit.parameters.iter().all(|p| p.std < 0.5));
    assert!(fit.rms_mm_before > 5.0, "{}", fit.rms_mm_before);
    let mut flagged = fit.outliers.clone();
    flagged.sort_unstable();
    assert_eq!(flagged, gross);
    assert_eq!(fit.warnings.len(), 2, "{:?}", fit.warnings);
    assert!(
        fit.warnings
            .iter()
            .any(|w| w
                .starts_with("servo_offset_deg[0], servo_offset_deg[1], servo_offset_deg[2] move")),
        "{:?}",
        fit.warnings
    );
    // The calibrated robot file reproduces the truth's tips through the fitted pose.
    let q = fit
        .robot
        .config_from_servo_angles(&[100.0, 80.0, 95.0, 70.0, 110.0, 90.0])
        .unwrap();
    let t = truth
        .config_from_servo_angles(&[100.0, 80.0, 95.0, 70.0, 110.0, 90.0])
        .unwrap();
    let moved = (fit.base_pose * fit.robot.tip_position(&q.config).push(1.0)).xyz();
    let real = Rotation3::new(pose.0) * truth.tip_position(&t.config) + pose.1;
    assert!((moved - real).norm() < 0.1, "{moved} vs {real}");
}

/// A servo that never moved from neutral leaves its own pulley radius invisible: reported as
/// not determined, with an infinite deviation, not a confident value.
#[test]
fn a_pulley_whose_servo_never_moved_is_reported_unidentifiable() {
    let (truth, _) = perturbed();
    let mut noise = Noise(7);
    let (mut angles, _) = samples(
        &truth,
        60,
        (Vector3::zeros(), Vector3::zeros()),
        0.0,
        &mut noise,
    );
    for row in angles.chunks_mut(6) {
        row[2] = 90.0;
    }
    let tips: Vec<Vector3<f64>> = angles
        .chunks(6)
        .map(|row| truth.tip_position(&truth.config_from_servo_angles(row).unwrap().config))
        .collect();
    let options = CalibrationOptions {
        groups: vec![Group::PulleyRadiusMmPerTendon],
        ..CalibrationOptions::default()
    };
    let fit = calibrate(&Robot::paper(), &angles, &tips, &options).unwrap();
    let blind = &fit.parameters[2];
    assert!(blind.std.is_infinite() && blind.value == 25.5, "{blind:?}");
    assert!(
        fit.warnings
            .iter()
            .any(|w| w.starts_with("pulley_radius_mm/tendon[2] has no effect")),
        "{:?}",
        fit.warnings
    );
    assert!(
        fit.parameters
            .iter()
            .enumerate()
            .all(|(i, p)| i == 2 || p.std.is_finite())
    );
}

#[test]
fn too_few_samples_bad_rows_and_bad_options_are_errors_or_counted() {
    let robot = Robot::paper();
    let options = CalibrationOptions {
        groups: vec![Group::ServoOffsetDeg, Group::BasePose],
        ..CalibrationOptions::default()
    };
    let angles = vec![90.0; 6 * 3];
    let tips = vec![Vector3::new(0.0, 0.0, 310.0); 3];
    let e = calibrate(&robot, &angles, &tips, &options).unwrap_err();
    assert_eq!(
        e.to_string(),
        "calibrating 12 parameters needs at least 6 distinct samples (different servo angles, finite, not held out), got 1"
    );
    let e = calibrate(&robot, &angles[..12], &tips, &options).unwrap_err();
    assert!(e.to_string().contains("expected 18"), "{e}");
    // A sample's angle beyond its servo's range names the row, the tendon and the angle.
    let mut beyond: Vec<f64> = (0..10)
        .flat_map(|k| (0..6).map(move |i| 80.0 + f64::from(k) + 2.0 * f64::from(i)))
        .collect();
    beyond[3 * 6 + 2] = 181.0;
    let tips_10 = vec![Vector3::new(0.0, 0.0, 310.0); 10];
    let e = calibrate(&robot, &beyond, &tips_10, &CalibrationOptions::default()).unwrap_err();
    assert_eq!(
        e.to_string(),
        "calibration: sample row 3 (0 = first data row): tendon 2's servo angle 181 deg is outside [0, 180] deg"
    );
    let twice = CalibrationOptions {
        groups: vec![Group::LengthMm, Group::LengthMm],
        ..CalibrationOptions::default()
    };
    let e = calibrate(&robot, &angles, &tips, &twice).unwrap_err();
    assert!(
        e.to_string()
            .contains("a parameter group is asked for twice"),
        "{e}"
    );
    let e = "servo_ofset_deg".parse::<Group>().unwrap_err();
    assert!(e.to_string().contains("expected 'length_mm'"), "{e}");
    assert_eq!(
        "pulley_radius_mm/tendon".parse::<Group>().unwrap(),
        Group::PulleyRadiusMmPerTendon
    );
    // A row with a NaN is skipped and counted.
    let (truth, _) = perturbed();
    let mut noise = Noise(11);
    let (mut angles, mut tips) = samples(
        &truth,
        30,
        (Vector3::zeros(), Vector3::zeros()),
        0.0,
        &mut noise,
    );
    angles[6 * 4 + 1] = f64::NAN;
    tips[9].y = f64::NAN;
    let pulley = CalibrationOptions {
        groups: vec![Group::PulleyRadiusMm],
        ..CalibrationOptions::default()
    };
    let fit = calibrate(&robot, &angles, &tips, &pulley).unwrap();
    assert_eq!(fit.skipped, 2);
    assert!(fit.residuals_mm[4].is_none() && fit.residuals_mm[9].is_none());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    /// Exact, noiseless data from the paper's robot, fitted from a perturbed guess (lengths off
    /// by up to 3 mm, pulleys by up to 5 %): the fit lands on the values of the robot that made
    /// the data, not on the guess.
    #[test]
    fn noiseless_data_are_fitted_back_to_the_robot_that_made_them(
        seed in 1u64..u64::MAX,
        dl in proptest::array::uniform2(-3.0..3.0f64),
        factor in 0.95..1.05f64,
    ) {
        let truth = Robot::paper();
        let mut noise = Noise(seed);
        let (angles, tips) = samples(&truth, 40, (Vector3::zeros(), Vector3::zeros()), 0.0, &mut noise);
        let mut d = RobotDescription::from(truth.clone()).with_actuator_errors(factor, &[]);
        d.segments[0].length_mm += dl[0];
        d.segments[1].length_mm += dl[1];
        let guess = Robot::<2>::try_from(d).unwrap();
        let options = CalibrationOptions {
            groups: vec![Group::LengthMm, Group::PulleyRadiusMm],
            ..CalibrationOptions::default()
        };
        let fit = calibrate(&guess, &angles, &tips, &options).unwrap();
        prop_assert!(fit.converged(), "{:?}", fit.status);
        prop_assert_eq!(fit.parameters.len(), 3);
        for p in &fit.parameters {
            let made = match p.group {
                Group::LengthMm => 155.0,
                Group::PulleyRadiusMm => 25.5,
                _ => unreachable!("only lengths and the pulley are fitted"),
            };
            prop_assert!((p.value - made).abs() < 1e-6, "{}: {} vs {made} (guess {})", p.name(), p.value, p.nominal);
        }
        prop_assert!(fit.rms_mm < 1e-9);
    }

    /// A rigid transform of every measured tip is absorbed by the base pose alone.
    #[test]
    fn a_rigid_transform_of_the_tips_is_absorbed_by_the_base_pose(
        w in proptest::array::uniform3(-0.3..0.3f64),
        t in proptest::array::uniform3(-50.0..50.0f64),
        seed in 1u64..u64::MAX,
    ) {
        let robot = Robot::paper();
        let mut noise = Noise(seed);
        let pose = (Vector3::from(w), Vector3::from(t));
        let (angles, tips) = samples(&robot, 30, pose, 0.0, &mut noise);
        let options = CalibrationOptions {
            groups: vec![Group::BasePose],
            ..CalibrationOptions::default()
        };
        let fit = calibrate(&robot, &angles, &tips, &options).unwrap();
        prop_assert!(fit.rms_mm < 1e-6, "rms {} mm", fit.rms_mm);
        let expected = [w[0], w[1], w[2], t[0], t[1], t[2]];
        for (p, e) in fit.parameters.iter().zip(expected) {
            prop_assert!((p.value - e).abs() < 1e-6, "{}: {} vs {e}", p.name(), p.value);
        }
    }
}

/// The load-aware model: data from the statics of a robot under its own weight whose
/// backbones are 20 % stiffer and 10 % softer than the nominal spring and whose pulleys are
/// 4 % larger, 80 samples with 0.05 mm noise: the stiffnesses and the pulley radius come back
/// within 3 reported deviations, the held-out error falls to the noise.
#[test]
fn the_load_aware_model_recovers_the_backbones_bending_stiffness() {
    use contikin::{BackboneDescription, Loads, Model, Rod, StaticsOptions};
    let spring = |bending: f64| BackboneDescription {
        bending_stiffness_nmm2: Some(bending),
        torsional_stiffness_nmm2: Some(4e4),
        axial_stiffness_n: Some(2e4),
        shear_stiffness_n: Some(1e4),
        ..BackboneDescription::default()
    };
    let nominal = Robot::paper().with_backbone(spring(5e4)).unwrap();
    let mut d = RobotDescription::from(nominal.clone());
    d.segments[0].backbone = Some(spring(6e4));
    d.segments[1].backbone = Some(spring(4.5e4));
    for s in d.segments.iter_mut() {
        for t in s.tendons.iter_mut() {
            t.actuator.pulley_radius_mm *= 1.04;
        }
    }
    let truth: Robot<2> = Robot::try_from(d).unwrap();
    let rod = Rod::from_robot(&truth).unwrap();
    let loads = Loads {
        gravity_mps2: Vector3::new(0.0, 0.0, -9.81),
        ..Loads::default()
    };
    let sigma = 0.05;
    let mut noise = Noise(21);
    let (mut angles, mut tips) = (Vec::new(), Vec::new());
    for _ in 0..80 {
        let row: Vec<f64> = (0..6).map(|_| 75.0 + 30.0 * noise.uniform()).collect();
        let shortening = truth.tendon_displacements_from_servo_angles(&row).unwrap();
        let r = rod
            .solve_displacements(&shortening, &loads, None, &StaticsOptions::default())
            .unwrap();
        assert!(r.converged());
        tips.push(
            r.tip_mm + Vector3::new(noise.gaussian(), noise.gaussian(), noise.gaussian()) * sigma,
        );
        angles.extend(row);
    }
    let options = CalibrationOptions {
        groups: vec![Group::BendingStiffness, Group::PulleyRadiusMm],
        model: Model::Statics(loads),
        holdout: 0.25,
        ..CalibrationOptions::default()
    };
    let start = std::time::Instant::now();
    let fit = calibrate(&nominal, &angles, &tips, &options).unwrap();
    let seconds = start.elapsed().as_secs_f64();
    assert_recovered(&fit, &[6e4, 4.5e4, 25.5 * 1.04], sigma);
    assert!(fit.rms_mm_before > 1.0, "{}", fit.rms_mm_before);
    // Not a timed assertion: the figure for the README is the bench's.
    eprintln!(
        "statics calibration: {seconds:.2} s, {} iterations",
        fit.iterations
    );
    // The constant-curvature model has no stiffness to fit.
    let cc = CalibrationOptions {
        groups: vec![Group::BendingStiffness],
        ..CalibrationOptions::default()
    };
    let e = calibrate(&nominal, &angles, &tips, &cc).unwrap_err();
    assert!(
        e.to_string()
            .contains("\"bending_stiffness\" is a parameter of a model with a backbone"),
        "{e}"
    );
}

/// Rule 2: calibration never hands back a confident wrong parameter. Each case was seen to
/// fail (a wrong value with a finite deviation, or a fit called good that is not).
mod rule2 {
    use super::*;
    use contikin::{CalibrationStatus, Error};

    /// Samples of `perturbed()` with servo 1 never leaving 90°, with `sigma` mm of noise.
    fn servo_one_unmoved(sigma: f64) -> (Vec<f64>, Vec<Vector3<f64>>) {
        let (truth, _) = perturbed();
        let mut noise = Noise(31);
        let (mut angles, _) = samples(
            &truth,
            80,
            (Vector3::zeros(), Vector3::zeros()),
            0.0,
            &mut noise,
        );
        for row in angles.chunks_mut(6) {
            row[0] = 90.0;
        }
        let tips = angles
            .chunks(6)
            .map(|row| {
                truth.tip_position(&truth.config_from_servo_angles(row).unwrap().config)
                    + Vector3::new(noise.gaussian(), noise.gaussian(), noise.gaussian()) * sigma
            })
            .collect();
        (angles, tips)
    }

    /// Offsets and per-servo pulleys with servo 1 unmoved: only the product of its pulley and
    /// offset reaches its tendon, so its pulley stays nominal with an infinite deviation (it
    /// was fitted to 0.68 mm without noise and 14.56 mm with 0.1 mm, with finite deviations).
    #[test]
    fn an_unmoved_servos_pulley_is_never_fitted_beside_its_offset() {
        for sigma in [0.0, 0.1] {
            let (angles, tips) = servo_one_unmoved(sigma);
            let options = CalibrationOptions {
                groups: vec![Group::ServoOffsetDeg, Group::PulleyRadiusMmPerTendon],
                ..CalibrationOptions::default()
            };
            let fit = calibrate(&Robot::paper(), &angles, &tips, &options).unwrap();
            let pulley = &fit.parameters[6];
            assert_eq!(pulley.name(), "pulley_radius_mm/tendon[0]");
            assert!(
                pulley.value == 25.5 && pulley.std.is_infinite(),
                "σ {sigma}: {pulley:?}"
            );
            assert!(
                fit.warnings
                    .iter()
                    .any(|w| w.starts_with("pulley_radius_mm/tendon[0] cannot be told")),
                "{:?}",
                fit.warnings
            );
            // The robot file keeps the nominal pulley: servo 1 is driven as before.
            assert_eq!(
                fit.robot
                    .tendons()
                    .next()
                    .unwrap()
                    .actuator
                    .pulley_radius_mm,
                25.5
            );
            // Every other pulley is determined and near the truth (4 % larger).
            for p in &fit.parameters[7..] {
                assert!(p.std.is_finite() && (p.value - 26.52).abs() < 0.5, "{p:?}");
            }
        }
    }

    /// 50 copies of one sample are one sample: too few for 7 parameters (they "determined"
    /// them with deviations of 1e-15 while the pulley moved to 26.37 mm).
    #[test]
    fn repeated_copies_of_one_sample_count_once() {
        let (truth, _) = perturbed();
        let row = [100.0, 80.0, 95.0, 70.0, 110.0, 90.0];
        let tip = truth.tip_position(&truth.config_from_servo_angles(&row).unwrap().config);
        let angles: Vec<f64> = row.iter().copied().cycle().take(6 * 50).collect();
        let tips = vec![tip; 50];
        let options = CalibrationOptions {
            groups: vec![Group::ServoOffsetDeg, Group::PulleyRadiusMm],
            ..CalibrationOptions::default()
        };
        let e = calibrate(&Robot::paper(), &angles, &tips, &options).unwrap_err();
        assert_eq!(
            e,
            Error::TooFewSamples {
                parameters: 7,
                needed: 4,
                found: 1
            }
        );
    }

    /// Tips given in metres: the fit cannot explain them, says so and names the likely unit
    /// (it went from 304 to 198 mm RMS with a servo offset of −90° and exit 0).
    #[test]
    fn tips_in_metres_are_a_poor_fit_that_names_the_unit() {
        let (truth, _) = perturbed();
        let mut noise = Noise(5);
        let (angles, tips) = samples(
            &truth,
            60,
            (Vector3::zeros(), Vector3::zeros()),
            0.1,
            &mut noise,
        );
        let metres: Vec<Vector3<f64>> = tips.iter().map(|t| t * 1e-3).collect();
        let fit = calibrate(
            &Robot::paper(),
            &angles,
            &metres,
            &CalibrationOptions::default(),
        )
        .unwrap();
        assert_eq!(fit.status, CalibrationStatus::PoorFit);
        assert!(!fit.converged());
        assert!(
            fit.warnings.iter().any(|w| w.contains("metres, not mm")),
            "{:?}",
            fit.warnings
        );
        // The same data in mm converge.
        let fit = calibrate(
            &Robot::paper(),
            &angles,
            &tips,
            &CalibrationOptions::default(),
        )
        .unwrap();
        assert!(fit.converged(), "{:?}", fit.status);
    }

    /// The common offset of a segment's servos, which the constant-curvature model cannot see,
    /// stays at its nominal value as the warning says, whatever the loss scale (at
    /// 1e-12 mm it moved by +1.26°).
    #[test]
    fn the_common_offset_stays_nominal_as_the_warning_says() {
        let (truth, _) = perturbed();
        let mut noise = Noise(9);
        let (angles, tips) = samples(
            &truth,
            80,
            (Vector3::zeros(), Vector3::zeros()),
            0.1,
            &mut noise,
        );
        for scale in [1e-9, 1.0] {
            let options = CalibrationOptions {
                groups: vec![Group::ServoOffsetDeg, Group::PulleyRadiusMm],
                loss_scale_mm: scale,
                ..CalibrationOptions::default()
            };
            let fit = calibrate(&Robot::paper(), &angles, &tips, &options).unwrap();
            assert_eq!(fit.warnings.len(), 2, "{:?}", fit.warnings);
            for segment in 0..2 {
                let common: f64 = fit.parameters[3 * segment..3 * segment + 3]
                    .iter()
                    .map(|p| p.value)
                    .sum::<f64>()
                    / 3.0;
                assert!(
                    common.abs() < 1e-4,
                    "scale {scale}: segment {segment} moved by {common} deg"
                );
            }
        }
    }

    /// A fit stopped by its iterations is not converged, and says so.
    #[test]
    fn a_fit_out_of_iterations_is_not_converged() {
        let (truth, _) = perturbed();
        let mut noise = Noise(3);
        let (angles, tips) = samples(
            &truth,
            40,
            (Vector3::zeros(), Vector3::zeros()),
            0.1,
            &mut noise,
        );
        let options = CalibrationOptions {
            groups: vec![
                Group::ServoOffsetDeg,
                Group::PulleyRadiusMm,
                Group::LengthMm,
            ],
            max_iterations: 1,
            ..CalibrationOptions::default()
        };
        let fit = calibrate(&Robot::paper(), &angles, &tips, &options).unwrap();
        assert_eq!(fit.status, CalibrationStatus::MaxIterations);
        assert!(
            fit.warnings.iter().any(|w| w.contains("not converged")),
            "{:?}",
            fit.warnings
        );
    }

    /// Five gross outliers (1e6 mm) are flagged and leave the deviations as the inliers give
    /// them (they inflated them about 1000×).
    #[test]
    fn deviations_come_from_the_inliers() {
        let (truth, _) = perturbed();
        let mut noise = Noise(13);
        let (angles, tips) = samples(
            &truth,
            100,
            (Vector3::zeros(), Vector3::zeros()),
            0.1,
            &mut noise,
        );
        let options = CalibrationOptions {
            groups: vec![Group::PulleyRadiusMm],
            ..CalibrationOptions::default()
        };
        let clean = calibrate(&Robot::paper(), &angles, &tips, &options).unwrap();
        let mut gross = tips.clone();
        for r in [3, 30, 50, 70, 90] {
            gross[r] += Vector3::new(1e6, 0.0, 0.0);
        }
        let fit = calibrate(&Robot::paper(), &angles, &gross, &options).unwrap();
        assert_eq!(fit.outliers, vec![3, 30, 50, 70, 90]);
        let (a, b) = (fit.parameters[0].std, clean.parameters[0].std);
        assert!(
            a < 1.5 * b && b < 1.5 * a,
            "σ {a} with outliers against {b}"
        );
    }
}

/// Servo angles (deg) that bend both segments of `robot` back and forth (θ between 0.05 and
/// 1.1 rad, each segment at its own pace), `rows` of them in the order they are commanded.
fn back_and_forth(robot: &Robot<2>, rows: usize) -> Vec<f64> {
    let mut angles = Vec::new();
    for k in 0..rows {
        let t = k as f64;
        let q = contikin::Config::<2>::from_flat(&[
            0.6,
            0.6 + 0.5 * (std::f64::consts::TAU * t / 16.0).sin(),
            2.2,
            0.6 + 0.5 * (std::f64::consts::TAU * t / 12.0 + 1.0).sin(),
        ])
        .unwrap();
        angles.extend(robot.servo_angles_deg(&q).unwrap());
    }
    angles
}

/// The tips (mm) of `robot` at each row of `angles` (deg) in order, each solved from the last
/// row's answer and its friction history (the way a robot goes through them).
fn tips_in_order(robot: &Robot<2>, angles: &[f64]) -> Vec<Vector3<f64>> {
    use contikin::{Loads, Rod, StaticsOptions, StaticsResult};
    let rod = Rod::from_robot(robot).unwrap();
    let mut last: Option<StaticsResult> = None;
    let mut tips = Vec::new();
    for (k, row) in angles.chunks(robot.n_tendons()).enumerate() {
        let d = robot.tendon_displacements_from_servo_angles(row).unwrap();
        let o = StaticsOptions::default();
        let r = match &last {
            Some(l) => rod
                .with_history(l)
                .solve_displacements(&d, &Loads::default(), Some(l), &o),
            None => rod.solve_displacements(&d, &Loads::default(), None, &o),
        }
        .unwrap();
        assert!(r.converged(), "row {k}: {:?}", r.status);
        tips.push(r.tip_mm);
        last = Some(r);
    }
    tips
}

/// Friction identified: data from the statics of the tdcr robot with μ = 0.2 on every
/// tendon, driven back and forth (each row solved from the last row's friction history), with
/// 0.1 mm of noise; fitted from a frictionless nominal robot, whose tips are millimetres off,
/// μ comes back within 3 reported deviations and the held-out error falls to the noise. Data
/// with no reversal are fitted with a warning; the constant-curvature model has no μ.
#[test]
fn the_friction_coefficient_is_identified_from_back_and_forth_motion() {
    use contikin::{Loads, Model};
    let truth = tdcr_with_friction(0.2);
    let angles = back_and_forth(&truth, ROWS);
    let sigma = 0.1;
    let mut noise = Noise(0x5eed_f00d);
    let started = std::time::Instant::now();
    let exact = tips_in_order(&truth, &angles);
    eprintln!(
        "{ROWS} rows in order: {:.2} s",
        started.elapsed().as_secs_f64()
    );
    let tips: Vec<Vector3<f64>> = exact
        .iter()
        .map(|t| t + Vector3::new(noise.gaussian(), noise.gaussian(), noise.gaussian()) * sigma)
        .collect();
    let nominal = tdcr_with_friction(0.0);
    let miss = tips_in_order(&nominal, &angles)
        .iter()
        .zip(&exact)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    assert!(miss > 1.5, "the frictionless robot is only {miss} mm off");
    let options = CalibrationOptions {
        groups: vec![Group::FrictionCoefficient],
        model: Model::Statics(Loads::default()),
        holdout: 0.25,
        ..CalibrationOptions::default()
    };
    let started = std::time::Instant::now();
    let fit = calibrate(&nominal, &angles, &tips, &options).unwrap();
    eprintln!(
        "friction calibration: {:.2} s, {} iterations, mu = {} +- {}, rms {} mm (before {} mm)",
        started.elapsed().as_secs_f64(),
        fit.iterations,
        fit.parameters[0].value,
        fit.parameters[0].std,
        fit.rms_mm,
        fit.rms_mm_before,
    );
    assert!(fit.converged(), "{:?} {:?}", fit.status, fit.warnings);
    assert_recovered(&fit, &[0.2], sigma);
    assert!(fit.warnings.is_empty(), "{:?}", fit.warnings);
    assert!(fit.parameters[0].std < 0.02, "{}", fit.parameters[0].std);
    assert!(
        fit.robot
            .tendons()
            .all(|t| t.friction_coefficient == fit.parameters[0].value)
    );

    // Segment 1 bent one way only: no servo reverses.
    let pull: Vec<f64> = (0..8)
        .flat_map(|k| {
            let q =
                contikin::Config::<2>::from_flat(&[0.6, 0.1 + 0.1 * k as f64, 2.2, 0.3]).unwrap();
            truth.servo_angles_deg(&q).unwrap()
        })
        .collect();
    let pull_tips = tips_in_order(&truth, &pull);
    let one_way = CalibrationOptions {
        holdout: 0.0,
        ..options.clone()
    };
    let fit = calibrate(&nominal, &pull, &pull_tips, &one_way).unwrap();
    assert!(
        fit.warnings.iter().any(|w| w.contains("no servo reverses")),
        "{:?}",
        fit.warnings
    );

    let cc = CalibrationOptions {
        groups: vec![Group::FrictionCoefficient],
        ..CalibrationOptions::default()
    };
    let e = calibrate(&nominal, &angles, &tips, &cc).unwrap_err();
    assert!(e.to_string().contains("\"friction_coefficient\""), "{e}");
}

/// Rows of the back-and-forth data of the friction calibration test.
const ROWS: usize = 24;
