//! The Cosserat statics on the tdcr-modeling robot: cold solves of the 40 reference cases
//! (`crates/contikin/tests/data/tdcr_reference.csv`, where the published C++ reference takes
//! a median 60 ms each) and warm-started steps along a tension ramp; the inverse statics of
//! the paper's robot (an assumed spring backbone) under its weight, cold and along a dense
//! path: `cargo bench -p contikin-benches --bench statics`. The accuracy test beside it is
//! `tips_agree_with_the_published_reference_to_micrometres` in `crates/contikin/tests/statics.rs`.

use std::hint::black_box;
use std::time::Instant;

use contikin::nalgebra::Vector3;
use contikin::{
    BackboneDescription, Config, InverseStaticsOptions, Loads, Robot, Rod, StaticsOptions,
    StaticsResult,
};
use criterion::Criterion;

/// Median and mean cold time, convergence and iterations of `solve` over the cases, printed once
/// under `name`.
fn report(
    name: &str,
    cases: &[([f64; 6], Loads)],
    solve: impl Fn(&[f64; 6], &Loads) -> StaticsResult,
) {
    let mut times = Vec::new();
    let mut iterations = Vec::new();
    let mut ok = 0;
    for (inputs, loads) in cases {
        let start = Instant::now();
        let r = black_box(solve(inputs, loads));
        times.push(start.elapsed().as_secs_f64() * 1e6);
        iterations.push(r.iterations);
        ok += usize::from(r.converged());
    }
    let mean = times.iter().sum::<f64>() / times.len() as f64;
    times.sort_by(f64::total_cmp);
    iterations.sort_unstable();
    println!(
        "{name}: {ok} of {} converged, median {:.0} us, mean {mean:.0} us (max {:.0} us), median {} iterations",
        cases.len(),
        times[times.len() / 2],
        times[times.len() - 1],
        iterations[iterations.len() / 2]
    );
}

/// The displacements each case's tension solve produces, the slack tendons commanded 0.5 mm
/// less (so that they stay slack): the same robots under displacement control.
fn displacement_cases(rod: &Rod<2>, cases: &[([f64; 6], Loads)]) -> Vec<([f64; 6], Loads)> {
    let options = StaticsOptions::default();
    cases
        .iter()
        .map(|(tensions, loads)| {
            let r = rod
                .solve(tensions, loads, None, &options)
                .expect("valid input");
            let mut commands = [0.0; 6];
            for (k, c) in commands.iter_mut().enumerate() {
                let d = r.tendon_displacements_mm[k];
                *c = if tensions[k] == 0.0 { d - 0.5 } else { d };
            }
            (commands, *loads)
        })
        .collect()
}

