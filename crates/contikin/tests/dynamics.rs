//! The dynamics against references that are not the code itself: Euler–Bernoulli's first
//! mode of a cantilever, the statics' answer a damped rod settles on, and the trajectory of
//! Till, Aloi & Rucker's public tendon-robot example (their C++ built and run here; the
//! fixture is its output).

use contikin::nalgebra::Vector3;
use contikin::{
    Actuator, Backbone, Convention, Coupling, Damping, DynamicsOptions, Loads, Robot, Rod, Segment,
    Simulation, StaticsOptions, Stiffness, TendonCommand, TendonValues,
};

/// One straight segment of `length_mm` of a round rod (E in MPa, ν = 0.3, radius in mm)
/// weighing `mass_g`, three tendons at `tendon_radius_mm` (holes at 0°, 120°, 240°), each
/// with axial stiffness `tendon_ea_n` (None: inextensible).
fn one_segment(
    length_mm: f64,
    youngs_mpa: f64,
    radius_mm: f64,
    mass_g: f64,
    tendon_radius_mm: f64,
    tendon_ea_n: Option<f64>,
) -> Rod<1> {
    let third = 2.0 * std::f64::consts::PI / 3.0;
    let mut s = Segment::new(
        length_mm,
        tendon_radius_mm,
        std::f64::consts::PI,
        &[0.0, third, 2.0 * third],
        Actuator::paper(),
    )
    .unwrap();
    for t in &mut s.tendons {
        t.stiffness_n = tendon_ea_n;
    }
    let robot = Robot::new([s], Convention::TorsionFree, Coupling::Uncoupled).unwrap();
    let stiffness = Stiffness::round_rod(youngs_mpa, 0.3, radius_mm).unwrap();
    Rod::new(&robot, [Backbone { stiffness, mass_g }]).unwrap()
}

fn values(v: &[f64]) -> TendonValues {
    v.try_into().unwrap()
}

fn tensions(v: &[f64]) -> TendonCommand {
    TendonCommand::TensionsN(values(v))
}

fn displacements(v: &[f64]) -> TendonCommand {
    TendonCommand::DisplacementsMm(values(v))
}

fn tip_force(x_n: f64) -> Loads {
    Loads {
        tip_force_n: Vector3::new(x_n, 0.0, 0.0),
        ..Loads::default()
    }
}

/// Till's cantilever (his `00_Cosserat_Rod_PDE`): steel, E = 200 GPa, r = 1 mm, ρ = 8000
/// kg/m³, L = 500 mm (12.57 g). Its first mode: f₁ = (1.8751²/2π)·√(EI/(ρA·L⁴)) = 5.596 Hz.
fn steel_cantilever() -> (Rod<1>, f64) {
    let (length, radius) = (500.0, 1.0);
    let area_m2 = std::f64::consts::PI * (radius * 1e-3_f64).powi(2);
    let mass_g = 8000.0 * area_m2 * length * 1e-3 * 1e3;
    let rod = one_segment(length, 200e3, radius, mass_g, 0.5, None);
    let ei_nm2 = 200e9 * std::f64::consts::PI * (radius * 1e-3_f64).powi(4) / 4.0;
    let rho_a = mass_g * 1e-3 / (length * 1e-3);
    let f1 = 1.8751_f64.powi(2) / (2.0 * std::f64::consts::PI)
        * (ei_nm2 / (rho_a * (length * 1e-3_f64).powi(4))).sqrt();
    (rod, f1)
}

