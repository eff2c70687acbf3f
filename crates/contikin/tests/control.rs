//! Closed-loop tip control on a simulated robot: the load-aware statics of a "true" robot whose
//! pulleys, servo zeros and weight the controller's constant-curvature model does not know,
//! measured with noise.

mod common;

use common::Noise;
use contikin::nalgebra::Vector3;
use contikin::{
    BackboneDescription, Command, Config, ControlledRobot, ControllerOptions, Hold, IkOptions,
    JacobianSource, Loads, Model, Robot, RobotDescription, Rod, RunOptions, StaticsOptions,
    StaticsResult, Stop, TipController, TipReading,
};

/// The plant: the paper's robot on the demo's spring under its own weight, its pulleys 4 %
/// larger and its servos a few degrees off; the tip measured with `sigma` mm of noise,
/// `latency` periods late. (The same loop through the board's bytes, servos and sensor
/// faults is in servo-link's `tests/closed_loop.rs`.)
struct Plant {
    truth: Robot<2>,
    rod: Rod<2>,
    loads: Loads,
    last: Option<StaticsResult>,
    noise: Noise,
    sigma: f64,
    latency: usize,
    angles: Vec<f64>,
    clock_s: f64,
    /// The true tips after each period, with their times.
    tips: Vec<(f64, Vector3<f64>)>,
}

impl Plant {
    fn new(sigma: f64, seed: u64, latency: usize) -> Self {
        let spring = BackboneDescription::ASSUMED_PAPER_SPRING;
        let d = RobotDescription::from(Robot::paper().with_backbone(spring).unwrap())
            .with_actuator_errors(1.04, &[2.0, -3.0, 1.0, -1.5, 2.5, -1.0]);
        let truth: Robot<2> = Robot::try_from(d).unwrap();
        let rod = Rod::from_robot(&truth).unwrap();
        let loads = Loads {
            gravity_mps2: Vector3::new(0.0, 0.0, -9.81),
            ..Loads::default()
        };
        Self {
            truth,
            rod,
            loads,
            last: None,
            noise: Noise(seed),
            sigma,
            latency,
            angles: vec![90.0; 6],
            clock_s: 0.0,
            tips: Vec::new(),
        }
    }

    /// The true tip at `angles` (mm).
    fn tip(&mut self, angles: &[f64]) -> Vector3<f64> {
        let d = self
            .truth
            .tendon_displacements_from_servo_angles(angles)
            .unwrap();
        let r = self
            .rod
            .solve_displacements(
                &d,
                &self.loads,
                self.last.as_ref(),
                &StaticsOptions::default(),
            )
            .unwrap();
        assert!(r.converged());
        let tip = r.tip_mm;
        self.last = Some(r);
        tip
    }
}

impl ControlledRobot for Plant {
    type Error = contikin::Error;

    fn command(&mut self, angles_deg: &[f64]) -> Result<(), contikin::Error> {
        self.truth.check_servo_angles(angles_deg)?;
        self.angles = angles_deg.to_vec();
        Ok(())
    }

    fn wait(&mut self, period_s: f64) -> Result<(), contikin::Error> {
        self.clock_s += period_s;
        let angles = self.angles.clone();
        let tip = self.tip(&angles);
        self.tips.push((self.clock_s, tip));
        Ok(())
    }

    fn measure(&mut self) -> Result<Option<TipReading>, contikin::Error> {
        let k = self.tips.len().checked_sub(1 + self.latency);
        Ok(k.map(|k| {
            let (time_s, tip) = self.tips[k];
            let noise = Vector3::new(
                self.noise.gaussian(),
                self.noise.gaussian(),
                self.noise.gaussian(),
            );
            TipReading {
                time_s,
                tip_mm: tip + noise * self.sigma,
            }
        }))
    }

    fn now_s(&self) -> f64 {
        self.clock_s
    }
}

/// Runs `cycles` corrections of `controller` toward `target` from the open-loop (CC) answer
/// (tolerance 0: every cycle is run); returns the open-loop miss and the true error after
/// each cycle.
fn reach(
    controller: &mut TipController<2>,
    target: &Vector3<f64>,
    start: Option<&[f64]>,
    cycles: usize,
    plant: &mut Plant,
) -> (f64, Vec<f64>) {
    let options = RunOptions {
        cycles,
        tolerance_mm: 0.0,
        ..RunOptions::default()
    };
    let run = controller
        .reach(plant, target, start, &options, |_| true)
        .unwrap();
    assert_eq!(run.stop, Stop::CyclesUsedUp, "{:?}", run.cycles.last());
    for c in &run.cycles {
        controller
            .model()
            .check_servo_angles(&c.commanded_deg)
            .unwrap();
    }
    let errors: Vec<f64> = plant
        .tips
        .iter()
        .map(|(_, t)| (t - target).norm())
        .collect();
    // The first tip is the open-loop command's.
    (errors[0], errors)
}

