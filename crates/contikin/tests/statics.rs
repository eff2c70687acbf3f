//! The Cosserat statics against closed forms, the constant-curvature model, and the published
//! C++ reference (tdcr-modeling's `CosseratRodModel`) on its own robot.

mod common;

use contikin::nalgebra::Vector3;
use contikin::{Backbone, Loads, Robot, Rod, StaticsOptions, Stiffness};

const DEG: f64 = std::f64::consts::PI / 180.0;

/// The tdcr-modeling robot and rod (the presets).
fn tdcr() -> (Robot<2>, Rod<2>) {
    (Robot::tdcr_modeling(), Rod::tdcr_modeling())
}

fn niti() -> Stiffness {
    Stiffness::round_rod(60e3, 0.3, 0.5).unwrap()
}

/// One segment of `length` mm with three tendons at `radius` mm, holes at 90°, 210°, 330°.
fn one_segment(length: f64, radius: f64, mass_g: f64) -> (Robot<1>, Rod<1>) {
    one_segment_turned(length, radius, mass_g, 0.0)
}

/// [`one_segment`] with every hole turned by `turn` (rad).
fn one_segment_turned(length: f64, radius: f64, mass_g: f64, turn: f64) -> (Robot<1>, Rod<1>) {
    let holes = [90.0 * DEG + turn, 210.0 * DEG + turn, 330.0 * DEG + turn];
    let (robot, rod, _) = common::niti_segment(length, radius, &holes, mass_g);
    (robot, rod)
}

/// The 40 seeded cases the C++ reference was run on: tensions (6, N), tip force (3, N), then
/// its convergence flag, χ², tip (3, mm) and time.
fn reference_rows() -> Vec<Vec<f64>> {
    include_str!("data/tdcr_reference.csv")
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("tau1"))
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

/// The displacements a tension-controlled solve produced, as commands: the slack tendons
/// (tension 0 in `taus`) 0.5 mm less, so that they stay clearly slack.
fn commands_keeping_slack(taus: &[f64], by_tension: &contikin::StaticsResult) -> Vec<f64> {
    taus.iter()
        .zip(&by_tension.tendon_displacements_mm)
        .map(|(t, d)| if *t == 0.0 { d - 0.5 } else { *d })
        .collect()
}

/// `actual` within `tolerance` of `expected`, relative.
fn assert_relative(actual: f64, expected: f64, tolerance: f64) {
    let error = ((actual - expected) / expected).abs();
    assert!(
        error < tolerance,
        "{actual} vs {expected}: {error:e} relative"
    );
}

/// The tip of an arc of reference length `length`, curvature `kappa` per reference length
/// and axial stretch `stretch`, bent towards +y.
fn arc_tip(length: f64, kappa: f64, stretch: f64) -> Vector3<f64> {
    let theta = kappa * length;
    let rho = stretch / kappa;
    Vector3::new(0.0, rho * (1.0 - theta.cos()), rho * theta.sin())
}

#[test]
fn one_tendon_bends_one_segment_into_an_arc_of_curvature_tau_r_over_ei() {
    let (_, rod) = one_segment(150.0, 8.0, 0.0);
    let k = niti();
    for tau in [0.5, 2.0, 5.0] {
        let r = rod
            .solve(
                &[tau, 0.0, 0.0],
                &Loads::default(),
                None,
                &StaticsOptions::default(),
            )
            .unwrap();
        assert!(r.converged(), "{r:?}");
        // Exactly an arc: the tendon's moment τ·d is the same everywhere, and the backbone is
        // shortened by τ/EA along it (shear stays 0).
        let expected = arc_tip(150.0, tau * 8.0 / k.bending_nmm2, 1.0 - tau / k.axial_n);
        // 12 steps of the order-6 Runge–Kutta: 7.7e-6 mm off at τ = 5 N (θ = 2 rad), measured
        // (classic Runge–Kutta at 32 steps, the earlier default: 3.4e-5 mm).
        let error = (r.tip_mm - expected).norm();
        assert!(
            error < 1e-4,
            "tau {tau}: tip {:?} vs {expected:?}, {error:e} mm",
            r.tip_mm
        );
        // Without the axial strain the tip would be off by about L·τ/EA.
        let inextensible = arc_tip(150.0, tau * 8.0 / k.bending_nmm2, 1.0);
        assert!((r.tip_mm - inextensible).norm() > 0.5 * 150.0 * tau / k.axial_n);
    }
}

/// Symmetry at the edge: one tendon at 40 N curls a 100 mm segment 10.9 rad (past its bend
/// limit, 1.7 turns). The answer is on the closed-form arc with its holes as given and with
/// every hole turned 1e-9 rad, and both agree (before, one said converged 0.98 mm off the arc
/// and the other stalled; then both stalled on a coarse Jacobian).
#[test]
fn a_segment_curled_past_a_turn_is_the_arc_whatever_its_hole_angles() {
    let k = niti();
    let tau = 40.0;
    let expected = arc_tip(100.0, tau * 8.0 / k.bending_nmm2, 1.0 - tau / k.axial_n);
    let mut tips = Vec::new();
    for turn in [0.0, 1e-9] {
        let (_, rod) = one_segment_turned(100.0, 8.0, 0.0, turn);
        let r = rod
            .solve(
                &[tau, 0.0, 0.0],
                &Loads::default(),
                None,
                &StaticsOptions::default(),
            )
            .unwrap();
        assert!(
            r.converged(),
            "turned {turn}: {:?} after {}",
            r.status,
            r.iterations
        );
        let error = (r.tip_mm - expected).norm();
        assert!(
            error < 1e-3,
            "turned {turn}: {:?} vs {expected:?}, {error:e} mm",
            r.tip_mm
        );
        tips.push(r.tip_mm);
    }
    assert!((tips[0] - tips[1]).norm() < 1e-6, "{tips:?}");
}

#[test]
fn small_tip_force_deflects_a_cantilever_by_f_l3_over_3ei() {
    let (_, rod) = one_segment(200.0, 8.0, 0.0);
    let k = niti();
    let f = 1e-3; // N: a deflection of about 0.9 mm on 200 mm
    let loads = Loads {
        tip_force_n: Vector3::new(f, 0.0, 0.0),
        ..Loads::default()
    };
    let r = rod
        .solve(&[0.0; 3], &loads, None, &StaticsOptions::default())
        .unwrap();
    assert!(r.converged());
    // Euler–Bernoulli plus the shear term F·L/GA; the geometric nonlinearity is of relative
    // size (δ/L)² ≈ 2e-5.
    let expected = f * 200f64.powi(3) / (3.0 * k.bending_nmm2) + f * 200.0 / k.shear_n;
    assert_relative(r.tip_mm.x, expected, 1e-4);
}

#[test]
fn a_slack_cantilevers_tip_compliance_is_l3_over_3ei_across_and_l_over_ea_along() {
    let (_, rod) = one_segment(200.0, 8.0, 0.0);
    let k = niti();
    let o = StaticsOptions::default();
    let loads = Loads::default();
    // Every tendon let out 1 mm: slack, the rod alone carries the force.
    let at = rod
        .solve_displacements(&[-1.0; 3], &loads, None, &o)
        .unwrap();
    assert!(at.converged() && at.tensions_n.iter().all(|t| *t == 0.0));
    let c = rod.tip_compliance(&at, &loads, &o);
    let across = 200f64.powi(3) / (3.0 * k.bending_nmm2) + 200.0 / k.shear_n;
    assert_relative(c[(0, 0)], across, 1e-5);
    assert_relative(c[(1, 1)], across, 1e-5);
    assert_relative(c[(2, 2)], 200.0 / k.axial_n, 1e-5);
    for (i, j) in [(0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1)] {
        assert!(
            c[(i, j)].abs() < 1e-6 * across,
            "c[{i},{j}] = {:e}",
            c[(i, j)]
        );
    }
}

