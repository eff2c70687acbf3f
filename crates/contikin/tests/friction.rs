//! Tendon friction in the statics against the capstan law's closed forms, the frictionless
//! statics, and the properties a hysteresis loop of Coulomb friction must have.

mod common;

use contikin::{Backbone, Loads, Robot, RobotDescription, Rod, StaticsOptions, StaticsResult};

const DEG: f64 = std::f64::consts::PI / 180.0;

/// One 100 mm NiTi segment (E = 60 GPa, r = 0.5 mm) with three tendons 8 mm off the axis
/// (holes at 90°, 210°, 330°), each with friction coefficient `mu`; and its EI (N·mm²).
fn one_segment(mu: f64) -> (Rod<1>, f64) {
    let (robot, _, k) =
        common::niti_segment(100.0, 8.0, &[90.0 * DEG, 210.0 * DEG, 330.0 * DEG], 0.0);
    let mut d = RobotDescription::from(robot);
    for t in &mut d.segments[0].tendons {
        t.friction_coefficient = mu;
    }
    let robot = Robot::<1>::try_from(d).unwrap();
    let rod = Rod::new(
        &robot,
        [Backbone {
            stiffness: k,
            mass_g: 0.0,
        }],
    )
    .unwrap();
    (rod, k.bending_nmm2)
}

/// The tdcr-modeling robot with friction coefficient `mu` on every tendon.
fn tdcr(mu: f64) -> Rod<2> {
    Rod::from_robot(&common::tdcr_with_friction(mu)).unwrap()
}

/// The wrap angle of the closed form: ψ(s) = ln(1 + μ·τ₀·r·s/EI)/μ (rad), s in mm.
fn capstan_wrap(mu: f64, tension_n: f64, radius_mm: f64, bending_nmm2: f64, s: f64) -> f64 {
    (1.0 + mu * tension_n * radius_mm * s / bending_nmm2).ln() / mu
}

/// The tip (y, z) in mm of a planar rod of `length` whose tangent turns by `psi(s)` and whose
/// arc length element is `stretch(s)`·ds, by Simpson's rule on 2 000 intervals.
fn planar_tip(length: f64, psi: impl Fn(f64) -> f64, stretch: impl Fn(f64) -> f64) -> (f64, f64) {
    let n = 2000;
    let h = length / n as f64;
    let (mut y, mut z) = (0.0, 0.0);
    for i in 0..=n {
        let w = if i == 0 || i == n {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        };
        let (a, e) = (psi(i as f64 * h), stretch(i as f64 * h));
        y += w * e * a.sin();
        z += w * e * a.cos();
    }
    (y * h / 3.0, z * h / 3.0)
}

fn friction_of(r: &StaticsResult) -> &contikin::FrictionState {
    r.friction.as_ref().expect("a rod with friction reports it")
}

/// One tendon pulled from rest on one segment: its tension falls along it by the capstan law
/// τ = τ₀·e^(−μψ), and the bend follows ψ′ = (τ₀·r/EI)·e^(−μψ), i.e. ψ(s) = ln(1 +
/// μτ₀rs/EI)/μ: the tip's angle, its position and the tension where the tendon is tied
/// against these closed forms, the rod shortened by the local tension over EA.
#[test]
fn a_tendon_pulled_from_rest_bends_the_rod_by_the_capstan_law() {
    let options = StaticsOptions {
        steps_per_segment: 48,
        ..Default::default()
    };
    let ea = common::niti_segment(100.0, 8.0, &[0.0, 2.0, 4.0], 0.0)
        .2
        .axial_n;
    for mu in [0.1, 0.3, 0.5] {
        for tension in [1.0, 3.0] {
            let (rod, ei) = one_segment(mu);
            let r = rod
                .solve(&[tension, 0.0, 0.0], &Loads::default(), None, &options)
                .unwrap();
            assert!(r.converged(), "{:?}", r.status);
            let psi = |s: f64| capstan_wrap(mu, tension, 8.0, ei, s);
            let angle = r.tip_rotation[(1, 2)].atan2(r.tip_rotation[(2, 2)]);
            assert!(
                (angle - psi(100.0)).abs() < 2e-4,
                "μ {mu}, τ {tension}: tip angle {angle} vs {}",
                psi(100.0)
            );
            let compressed = |s: f64| 1.0 - tension * (-mu * psi(s)).exp() / ea;
            let (y, z) = planar_tip(100.0, psi, compressed);
            let miss =
                ((r.tip_mm.y - y).powi(2) + (r.tip_mm.z - z).powi(2) + r.tip_mm.x.powi(2)).sqrt();
            assert!(
                miss < 2e-3,
                "μ {mu}, τ {tension}: tip {} vs ({y}, {z}): {miss} mm",
                r.tip_mm
            );
            let f = friction_of(&r);
            assert!((f.wrap_angles_rad[0] - psi(100.0)).abs() < 2e-4);
            let distal = tension * (-mu * f.wrap_angles_rad[0]).exp();
            assert!((f.distal_tensions_n[0] - distal).abs() < 1e-9 * tension);
            // Friction takes from the bend: less than the frictionless rod's τ₀·r·L/EI.
            assert!(angle < tension * 8.0 * 100.0 / ei);
        }
    }
}