/// The cantilever released from a small tip load: the mean period between the tip's
/// downward zero crossings (s) and the tip's amplitude in its last full swing over its first.
fn free_vibration(
    rod: &Rod<1>,
    dt_s: f64,
    alpha: f64,
    steps_per_segment: usize,
    duration_s: f64,
) -> (f64, f64) {
    let options = DynamicsOptions {
        dt_s,
        alpha,
        steps_per_segment,
        ..DynamicsOptions::default()
    };
    let zero = tensions(&[0.0; 3]);
    let mut sim =
        Simulation::new(rod, Damping::default(), options, &zero, &tip_force(0.01)).unwrap();
    let start = sim.state().tip_mm.x;
    assert!(
        start > 2.0 && start < 3.0,
        "the static deflection {start} mm"
    );
    let (mut last, mut crossings, mut extremes) = (start, Vec::new(), vec![start]);
    let mut extreme = start;
    let steps = (duration_s / dt_s).round() as usize;
    for i in 1..=steps {
        let s = sim.step(&zero, &Loads::default()).unwrap();
        assert!(s.converged(), "step {i}: {:?}", s.status);
        let x = s.tip_mm.x;
        if last > 0.0 && x <= 0.0 {
            // Linear interpolation of the crossing between the two steps.
            crossings.push((i as f64 - 1.0 + last / (last - x)) * dt_s);
        }
        if (x > 0.0) != (last > 0.0) {
            extremes.push(extreme.abs());
            extreme = 0.0;
        }
        if x.abs() > extreme.abs() {
            extreme = x;
        }
        last = x;
    }
    // From the second crossing on: the release's higher modes have died down by then.
    let periods = crossings.len() - 2;
    let period = (crossings[periods + 1] - crossings[1]) / periods as f64;
    (period, extremes[extremes.len() - 1] / extremes[0])
}

/// The first mode's period against Euler–Bernoulli within 1 % at dt = 1 ms, converging as
/// dt falls (measured 2026-12-17, BDF2, from the second zero crossing on: +0.65 % at 4 ms,
/// +0.19 % at 2 ms, +0.077 % at 1 ms, the same with 8, 16 or 32 arc-length steps). BDF2's
/// numerical damping takes 3.2 % of the amplitude over 0.6 s at 2 ms, α = −0.3 2.6 %
/// (stated on `DynamicsOptions::alpha`).
#[test]
fn a_cantilevers_first_mode_has_the_euler_bernoulli_period() {
    let (rod, f1) = steel_cantilever();
    let exact = 1.0 / f1;
    let mut errors = Vec::new();
    for dt in [4e-3, 2e-3, 1e-3] {
        let (period, _) = free_vibration(&rod, dt, 0.0, 8, 1.5);
        errors.push((period - exact).abs() / exact);
    }
    eprintln!("BDF2 period error at dt = 4, 2, 1 ms: {errors:?}");
    assert!(errors[2] < 0.01, "{errors:?}");
    assert!(errors[0] > errors[1] && errors[1] > errors[2], "{errors:?}");
    // The arc-length grid is converged: 16 steps give the period of 8.
    let (fine, _) = free_vibration(&rod, 1e-3, 0.0, 16, 1.5);
    assert!(((fine - exact) / exact - errors[2]).abs() < 1e-4);
    let (bdf2, kept_bdf2) = free_vibration(&rod, 2e-3, 0.0, 8, 0.6);
    let (less, kept_less) = free_vibration(&rod, 2e-3, contikin::MIN_ALPHA, 8, 0.6);
    eprintln!("amplitude kept over 0.6 s at 2 ms: BDF2 {kept_bdf2}, α = −0.3 {kept_less}");
    for period in [bdf2, less] {
        assert!((period - exact).abs() / exact < 0.01, "{period} s");
    }
    // No damping, no drag: what is lost is the scheme's numerical damping, less for α < 0.
    assert!(
        kept_bdf2 < 0.99 && kept_less > kept_bdf2,
        "{kept_bdf2} {kept_less}"
    );
}