#[test]
fn tip_compliance_matches_central_differences_of_solves_with_the_tendons_held() {
    let (_, rod) = tdcr();
    let o = StaticsOptions::default();
    let h = 1e-3; // N
    // Bent by taut tendons, by taut and slack ones, and under a side load and gravity.
    let cases: [([f64; 6], Loads); 3] = [
        ([2.0, 0.5, 0.6, 1.0, 0.3, 0.4], Loads::default()),
        ([1.0, 0.0, 0.0, 0.0, 0.8, 0.0], Loads::default()),
        (
            [0.5, 1.5, 0.2, 0.0, 0.0, 1.2],
            Loads {
                tip_force_n: Vector3::new(0.1, -0.05, 0.0),
                gravity_mps2: Vector3::new(0.0, -9.81, 0.0),
                ..Loads::default()
            },
        ),
    ];
    for (taus, loads) in cases {
        let by_tension = rod.solve(&taus, &loads, None, &o).unwrap();
        let d = commands_keeping_slack(&taus, &by_tension);
        let at = rod.solve_displacements(&d, &loads, None, &o).unwrap();
        assert!(at.converged(), "{:?}", at.status);
        let c = rod.tip_compliance(&at, &loads, &o);
        for k in 0..3 {
            let tip = |sign: f64| {
                let mut l = loads;
                l.tip_force_n[k] += sign * h;
                let r = rod.solve_displacements(&d, &l, Some(&at), &o).unwrap();
                assert!(r.converged());
                r.tip_mm
            };
            let column = (tip(1.0) - tip(-1.0)) / (2.0 * h);
            let error = (c.column(k) - column).norm() / column.norm();
            assert!(
                error < 1e-4,
                "{taus:?} column {k}: {:?} vs {column:?} ({error:e})",
                c.column(k).into_owned()
            );
        }
    }
}

#[test]
fn small_uniform_weight_deflects_a_cantilever_by_q_l4_over_8ei() {
    let mass_g = 0.05; // g over 200 mm, gravity across the rod: about 0.2 mm of sag
    let (_, rod) = one_segment(200.0, 8.0, mass_g);
    let k = niti();
    let loads = Loads {
        gravity_mps2: Vector3::new(-9.81, 0.0, 0.0),
        ..Loads::default()
    };
    let r = rod
        .solve(&[0.0; 3], &loads, None, &StaticsOptions::default())
        .unwrap();
    assert!(r.converged());
    let q = mass_g * 1e-3 * 9.81 / 200.0; // N/mm
    let expected =
        -(q * 200f64.powi(4) / (8.0 * k.bending_nmm2) + q * 200f64.powi(2) / (2.0 * k.shear_n));
    assert_relative(r.tip_mm.x, expected, 1e-4);
}

#[test]
fn pure_tip_moment_bends_a_rod_into_a_circle() {
    let (_, rod) = one_segment(150.0, 8.0, 0.0);
    let k = niti();
    let m = 20.0; // N·mm about −x: bends towards +y, θ ≈ 1 rad
    let loads = Loads {
        tip_moment_nmm: Vector3::new(-m, 0.0, 0.0),
        ..Loads::default()
    };
    let r = rod
        .solve(&[0.0; 3], &loads, None, &StaticsOptions::default())
        .unwrap();
    assert!(r.converged());
    let expected = arc_tip(150.0, m / k.bending_nmm2, 1.0);
    // 3.7e-8 mm off with the default 12 steps (measured); 1e-9 mm with 512.
    assert!(
        (r.tip_mm - expected).norm() < 1e-5,
        "{:?} vs {expected:?}",
        r.tip_mm
    );
    let fine = StaticsOptions {
        steps_per_segment: 512,
        ..StaticsOptions::default()
    };
    let r = rod.solve(&[0.0; 3], &loads, None, &fine).unwrap();
    assert!(
        (r.tip_mm - expected).norm() < 1e-8,
        "{:?} vs {expected:?}",
        r.tip_mm
    );
}

/// With no load but the tendons, a segment pulled by one tendon is the constant-curvature
/// arc of its tendon displacements, once the backbone's shortening is taken out of them.
#[test]
fn unloaded_shape_agrees_with_the_cc_model_up_to_the_extension() {
    let (robot, rod) = one_segment(150.0, 8.0, 0.0);
    let k = niti();
    let tau = 3.0;
    let r = rod
        .solve(
            &[tau, 0.0, 0.0],
            &Loads::default(),
            None,
            &StaticsOptions::default(),
        )
        .unwrap();
    // Every tendon is shortened by the backbone's compression τ·L/EA, plus its bending part.
    let shortening = tau * 150.0 / k.axial_n;
    let bending: Vec<f64> = r
        .tendon_displacements_mm
        .iter()
        .map(|d| d - shortening)
        .collect();
    let fit = robot.config_from_tendon_displacements(&bending).unwrap();
    assert!(fit.residual_mm < 1e-6, "{}", fit.residual_mm);
    let cc_tip = robot.tip_position(&fit.config);
    // The CC model is inextensible: its tip differs from the Cosserat one by the compression.
    let diff = (cc_tip - r.tip_mm).norm();
    assert!(
        diff < 1.5 * shortening && diff > 0.5 * shortening,
        "{diff} vs {shortening}"
    );
}

#[test]
fn more_steps_move_the_tip_by_less_than_a_tenth_of_a_micrometre() {
    let (_, rod) = tdcr();
    let tensions = [5.0, 0.0, 0.0, 0.0, 2.0, 0.0];
    let loads = Loads {
        tip_force_n: Vector3::new(0.1, -0.2, 0.0),
        ..Loads::default()
    };
    let fine = StaticsOptions {
        steps_per_segment: 256,
        ..StaticsOptions::default()
    };
    let a = rod
        .solve(&tensions, &loads, None, &StaticsOptions::default())
        .unwrap();
    let b = rod.solve(&tensions, &loads, None, &fine).unwrap();
    assert!(a.converged() && b.converged());
    // Measured: 2.0e-6 mm between 12 and 256 steps per segment.
    assert!(
        (a.tip_mm - b.tip_mm).norm() < 1e-4,
        "{:e}",
        (a.tip_mm - b.tip_mm).norm()
    );
}

/// The default integration (Butcher's order-6 Runge–Kutta, 12 steps per segment) against 256
/// steps on the 40 reference cases (tensions up to 5 N, tip forces up to 0.5 N): measured at
/// most 1.2e-4 mm apart, and 2.1e-3 mm at 8 steps. Classic fourth-order Runge–Kutta at 32
/// steps, the earlier default with 128 instead of 84 derivatives a segment, was 2.9e-4 mm.
#[test]
fn twelve_steps_are_within_a_fifth_of_a_micrometre_of_256_on_the_reference_cases() {
    let (_, rod) = tdcr();
    let default = StaticsOptions::default();
    assert_eq!(default.steps_per_segment, 12);
    let with = |steps_per_segment| StaticsOptions {
        steps_per_segment,
        ..default
    };
    let (mut worst, mut worst_at_8) = (0.0_f64, 0.0_f64);
    for row in reference_rows() {
        let loads = Loads {
            tip_force_n: Vector3::new(row[6], row[7], row[8]),
            ..Loads::default()
        };
        let a = rod.solve(&row[..6], &loads, None, &default).unwrap();
        let b = rod.solve(&row[..6], &loads, Some(&a), &with(256)).unwrap();
        let c = rod.solve(&row[..6], &loads, Some(&a), &with(8)).unwrap();
        assert!(a.converged() && b.converged() && c.converged(), "{row:?}");
        worst = worst.max((a.tip_mm - b.tip_mm).norm());
        worst_at_8 = worst_at_8.max((c.tip_mm - b.tip_mm).norm());
    }
    assert!(worst < 2e-4, "{worst:e} mm");
    // Sixth order: two thirds of the steps, (3/2)⁶ ≈ 11 times the error.
    assert!(
        worst_at_8 > 5.0 * worst && worst_at_8 < 5e-3,
        "{worst_at_8:e} mm at 8 steps"
    );
}