/// With friction coefficients of 1e-12 the solve takes the friction path (wrap angles
/// integrated, tensions from the profiles, the fixed-point friction force) and must give the
/// frictionless statics: on the tdcr-modeling robot's reference load cases, under tension
/// and under displacement control.
#[test]
fn vanishing_friction_is_the_frictionless_statics() {
    let (plain, faint) = (Rod::tdcr_modeling(), tdcr(1e-12));
    assert!(faint.has_friction() && !plain.has_friction());
    // Tight enough that both solves' answers are within 1e-8 mm of the exact one.
    let options = StaticsOptions {
        tolerance: 1e-12,
        ..Default::default()
    };
    let loads = Loads {
        tip_force_n: contikin::nalgebra::Vector3::new(0.1, -0.2, 0.0),
        ..Loads::default()
    };
    for taus in [
        [2.0, 0.0, 0.0, 0.0, 1.0, 0.0],
        [0.5, 1.5, 0.0, 3.0, 0.0, 0.2],
    ] {
        let a = plain.solve(&taus, &loads, None, &options).unwrap();
        let b = faint.solve(&taus, &loads, None, &options).unwrap();
        assert!(a.converged() && b.converged());
        assert!(
            (a.tip_mm - b.tip_mm).norm() < 1e-8,
            "{} vs {}",
            a.tip_mm,
            b.tip_mm
        );
        for (x, y) in a
            .tendon_displacements_mm
            .iter()
            .zip(&b.tendon_displacements_mm)
        {
            assert!((x - y).abs() < 1e-9);
        }
        let commands: Vec<f64> = a.tendon_displacements_mm.iter().map(|d| d - 0.01).collect();
        let c = plain
            .solve_displacements(&commands, &loads, None, &options)
            .unwrap();
        let d = faint
            .solve_displacements(&commands, &loads, None, &options)
            .unwrap();
        assert!(c.converged() && d.converged());
        assert!(
            (c.tip_mm - d.tip_mm).norm() < 1e-8,
            "{} vs {}",
            c.tip_mm,
            d.tip_mm
        );
        assert_eq!(a.friction, None);
        assert!(b.friction.is_some());
    }
}

/// One solve after another along `tensions` (servo ends, N) of tendon 0 of the tdcr-modeling
/// robot with friction `mu`, each from the last one's history: the results.
fn tension_path(mu: f64, tensions: &[f64]) -> Vec<StaticsResult> {
    let rod = tdcr(mu);
    let options = StaticsOptions::default();
    let mut out: Vec<StaticsResult> = Vec::new();
    for &tau in tensions {
        let command = [tau, 0.0, 0.0, 0.0, 0.0, 0.0];
        let r = match out.last() {
            Some(last) => {
                rod.with_history(last)
                    .solve(&command, &Loads::default(), Some(last), &options)
            }
            None => rod.solve(&command, &Loads::default(), None, &options),
        }
        .unwrap();
        assert!(r.converged(), "{tau} N: {:?}", r.status);
        out.push(r);
    }
    out
}

