//! Calibration: 6 servo offsets, the pulley radius and the two segment lengths of the paper's
//! robot from 500 samples (synthetic, a perturbed robot measured with 0.1 mm noise), with the
//! constant-curvature model (criterion) and with the load-aware model (the same data re-made
//! by the statics under gravity, on an assumed spring; timed three times, the median printed:
//! one run takes seconds): `cargo bench -p contikin-benches --bench calibration`. The
//! accuracy tests beside it are in `crates/contikin/tests/calibration.rs`.

use std::hint::black_box;
use std::time::Instant;

use contikin::nalgebra::Vector3;
use contikin::{
    BackboneDescription, CalibrationOptions, Group, Loads, Model, Robot, RobotDescription, Rod,
    StaticsOptions, calibrate,
};
use criterion::Criterion;

/// The assumed spring backbone of the demo.
fn spring() -> BackboneDescription {
    BackboneDescription::ASSUMED_PAPER_SPRING
}

/// The perturbed robot's servo angles and (noisy) tips, 500 samples: constant curvature, or
/// the statics under `loads`.
fn data(statics: Option<Loads>) -> (Vec<f64>, Vec<Vector3<f64>>) {
    let offsets = [2.0, -3.0, 1.0, -1.5, 2.5, -1.0];
    let mut d = RobotDescription::from(Robot::paper().with_backbone(spring()).expect("complete"))
        .with_actuator_errors(1.04, &offsets);
    d.segments[0].length_mm += 2.0;
    d.segments[1].length_mm -= 1.5;
    let truth = Robot::<2>::try_from(d).expect("a valid robot");
    let rod = Rod::from_robot(&truth).expect("a backbone");
    let mut uniform = contikin_benches::uniform_draws(0x2545_f491_4f6c_dd1d);
    let mut angles = Vec::new();
    let mut tips = Vec::new();
    for _ in 0..500 {
        let row: Vec<f64> = (0..6).map(|_| 60.0 + 60.0 * uniform()).collect();
        let tip = match &statics {
            None => truth.tip_position(
                &truth
                    .config_from_servo_angles(&row)
                    .expect("in range")
                    .config,
            ),
            Some(loads) => {
                let d = truth
                    .tendon_displacements_from_servo_angles(&row)
                    .expect("in range");
                rod.solve_displacements(&d, loads, None, &StaticsOptions::default())
                    .expect("valid")
                    .tip_mm
            }
        };
        // Uniform noise of the same variance as Gaussian noise of 0.1 mm.
        let noise =
            Vector3::new(uniform(), uniform(), uniform()).map(|u| (u - 0.5) * 0.1 * 12f64.sqrt());
        tips.push(tip + noise);
        angles.extend(row);
    }
    (angles, tips)
}

fn main() {
    let (angles, tips) = data(None);
    let nominal = Robot::paper();
    let options = CalibrationOptions {
        groups: vec![
            Group::ServoOffsetDeg,
            Group::PulleyRadiusMm,
            Group::LengthMm,
        ],
        ..CalibrationOptions::default()
    };
    let fit = calibrate(&nominal, &angles, &tips, &options).expect("enough samples");
    println!(
        "calibration: RMS {:.3} mm -> {:.3} mm in {} iterations; pulley {:.3} ± {:.3} mm",
        fit.rms_mm_before,
        fit.rms_mm,
        fit.iterations,
        fit.parameters[6].value,
        fit.parameters[6].std
    );
    let mut c = Criterion::default().configure_from_args();
    c.bench_function(
        "calibration/cc_6_offsets_pulley_2_lengths_500_samples",
        |b| {
            b.iter(|| {
                black_box(calibrate(&nominal, &angles, &tips, &options).expect("enough samples"))
            })
        },
    );
    c.final_summary();
    let weight = Loads {
        gravity_mps2: Vector3::new(0.0, 0.0, -9.81),
        ..Loads::default()
    };
    let (angles, tips) = data(Some(weight));
    let on_spring = Robot::paper().with_backbone(spring()).expect("complete");
    let statics = CalibrationOptions {
        model: Model::Statics(weight),
        ..options
    };
    let mut seconds = Vec::new();
    for _ in 0..3 {
        let start = Instant::now();
        let fit = calibrate(&on_spring, &angles, &tips, &statics).expect("enough samples");
        seconds.push(start.elapsed().as_secs_f64());
        println!(
            "statics calibration: RMS {:.3} mm -> {:.3} mm in {} iterations, {:.2} s",
            fit.rms_mm_before,
            fit.rms_mm,
            fit.iterations,
            seconds[seconds.len() - 1]
        );
    }
    seconds.sort_by(f64::total_cmp);
    println!(
        "statics calibration, 9 parameters from 500 samples: median {:.2} s of 3",
        seconds[1]
    );
}