/// The tip controller's load-aware model ([`contikin::LoadAware`], what `TipController`
/// calls): on the paper's robot on the assumed spring under gravity, at 20 servo-angle sets
/// within ±15° of the control bench's and then 20 steps of a control cycle's size (0.4° a
/// servo), visited in turn with one warm state as the controller does (so both its fresh and
/// its moved-along linearizations are checked, 18 of them moved along), its tip against the
/// 32-step statics, and its Jacobian in the servo angles against central differences (0.05°)
/// of that statics' tip, column by column for the taut tendons (0.05 N or more). A slack
/// tendon's column is by design what pulling it in does once its slack is taken up, which no
/// difference at the point sees: there the fine statics must not move at all. Measured: the
/// tip within 0.06 µm, the taut columns within 7.5e-4 (relative; forward differences on 3
/// steps). Before the moved-along point was checked for tendons turning taut, one that did
/// (a slack tendon stretched by the rod's motion) left the Jacobian 96 % off.
#[test]
fn the_controllers_load_aware_model_matches_the_fine_statics() {
    use contikin::{BackboneDescription, LoadAware, LoadAwareWarm, TipModel};
    let paper = Robot::paper()
        .with_backbone(BackboneDescription::ASSUMED_PAPER_SPRING)
        .unwrap();
    let rod = Rod::from_robot(&paper).unwrap();
    let loads = Loads {
        gravity_mps2: Vector3::new(0.0, 0.0, -9.81),
        ..Loads::default()
    };
    let fine = StaticsOptions {
        steps_per_segment: 32,
        ..StaticsOptions::default()
    };
    let fine_solve = |angles: &[f64; 6]| {
        let d = paper
            .tendon_displacements_from_servo_angles(angles)
            .unwrap();
        let r = rod.solve_displacements(&d, &loads, None, &fine).unwrap();
        assert!(r.converged(), "{angles:?}");
        r
    };
    let model = LoadAware { loads };
    let mut warm = LoadAwareWarm::default();
    let base = [100.0, 85.0, 80.0, 95.0, 75.0, 110.0];
    let mut seed = 12345_u64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let h = 0.05;
    let (mut tip, mut jacobian, mut taut_columns, mut moved_along) = (0.0_f64, 0.0_f64, 0, 0);
    // 20 sets far apart, then 20 cycles of a controller's size (0.4° a servo) from the last.
    let mut angles = base;
    for k in 0..40 {
        let far = k < 20;
        angles = std::array::from_fn(|i| match (k, far) {
            (0, _) => base[i],
            (_, true) => base[i] + 30.0 * next(),
            (_, false) => angles[i] + 0.8 * next(),
        });
        let reference = fine_solve(&angles);
        let model_tip = model.tip_mm(&paper, &angles, &mut warm).unwrap();
        tip = tip.max((model_tip - reference.tip_mm).norm());
        let j = model
            .jacobian_mm_per_deg(&paper, &angles, 0.0, &mut warm)
            .unwrap();
        // A solved point's equilibrium error is the integration's (about 1e-10); a point
        // moved along by the linear response has more.
        let lin = &warm.linearized.as_ref().unwrap().2;
        moved_along += usize::from(lin.residual > 1e-8);
        for c in 0..6 {
            let (mut up, mut down) = (angles, angles);
            up[c] += h;
            down[c] -= h;
            let column = (fine_solve(&up).tip_mm - fine_solve(&down).tip_mm) / (2.0 * h);
            let tension = reference.tensions_n[c];
            if tension >= 0.05 {
                let error = (j.column(c) - column).norm() / column.norm();
                jacobian = jacobian.max(error);
                taut_columns += 1;
            } else if tension == 0.0 {
                assert!(
                    column.norm() < 1e-9,
                    "slack tendon {c} at {angles:?}: {column}"
                );
                assert!(
                    j.column(c).norm() > 0.0,
                    "slack tendon {c}: no take-up column"
                );
            }
        }
    }
    assert!(
        moved_along >= 5,
        "{moved_along} of 40 linearizations moved along"
    );
    assert!(taut_columns >= 60, "{taut_columns} taut columns");
    assert!(tip < 1e-3, "{tip:e} mm");
    assert!(jacobian < 1e-3, "{jacobian:e}");
}

/// Warm starts along a tension ramp under a side load learn how the base wrench moves with the
/// tensions (`warm_start`: the slope by secant updates, and its change along the path): they
/// land on the cold answers, and start nearer them than the straight rod's response does.
/// Measured over 40 steps: 165 against 236 iterations (201 with the slope alone).
#[test]
fn warm_starts_learn_how_the_wrench_moves_along_a_ramp() {
    let (_, rod) = tdcr();
    let o = StaticsOptions::default();
    let loads = Loads {
        tip_force_n: Vector3::new(0.2, 0.0, 0.0),
        ..Loads::default()
    };
    let ramp = |k: u32| [0.1 * f64::from(k), 0.0, 0.0, 0.0, 0.5, 0.0];
    let first = rod.solve(&ramp(0), &loads, None, &o).unwrap();
    assert!(first.warm_start.is_none());
    let (mut learned, mut straight) = (first.clone(), first);
    let (mut learned_iterations, mut straight_iterations) = (0, 0);
    for k in 1..=40 {
        learned = rod.solve(&ramp(k), &loads, Some(&learned), &o).unwrap();
        // The same start without what the ramp taught: the straight rod's response.
        straight.warm_start = None;
        straight = rod.solve(&ramp(k), &loads, Some(&straight), &o).unwrap();
        let cold = rod.solve(&ramp(k), &loads, None, &o).unwrap();
        assert!(learned.converged() && straight.converged() && cold.converged());
        assert!(learned.warm_start.is_some());
        assert!((learned.tip_mm - cold.tip_mm).norm() < 1e-6, "step {k}");
        learned_iterations += learned.iterations;
        straight_iterations += straight.iterations;
    }
    assert!(
        learned_iterations < straight_iterations,
        "{learned_iterations} learned vs {straight_iterations} straight"
    );
}

#[test]
fn bad_inputs_are_errors_and_never_a_false_converged() {
    let (_, rod) = tdcr();
    let o = StaticsOptions::default();
    let refused = |tensions: &[f64], loads: &Loads, why: &str| {
        let e = rod.solve(tensions, loads, None, &o).unwrap_err();
        assert!(e.to_string().contains(why), "{e}");
    };
    refused(&[1.0; 5], &Loads::default(), "expected 6 values, got 5");
    let pushing = [1.0, -1.0, 0.0, 0.0, 0.0, 0.0];
    refused(&pushing, &Loads::default(), "a tendon can only pull");
    let nan_tension = [f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0];
    refused(&nan_tension, &Loads::default(), "got NaN");
    let nan = Loads {
        tip_force_n: Vector3::new(f64::NAN, 0.0, 0.0),
        ..Loads::default()
    };
    refused(
        &[0.0; 6],
        &nan,
        "loads (tip force, tip moment, gravity): value 0 is not finite",
    );
    // One iteration cannot reach 1e-10 from the straight guess under a large side load (with
    // tendons alone it can: the straight guess is then nearly exact, the base only reacting to
    // the tendons' pull).
    let short = StaticsOptions {
        max_iterations: 1,
        ..o
    };
    let side = Loads {
        tip_force_n: Vector3::new(0.5, 0.0, 0.0),
        ..Loads::default()
    };
    let r = rod
        .solve(&[5.0, 0.0, 0.0, 0.0, 5.0, 0.0], &side, None, &short)
        .unwrap();
    assert!(!r.converged() && r.residual_n.is_finite() && r.tip_mm.iter().all(|v| v.is_finite()));
}