/// 0 → 4 → 0 N and back in 0.25 N steps.
fn cycle() -> Vec<f64> {
    let up: Vec<f64> = (0..=16).map(|i| i as f64 * 0.25).collect();
    let down: Vec<f64> = up.iter().rev().skip(1).copied().collect();
    up.into_iter().chain(down).collect()
}

/// A loading–unloading cycle is a closed loop: at each tension the rod is bent further on the
/// way back (its far part keeps the tension it had); the loop is wider the higher μ; the work
/// the servo does around it, ∮τ₀·dΔ (N·mm, Δ its pull-in), is positive (dissipated) and grows
/// with μ; and the loop closes where the tendon goes slack.
#[test]
fn a_loading_cycle_is_a_hysteresis_loop_that_widens_with_friction() {
    let taus = cycle();
    let mut widths = Vec::new();
    let mut works = Vec::new();
    for mu in [0.1, 0.3] {
        let path = tension_path(mu, &taus);
        let bend = |r: &StaticsResult| r.tip_mm.x.hypot(r.tip_mm.y);
        let mut widest: f64 = 0.0;
        for i in 1..16 {
            let (up, down) = (&path[i], &path[32 - i]);
            assert_eq!(taus[i], taus[32 - i]);
            assert!(
                bend(down) > bend(up),
                "μ {mu} at {} N: {} vs {}",
                taus[i],
                bend(down),
                bend(up)
            );
            widest = widest.max(bend(down) - bend(up));
        }
        // Slack at both ends of the loop: the same straight rod.
        assert!(
            (path[0].tip_mm - path[32].tip_mm).norm() < 1e-6,
            "{} vs {}",
            path[0].tip_mm,
            path[32].tip_mm
        );
        // The servo's work around the loop, trapezoidal in the pull-in of tendon 0.
        let work: f64 = path
            .windows(2)
            .zip(taus.windows(2))
            .map(|(r, t)| {
                0.5 * (t[0] + t[1])
                    * (r[1].tendon_displacements_mm[0] - r[0].tendon_displacements_mm[0])
            })
            .sum();
        assert!(work > 0.0, "μ {mu}: {work} N·mm");
        widths.push(widest);
        works.push(work);
    }
    assert!(widths[1] > 1.5 * widths[0], "{widths:?}");
    assert!(works[1] > 1.5 * works[0], "{works:?}");
}

/// Let out step by step after a pull, the reversal starts at the servo end and travels in:
/// its wrap angle grows with the release while the tendon's far end keeps sticking (its
/// tension there stays above a tendon pulled to the same servo tension from rest), until the
/// whole tendon slides out and its tension rises all along it (τ_end = τ₀·e^(+μψ_end)).
#[test]
fn a_reversal_travels_in_from_the_servo_end() {
    let mu = 0.3;
    let taus = [4.0, 3.8, 3.5, 3.2, 2.9, 2.6, 2.3, 2.0, 1.5, 1.0];
    let path = tension_path(mu, &taus);
    let mut last_reversal = 0.0;
    let mut slid_out = false;
    for (r, &tau) in path.iter().zip(&taus).skip(1) {
        let f = friction_of(r);
        let profile = &f.profiles[0];
        assert!(!profile.pulled_last());
        let wrap = f.wrap_angles_rad[0];
        match profile.reversals().first() {
            Some(&at) if at < wrap => {
                assert!(!slid_out, "a reversal inside after the tendon slid out");
                assert!(at > last_reversal, "{at} after {last_reversal}");
                last_reversal = at;
                let fresh = tension_path(mu, &[tau]);
                assert!(f.distal_tensions_n[0] > friction_of(&fresh[0]).distal_tensions_n[0]);
            }
            _ => {
                slid_out = true;
                let expected = tau * (mu * wrap).exp();
                assert!((f.distal_tensions_n[0] - expected).abs() < 1e-9 * expected);
            }
        }
    }
    assert!(
        last_reversal > 0.0 && slid_out,
        "the release should travel in and then through"
    );
}

