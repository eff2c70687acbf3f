//! The stability verdict of the statics against closed forms: Euler's load of a cantilever,
//! the elastica's two branches under a dead side load, and the reference cases.

use contikin::nalgebra::Vector3;
use contikin::{Loads, Rod, Stability, StaticsOptions, StaticsStatus, Stiffness};

mod common;

/// One 100 mm segment of a 0.5 mm NiTi rod, three tendons at 5 mm (holes turned off the axes,
/// so that no symmetry of the pattern helps).
fn column() -> (Rod<1>, Stiffness) {
    let (_, rod, k) = common::niti_segment(100.0, 5.0, &[0.5, 2.6, 4.7], 0.0);
    (rod, k)
}

fn pressed(p_n: f64) -> Loads {
    Loads {
        tip_force_n: Vector3::new(0.0, 0.0, -p_n),
        ..Loads::default()
    }
}

/// A straight cantilever under a dead tip load P is stable below Euler's π²EI/(4L²) and not
/// above it (the two bending planes cross together: det J only touches zero there); far above
/// it, the first conjugate point is where kL = π/2 would put it, k = √(P/EI).
#[test]
fn a_column_is_stable_below_eulers_load_and_unstable_above() {
    let (rod, k) = column();
    let euler = std::f64::consts::PI.powi(2) * k.bending_nmm2 / (4.0 * 100.0 * 100.0);
    let o = StaticsOptions::default();
    for share in [0.5, 0.9, 0.98] {
        let r = rod
            .solve(&[0.0; 3], &pressed(share * euler), None, &o)
            .unwrap();
        assert!(r.converged(), "{share}: {:?}", r.status);
        assert_eq!(r.stability, Stability::Stable, "{share} of Euler's load");
    }
    for share in [1.02, 1.5, 550.0] {
        let r = rod
            .solve(&[0.0; 3], &pressed(share * euler), None, &o)
            .unwrap();
        assert_eq!(r.status, StaticsStatus::Unstable, "{share} of Euler's load");
        assert!(!r.converged());
        let Stability::Unstable { conjugate_at_mm } = r.stability else {
            panic!("{share}: {:?}", r.stability)
        };
        // The bending block of J is cos(k s): its first zero at s = π/(2k), within a step
        // (8.3 mm at 12 steps).
        let first = std::f64::consts::PI / 2.0 / (share * euler / k.bending_nmm2).sqrt();
        assert!(
            conjugate_at_mm >= first.min(100.0) - 1e-9
                && conjugate_at_mm <= first + 100.0 / 12.0 + 1e-9,
            "{share}: conjugate point at {conjugate_at_mm} mm, expected about {first}"
        );
    }
}

/// The published reference's robot without tendon tension and a dead tip force along +x: up to
/// about 0.78 N the rod bends with the force; past it a direct solve lands on the branch curled
/// against it (x = −88 mm, an elastica's unstable branch). That answer is refused as unstable
/// or replaced by the stable branch (bent with the force) found by load continuation.
#[test]
fn the_elastica_s_branch_against_a_side_load_is_never_an_answer() {
    let rod = Rod::tdcr_modeling();
    let o = StaticsOptions::default();
    for f in [0.5, 0.775, 0.8, 1.0] {
        let side = Loads {
            tip_force_n: Vector3::new(f, 0.0, 0.0),
            ..Loads::default()
        };
        let r = rod.solve(&[0.0; 6], &side, None, &o).unwrap();
        if r.converged() {
            assert_eq!(r.stability, Stability::Stable);
            assert!(r.tip_mm.x > 100.0, "{f} N: the tip at {:?}", r.tip_mm);
        } else {
            assert_eq!(r.status, StaticsStatus::Unstable, "{f} N");
        }
    }
    let at_half = rod
        .solve(
            &[0.0; 6],
            &Loads {
                tip_force_n: Vector3::new(0.5, 0.0, 0.0),
                ..Loads::default()
            },
            None,
            &o,
        )
        .unwrap();
    assert!(at_half.converged() && at_half.tip_mm.x > 150.0);
}

/// The 40 reference cases (tensions up to 5 N, tip forces up to 0.5 N) are all stable, as the
/// C++ reference's answers are taken to be.
#[test]
fn the_reference_cases_are_stable() {
    let rod = Rod::tdcr_modeling();
    let o = StaticsOptions::default();
    let rows: Vec<Vec<f64>> = include_str!("data/tdcr_reference.csv")
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("tau1"))
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 40);
    for (i, v) in rows.iter().enumerate() {
        let loads = Loads {
            tip_force_n: Vector3::new(v[6], v[7], v[8]),
            ..Loads::default()
        };
        let r = rod.solve(&v[..6], &loads, None, &o).unwrap();
        assert!(r.converged(), "case {i}: {:?}", r.status);
        assert_eq!(r.stability, Stability::Stable, "case {i}");
    }
}