/// The 40 cases of `tests/data/tdcr_reference.csv`: every one converges cold (the reference
/// converged on 26), and where the reference converged tightly (sum of squared residuals below
/// 1e-12; looser ones are off by up to 2 mm, the reference's own residual times the tip's
/// compliance) the tips of the model as published ([`Rod::as_published`]) agree to
/// micrometres. The default rod, whose tendons also load the middle disk where they turn,
/// converges on all 40 and differs from the reference by up to 1.7 mm (measured), where a
/// tip force twists the rod: that is the turns' load, not integration error.
#[test]
fn tips_agree_with_the_published_reference_to_micrometres() {
    let (_, rod) = tdcr();
    let rows = reference_rows();
    assert_eq!(rows.len(), 40);
    let (mut compared, mut worst, mut turned) = (0, 0.0_f64, 0.0_f64);
    for row in &rows {
        let loads = Loads {
            tip_force_n: Vector3::new(row[6], row[7], row[8]),
            ..Loads::default()
        };
        let o = StaticsOptions::default();
        let published = rod
            .as_published()
            .solve(&row[..6], &loads, None, &o)
            .unwrap();
        assert!(published.converged(), "{row:?}: {published:?}");
        let balanced = rod.solve(&row[..6], &loads, None, &o).unwrap();
        assert!(balanced.converged(), "{row:?}: {balanced:?}");
        if row[9] == 1.0 && row[10] < 1e-12 {
            let reference = Vector3::new(row[11], row[12], row[13]);
            worst = worst.max((published.tip_mm - reference).norm());
            turned = turned.max((balanced.tip_mm - reference).norm());
            compared += 1;
        }
    }
    // Measured: 23 cases compared, largest difference 1.9e-3 mm (the reference's own
    // integration error, mostly: 256 steps here move the tips by at most 1.2e-4 mm).
    assert!(compared >= 20, "{compared}");
    assert!(worst < 5e-3, "largest difference {worst} mm");
    assert!(
        turned > 0.1 && turned < 3.0,
        "the turns move the tips by {turned} mm"
    );
}

/// Maxwell–Betti's reciprocity, which any conservative model obeys: on a two-segment robot
/// bent and twisted by its tendons, how far the tip moves per newton of tension equals how far
/// the tendon shortens per newton of tip force, and the tendons' compliance ∂sᵢ/∂τⱼ is
/// symmetric; by central differences of converged solves, within 1e-5 of their size
/// (measured: 8e-7 at worst, with no load and with tip forces of 0.05 N). The model as
/// published misses both by 3.5e-4 under a tip force (5.7e-5 reciprocity with none): its
/// tendons turn at the middle disk without loading it.
#[test]
fn tip_and_tendons_are_reciprocal() {
    let holes = [0.0, 90.0 * DEG, 200.0 * DEG];
    let s = contikin::Segment::new(100.0, 5.0, 2.5, &holes, contikin::Actuator::paper()).unwrap();
    let robot = Robot::new(
        [s.clone(), s],
        contikin::Convention::TorsionFree,
        contikin::Coupling::PassThrough,
    )
    .unwrap();
    let backbone = Backbone {
        stiffness: niti(),
        mass_g: 0.0,
    };
    let balanced = Rod::new(&robot, [backbone; 2]).unwrap();
    let o = StaticsOptions::default();
    let taus = [2.0, 1.0, 0.5, 0.7, 0.3, 1.2];
    let h = 1e-4;
    // How far tip-per-tension is from shortening-per-force, and the compliance from its
    // transpose, each relative to its size.
    let misses = |rod: &Rod<2>, force: Vector3<f64>| {
        let at = |t: &[f64; 6], f: Vector3<f64>| {
            let loads = Loads {
                tip_force_n: f,
                ..Loads::default()
            };
            let r = rod.solve(t, &loads, None, &o).unwrap();
            assert!(r.converged(), "{:?}", r.status);
            r
        };
        let mut tip_per_tension = contikin::nalgebra::SMatrix::<f64, 3, 6>::zeros();
        let mut compliance = contikin::nalgebra::SMatrix::<f64, 6, 6>::zeros();
        for c in 0..6 {
            let (mut up, mut down) = (taus, taus);
            up[c] += h;
            down[c] -= h;
            let (a, b) = (at(&up, force), at(&down, force));
            tip_per_tension.set_column(c, &((a.tip_mm - b.tip_mm) / (2.0 * h)));
            for i in 0..6 {
                compliance[(i, c)] =
                    (a.tendon_displacements_mm[i] - b.tendon_displacements_mm[i]) / (2.0 * h);
            }
        }
        let mut shortening_per_force = contikin::nalgebra::SMatrix::<f64, 6, 3>::zeros();
        for c in 0..3 {
            let (mut up, mut down) = (force, force);
            up[c] += h;
            down[c] -= h;
            let (a, b) = (at(&taus, up), at(&taus, down));
            for i in 0..6 {
                shortening_per_force[(i, c)] =
                    (a.tendon_displacements_mm[i] - b.tendon_displacements_mm[i]) / (2.0 * h);
            }
        }
        (
            (tip_per_tension.transpose() - shortening_per_force).norm()
                / shortening_per_force.norm(),
            (compliance - compliance.transpose()).norm() / compliance.norm(),
        )
    };
    for force in [
        Vector3::zeros(),
        Vector3::new(0.05, 0.0, 0.0),
        Vector3::new(0.0, 0.05, -0.05),
    ] {
        let (reciprocity, symmetry) = misses(&balanced, force);
        assert!(
            reciprocity < 1e-5 && symmetry < 1e-5,
            "{force:?}: {reciprocity:e}, {symmetry:e}"
        );
    }
    let (reciprocity, symmetry) = misses(&balanced.as_published(), Vector3::new(0.0, 0.05, -0.05));
    assert!(
        reciprocity > 1e-4 && symmetry > 1e-4,
        "{reciprocity:e}, {symmetry:e}"
    );
}

mod convergence {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(96))]

        /// The mechanics issue's convergence target beyond the 40 seeded cases: cold solves on
        /// fresh random tensions up to 5 N (a quarter of them slack) and tip forces up to
        /// 0.5 N in any direction all converge, to an equilibrium within the tolerance.
        #[test]
        fn cold_solves_converge_on_random_tensions_and_tip_forces(
            taus in proptest::array::uniform6(prop_oneof![1 => Just(0.0), 3 => 0.0..5.0f64]),
            direction in proptest::array::uniform3(-1.0..1.0f64),
            size in 0.0..0.5f64,
        ) {
            let (_, rod) = tdcr();
            let d = Vector3::from(direction);
            prop_assume!(d.norm() > 1e-3);
            let loads = Loads { tip_force_n: d.normalize() * size, ..Loads::default() };
            let o = StaticsOptions::default();
            let r = rod.solve(&taus, &loads, None, &o).unwrap();
            prop_assert!(r.converged(), "{:?} {:?}: {:?}", taus, loads.tip_force_n, r.status);
            let scale = 1.0 + taus.iter().sum::<f64>() + size;
            prop_assert!(r.residual_n <= o.tolerance * scale, "{}", r.residual_n);
            prop_assert!(r.tip_mm.iter().all(|v| v.is_finite()));
        }
    }
}