/// Displacement control with friction and compliant tendons: the answer's displacements are
/// the commands, its stretch is the integral of the varying tension (the tension-controlled
/// solve at the tensions it found gives the same shape), and a displacement cycle is a loop
/// too (the servo tension needed on the way in is higher than on the way out).
#[test]
fn displacement_control_with_friction_holds_the_commands_and_loops() {
    let rod = tdcr(0.2);
    let options = StaticsOptions::default();
    let loads = Loads::default();
    let pulls: Vec<f64> = (0..=8)
        .map(|i| i as f64 * 0.5)
        .chain((0..8).rev().map(|i| i as f64 * 0.5))
        .collect();
    let mut path: Vec<StaticsResult> = Vec::new();
    for &d in &pulls {
        // Tendon 0 in, the other two of its segment let out by half that and more: slack.
        let command = [d, -d / 2.0 - 0.3, -d / 2.0 - 0.3, 0.0, 0.0, 0.0];
        let r = match path.last() {
            Some(last) => {
                rod.with_history(last)
                    .solve_displacements(&command, &loads, Some(last), &options)
            }
            None => rod.solve_displacements(&command, &loads, None, &options),
        }
        .unwrap();
        assert!(r.converged(), "{d} mm: {:?}", r.status);
        if r.tensions_n[0] > 0.0 {
            assert!((r.tendon_displacements_mm[0] - d).abs() < 1e-6);
            // The same tensions, given, from the same history: the same shape.
            let by_tension = match path.last() {
                Some(last) => {
                    rod.with_history(last)
                        .solve(&r.tensions_n, &loads, Some(last), &options)
                }
                None => rod.solve(&r.tensions_n, &loads, None, &options),
            }
            .unwrap();
            // Within the displacement solve's tolerance: its gaps, to 1e-10 of the load scale,
            // leave a stuck tendon's tension, and so the shape, micrometres free.
            assert!(
                (by_tension.tip_mm - r.tip_mm).norm() < 1e-5,
                "{} vs {}",
                by_tension.tip_mm,
                r.tip_mm
            );
        }
        path.push(r);
    }
    for i in 2..8 {
        let (up, down) = (&path[i], &path[16 - i]);
        assert_eq!(pulls[i], pulls[16 - i]);
        assert!(
            up.tensions_n[0] > down.tensions_n[0],
            "{} mm: {} vs {}",
            pulls[i],
            up.tensions_n[0],
            down.tensions_n[0]
        );
    }
}

/// The friction coefficient is checked where the robot is built: negative, past
/// MAX_FRICTION_COEFFICIENT or NaN is refused by name; the dynamics refuse a rod with
/// friction (modelled in the statics only) rather than ignore it.
#[test]
fn friction_coefficients_out_of_range_are_refused_by_name() {
    for bad in [-0.1, 2.5, f64::NAN] {
        let mut d = RobotDescription::from(Robot::tdcr_modeling());
        d.segments[1].tendons[2].friction_coefficient = bad;
        let e = Robot::<2>::try_from(d).unwrap_err().to_string();
        assert!(e.contains("friction_coefficient"), "{e}");
    }
    let Err(e) = contikin::Simulation::new(
        &tdcr(0.1),
        contikin::Damping::default(),
        contikin::DynamicsOptions::default(),
        &contikin::TendonCommand::TensionsN([1.0, 0.0, 0.0, 0.0, 0.0, 0.0].into_iter().collect()),
        &Loads::default(),
    ) else {
        panic!("a rod with friction simulated");
    };
    assert!(e.to_string().contains("friction"), "{e}");
}