/// A damped rod under gravity, released from one pull to another, comes to rest on the
/// statics' answer for the new pull: within 1e-6 of its length.
#[test]
fn a_damped_release_settles_onto_the_statics() {
    let rod = one_segment(100.0, 60e3, 0.5, 5.0, 5.0, Some(2e3));
    let gravity = Loads {
        gravity_mps2: Vector3::new(0.0, -9.81, 0.0),
        ..Loads::default()
    };
    let damping = Damping {
        bending_torsion_nmm2s: 30.0,
        shear_extension_ns: 0.05,
        drag_kg_per_m2: 1e-3,
    };
    let options = DynamicsOptions {
        dt_s: 2e-3,
        ..DynamicsOptions::default()
    };
    for (from, to) in [
        (tensions(&[1.0, 0.0, 0.0]), tensions(&[0.0, 1.5, 0.2])),
        (
            displacements(&[0.8, -0.5, -0.5]),
            displacements(&[-0.5, 0.6, 0.1]),
        ),
    ] {
        let mut sim = Simulation::new(&rod, damping, options, &from, &gravity).unwrap();
        for _ in 0..400 {
            assert!(sim.step(&to, &gravity).unwrap().converged());
        }
        let statics = match &to {
            TendonCommand::TensionsN(t) => rod.solve(t, &gravity, None, &StaticsOptions::default()),
            TendonCommand::DisplacementsMm(d) => {
                rod.solve_displacements(d, &gravity, None, &StaticsOptions::default())
            }
        }
        .unwrap();
        let miss = (sim.state().tip_mm - statics.tip_mm).norm();
        assert!(
            miss < 1e-6 * rod.length_mm(),
            "{to:?}: {miss} mm off the statics"
        );
        assert!(sim.state().tip_velocity_mm_per_s.norm() < 1e-3);
        for (a, b) in sim.state().tensions_n.iter().zip(&statics.tensions_n) {
            assert!(
                (a - b).abs() < 1e-6,
                "tensions {:?} vs {:?}",
                sim.state().tensions_n,
                statics.tensions_n
            );
        }
    }
}

/// Till's tendon robot on its own parameters (DESIGN.md §6): L = 714.4 mm, E = 207 GPa,
/// r = 0.675 mm, 34 g, gravity −9.81 m/s² along x, one tendon 15.06 mm along +x (the other two
/// holes of contikin's segment let out 200 mm: always slack), Bbt = 5e-4 N·m²·s, drag 1e-4,
/// dt = 50 ms, BDF2, his ramp of 16.19 mm (`Robot::till_tendon_robot`, whose tendon
/// compliance carries his 51.8 mm of tendon between the base and the motor). His step i solves
/// with the command of t = i·dt; so does this. Over the 25 s the tip stays within 1 % of the
/// length of his (measured 4.8 mm at worst; his first-order arc-length integration puts his
/// static start 1.5 mm from the converged one).
#[test]
fn tills_tendon_robot_follows_his_trajectory() {
    let rod = Rod::from_robot(&Robot::till_tendon_robot()).unwrap();
    let gravity = Loads {
        gravity_mps2: Vector3::new(-9.81, 0.0, 0.0),
        ..Loads::default()
    };
    let damping = Damping::TILL_TENDON_ROBOT;
    let options = DynamicsOptions {
        dt_s: 0.05,
        ..DynamicsOptions::default()
    };
    let command = |t: f64| displacements(&[contikin::till_tendon_pull_mm(t), -200.0, -200.0]);
    let text = include_str!("data/till_tendon_robot_dynamics.csv");
    let reference: Vec<Vec<f64>> = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("t_s"))
        .map(|l| l.split(',').map(|x| x.trim().parse().unwrap()).collect())
        .collect();
    assert_eq!(reference.len(), 500);
    let mut sim = Simulation::new(&rod, damping, options, &command(0.0), &gravity).unwrap();
    let mut worst: f64 = 0.0;
    let mut swing = (f64::INFINITY, f64::NEG_INFINITY);
    for row in &reference {
        let s = sim.step(&command(row[0]), &gravity).unwrap();
        assert!(s.converged(), "t = {}: {:?}", row[0], s.status);
        assert!(s.tensions_n[0] >= 0.0 && s.tensions_n[1] == 0.0);
        let theirs = Vector3::new(row[1], row[2], row[3]);
        worst = worst.max((s.tip_mm - theirs).norm());
        swing = (swing.0.min(s.tip_mm.x), swing.1.max(s.tip_mm.x));
    }
    eprintln!("worst tip distance from Till's trajectory: {worst} mm; tip x in {swing:?} mm");
    assert!(worst < 0.01 * rod.length_mm(), "{worst} mm");
    // It does swing: his tip goes from x = −267 to +329 mm.
    assert!(swing.0 < -250.0 && swing.1 > 310.0, "{swing:?}");
}