mod displacement_control {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]

        /// Solve with tensions, command the displacements that produced, solve again: the
        /// same tensions and tip. Tendons that were slack are commanded 0.5 mm less, so they
        /// stay slack with no tension.
        #[test]
        fn displacement_control_reproduces_the_tension_controlled_solution(
            taus in proptest::array::uniform6(prop_oneof![Just(0.0), 0.2..4.0f64]),
            fx in -0.2..0.2f64,
        ) {
            let (_, rod) = tdcr();
            let loads = Loads { tip_force_n: Vector3::new(fx, 0.0, 0.0), ..Loads::default() };
            let o = StaticsOptions::default();
            let by_tension = rod.solve(&taus, &loads, None, &o).unwrap();
            prop_assert!(by_tension.converged());
            let commands = commands_keeping_slack(&taus, &by_tension);
            let by_displacement = rod.solve_displacements(&commands, &loads, None, &o).unwrap();
            prop_assert!(by_displacement.converged(), "{:?}", by_displacement);
            for (a, b) in by_displacement.tensions_n.iter().zip(&taus) {
                prop_assert!((a - b).abs() < 1e-6, "{a} vs {b}");
            }
            let moved = (by_displacement.tip_mm - by_tension.tip_mm).norm();
            // The solves stop at 1e-10 of the load scale: measured up to 1.7e-6 mm apart.
            prop_assert!(moved < 1e-5, "tip moved {moved:e} mm; tensions {:?}", by_displacement.tensions_n);
        }
    }

    #[test]
    fn a_tendon_let_out_further_than_its_path_goes_slack() {
        let (_, rod) = tdcr();
        let o = StaticsOptions::default();
        // Tendon 1 pulled in 3 mm bends segment 1; tendon 2 let out 5 mm, far more than the
        // bend lengthens its path.
        let r = rod
            .solve_displacements(
                &[3.0, -5.0, 0.0, 0.0, 0.0, 0.0],
                &Loads::default(),
                None,
                &o,
            )
            .unwrap();
        assert!(r.converged());
        assert_eq!(r.tensions_n[1], 0.0);
        assert!(
            r.tendon_displacements_mm[1] > -5.0,
            "{:?}",
            r.tendon_displacements_mm
        );
        assert!((r.tendon_displacements_mm[0] - 3.0).abs() < 1e-6);
        // Tendon 3 (at 210°, on the far side) was commanded 0: the bend would lengthen its
        // path, so it is taut and holds back.
        assert!(r.tensions_n[2] > 0.0 && (r.tendon_displacements_mm[2]).abs() < 1e-6);
    }

    #[test]
    fn warm_starts_follow_a_displacement_ramp() {
        let (_, rod) = tdcr();
        let o = StaticsOptions::default();
        let mut previous = None::<contikin::StaticsResult>;
        for k in 0..=20 {
            let d = 0.2 * f64::from(k);
            let r = rod
                .solve_displacements(
                    &[d, 0.0, 0.0, 0.0, d / 2.0, 0.0],
                    &Loads::default(),
                    previous.as_ref(),
                    &o,
                )
                .unwrap();
            assert!(r.converged(), "step {k}: {r:?}");
            assert!((r.tendon_displacements_mm[0] - d).abs() < 1e-6);
            previous = Some(r);
        }
    }
}

mod sensitivity {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(16))]

        /// The load-aware Jacobian of the tip in the tendon displacements against central
        /// differences of full displacement-controlled solves, under a tip force: the taut
        /// tendons' columns agree (measured up to 1.6e-3 of the largest column over 256
        /// cases, 4e-4 on the regression case with every tendon taut, where forward
        /// differences, as before, reached 1.0e-2). A slack tendon's column is what pulling it in
        /// does once its slack is taken up: against forward differences from the command
        /// that just takes it up (within 3 %, the one-sided difference), while moving the
        /// command of a clearly slack tendon moves nothing.
        #[test]
        fn displacement_jacobian_matches_central_differences(
            taus in proptest::array::uniform6(prop_oneof![1 => Just(0.0), 3 => 0.3..4.0f64]),
            fx in -0.3..0.3f64,
        ) {
            let (_, rod) = tdcr();
            let loads = Loads { tip_force_n: Vector3::new(fx, 0.0, 0.0), ..Loads::default() };
            let o = StaticsOptions::default();
            let by_tension = rod.solve(&taus, &loads, None, &o).unwrap();
            prop_assume!(by_tension.converged());
            // Slack tendons commanded 0.5 mm less than their path: clearly slack.
            let commands = commands_keeping_slack(&taus, &by_tension);
            let at = rod.solve_displacements(&commands, &loads, None, &o).unwrap();
            prop_assert!(at.converged());
            let j = rod.displacement_jacobian(&at, &loads, &o);
            let h = 1e-4;
            let mut worst: f64 = 0.0;
            let scale = (0..6).map(|c| j.column(c).norm()).fold(0.0, f64::max);
            let tip = |d: &[f64]| {
                let r = rod.solve_displacements(d, &loads, Some(&at), &o).unwrap();
                assert!(r.converged());
                r.tip_mm
            };
            for c in 0..6 {
                let mut up = commands.clone();
                let mut down = commands.clone();
                up[c] += h;
                down[c] -= h;
                let fd = (tip(&up) - tip(&down)) / (2.0 * h);
                if taus[c] == 0.0 {
                    prop_assert!(fd.norm() < 1e-9, "slack tendon {c} moves the tip: {fd}");
                    // From the command that takes its slack up exactly, pulled in further.
                    let mut taken_up = commands.clone();
                    taken_up[c] = by_tension.tendon_displacements_mm[c];
                    let base = tip(&taken_up);
                    taken_up[c] += 1e-3;
                    let pulled = (tip(&taken_up) - base) / 1e-3;
                    prop_assert!(
                        (pulled - j.column(c)).norm() < 0.03 * scale,
                        "slack tendon {c}: pulled {pulled}, Jacobian {}", j.column(c)
                    );
                } else {
                    worst = worst.max((fd - j.column(c)).norm() / scale);
                }
            }
            prop_assert!(worst < 1e-2, "relative error {worst:e}");
        }
    }

    /// A linearization moved along by the tendons' linear response (no solve) matches the
    /// one at the solved equilibrium. On the stiff NiTi robot 5 µm on two tendons already
    /// moves the tensions by 0.2 N: the predicted tensions agree to 6e-4 N, the Jacobians
    /// within 1e-2 (relative; measured 3e-3), and the predicted point is an equilibrium to
    /// 1e-5 of the load scale (measured 8e-7). After 2 mm its error says to solve again.
    #[test]
    fn a_relinearized_point_matches_the_solved_one_for_small_moves() {
        let (_, rod) = tdcr();
        let loads = Loads {
            tip_force_n: Vector3::new(0.1, 0.0, 0.0),
            ..Loads::default()
        };
        let o = StaticsOptions::default();
        // Every tendon taut: the displacements of a tension-controlled solve.
        let by_tension = rod
            .solve(&[2.0, 0.5, 0.6, 1.0, 0.3, 0.4], &loads, None, &o)
            .unwrap();
        let d = by_tension.tendon_displacements_mm.clone();
        let at = rod.solve_displacements(&d, &loads, None, &o).unwrap();
        assert!(
            at.tensions_n.iter().all(|t| *t > 0.0),
            "{:?}",
            at.tensions_n
        );
        let lin = rod.linearize(&at, &loads, &o);
        for (step, tolerance) in [(0.005, 1e-2), (2.0, f64::INFINITY)] {
            let change = [step, 0.0, -step / 2.0, 0.0, 0.0, 0.0];
            let predicted = rod.relinearize(&lin, &change, &loads, &o);
            let d2: Vec<f64> = d.iter().zip(&change).map(|(v, c)| v + c).collect();
            let solved = rod.solve_displacements(&d2, &loads, Some(&at), &o).unwrap();
            let exact = rod.linearize(&solved, &loads, &o);
            let error = (predicted.jacobian - exact.jacobian).norm() / exact.jacobian.norm();
            if tolerance.is_finite() {
                assert!(error < tolerance, "Jacobian off by {error:e}");
                assert!(
                    predicted.residual < 1e-5,
                    "residual {:e}",
                    predicted.residual
                );
            } else {
                assert!(
                    predicted.residual > 1e-3,
                    "a 2 mm move predicted to {:e}",
                    predicted.residual
                );
            }
        }
    }
}