/// A converged answer with friction is a finite one, also at the largest coefficient and far
/// past sensible tensions: over a grid of commands up to 1e6 N at μ = 2 (and 0.5), every
/// answer either converged with a finite tip, tensions and wrap angles, or says why not;
/// none is `converged` with a NaN anywhere.
#[test]
fn friction_never_hands_back_a_nan_as_converged() {
    let options = StaticsOptions::default();
    let mut converged = 0;
    let mut refused = 0;
    for mu in [0.5, 2.0] {
        let rod = tdcr(mu);
        for &t0 in &[0.0, 0.5, 5.0, 50.0, 1e3, 1e6] {
            for &t4 in &[0.0, 2.0, 1e4] {
                let taus = [t0, 0.0, 0.3, 0.0, t4, 0.0];
                let r = rod.solve(&taus, &Loads::default(), None, &options).unwrap();
                if r.converged() {
                    converged += 1;
                    let f = friction_of(&r);
                    assert!(
                        r.tip_mm.iter().all(|v| v.is_finite())
                            && f.distal_tensions_n.iter().all(|v| v.is_finite())
                            && f.wrap_angles_rad.iter().all(|v| v.is_finite()),
                        "μ {mu}, {taus:?}: {r:?}"
                    );
                } else {
                    refused += 1;
                }
                // And from that answer's history, a release to a tenth.
                let down = taus.map(|t| t / 10.0);
                let back = rod
                    .with_history(&r)
                    .solve(&down, &Loads::default(), None, &options)
                    .unwrap();
                if back.converged() {
                    assert!(
                        back.tip_mm.iter().all(|v| v.is_finite()),
                        "μ {mu}, {taus:?} down"
                    );
                }
            }
        }
    }
    // Both kinds occur: the grid reaches past what the rod can carry.
    assert!(
        converged > 10 && refused > 0,
        "{converged} converged, {refused} not"
    );
}

/// A let-out tendon holds more tension inside than at its servo: its rated load is checked
/// against the largest tension along it (against the profile sampled finely), so a release
/// whose servo tension is under the limit but whose inside is over it is flagged.
#[test]
fn rated_loads_are_checked_where_a_let_out_tendon_is_pulled_hardest() {
    let mut d = RobotDescription::from(Robot::tdcr_modeling());
    for t in d.segments.iter_mut().flat_map(|s| s.tendons.iter_mut()) {
        t.friction_coefficient = 0.3;
    }
    d.segments[0].tendons[0].max_tension_n = Some(2.6);
    let rod = Rod::from_robot(&Robot::<2>::try_from(d).unwrap()).unwrap();
    let options = StaticsOptions::default();
    let pull = |t: f64| [t, 0.0, 0.0, 0.0, 0.0, 0.0];
    let up = rod
        .solve(&pull(3.0), &Loads::default(), None, &options)
        .unwrap();
    let down = rod
        .with_history(&up)
        .solve(&pull(2.5), &Loads::default(), Some(&up), &options)
        .unwrap();
    assert!(up.converged() && down.converged());
    let f = friction_of(&down);
    let (profile, wrap) = (&f.profiles[0], f.wrap_angles_rad[0]);
    let sampled = (0..=10_000)
        .map(|k| profile.tension_n(wrap * k as f64 / 10_000.0))
        .fold(0.0, f64::max);
    let largest = down.largest_tensions_n()[0];
    // The true peak is at a kink: the samples, 1e-4 of the wrap apart, reach it within μτ·Δψ.
    assert!(
        largest >= sampled - 1e-12 && largest - sampled < 1e-4,
        "{largest} vs {sampled}"
    );
    assert!(
        down.tensions_n[0] < 2.6 && largest > 2.6,
        "{} at the servo, {largest} inside",
        down.tensions_n[0]
    );
    assert!(down.over_limit[0] && up.over_limit[0]);
    assert!(!down.over_limit[1..].iter().any(|&o| o));
}