fn main() {
    let rod = Rod::tdcr_modeling();
    let cases = contikin_benches::tdcr_reference_cases();
    let options = StaticsOptions::default();
    report("tdcr cold solves", &cases, |t, l| {
        rod.solve(t, l, None, &options).expect("valid input")
    });
    let by_displacement = displacement_cases(&rod, &cases);
    report(
        "tdcr cold solves under displacement control",
        &by_displacement,
        |d, l| {
            rod.solve_displacements(d, l, None, &options)
                .expect("valid input")
        },
    );
    let mut c = Criterion::default().configure_from_args();
    c.bench_function("statics/cold_tdcr_40_reference_cases", |b| {
        b.iter(|| {
            for (tensions, loads) in &cases {
                black_box(
                    rod.solve(tensions, loads, None, &options)
                        .expect("valid input"),
                );
            }
        })
    });
    // A new user's robot (issue 22; accuracy: the test
    // `every_niti_command_converges_to_an_equilibrium_that_meets_it`): 24 cold solves.
    let (niti, niti_loads, niti_commands) = contikin_benches::niti_three_segments();
    c.bench_function("statics/cold_niti_three_segments_24_commands", |b| {
        b.iter(|| {
            for commands in &niti_commands {
                black_box(
                    niti.solve_displacements(commands, &niti_loads, None, &options)
                        .expect("valid input"),
                );
            }
        })
    });
    c.bench_function("statics/cold_tdcr_40_cases_by_displacement", |b| {
        b.iter(|| {
            for (commands, loads) in &by_displacement {
                black_box(
                    rod.solve_displacements(commands, loads, None, &options)
                        .expect("valid input"),
                );
            }
        })
    });
    // The tip compliance at each displacement-controlled answer (accuracy: the tests
    // `tip_compliance_matches_central_differences_of_solves_with_the_tendons_held` and
    // `a_slack_cantilevers_tip_compliance_is_l3_over_3ei_across_and_l_over_ea_along`).
    let answers: Vec<_> = by_displacement
        .iter()
        .map(|(d, l)| {
            let at = rod
                .solve_displacements(d, l, None, &options)
                .expect("valid input");
            (at, *l)
        })
        .filter(|(at, _)| at.converged())
        .collect();
    c.bench_function("statics/tip_compliance_tdcr_by_displacement_answers", |b| {
        b.iter(|| {
            for (at, loads) in &answers {
                black_box(rod.tip_compliance(at, loads, &options));
            }
        })
    });
    println!("tip compliance: {} converged answers a pass", answers.len());
    // A slow ramp: tendon 1 from 0 to 4 N and back with a 0.2 N side load, each point started
    // from the base wrench of the one before (as a trajectory would).
    let loads = Loads {
        tip_force_n: Vector3::new(0.2, 0.0, 0.0),
        ..Loads::default()
    };
    let ramp: Vec<[f64; 6]> = (0..200)
        .map(|k| {
            let t = 4.0 * (1.0 - (f64::from(k) / 100.0 - 1.0).abs());
            [t, 0.0, 0.0, 0.0, 0.5, 0.0]
        })
        .collect();
    // One pass of the ramp first: how many iterations a warm step takes.
    let mut previous = rod
        .solve(&ramp[0], &loads, None, &options)
        .expect("valid input");
    let mut counts = std::collections::BTreeMap::new();
    for k in 1..2000 {
        previous = rod
            .solve(&ramp[k % ramp.len()], &loads, Some(&previous), &options)
            .expect("valid input");
        *counts.entry(previous.iterations).or_insert(0) += 1;
    }
    println!("warm steps along the tension ramp, iterations: count {counts:?}");
    c.bench_function("statics/warm_step_tension_ramp", |b| {
        let mut previous = rod
            .solve(&ramp[0], &loads, None, &options)
            .expect("valid input");
        let mut k = 0;
        b.iter(|| {
            k += 1;
            previous = rod
                .solve(&ramp[k % ramp.len()], &loads, Some(&previous), &options)
                .expect("valid input");
            black_box(previous.tip_mm)
        })
    });
    // Inverse statics: the paper's robot on the spring of the demo, under its own weight.
    let spring = BackboneDescription::ASSUMED_PAPER_SPRING;
    let paper = Robot::paper()
        .with_backbone(spring)
        .expect("a complete backbone");
    let paper_rod = Rod::from_robot(&paper).expect("a backbone");
    let weight = Loads {
        gravity_mps2: Vector3::new(0.0, 0.0, -9.81),
        ..Loads::default()
    };
    let along = InverseStaticsOptions {
        report_cc_miss: false,
        ..InverseStaticsOptions::default()
    };
    // 400 points 0.07 mm apart: the tips of configurations along a line in configuration space.
    let path: Vec<Vector3<f64>> = (0..400)
        .map(|k| {
            let s = f64::from(k) / 399.0;
            let q = [0.5 + 0.3 * s, 0.6, 2.0 + 0.2 * s, 0.7 - 0.1 * s];
            paper.tip_position(&Config::<2>::from_flat(&q).expect("4 values"))
        })
        .collect();
    c.bench_function("statics/inverse_cold_paper_under_weight", |b| {
        let mut k = 0;
        b.iter(|| {
            k = (k + 37) % path.len();
            black_box(
                paper_rod
                    .solve_inverse(&paper, &path[k], &weight, None, &along)
                    .expect("reachable"),
            )
        })
    });
    c.bench_function("statics/inverse_warm_path_point_paper_under_weight", |b| {
        let mut previous = paper_rod
            .solve_inverse(&paper, &path[0], &weight, None, &along)
            .expect("reachable");
        let mut k = 0;
        b.iter(|| {
            // Forward along the path and back, so that every step is a neighbour's.
            k += 1;
            let i = k % (2 * path.len() - 2);
            let i = if i < path.len() {
                i
            } else {
                2 * path.len() - 2 - i
            };
            previous = paper_rod
                .solve_inverse(&paper, &path[i], &weight, Some(&previous), &along)
                .expect("reachable");
            black_box(previous.residual_mm)
        })
    });
    c.final_summary();
}