fn targets(model: &Robot<2>) -> Vec<Vector3<f64>> {
    [
        [1.0, 0.6, 2.0, 0.5],
        [2.5, 0.9, 0.3, 0.4],
        [4.0, 0.4, 5.0, 0.8],
        [5.5, 0.7, 1.5, 0.6],
    ]
    .iter()
    .map(|q| model.tip_position(&Config::<2>::from_flat(q).unwrap()))
    .collect()
}

/// Across the workspace, where the open-loop command misses by 20 to 64 mm (the spring sags
/// under the robot's weight, the pulleys and servo zeros are off), the online (Broyden)
/// Jacobian brings the true tip within 0.5 mm in at most 30 cycles with 0.1 mm of noise; the
/// constant-curvature model's own Jacobian does on the targets it describes well enough, and
/// oscillates on the one where the loaded robot misses by 64 mm (measured: 25 to 32 mm).
#[test]
fn reach_gets_within_half_a_millimetre_in_thirty_cycles() {
    let model = Robot::paper();
    for (i, target) in targets(&model).iter().enumerate() {
        for source in [JacobianSource::Broyden, JacobianSource::Model] {
            let mut plant = Plant::new(0.1, 11 + i as u64, 0);
            let o = ControllerOptions {
                jacobian: source,
                ..ControllerOptions::default()
            };
            let mut c = TipController::new(model.clone(), o).unwrap();
            let (open_loop, errors) = reach(&mut c, target, None, 30, &mut plant);
            assert!(
                open_loop > 2.0,
                "target {i}: open loop only {open_loop} mm off"
            );
            let last = errors[errors.len() - 1];
            if source == JacobianSource::Model && i == 1 {
                assert!(last > 5.0, "the CC Jacobian now converges here: {last} mm");
                continue;
            }
            assert!(
                last < 0.5,
                "target {i}, {source:?}: {last} mm after 30 cycles (open loop {open_loop} mm): {errors:.2?}"
            );
        }
    }
}

/// The load-aware model (the nominal spring under gravity; pulleys and servo zeros still
/// nominal): its open loop misses by far less than constant curvature's, and its own
/// Jacobian, recomputed every cycle at the statics' equilibrium, converges on every target,
/// the one where the CC Jacobian oscillates included.
#[test]
fn the_load_aware_model_starts_closer_and_its_jacobian_converges_everywhere() {
    let spring = BackboneDescription::ASSUMED_PAPER_SPRING;
    let model = Robot::paper().with_backbone(spring).unwrap();
    let loads = Loads {
        gravity_mps2: Vector3::new(0.0, 0.0, -9.81),
        ..Loads::default()
    };
    for (i, target) in targets(&Robot::paper()).iter().enumerate() {
        let mut open = Vec::new();
        for model_kind in [Model::ConstantCurvature, Model::Statics(loads)] {
            let o = ControllerOptions {
                model: model_kind,
                ..ControllerOptions::default()
            };
            let mut c = TipController::new(model.clone(), o).unwrap();
            let mut plant = Plant::new(0.1, 21 + i as u64, 0);
            let (open_loop, errors) = reach(&mut c, target, None, 30, &mut plant);
            open.push(open_loop);
            if let Model::Statics(_) = model_kind {
                let last = errors[errors.len() - 1];
                assert!(
                    last < 0.5,
                    "target {i}: {last} mm after 30 cycles: {errors:.2?}"
                );
            }
        }
        // Pulleys 4 % and zeros 3 degrees off still miss by millimetres, but less.
        assert!(open[1] < 0.5 * open[0], "target {i}: open loop {open:?} mm");
    }
}