/// Displacement control in time: a tendon let out goes slack (tension exactly 0, its path
/// shorter than the command allows) and takes up again without a jump; no tension is ever
/// negative.
#[test]
fn a_tendon_let_out_goes_slack_and_takes_up_without_a_jump() {
    let rod = one_segment(100.0, 60e3, 0.5, 5.0, 5.0, Some(2e3));
    let gravity = Loads {
        gravity_mps2: Vector3::new(0.0, 0.0, -9.81),
        ..Loads::default()
    };
    let damping = Damping {
        bending_torsion_nmm2s: 10.0,
        ..Damping::default()
    };
    let options = DynamicsOptions::default();
    // Tendon 0 pulled 1 mm, let out to −1 mm over 0.2 s, held, pulled back over 0.2 s.
    let pulled = |t: f64| {
        if t < 0.1 {
            1.0
        } else if t < 0.3 {
            1.0 - 2.0 * (t - 0.1) / 0.2
        } else if t < 0.5 {
            -1.0
        } else if t < 0.7 {
            -1.0 + 2.0 * (t - 0.5) / 0.2
        } else {
            1.0
        }
    };
    let command = |t: f64| displacements(&[pulled(t), -0.5, -0.5]);
    let mut sim = Simulation::new(&rod, damping, options, &command(0.0), &gravity).unwrap();
    let (mut slack_steps, mut largest_move, mut last) = (0, 0.0_f64, sim.state().tip_mm);
    for i in 1..=900 {
        let t = i as f64 * options.dt_s;
        let s = sim.step(&command(t), &gravity).unwrap();
        assert!(s.converged(), "t = {t}: {:?}", s.status);
        assert!(s.tensions_n.iter().all(|&x| x >= 0.0), "{:?}", s.tensions_n);
        if s.tensions_n[0] == 0.0 {
            slack_steps += 1;
            // Slack: the path asks less than the command lets out.
            assert!(s.tendon_displacements_mm[0] >= pulled(t) - 1e-9);
        }
        largest_move = largest_move.max((s.tip_mm - last).norm());
        last = s.tip_mm;
    }
    assert!(slack_steps > 100, "slack for {slack_steps} steps");
    assert!(sim.state().tensions_n[0] > 0.0, "taut again at the end");
    // The ramp moves the tip by about 0.1 mm a step; a jump at take-up would be millimetres.
    eprintln!("largest tip move in one step: {largest_move} mm");
    assert!(largest_move < 0.3, "{largest_move} mm in one step");
}

