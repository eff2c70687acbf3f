//! The tendons' rated loads (`max_tension_n`): flagged in every statics result, and refused by
//! the controller before a command that would exceed one is sent. Each tension is checked
//! against an independent solve of the same rod (cold, not the guard's warm one).

use contikin::{
    BackboneDescription, Config, ControlledRobot, ControllerOptions, Error, Hold, Loads, Model,
    Robot, RobotDescription, Rod, RunOptions, StaticsOptions, Stop, TensionGuard, TipController,
    TipReading,
};

/// `robot` with every tendon rated `max_n` (N).
fn rated<const N: usize>(robot: Robot<N>, max_n: f64) -> Robot<N> {
    let mut d = RobotDescription::from(robot);
    for t in d.segments.iter_mut().flat_map(|s| s.tendons.iter_mut()) {
        t.max_tension_n = Some(max_n);
    }
    Robot::try_from(d).unwrap()
}

/// The largest tension (N) the robot's rod carries with its servos at `angles` under
/// `loads`, by a cold displacement-controlled solve.
fn max_tension_n<const N: usize>(robot: &Robot<N>, angles: &[f64], loads: &Loads) -> f64 {
    let rod = Rod::from_robot(robot).unwrap();
    let d = robot
        .tendon_displacements_from_servo_angles(angles)
        .unwrap();
    let r = rod
        .solve_displacements(&d, loads, None, &StaticsOptions::default())
        .unwrap();
    assert!(r.converged(), "{:?}", r.status);
    r.tensions_n.iter().copied().fold(0.0, f64::max)
}

/// The paper's robot on the demo's spring.
fn spring_robot() -> Robot<2> {
    Robot::paper()
        .with_backbone(BackboneDescription::ASSUMED_PAPER_SPRING)
        .unwrap()
}

#[test]
fn rule1_results_flag_the_tendons_over_their_rated_load() {
    let robot = rated(Robot::tdcr_modeling(), 4.0);
    let rod = Rod::from_robot(&robot).unwrap();
    let tensions = [5.0, 4.0, 0.0, 3.0, 0.0, 4.5];
    let solve = |rod: &Rod<2>| {
        rod.solve(
            &tensions,
            &Loads::default(),
            None,
            &StaticsOptions::default(),
        )
        .unwrap()
    };
    let r = solve(&rod);
    assert!(r.converged());
    assert_eq!(
        r.over_limit.as_slice(),
        &[true, false, false, false, false, true]
    );
    // Without limits nothing is flagged, and the same answer comes back.
    let free = solve(&Rod::tdcr_modeling());
    assert!(free.over_limit.iter().all(|&o| !o));
    assert_eq!(free.tip_mm, r.tip_mm);
    // The robot says which one, and by how much.
    match robot.check_tensions(&r.tensions_n) {
        Err(Error::OverTension {
            tendon: 0,
            tension_n,
            max_n,
        }) => assert_eq!((tension_n, max_n), (5.0, 4.0)),
        other => panic!("{other:?}"),
    }
}

#[test]
fn rule1_a_rated_load_needs_a_backbone_and_a_positive_value() {
    let mut d = RobotDescription::from(Robot::paper());
    d.segments[1].tendons[2].max_tension_n = Some(20.0);
    let e = Robot::<2>::try_from(d.clone()).unwrap_err();
    assert!(e.to_string().contains("max_tension_n"), "{e}");
    d.backbone = Some(BackboneDescription::ASSUMED_PAPER_SPRING);
    assert!(Robot::<2>::try_from(d.clone()).is_ok());
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        d.segments[1].tendons[2].max_tension_n = Some(bad);
        let e = Robot::<2>::try_from(d.clone()).unwrap_err();
        assert!(e.to_string().contains("max_tension_n"), "{bad}: {e}");
    }
}

/// Servo zeros a degree off on an axially stiff rod (the tdcr robot: NiTi, inextensible
/// tendons): commands whose three tendons do not sum to a bend pull 5–30 N. The guard
/// refuses exactly the commands an independent solve puts over the limit, whatever the order
/// it sees them in (its warm start does not change the verdict).
#[test]
fn rule1_the_guard_refuses_exactly_the_commands_over_the_limit() {
    let limit = 15.0;
    let robot = rated(Robot::tdcr_modeling(), limit);
    let mut guard = TensionGuard::new(&robot, Loads::default())
        .unwrap()
        .unwrap();
    let (mut over, mut under) = (0, 0);
    for (k, q) in robot.random_configs(7, 10).take(24).enumerate() {
        let mut angles = robot.servo_angles_unchecked_deg(&q).to_vec();
        // One servo 0.3–1.5 degrees off its consistent angle.
        angles[k % 6] += 0.3 + 0.05 * k as f64;
        if robot.check_servo_angles(&angles).is_err() {
            continue;
        }
        let truth = max_tension_n(&robot, &angles, &Loads::default());
        match guard.check(&angles) {
            Ok(r) => {
                assert!(truth <= limit * (1.0 + 1e-9), "{k}: passed at {truth} N");
                assert!(
                    (r.tensions_n.iter().copied().fold(0.0, f64::max) - truth).abs()
                        < 1e-6 * truth.max(1.0)
                );
                under += 1;
            }
            Err(Error::OverTension { tension_n, .. }) => {
                assert!(truth > limit, "{k}: refused at {truth} N");
                assert!(tension_n > limit);
                over += 1;
            }
            Err(e) => panic!("{k}: {e}"),
        }
    }
    assert!(over >= 3 && under >= 3, "over {over}, under {under}");
}