/// The online (Broyden) Jacobian gets there from a deliberately wrong model (pulleys 15 %
/// small, segments 10 mm short), and with two cycles of latency the gain of the rule
/// converges.
#[test]
fn broyden_from_a_wrong_model_and_two_cycles_of_latency_still_converge() {
    let model = Robot::paper();
    let mut d = RobotDescription::from(model.clone());
    for s in d.segments.iter_mut() {
        s.length_mm -= 10.0;
        for t in s.tendons.iter_mut() {
            t.actuator.pulley_radius_mm *= 0.85;
        }
    }
    let wrong: Robot<2> = Robot::try_from(d).unwrap();
    let target = targets(&model)[0];
    let options = ControllerOptions {
        jacobian: JacobianSource::Broyden,
        ..ControllerOptions::default()
    };
    let mut plant = Plant::new(0.1, 5, 0);
    let mut c = TipController::new(wrong.clone(), options).unwrap();
    // The short model cannot reach the target (a run from its own answer would stop as
    // outside the workspace): start from its best miss.
    let best = wrong.solve(&target, None, &IkOptions::default());
    assert!(!best.converged());
    let start = wrong.servo_angles_deg(&best.q).unwrap();
    let (_, errors) = reach(&mut c, &target, Some(&start), 40, &mut plant);
    let last = errors[errors.len() - 1];
    assert!(last < 0.5, "Broyden: {last} mm after 40 cycles");
    // Two cycles late, compensated by the model (a Smith predictor), at the default gain.
    let mut plant = Plant::new(0.1, 6, 2);
    let late = ControllerOptions {
        latency_cycles: 2,
        jacobian: JacobianSource::Broyden,
        ..ControllerOptions::default()
    };
    let mut c = TipController::new(model.clone(), late).unwrap();
    let (_, errors) = reach(&mut c, &target, None, 40, &mut plant);
    let last = errors[errors.len() - 1];
    assert!(
        last < 0.5,
        "latency 2: {last} mm after 40 cycles: {errors:.2?}"
    );
}

/// A sensor that stops answering holds the robot in the very cycle; a gain above 1 or a bad
/// period is refused; no command ever leaves the servo ranges, even toward a target beyond
/// reach (the controller holds at the limit instead).
#[test]
fn dropouts_hold_bad_gains_are_refused_and_commands_stay_in_range() {
    let model = Robot::paper();
    let mut c = TipController::new(model.clone(), ControllerOptions::default()).unwrap();
    let angles = [90.0; 6];
    let target = Vector3::new(50.0, 0.0, 280.0);
    assert_eq!(
        c.step(&target, None, &angles).unwrap(),
        Command::Hold(Hold::SensorDropout)
    );
    for bad in [0.0, 1.5, f64::NAN] {
        let o = ControllerOptions {
            gain: bad,
            ..ControllerOptions::default()
        };
        let e = TipController::new(model.clone(), o).err().unwrap();
        assert!(
            e.to_string()
                .contains("gain must be finite and within [1e-06, 1]"),
            "{e}"
        );
    }
    let e = TipController::new(
        model.clone(),
        ControllerOptions {
            period_s: 0.0,
            ..ControllerOptions::default()
        },
    )
    .err()
    .unwrap();
    assert!(
        e.to_string()
            .contains("period_s must be finite and within [0.0001, 10], got 0"),
        "{e}"
    );
    // Far out of reach: every command stays inside 0–180°, each step within the MG996R's
    // 353 deg/s over 20 ms, and the controller ends holding at a limit (or still moving
    // inside the range), never beyond it.
    let far = Vector3::new(400.0, 0.0, 0.0);
    let mut plant = Plant::new(0.0, 1, 0);
    let mut angles = vec![90.0; 6];
    let mut held = false;
    for _ in 0..200 {
        let tip = plant.tip(&angles);
        match c.step(&far, Some(&tip), &angles).unwrap() {
            Command::Move(next) => {
                // Within the actuators' 0–180° (read here, not through the check `step` made).
                assert!(next.iter().all(|a| (0.0..=180.0).contains(a)), "{next:?}");
                for (a, b) in next.iter().zip(&angles) {
                    assert!((a - b).abs() <= 353.0 * 0.02 + 1e-9);
                }
                angles = next.to_vec();
            }
            Command::Hold(Hold::AtServoLimit | Hold::ErrorGrowing) => {
                held = true;
                break;
            }
            Command::Hold(other) => panic!("{other:?}"),
        }
    }
    assert!(
        held || angles.iter().any(|a| *a == 0.0 || *a == 180.0),
        "{angles:?}"
    );
}

/// Rule 3: a control period outside 0.1 ms to 10 s is refused (at 1e-9 s a reach ran for
/// hours: its time grows as 1/period).
#[test]
fn rule3_a_period_out_of_range_is_refused() {
    for period_s in [1e-9, 5e-5, 11.0, f64::NAN] {
        let o = ControllerOptions {
            period_s,
            ..ControllerOptions::default()
        };
        let e = TipController::new(Robot::paper(), o).unwrap_err();
        assert!(e.to_string().contains("period_s"), "{period_s}: {e}");
    }
    for period_s in [1e-4, 10.0] {
        let o = ControllerOptions {
            period_s,
            ..ControllerOptions::default()
        };
        assert!(TipController::new(Robot::paper(), o).is_ok());
    }
}
