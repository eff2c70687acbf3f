//! Calibration with the constant-curvature model: 6 servo offsets, the pulley radius and the
//! two segment lengths of the paper's robot from 500 samples (synthetic, a perturbed robot
//! measured with 0.1 mm noise): `cargo bench -p contikin-benches --bench calibration`. The
//! accuracy test beside it is `crates/contikin/tests/calibration.rs`.

use std::hint::black_box;

use contikin::nalgebra::Vector3;
use contikin::{CalibrationOptions, Group, Robot, RobotDescription, calibrate};
use criterion::Criterion;

/// The perturbed robot's servo angles and (noisy) tips, 500 samples.
fn data() -> (Vec<f64>, Vec<Vector3<f64>>) {
    let offsets = [2.0, -3.0, 1.0, -1.5, 2.5, -1.0];
    let mut d = RobotDescription::from(Robot::paper());
    d.segments[0].length_mm += 2.0;
    d.segments[1].length_mm -= 1.5;
    let mut k = 0;
    for s in d.segments.iter_mut() {
        for t in s.tendons.iter_mut() {
            t.actuator.pulley_radius_mm *= 1.04;
            t.actuator.neutral_deg -= offsets[k];
            k += 1;
        }
    }
    let truth = Robot::<2>::try_from(d).expect("a valid robot");
    let mut seed = 0x2545_f491_4f6c_dd1d_u64;
    let mut uniform = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut angles = Vec::new();
    let mut tips = Vec::new();
    for _ in 0..500 {
        let row: Vec<f64> = (0..6).map(|_| 60.0 + 60.0 * uniform()).collect();
        let q = truth
            .config_from_servo_angles(&row)
            .expect("in range")
            .config;
        // Uniform noise of the same variance as Gaussian noise of 0.1 mm.
        let noise =
            Vector3::new(uniform(), uniform(), uniform()).map(|u| (u - 0.5) * 0.1 * 12f64.sqrt());
        tips.push(truth.tip_position(&q) + noise);
        angles.extend(row);
    }
    (angles, tips)
}

fn main() {
    let (angles, tips) = data();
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
}