/// The implicit scheme has no stability limit on dt: rods from 1 MPa to 200 GPa, stepped at
/// 1 to 50 ms (the steel rod's first period is 4 ms), never swing past their release
/// amplitude. Where single shooting is well conditioned (k·L ≤ 12, `shooting_exponent`) every
/// step converges; past it a step may fail, and then says so: no step is ever converged with
/// a state that is not finite.
#[test]
fn soft_and_stiff_rods_stay_bounded_at_any_step() {
    let mut well_conditioned = 0;
    for youngs_mpa in [1.0, 1e3, 200e3] {
        let rod = one_segment(100.0, youngs_mpa, 1.0, 2.5, 0.5, None);
        // A tip load that bends each rod about 5 mm: F = 3EI·δ/L³.
        let ei = youngs_mpa * std::f64::consts::PI / 4.0;
        let load = tip_force(3.0 * ei * 5.0 / 1e6);
        for dt_s in [1e-3, 1e-2, 5e-2] {
            let options = DynamicsOptions {
                dt_s,
                steps_per_segment: 6,
                ..DynamicsOptions::default()
            };
            let zero = tensions(&[0.0; 3]);
            let mut sim = Simulation::new(&rod, Damping::default(), options, &zero, &load).unwrap();
            let exponent = sim.shooting_exponent();
            let start = sim.state().tip_mm.x;
            for i in 0..200 {
                let s = sim.step(&zero, &Loads::default()).unwrap();
                let finite = s.tip_mm.iter().all(|v| v.is_finite());
                assert!(!s.converged() || finite, "a converged state is finite");
                if exponent <= 12.0 {
                    assert!(
                        s.converged(),
                        "E = {youngs_mpa}, dt = {dt_s}, step {i}: {:?}",
                        s.status
                    );
                    assert!(
                        s.tip_mm.x.abs() <= start * 1.001,
                        "E = {youngs_mpa} MPa, dt = {dt_s} s, step {i}: tip x {} mm from {start}",
                        s.tip_mm.x
                    );
                }
            }
            well_conditioned += usize::from(exponent <= 12.0);
        }
    }
    // 1 MPa at 50 ms, 1 GPa at 10 and 50 ms, steel at every step.
    assert!(well_conditioned >= 6, "{well_conditioned}");
}

/// Wrong input is refused by name: options out of range, a command of the other kind, a
/// storage too small.
#[test]
fn bad_input_is_refused_with_its_name() {
    let rod = one_segment(100.0, 60e3, 0.5, 5.0, 5.0, None);
    let zero = tensions(&[0.0; 3]);
    let bad = DynamicsOptions {
        dt_s: 0.0,
        ..DynamicsOptions::default()
    };
    let e = Simulation::new(&rod, Damping::default(), bad, &zero, &Loads::default()).unwrap_err();
    assert!(e.to_string().starts_with("dt_s"), "{e}");
    let negative = Damping {
        drag_kg_per_m2: -1.0,
        ..Damping::default()
    };
    let e = Simulation::new(
        &rod,
        negative,
        DynamicsOptions::default(),
        &zero,
        &Loads::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("drag_kg_per_m2"), "{e}");
    let mut sim = Simulation::new(
        &rod,
        Damping::default(),
        DynamicsOptions::default(),
        &zero,
        &Loads::default(),
    )
    .unwrap();
    let e = sim
        .step(&displacements(&[0.0; 3]), &Loads::default())
        .unwrap_err();
    assert!(e.to_string().contains("tension control"), "{e}");
    let e = sim
        .step(&tensions(&[-1.0, 0.0, 0.0]), &Loads::default())
        .unwrap_err();
    assert!(e.to_string().contains("tensions"), "{e}");
    let short = vec![contikin::Slot::default(); 10];
    let e = Simulation::with_storage(
        &rod,
        Damping::default(),
        DynamicsOptions::default(),
        &zero,
        &Loads::default(),
        short,
    )
    .unwrap_err();
    assert!(e.to_string().contains("storage"), "{e}");
}

