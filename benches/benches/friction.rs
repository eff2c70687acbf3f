//! Tendon friction in the statics against the same solves without it, on the tdcr-modeling
//! robot (every tendon μ = 0.2): cold solves of the 40 reference cases under tension and under
//! displacement control (pulled from rest), and warm steps along a displacement cycle (tendon
//! 1 pulled in to 4 mm and let back out in 0.5 mm steps, each from the last one's history):
//! `cargo bench -p contikin-benches --bench friction`. The accuracy tests beside it are in
//! `crates/contikin/tests/friction.rs` (the capstan law's closed form, vanishing friction).

use std::hint::black_box;

use contikin::{Loads, Robot, RobotDescription, Rod, StaticsOptions, StaticsResult};
use criterion::Criterion;

/// The tdcr-modeling rod with friction coefficient `mu` on every tendon.
fn rod(mu: f64) -> Rod<2> {
    let mut d = RobotDescription::from(Robot::tdcr_modeling());
    for t in d.segments.iter_mut().flat_map(|s| s.tendons.iter_mut()) {
        t.friction_coefficient = mu;
    }
    Rod::from_robot(&Robot::<2>::try_from(d).expect("valid")).expect("a backbone")
}

/// The displacement commands of one cycle: tendon 1 pulled in to 4 mm in 0.5 mm steps and let
/// back out, the other two of its segment let out by half that and 0.3 mm more.
fn cycle() -> Vec<[f64; 6]> {
    (0..=8)
        .chain((0..8).rev())
        .map(|k| {
            let d = f64::from(k) * 0.5;
            [d, -d / 2.0 - 0.3, -d / 2.0 - 0.3, 0.0, 0.0, 0.0]
        })
        .collect()
}

/// One warm step along the cycle from `last` (with its history when the rod has friction).
fn step(
    rod: &Rod<2>,
    command: &[f64; 6],
    last: &StaticsResult,
    options: &StaticsOptions,
) -> StaticsResult {
    rod.with_history(last)
        .solve_displacements(command, &Loads::default(), Some(last), options)
        .expect("valid input")
}

fn main() {
    let (plain, rubbing) = (rod(0.0), rod(0.2));
    let cases = contikin_benches::tdcr_reference_cases();
    let options = StaticsOptions::default();
    let by_displacement: Vec<([f64; 6], Loads)> = cases
        .iter()
        .map(|(t, l)| {
            let r = plain.solve(t, l, None, &options).expect("valid input");
            let mut d = [0.0; 6];
            for (k, c) in d.iter_mut().enumerate() {
                *c = r.tendon_displacements_mm[k] - if t[k] == 0.0 { 0.5 } else { 0.0 };
            }
            (d, *l)
        })
        .collect();
    for (name, r) in [("without", &plain), ("with", &rubbing)] {
        let converged = by_displacement
            .iter()
            .filter(|(d, l)| {
                r.solve_displacements(d, l, None, &options)
                    .expect("valid")
                    .converged()
            })
            .count();
        let mut last = r
            .solve_displacements(&cycle()[0], &Loads::default(), None, &options)
            .expect("valid");
        let mut iterations = Vec::new();
        for command in cycle().iter().skip(1) {
            last = step(r, command, &last, &options);
            assert!(
                last.converged(),
                "{name} friction: {command:?} {:?}",
                last.status
            );
            iterations.push(last.iterations);
        }
        iterations.sort_unstable();
        println!(
            "{name} friction: {converged} of 40 cold displacement cases converged; cycle steps: median {} iterations, most {}",
            iterations[iterations.len() / 2],
            iterations[iterations.len() - 1]
        );
    }
    let mut c = Criterion::default().configure_from_args();
    for (name, r) in [("frictionless", &plain), ("mu_0.2", &rubbing)] {
        c.bench_function(
            &format!("friction/cold_tdcr_40_reference_cases_{name}"),
            |b| {
                b.iter(|| {
                    for (tensions, loads) in &cases {
                        black_box(
                            r.solve(tensions, loads, None, &options)
                                .expect("valid input"),
                        );
                    }
                })
            },
        );
        c.bench_function(
            &format!("friction/cold_tdcr_40_cases_by_displacement_{name}"),
            |b| {
                b.iter(|| {
                    for (commands, loads) in &by_displacement {
                        black_box(
                            r.solve_displacements(commands, loads, None, &options)
                                .expect("valid input"),
                        );
                    }
                })
            },
        );
        c.bench_function(
            &format!("friction/warm_displacement_cycle_16_steps_{name}"),
            |b| {
                let commands = cycle();
                b.iter(|| {
                    let mut last = r
                        .solve_displacements(&commands[0], &Loads::default(), None, &options)
                        .expect("valid input");
                    for command in &commands[1..] {
                        last = step(r, command, &last, &options);
                    }
                    black_box(last.tip_mm)
                })
            },
        );
    }
    c.final_summary();
}