/// Tendons held at their length can only stabilise: the reference robot held straight while a
/// side force pulls its tendons taut is stable with the lengths held, although the same
/// tensions as dead loads (tension control) would not hold it.
#[test]
fn held_tendons_stabilise_what_the_same_tensions_would_not() {
    let rod = Rod::tdcr_modeling();
    let o = StaticsOptions::default();
    let side = Loads {
        tip_force_n: Vector3::new(0.5, 0.0, 0.0),
        ..Loads::default()
    };
    let held = rod.solve_displacements(&[0.0; 6], &side, None, &o).unwrap();
    assert!(held.converged(), "{:?}", held.status);
    assert_eq!(held.stability, Stability::Stable);
    assert!(
        held.tensions_n.iter().any(|t| *t > 1.0),
        "{:?}",
        held.tensions_n
    );
    let by_tension = rod.solve(&held.tensions_n, &side, Some(&held), &o).unwrap();
    assert!(
        matches!(by_tension.stability, Stability::Unstable { .. })
            || (by_tension.tip_mm - held.tip_mm).norm() > 1.0,
        "{:?} at {:?}",
        by_tension.stability,
        by_tension.tip_mm
    );
}

/// Tension control curling the rod past a half turn, then a side force: a direct solve lands
/// on a branch with the tip up, which is unstable; load continuation with the tendons first
/// follows the curled branch, stable, to the full force (a proptest case).
#[test]
fn the_stable_branch_is_followed_where_the_direct_solve_finds_an_unstable_one() {
    let rod = Rod::tdcr_modeling();
    let o = StaticsOptions::default();
    let taus = [0.0, 0.0, 4.381257288042741, 0.0, 0.0, 4.142940887323844];
    let side = Vector3::new(0.31705572674375737, 0.1666560977192078, 0.0);
    let mut last_z: Option<f64> = None;
    for share in [0.9, 0.95, 1.0] {
        let loads = Loads {
            tip_force_n: side * share,
            ..Loads::default()
        };
        let r = rod.solve(&taus, &loads, None, &o).unwrap();
        assert!(r.converged(), "{share}: {:?}", r.status);
        assert_eq!(r.stability, Stability::Stable);
        // The curled branch: the tip below the base, moving a little with the force.
        assert!(r.tip_mm.z < -60.0, "{share}: {:?}", r.tip_mm);
        if let Some(z) = last_z {
            assert!((r.tip_mm.z - z).abs() < 5.0);
        }
        last_z = Some(r.tip_mm.z);
    }
}

/// Four tendons at quarter turns hold a column's length: their tensions can shift between the
/// opposite pairs without moving anything (a redundancy), and the solve used to end with one
/// pair at zero tension exactly at its command, counted slack: the verdict then depended on
/// how the holes were turned (at half the critical load: unstable unturned and turned by up to
/// 1e-6 rad, stable at 1e-3 rad, not checked at 0.3 rad; 6e80a40). Now the pairs share the
/// tension and the verdict is the closed form's for every turn: a cantilever whose tip's slope
/// the held tendons fix buckles at π²EI/L², four times Euler's cantilever load; stable at 0.5
/// to 3.8 times Euler's load, unstable at 4.2 and 5.
#[test]
fn four_held_tendons_share_their_tension_and_hold_a_column_to_its_critical_load() {
    use contikin::{Actuator, Backbone, Convention, Coupling, Robot, Segment};
    let k = Stiffness::round_rod(60e3, 0.3, 0.5).unwrap();
    let euler = std::f64::consts::PI.powi(2) * k.bending_nmm2 / (4.0 * 100.0 * 100.0);
    for turn in [0.0, 1e-9, 1e-6, 1e-3, 0.3] {
        let holes: Vec<f64> = (0..4)
            .map(|i| turn + f64::from(i) * std::f64::consts::FRAC_PI_2)
            .collect();
        let s = Segment::new(100.0, 5.0, std::f64::consts::PI, &holes, Actuator::paper()).unwrap();
        let robot = Robot::new([s], Convention::TorsionFree, Coupling::Uncoupled).unwrap();
        let backbone = Backbone {
            stiffness: k,
            mass_g: 0.0,
        };
        let rod = Rod::new(&robot, [backbone]).unwrap();
        for (share, stable) in [
            (0.5, true),
            (2.0, true),
            (3.8, true),
            (4.2, false),
            (5.0, false),
        ] {
            let r = rod
                .solve_displacements(
                    &[0.05; 4],
                    &pressed(share * euler),
                    None,
                    &StaticsOptions::default(),
                )
                .unwrap();
            let at = format!(
                "turned {turn} rad, {share} Euler loads: {:?} {:?} {:?}",
                r.status, r.stability, r.tensions_n
            );
            if stable {
                assert!(r.converged() && r.stability == Stability::Stable, "{at}");
                let (least, most) = r
                    .tensions_n
                    .iter()
                    .fold((f64::INFINITY, 0.0_f64), |(a, b), t| (a.min(*t), b.max(*t)));
                assert!(least > 0.99 * most, "{at}");
                assert!(r.tip_mm.x.hypot(r.tip_mm.y) < 1e-6, "{at}: {:?}", r.tip_mm);
            } else {
                assert!(
                    !r.converged() && matches!(r.stability, Stability::Unstable { .. }),
                    "{at}"
                );
            }
        }
    }
}