/// The stability verdict holds through the friction path too (the scan takes each point's
/// own tensions): a straight column with friction on its tendons is stable below Euler's
/// π²EI/(4L²) of dead tip load and refused as unstable above it, slack and with 0.2 N on
/// every tendon (a tendon's pull moves with the rod, so it adds no dead load).
#[test]
fn a_column_with_friction_is_stable_below_eulers_load_and_unstable_above() {
    let (rod, ei) = one_segment(0.3);
    let euler = std::f64::consts::PI.powi(2) * ei / (4.0 * 100.0 * 100.0);
    let options = StaticsOptions::default();
    for tensions in [[0.0; 3], [0.2; 3]] {
        for (share, stable) in [(0.5, true), (0.9, true), (1.5, false), (3.0, false)] {
            let loads = Loads {
                tip_force_n: contikin::nalgebra::Vector3::new(0.0, 0.0, -share * euler),
                ..Loads::default()
            };
            let r = rod.solve(&tensions, &loads, None, &options).unwrap();
            if stable {
                assert!(r.converged(), "{tensions:?} at {share}: {:?}", r.status);
                assert_eq!(r.stability, contikin::Stability::Stable);
            } else {
                assert!(
                    !r.converged(),
                    "{tensions:?} at {share} of Euler's load: {:?}",
                    r.stability
                );
                assert_eq!(r.status, contikin::StaticsStatus::Unstable);
            }
        }
    }
}

/// The tdcr robot's tendon 1 pulled in to 4 mm in `step_mm` steps and let back out, the other
/// two of segment 1 let out by half that and 0.3 mm more, segment 2's held at 0 (taut, their
/// paths through segment 1 lengthening): each step solved from the last one's history.
fn displacement_cycle(mu: f64, step_mm: f64) -> Vec<StaticsResult> {
    let rod = tdcr(mu);
    let options = StaticsOptions::default();
    let n = (4.0 / step_mm).round() as i32;
    let mut last: Option<StaticsResult> = None;
    let mut out = Vec::new();
    for k in (0..=n).chain((0..n).rev()) {
        let d = f64::from(k) * step_mm;
        let command = [d, -d / 2.0 - 0.3, -d / 2.0 - 0.3, 0.0, 0.0, 0.0];
        let r = match &last {
            Some(l) => rod.with_history(l).solve_displacements(
                &command,
                &Loads::default(),
                Some(l),
                &options,
            ),
            None => rod.solve_displacements(&command, &Loads::default(), None, &options),
        }
        .unwrap();
        assert!(
            r.converged(),
            "mu {mu}, {step_mm} mm steps, at {d} mm: {:?}",
            r.status
        );
        last = Some(r.clone());
        out.push(r);
    }
    out
}

/// Two tendons mirror images of each other (segment 2's at −30° and 210°, mirrored about
/// the plane segment 1 bends in) at equal tensions, after a pull: their shortenings are equal,
/// and they move continuously as the tensions part. Two reversals met in one integration
/// step used to be placed by whichever came first: the shortenings jumped by 1.2e-4 mm as the
/// order swapped, and the first release of the cycle below stalled at μ = 0.2, 0.3 and 0.5.
/// Now every step of it converges.
#[test]
fn mirrored_tendons_move_continuously_and_every_release_converges() {
    let mu = 0.2;
    let pulled = displacement_cycle(mu, 0.25);
    let last = &pulled[16]; // at 4 mm, the end of the pull
    let rod = tdcr(mu).with_history(last);
    let options = StaticsOptions::default();
    let at = |d: f64| {
        let t = [3.1113, 0.0, 0.0, 0.0, 1.9609 + d, 1.9609 - d];
        let r = rod
            .solve(&t, &Loads::default(), Some(last), &options)
            .unwrap();
        assert!(r.converged());
        (r.tendon_displacements_mm[4], r.tendon_displacements_mm[5])
    };
    let (a, b) = at(0.0);
    assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    let h = 1e-6;
    let (up, _) = at(h);
    let (down, _) = at(-h);
    let slope = (at(10.0 * h).0 - at(-10.0 * h).0) / (20.0 * h);
    assert!(
        (up - down - 2.0 * h * slope).abs() < 1e-3 * (2.0 * h * slope).abs(),
        "across the mirror point: {} mm against {} mm from the slope",
        up - down,
        2.0 * h * slope
    );
    for (mu, step) in [(0.3, 0.25), (0.5, 0.5), (0.5, 0.25)] {
        assert_eq!(
            displacement_cycle(mu, step).len(),
            (2.0 * 4.0 / step) as usize + 1
        );
    }
}