mod robot_files {
    use contikin::{BackboneDescription, Error, Robot, RobotDescription, Rod};

    #[test]
    fn a_robot_file_carries_the_backbone_and_the_masses() {
        let text = Robot::tdcr_modeling().segments()[0].clone();
        assert_eq!(text.mass_g, 0.0);
        let toml_text = toml::to_string(&RobotDescription::from(Robot::tdcr_modeling())).unwrap();
        assert!(
            toml_text.contains("[backbone]") && toml_text.contains("youngs_modulus_mpa = 60000.0"),
            "{toml_text}"
        );
        let back: Robot<2> = toml::from_str(&toml_text).unwrap();
        assert_eq!(back, Robot::tdcr_modeling());
        assert_eq!(Rod::from_robot(&back).unwrap(), Rod::tdcr_modeling());
        // A segment's own backbone wins over the robot's: twice the radius, 16 times EI.
        let mut d = RobotDescription::from(Robot::tdcr_modeling());
        d.segments[1].backbone = Some(BackboneDescription::round_rod(60e3, 0.3, 1.0));
        d.segments[1].mass_g = 2.0;
        let stiff: Robot<2> = d.try_into().unwrap();
        let rod = Rod::from_robot(&stiff).unwrap();
        assert_ne!(rod, Rod::tdcr_modeling());
    }

    #[test]
    fn the_papers_robot_says_which_stiffness_it_lacks() {
        let paper = Robot::paper();
        assert_eq!(paper.segments()[0].mass_g, 37.6); // Table 1
        let err = Rod::from_robot(&paper).unwrap_err();
        let text = err.to_string();
        assert!(
            text.starts_with("segment 0: backbone: no backbone stiffness"),
            "{text}"
        );
        for name in ["youngs_modulus_mpa", "bending_stiffness_nmm2", "[backbone]"] {
            assert!(text.contains(name), "{text}");
        }
    }

    #[test]
    fn incomplete_mixed_or_misspelt_backbones_are_errors() {
        let half = BackboneDescription {
            youngs_modulus_mpa: Some(60e3),
            ..BackboneDescription::default()
        };
        assert!(matches!(
            half.stiffness(1),
            Err(Error::Backbone { segment: 1, .. })
        ));
        let mixed = BackboneDescription {
            bending_stiffness_nmm2: Some(1e4),
            ..BackboneDescription::round_rod(60e3, 0.3, 0.5)
        };
        assert!(
            mixed
                .stiffness(0)
                .unwrap_err()
                .to_string()
                .contains("not both")
        );
        let negative = BackboneDescription::round_rod(-1.0, 0.3, 0.5);
        let e = Robot::paper().with_backbone(negative).unwrap_err();
        assert!(
            e.to_string()
                .contains("youngs_modulus_mpa and radius_mm must be finite and > 0"),
            "{e}"
        );
        let typo = toml::to_string(&RobotDescription::from(Robot::tdcr_modeling()))
            .unwrap()
            .replace("poisson_ratio", "poisson_ration");
        let err = toml::from_str::<RobotDescription>(&typo)
            .unwrap_err()
            .to_string();
        assert!(err.contains("unknown field `poisson_ration`"), "{err}");
    }
}

mod inverse {
    use super::*;
    use contikin::{BackboneDescription, InverseStaticsOptions};

    /// The paper's robot on the demo's assumed spring, with axial stiffness `axial_n` (N;
    /// the demo's is 2e4).
    fn spring_robot_with(axial_n: f64) -> (Robot<2>, Rod<2>) {
        let spring = BackboneDescription {
            axial_stiffness_n: Some(axial_n),
            ..BackboneDescription::ASSUMED_PAPER_SPRING
        };
        let robot = Robot::paper().with_backbone(spring).unwrap();
        let rod = Rod::from_robot(&robot).unwrap();
        (robot, rod)
    }

    fn spring_robot() -> (Robot<2>, Rod<2>) {
        spring_robot_with(2e4)
    }

    fn gravity() -> Loads {
        Loads {
            gravity_mps2: Vector3::new(0.0, 0.0, -9.81),
            ..Loads::default()
        }
    }

    /// The paper's robot on an assumed spring backbone under its own weight: for targets
    /// across its workspace, the commands found put the loaded tip on the target, checked by
    /// a fresh (cold) forward solve of those commands; every tendon holds at least the
    /// pretension, one per segment about it (the least total tension); the CC answer
    /// alone misses.
    #[test]
    fn commands_found_under_load_reach_the_target_in_a_fresh_forward_solve() {
        let (robot, rod) = spring_robot();
        let loads = gravity();
        let options = InverseStaticsOptions::default();
        let reachable =
            |flat: [f64; 4]| robot.tip_position(&contikin::Config::<2>::from_flat(&flat).unwrap());
        for target in [
            Vector3::new(100.0, -100.0, 230.0),
            reachable([0.5, 0.4, 3.0, 0.9]),
            reachable([2.5, 1.2, 0.3, 1.0]),
            reachable([4.0, 0.2, 1.0, 0.2]),
        ] {
            let r = rod
                .solve_inverse(&robot, &target, &loads, None, &options)
                .unwrap();
            assert!(
                r.converged,
                "{target:?}: {} mm after {} iterations",
                r.residual_mm, r.iterations
            );
            let miss = r.cc_miss_mm.unwrap();
            assert!(miss > 0.1, "{miss}"); // 0.8 to 6 mm here
            // The least tendon of each segment sits at the pretension, up to the smoothing
            // of the tension rule (w·ln 2 = 0.014 N at most).
            for group in r.statics.tensions_n.chunks(3) {
                let least = group.iter().copied().fold(f64::INFINITY, f64::min);
                let above = least - options.min_tension_n;
                assert!((0.0..0.014).contains(&above), "{group:?}");
            }
            let again = rod
                .solve_displacements(
                    &r.tendon_displacements_mm,
                    &loads,
                    None,
                    &StaticsOptions::default(),
                )
                .unwrap();
            assert!(again.converged());
            assert!((again.tip_mm - target).norm() < 2e-3, "{:?}", again.tip_mm);
            for (a, b) in again.tensions_n.iter().zip(&r.statics.tensions_n) {
                assert!((a - b).abs() < 1e-4, "{a} vs {b} N");
            }
        }
    }

    /// Along a path, each point started from the one before: every point converges, in fewer
    /// iterations than a cold start, to the answer a cold start finds for the same target
    /// within the tolerance of the tips (the redundancy may resolve differently, the tip not).
    #[test]
    fn warm_starts_follow_a_line_under_load() {
        let (robot, rod) = spring_robot();
        let loads = gravity();
        let options = InverseStaticsOptions {
            report_cc_miss: false,
            ..InverseStaticsOptions::default()
        };
        let mut previous = None;
        let (mut warm_iterations, mut cold_iterations) = (0, 0);
        // A path inside the workspace: the tips of configurations moving along a straight
        // line in configuration space (about 1.5 mm apart).
        for k in 0..20 {
            let s = f64::from(k) / 19.0;
            let q = [0.5 + 0.3 * s, 0.6, 2.0 + 0.2 * s, 0.7 - 0.1 * s];
            let target = robot.tip_position(&contikin::Config::<2>::from_flat(&q).unwrap());
            let r = rod
                .solve_inverse(&robot, &target, &loads, previous.as_ref(), &options)
                .unwrap();
            assert!(r.converged, "point {k}: {} mm", r.residual_mm);
            assert!(r.cc_miss_mm.is_none());
            let cold = rod
                .solve_inverse(&robot, &target, &loads, None, &options)
                .unwrap();
            assert!(cold.converged);
            assert!((cold.statics.tip_mm - r.statics.tip_mm).norm() < 2e-3);
            if k > 0 {
                warm_iterations += r.iterations;
                cold_iterations += cold.iterations;
            }
            previous = Some(r);
        }
        // Measured: 54 warm against 84 cold iterations over the 19 steps.
        assert!(
            warm_iterations < cold_iterations,
            "{warm_iterations} warm vs {cold_iterations} cold"
        );
    }