/// A command at the edge of what a time step can follow (an inextensible tendon pulled 5 mm in
/// one millisecond: a tension of hundreds of newtons for one step), from a fresh start and
/// after 50 steps at rest: a step that says converged is a right answer (finite, no tension
/// negative, every taut tendon exactly at its command, every slack one shorter), and a step
/// that is not says so. (Measured: from rest after 50 steps the first pulled step fails, from a
/// fresh start it converges; `contikin simulate` reports the failure.)
#[test]
fn a_converged_step_is_right_even_for_an_impulsive_command() {
    let robot = Robot::paper()
        .with_coupling(Coupling::PassThrough)
        .with_backbone(contikin::BackboneDescription::ASSUMED_PAPER_SPRING)
        .unwrap();
    let rod = Rod::from_robot(&robot).unwrap();
    let rest = displacements(&[0.0; 6]);
    let commanded = [5.0, -2.0, -2.0, 0.0, 0.0, 0.0];
    let pulled = displacements(&commanded);
    let (mut converged, mut failed) = (0, 0);
    for steps_at_rest in [0, 50] {
        let mut sim = Simulation::new(
            &rod,
            Damping::ASSUMED_PAPER_SPRING,
            DynamicsOptions::default(),
            &rest,
            &Loads::default(),
        )
        .unwrap();
        for _ in 0..steps_at_rest {
            assert!(sim.step(&rest, &Loads::default()).unwrap().converged());
        }
        for _ in 0..20 {
            let s = sim.step(&pulled, &Loads::default()).unwrap();
            if !s.converged() {
                failed += 1;
                continue;
            }
            converged += 1;
            assert!(s.tip_mm.iter().all(|v| v.is_finite()));
            for (i, (&tau, &shortening)) in s
                .tensions_n
                .iter()
                .zip(&s.tendon_displacements_mm)
                .enumerate()
            {
                assert!(tau >= 0.0 && tau.is_finite(), "tendon {i}: {tau} N");
                if tau > 0.0 {
                    assert!(
                        (shortening - commanded[i]).abs() < 1e-6,
                        "taut tendon {i}: {shortening} mm"
                    );
                } else {
                    assert!(
                        shortening >= commanded[i] - 1e-9,
                        "slack tendon {i}: {shortening} mm"
                    );
                }
            }
        }
    }
    eprintln!("{converged} steps converged, {failed} reported failed");
    assert!(converged > 0);
}

mod random {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]

        /// Random displacement commands and loads, stepped at random dt on a weighted rod:
        /// every step that says converged is a right answer (finite, no tension negative,
        /// every taut tendon at its command, every slack one shorter), and a step that is not
        /// says so; none panics.
        #[test]
        fn converged_steps_are_right_on_random_commands_and_loads(
            first in proptest::array::uniform3(-1.0..1.5f64),
            second in proptest::array::uniform3(-1.0..1.5f64),
            gravity in proptest::array::uniform3(-9.81..9.81f64),
            tip_force in proptest::array::uniform3(-0.05..0.05f64),
            dt_ms in 1u32..20,
        ) {
            let rod = one_segment(100.0, 60e3, 0.5, 5.0, 5.0, Some(2e3));
            let loads = Loads {
                gravity_mps2: Vector3::from(gravity),
                tip_force_n: Vector3::from(tip_force),
                ..Loads::default()
            };
            let options = DynamicsOptions {
                dt_s: f64::from(dt_ms) * 1e-3,
                steps_per_segment: 6,
                ..DynamicsOptions::default()
            };
            let damping = Damping { bending_torsion_nmm2s: 10.0, ..Damping::default() };
            let Ok(mut sim) = Simulation::new(&rod, damping, options, &displacements(&first), &loads) else {
                // No static first state (the statics say why): nothing to step.
                return Ok(());
            };
            let mut converged = 0;
            for k in 0..10 {
                let share = f64::from(k + 1) / 10.0;
                let asked: Vec<f64> = first.iter().zip(&second).map(|(a, b)| a + (b - a) * share).collect();
                let s = sim.step(&displacements(&asked), &loads).unwrap();
                if !s.converged() {
                    continue;
                }
                converged += 1;
                prop_assert!(s.tip_mm.iter().all(|v| v.is_finite()));
                for (i, (&tau, &shortening)) in s.tensions_n.iter().zip(&s.tendon_displacements_mm).enumerate() {
                    prop_assert!(tau >= 0.0 && tau.is_finite(), "tendon {}: {} N", i, tau);
                    if tau > 0.0 {
                        prop_assert!((shortening - asked[i]).abs() < 1e-6, "taut tendon {}: {} mm for {}", i, shortening, asked[i]);
                    } else {
                        prop_assert!(shortening >= asked[i] - 1e-9, "slack tendon {}: {} mm for {}", i, shortening, asked[i]);
                    }
                }
            }
            // Commands of a millimetre or two ramped over ten steps: the solver keeps up.
            prop_assert!(converged == 10, "{} of 10 steps converged", converged);
        }
    }
}