/// Records what it was sent; its tip is the model's own constant-curvature tip (the tension
/// rule does not depend on the plant).
struct Recorder {
    robot: Robot<2>,
    angles: Vec<f64>,
    sent: Vec<Vec<f64>>,
    clock_s: f64,
}

impl ControlledRobot for Recorder {
    type Error = Error;

    fn command(&mut self, angles_deg: &[f64]) -> Result<(), Error> {
        self.angles = angles_deg.to_vec();
        self.sent.push(angles_deg.to_vec());
        Ok(())
    }

    fn wait(&mut self, period_s: f64) -> Result<(), Error> {
        self.clock_s += period_s;
        Ok(())
    }

    fn measure(&mut self) -> Result<Option<TipReading>, Error> {
        let q = self.robot.config_from_servo_angles(&self.angles)?.config;
        Ok(Some(TipReading {
            time_s: self.clock_s,
            tip_mm: self.robot.tip_position(&q),
        }))
    }

    fn now_s(&self) -> f64 {
        self.clock_s
    }
}

/// A target whose open-loop command needs `needed` N (without loads, as a CC controller's
/// guard checks): rated at a quarter of it, reach sends nothing and says why; from neutral,
/// the controller walks toward it and never sends a command over the limit (each command
/// sent checked by an independent solve), though the same run unrated does; rated at twice
/// it, the run reaches.
#[test]
fn rule1_the_controller_never_sends_a_command_over_the_rated_load() {
    let plain = spring_robot();
    let q = Config::<2>::from_flat(&[1.0, 0.6, 2.0, 0.5]).unwrap();
    let target = plain.tip_position(&q);
    let open_loop = plain.servo_angles_deg(&q).unwrap();
    let needed = max_tension_n(&plain, &open_loop, &Loads::default());
    assert!(needed > 10.0, "{needed} N");
    let options = ControllerOptions::for_model(Model::ConstantCurvature);
    let run_options = RunOptions {
        cycles: 40,
        tolerance_mm: 0.5,
        ..RunOptions::default()
    };
    let run = |robot: &Robot<2>, start: Option<[f64; 6]>| {
        let mut c = TipController::new(robot.clone(), options).unwrap();
        let mut plant = Recorder {
            robot: Robot::paper(),
            angles: vec![90.0; 6],
            sent: Vec::new(),
            clock_s: 0.0,
        };
        let run = c
            .reach(
                &mut plant,
                &target,
                start.as_ref().map(|s| s.as_slice()),
                &run_options,
                |_| true,
            )
            .unwrap();
        let most = plant
            .sent
            .iter()
            .map(|a| max_tension_n(&plain, a, &Loads::default()))
            .fold(0.0, f64::max);
        (run, plant.sent.len(), most)
    };
    let low = 0.25 * needed;
    let (refused, sent, _) = run(&rated(plain.clone(), low), None);
    assert!(
        matches!(refused.stop, Stop::Held(Hold::OverTension { .. })),
        "{:?}",
        refused.stop
    );
    assert_eq!((sent, refused.start_deg.len()), (0, 0));

    let (free, _, free_most) = run(&plain, Some([90.0; 6]));
    assert_eq!(free.stop, Stop::Reached);
    assert!(free_most > low, "unrated, the run pulls {free_most} N");
    let (held, sent, most) = run(&rated(plain.clone(), low), Some([90.0; 6]));
    assert!(
        matches!(held.stop, Stop::Held(Hold::OverTension { .. })),
        "{:?}",
        held.stop
    );
    assert!(sent > 1, "it moved toward the target first");
    assert!(
        most <= low * (1.0 + 1e-9),
        "sent a command pulling {most} N over {low} N"
    );

    let (reached, _, most) = run(&rated(plain.clone(), 2.0 * needed), None);
    assert_eq!(reached.stop, Stop::Reached, "{:?}", reached.cycles.last());
    assert!(most <= 2.0 * needed);
}