    /// A ten times softer axial spring (EA = 2e3 N: the backbone shortens by 1.5 % under the
    /// tendons): the CC answer misses by 32 mm, and the previous iteration (displacement
    /// solves through a Broyden-updated CC Jacobian) stopped 19 mm off; the reduced Newton
    /// iteration, whose Jacobian comes from the rod, gets there.
    #[test]
    fn a_soft_axial_spring_far_from_the_cc_model_still_converges() {
        let (robot, rod) = spring_robot_with(2e3);
        let target = Vector3::new(100.0, -100.0, 230.0);
        let r = rod
            .solve_inverse(
                &robot,
                &target,
                &gravity(),
                None,
                &InverseStaticsOptions::default(),
            )
            .unwrap();
        assert!(r.converged, "{} mm", r.residual_mm);
        assert_eq!(r.status, contikin::StaticsStatus::Converged);
        assert!(r.cc_miss_mm.unwrap() > 30.0, "{:?}", r.cc_miss_mm);
        // The same target with one iteration: not converged, and the status says why.
        let one = InverseStaticsOptions {
            max_iterations: 1,
            ..InverseStaticsOptions::default()
        };
        let short = rod
            .solve_inverse(&robot, &target, &gravity(), None, &one)
            .unwrap();
        assert!(!short.converged && short.residual_mm > one.tolerance_mm);
        assert_eq!(short.status, contikin::StaticsStatus::MaxIterations);
    }

    #[test]
    fn a_target_outside_the_cc_workspace_or_bad_options_are_errors() {
        let robot = Robot::tdcr_modeling();
        let rod = Rod::from_robot(&robot).unwrap();
        let far = Vector3::new(0.0, 0.0, 500.0);
        let o = InverseStaticsOptions::default();
        let err = rod
            .solve_inverse(&robot, &far, &Loads::default(), None, &o)
            .unwrap_err();
        assert!(
            err.to_string()
                .starts_with("target is 300 mm from the nearest point"),
            "{err}"
        );
        let near = Vector3::new(40.0, 30.0, 170.0);
        for (bad, why) in [
            (
                InverseStaticsOptions {
                    min_tension_n: -1.0,
                    ..o
                },
                "min_tension_n must be finite and within [0, 1000], got -1",
            ),
            (
                InverseStaticsOptions {
                    tolerance_mm: 0.0,
                    ..o
                },
                "tolerance_mm must be finite and within",
            ),
            (
                InverseStaticsOptions {
                    min_tension_n: f64::NAN,
                    ..o
                },
                "min_tension_n must be finite and within [0, 1000], got NaN",
            ),
        ] {
            let e = rod
                .solve_inverse(&robot, &near, &Loads::default(), None, &bad)
                .unwrap_err();
            assert!(e.to_string().contains(why), "{e}");
        }
    }
}

mod tendon_compliance {
    use super::*;
    use contikin::RobotDescription;

    /// A compliant tendon: the same tensions give the same shape, and the servo must pull the
    /// tendon in further by its stretch, exactly path·(1 − 1/(1 + τ/EA)); displacement control
    /// of those commands finds the tensions and the shape again.
    #[test]
    fn a_stretching_tendon_needs_its_stretch_pulled_in_and_round_trips() {
        let (robot, stiff) = one_segment(100.0, 8.0, 0.0);
        let mut d = RobotDescription::from(robot);
        let ea = 500.0; // N: a soft tendon, 0.6 % stretch at 3 N
        for t in d.segments[0].tendons.iter_mut() {
            t.stiffness_n = Some(ea);
        }
        let robot: Robot<1> = Robot::try_from(d).unwrap();
        let soft = Rod::new(
            &robot,
            [Backbone {
                stiffness: niti(),
                mass_g: 0.0,
            }],
        )
        .unwrap();
        let o = StaticsOptions::default();
        let taus = [3.0, 0.0, 0.0];
        let a = stiff.solve(&taus, &Loads::default(), None, &o).unwrap();
        let b = soft.solve(&taus, &Loads::default(), None, &o).unwrap();
        assert!((a.tip_mm - b.tip_mm).norm() < 1e-12);
        // The path of tendon 0: straight length minus the inextensible shortening.
        let path = 100.0 - a.tendon_displacements_mm[0];
        let stretch = path * (1.0 - 1.0 / (1.0 + 3.0 / ea));
        assert!(
            (b.tendon_displacements_mm[0] - a.tendon_displacements_mm[0] - stretch).abs() < 1e-12
        );
        assert!(stretch > 0.5, "{stretch} mm");
        // Unloaded tendons do not stretch.
        assert_eq!(a.tendon_displacements_mm[1], b.tendon_displacements_mm[1]);
        let commands: Vec<f64> = b
            .tendon_displacements_mm
            .iter()
            .enumerate()
            .map(|(i, d)| if i == 0 { *d } else { d - 0.5 })
            .collect();
        let back = soft
            .solve_displacements(&commands, &Loads::default(), None, &o)
            .unwrap();
        assert!(back.converged());
        assert!(
            (back.tensions_n[0] - 3.0).abs() < 1e-6,
            "{:?}",
            back.tensions_n
        );
        assert!((back.tip_mm - b.tip_mm).norm() < 1e-5);
        // A stiffness that is not positive is refused.
        let mut bad = RobotDescription::from(robot.clone());
        bad.segments[0].tendons[1].stiffness_n = Some(-1.0);
        let e = Robot::<1>::try_from(bad).unwrap_err();
        assert!(e.to_string().contains("stiffness_n"), "{e}");
    }
}

mod end_masses {
    use super::*;
    use contikin::RobotDescription;

    /// A point mass at a segment's end (its disk; on the last one the tip tool): at the tip it
    /// is exactly a tip force m·g; at the end of the first of two equal segments it bends the
    /// cantilever as a point load at a = L/2 does, δ = F·a²(3L − a)/(6EI) at the tip (plus
    /// the shear F·a/GA), and a robot file carries it.
    #[test]
    fn an_end_mass_weighs_where_it_sits() {
        let base = Robot::tdcr_modeling();
        let g = Vector3::new(-9.81, 0.0, 0.0);
        let gravity = Loads {
            gravity_mps2: g,
            ..Loads::default()
        };
        let with = |segment: usize, grams: f64| {
            let mut d = RobotDescription::from(base.clone());
            d.segments[segment].end_mass_g = grams;
            Rod::from_robot(&Robot::<2>::try_from(d).unwrap()).unwrap()
        };
        let o = StaticsOptions::default();
        let tool = with(1, 0.1).solve(&[0.0; 6], &gravity, None, &o).unwrap();
        let pushed = Rod::from_robot(&base)
            .unwrap()
            .solve(
                &[0.0; 6],
                &Loads {
                    tip_force_n: g * 1e-4,
                    ..Loads::default()
                },
                None,
                &o,
            )
            .unwrap();
        assert!(
            (tool.tip_mm - pushed.tip_mm).norm() < 1e-12,
            "{} vs {}",
            tool.tip_mm,
            pushed.tip_mm
        );
        let disk = with(0, 0.1).solve(&[0.0; 6], &gravity, None, &o).unwrap();
        assert!(disk.converged());
        let k = niti();
        let (f, a, l) = (9.81e-4, 100.0, 200.0);
        let expected = f * a * a * (3.0 * l - a) / (6.0 * k.bending_nmm2) + f * a / k.shear_n;
        assert_relative(-disk.tip_mm.x, expected, 1e-4);
        let mut d = RobotDescription::from(base.clone());
        d.segments[0].end_mass_g = 0.1;
        let text = toml::to_string(&d).unwrap();
        assert!(text.contains("end_mass_g = 0.1"), "{text}");
        let back: RobotDescription = toml::from_str(&text).unwrap();
        assert_eq!(back.segments[0].end_mass_g, 0.1);
        d.segments[0].end_mass_g = -1.0;
        let e = Robot::<2>::try_from(d).unwrap_err();
        assert!(e.to_string().contains("end_mass_g"), "{e}");
    }

    /// A point mass along a segment weighs where it sits: 0.1 g at a = 0.3 L of the tdcr
    /// robot's first segment bends the cantilever as a point load there,
    /// δ = F·a²(3L − a)/(6EI) + F·a/GA at the tip (within 1e-4, the span's steps snapped to
    /// the mass); one at the segment's end is its end mass exactly; two masses add up as the
    /// linear beam says; a robot file carries them, and one beyond the segment is refused.
    #[test]
    fn a_point_mass_along_a_segment_weighs_where_it_sits() {
        let base = Robot::tdcr_modeling();
        let g = Vector3::new(-9.81, 0.0, 0.0);
        let gravity = Loads {
            gravity_mps2: g,
            ..Loads::default()
        };
        let o = StaticsOptions::default();
        let with = |masses: &[(f64, f64)]| {
            let mut d = RobotDescription::from(base.clone());
            for &(at_mm, mass_g) in masses {
                d.segments[0]
                    .point_masses
                    .push(contikin::PointMass { at_mm, mass_g })
                    .unwrap();
            }
            let rod = Rod::from_robot(&Robot::<2>::try_from(d).unwrap()).unwrap();
            let r = rod.solve(&[0.0; 6], &gravity, None, &o).unwrap();
            assert!(r.converged());
            r.tip_mm
        };
        let k = niti();
        let (f, l) = (9.81e-4, 200.0);
        let deflection =
            |a: f64| f * a * a * (3.0 * l - a) / (6.0 * k.bending_nmm2) + f * a / k.shear_n;
        assert_relative(-with(&[(30.0, 0.1)]).x, deflection(30.0), 1e-4);
        // Two masses: the deflections add (a linear beam under small loads).
        assert_relative(
            -with(&[(70.0, 0.1), (30.0, 0.1)]).x,
            deflection(30.0) + deflection(70.0),
            1e-3,
        );
        // At the segment's end (where the span's last step ends): the closed form there too.
        assert_relative(-with(&[(100.0, 0.1)]).x, deflection(100.0), 1e-4);
        // A robot file carries them; one past the segment's end is refused, naming the field.
        let mut d = RobotDescription::from(base.clone());
        d.segments[0]
            .point_masses
            .push(contikin::PointMass {
                at_mm: 40.0,
                mass_g: 0.5,
            })
            .unwrap();
        let text = toml::to_string(&d).unwrap();
        assert!(text.contains("at_mm = 40.0"), "{text}");
        let back: RobotDescription = toml::from_str(&text).unwrap();
        assert_eq!(back.segments[0].point_masses, d.segments[0].point_masses);
        d.segments[0].point_masses[0].at_mm = 120.0;
        let e = Robot::<2>::try_from(d).unwrap_err();
        assert!(e.to_string().contains("point_masses at_mm"), "{e}");
    }
}

mod solver_objects {
    use super::*;
    use contikin::{
        Error, ForwardStatics, InverseStatics, InverseStaticsOptions, TendonCommand, WarmSolver,
    };

    /// Each problem in order, each from the answer before: a walk written once for any
    /// [`WarmSolver`].
    fn walk<S: WarmSolver>(solver: &S, problems: &[S::Problem]) -> Vec<S::Answer> {
        let mut out: Vec<S::Answer> = Vec::new();
        for p in problems {
            let next = solver.solve(p, out.last()).unwrap();
            out.push(next);
        }
        out
    }

    /// Options are checked when a solver is built, with the same error the methods give on
    /// each call; built, the objects answer as the methods do, and one walk serves both.
    #[test]
    fn statics_solvers_check_their_options_once_and_solve_as_the_methods_do() {
        let (robot, rod) = tdcr();
        let o = StaticsOptions::default();
        let pull = [1.0, 0.0, 0.0, 0.5, 0.0, 0.0];
        for (bad, name) in [
            (
                StaticsOptions {
                    tolerance: 0.1,
                    ..o
                },
                "tolerance",
            ),
            (
                StaticsOptions {
                    tolerance: f64::NAN,
                    ..o
                },
                "tolerance",
            ),
            (
                StaticsOptions {
                    steps_per_segment: 0,
                    ..o
                },
                "steps_per_segment",
            ),
            (
                StaticsOptions {
                    max_iterations: 0,
                    ..o
                },
                "max_iterations",
            ),
        ] {
            let e = ForwardStatics::new(&rod, bad).unwrap_err();
            assert!(
                matches!(e, Error::BadOption { name: n, .. } if n == name),
                "{e}"
            );
            let by_tension = rod.solve(&pull, &Loads::default(), None, &bad);
            let by_displacement = rod.solve_displacements(&pull, &Loads::default(), None, &bad);
            let inverse = InverseStatics::new(
                &robot,
                InverseStaticsOptions {
                    statics: bad,
                    ..Default::default()
                },
            );
            for other in [
                by_tension.unwrap_err(),
                by_displacement.unwrap_err(),
                inverse.unwrap_err(),
            ] {
                assert_eq!(other.to_string(), e.to_string());
            }
        }
        let statics = ForwardStatics::new(&rod, o).unwrap();
        let sag = Loads {
            tip_force_n: Vector3::new(0.0, 0.1, -0.2),
            ..Loads::default()
        };
        let values: contikin::TendonValues = pull.as_slice().try_into().unwrap();
        let problems = [
            (TendonCommand::TensionsN(values.clone()), sag),
            (TendonCommand::DisplacementsMm(values), sag),
        ];
        let found = walk(&statics, &problems);
        let by_tension = rod.solve(&pull, &sag, None, &o).unwrap();
        assert_eq!(found[0], by_tension);
        let by_displacement = rod.solve_displacements(&pull, &sag, Some(&by_tension), &o);
        assert_eq!(found[1], by_displacement.unwrap());
        assert!(found.iter().all(|r| r.converged()));

        let io = InverseStaticsOptions::default();
        let inverse = InverseStatics::new(&robot, io).unwrap();
        let path: Vec<_> = (0..4)
            .map(|i| (Vector3::new(40.0 + f64::from(i), 30.0, 170.0), sag))
            .collect();
        let by_object = walk(&inverse, &path);
        let mut last = None;
        for ((target, loads), found) in path.iter().zip(&by_object) {
            let r = rod.solve_inverse(&robot, target, loads, last.as_ref(), &io);
            let r = r.unwrap();
            assert!(r.converged && r.residual_mm < io.tolerance_mm);
            assert_eq!(*found, r);
            last = Some(r);
        }
    }

    /// A robot with no backbone has no inverse statics: refused when the solver is built,
    /// naming the segment.
    #[test]
    fn inverse_statics_of_a_robot_without_a_backbone_is_refused_when_built() {
        let e = InverseStatics::new(&Robot::paper(), Default::default()).unwrap_err();
        assert!(
            matches!(e, Error::Backbone { segment: 0, reason } if reason.contains("backbone")),
            "{e}"
        );
    }
}
