//! Closed-loop control end to end: the controller's commands become the board's bytes, a
//! simulated board ramps its servos, the servos have deadband and backlash, the load-aware
//! statics of a "true" robot (pulleys 4 % larger, servo zeros off, its own weight on a soft
//! spring) moves the tip, and a noisy sensor reads it.

mod common;

use contikin::nalgebra::Vector3;
use contikin::{
    BackboneDescription, Config, ControlledRobot, ControllerOptions, CycleState, Failure, Hold,
    JacobianSource, Robot, RobotDescription, Run, RunOptions, Stop, TipController,
};
use proptest::prelude::*;
use servo_link::plant::{PlantOptions, SensorModel, SimulatedRobot};
use servo_link::sim::Fault;

/// The paper's robot on the demo's assumed spring, pulleys 4 % larger, servo zeros off by up
/// to 3°.
fn truth() -> Robot<2> {
    let spring = BackboneDescription::ASSUMED_PAPER_SPRING;
    let d = RobotDescription::from(Robot::paper().with_backbone(spring).unwrap())
        .with_actuator_errors(1.04, &[2.0, -3.0, 1.0, -1.5, 2.5, -1.0]);
    Robot::try_from(d).unwrap()
}

fn plant(options: PlantOptions) -> SimulatedRobot<2> {
    SimulatedRobot::new(truth(), options).unwrap()
}

fn broyden() -> TipController<2> {
    let o = ControllerOptions {
        jacobian: JacobianSource::Broyden,
        ..ControllerOptions::default()
    };
    TipController::new(Robot::paper(), o).unwrap()
}

/// Every command of a run inside the model's servo ranges.
/// The paper's Fig. 8 line, 100 points (mm).
fn fig8_line() -> Vec<Vector3<f64>> {
    contikin::line(
        Vector3::new(201.0, 139.0, 104.0),
        Vector3::new(228.0, -68.0, 104.0),
        100,
    )
    .expect("a valid line")
    .collect()
}

/// Every command within the paper's servos' 0–180° (read here, not through the robot's own
/// check, which the controller already made).
fn assert_in_range(run: &Run) {
    for c in &run.cycles {
        assert!(
            c.commanded_deg.iter().all(|a| (0.0..=180.0).contains(a)),
            "{:?}",
            c.commanded_deg
        );
    }
}

/// Across the workspace, through the Maestro's bytes and its speed ramps, with 0.5° of
/// deadband and 0.5° of backlash and 0.1 mm of sensor noise: the open-loop command misses by
/// millimetres, and reach (Broyden) gets the true tip within 0.5 mm in at most 30 cycles.
#[test]
fn reach_through_the_board_gets_within_half_a_millimetre() {
    for (i, target) in common::reach_targets().into_iter().enumerate() {
        let mut robot = plant(PlantOptions {
            deadband_deg: 0.1,
            backlash_deg: 0.1,
            seed: 3 + i as u64,
            ..PlantOptions::default()
        });
        let options = RunOptions {
            tolerance_mm: 0.3,
            ..RunOptions::default()
        };
        let run = broyden()
            .reach(&mut robot, &target, None, &options, |_| true)
            .unwrap();
        assert_in_range(&run);
        let open_loop = run.first_error_mm().unwrap();
        let truth = (robot.true_tip_mm() - target).norm();
        assert!(open_loop > 2.0, "target {i}: open loop {open_loop} mm");
        assert_eq!(run.stop, Stop::Reached, "target {i}: {:?}", run.cycles);
        let cycles = run.cycles.len() - 1;
        assert!(cycles <= 30, "target {i}: {cycles} cycles");
        assert!(truth < 0.5, "target {i}: the true tip is {truth} mm off");
        // The board was told exactly the last command, through its calibration.
        let last = run.cycles.last().unwrap().commanded_deg.clone();
        let pulses = robot.target_pulses_us();
        for (a, us) in last.iter().zip(&pulses) {
            assert!(
                (1000.0 + a / 180.0 * 1000.0 - us).abs() <= 0.125,
                "{a} deg vs {us} us"
            );
        }
    }
}

/// The paper's Fig. 8 line, A(201, 139, 104) → B(228, −68, 104) mm, 100 points one period
/// apart (100 mm/s): played open loop the loaded robot misses by 69 to 90 mm the whole way;
/// tracked with feedback (after a closed-loop approach to A) its RMS error is at least 5×
/// smaller. Over the last 25 points the true robot needs servo 3 beyond 180°: the controller
/// keeps it at the limit and the error rises to about 5 mm by the end, which a growth margin
/// of 5 mm and a track tolerance of 6 mm let pass; elsewhere it stays below 2 mm.
#[test]
fn tracking_the_fig8_line_is_five_times_better_than_open_loop() {
    let points = fig8_line();
    let mut rms = Vec::new();
    for feedback in [false, true] {
        let mut robot = plant(PlantOptions::default());
        // The servo-limit stretch at the end lifts the error to about 5 mm: a 6 mm track
        // tolerance accepts it; the open loop is off the path by far more.
        let options = RunOptions {
            feedback,
            track_tolerance_mm: 6.0,
            ..RunOptions::default()
        };
        let o = ControllerOptions {
            jacobian: JacobianSource::Broyden,
            growth_mm: 5.0,
            ..ControllerOptions::default()
        };
        let run = TipController::new(Robot::paper(), o)
            .unwrap()
            .track(&mut robot, &points, None, &options, |_| true)
            .unwrap();
        if feedback {
            assert_eq!(run.stop, Stop::Tracked);
        } else {
            assert!(
                matches!(run.stop, Stop::OffPath { error_mm, .. } if error_mm > 60.0),
                "{:?}",
                run.stop
            );
            assert!(!run.converged());
        }
        assert_in_range(&run);
        assert_eq!(run.cycles.iter().filter(|c| c.point.is_some()).count(), 100);
        rms.push(run.rms_error_mm().unwrap());
        if feedback {
            // On the path, an error above 2 mm only where a servo is held at its range's end.
            for c in run.cycles.iter().filter(|c| c.point.is_some()) {
                let pinned = c.commanded_deg.iter().any(|a| *a <= 0.0 || *a >= 180.0);
                assert!(
                    c.error_mm.unwrap() < 2.0 || pinned,
                    "point {:?}: {:?} mm with the servos at {:?}",
                    c.point,
                    c.error_mm,
                    c.commanded_deg
                );
            }
        }
    }
    assert!(rms[0] > 20.0, "open loop RMS {} mm", rms[0]);
    assert!(
        rms[1] * 5.0 < rms[0],
        "closed loop RMS {} mm, open loop {} mm",
        rms[1],
        rms[0]
    );
    eprintln!(
        "Fig. 8 RMS: open loop {:.2} mm, tracked {:.2} mm",
        rms[0], rms[1]
    );
}

/// Integral action removes part of the lag behind the moving target: on the Fig. 8 line's
/// first 70 points (before any servo reaches its limit) integral shares of 0.1 to 0.4 lower
/// the RMS error, their median by at least 15 % (measured 2026-12-18: 1.17 mm without, a
/// median of 0.73 mm with). Any one share's figure is erratic (0.69 to 1.09 mm here), as
/// Broyden's updates learn the Jacobian along a path that the share changes.
#[test]
fn integral_action_removes_part_of_the_tracking_lag() {
    let points = fig8_line();
    let early_rms = |integral_gain: f64| {
        let o = ControllerOptions {
            jacobian: JacobianSource::Broyden,
            growth_mm: 5.0,
            integral_gain,
            ..ControllerOptions::default()
        };
        let run = TipController::new(Robot::paper(), o)
            .unwrap()
            .track(
                &mut plant(PlantOptions::default()),
                &points,
                None,
                &RunOptions {
                    track_tolerance_mm: 6.0,
                    ..RunOptions::default()
                },
                |_| true,
            )
            .unwrap();
        assert_eq!(run.stop, Stop::Tracked);
        let e: Vec<f64> = run
            .cycles
            .iter()
            .filter(|c| c.point.is_some_and(|p| p < 70))
            .map(|c| c.error_mm.unwrap())
            .collect();
        (e.iter().map(|v| v * v).sum::<f64>() / e.len() as f64).sqrt()
    };
    let without = early_rms(0.0);
    let mut with: Vec<f64> = [0.1, 0.15, 0.2, 0.3, 0.4].map(early_rms).into();
    with.sort_by(f64::total_cmp);
    assert!(
        with[2] < 0.85 * without,
        "RMS {with:?} mm with integral action, {without} mm without"
    );
}

/// A sensor that stops answering stops the robot within one period: the cycle that finds no
/// reading holds, and no byte reaches the board after it. A late reading (beyond the
/// timeout) stops it the same way.
#[test]
fn a_silent_sensor_stops_the_robot_within_one_period() {
    let model = Robot::paper();
    let target = model.tip_position(&Config::<2>::from_flat(&[1.0, 0.6, 2.0, 0.5]).unwrap());
    // Tolerance 0: without faults the run would use all its cycles.
    let options = RunOptions {
        tolerance_mm: 0.0,
        ..RunOptions::default()
    };
    let mut robot = plant(PlantOptions::default());
    let mut c = broyden();
    let mut stopper = Watched::new(&mut robot);
    stopper.quiet_after = Some(5);
    let run = c
        .reach(&mut stopper, &target, None, &options, |_| true)
        .unwrap();
    assert_eq!(run.stop, Stop::Held(Hold::SensorDropout));
    assert_eq!(
        run.cycles.last().unwrap().state,
        CycleState::Held(Hold::SensorDropout)
    );
    assert_eq!(
        stopper.commands_after_quiet, 0,
        "commands after the sensor went quiet"
    );
    // The hold came in the first cycle without a reading.
    assert_eq!(
        run.cycles
            .iter()
            .filter(|c| c.measured_mm.is_none())
            .count(),
        1
    );

    // Readings three periods late, with the controller expecting none: a timeout.
    let mut robot = plant(PlantOptions {
        sensor: SensorModel {
            latency_cycles: 3,
            ..SensorModel::default()
        },
        ..PlantOptions::default()
    });
    let run = broyden()
        .reach(&mut robot, &target, None, &options, |_| true)
        .unwrap();
    assert_eq!(run.stop, Stop::Held(Hold::SensorTimeout));
    assert_eq!(run.cycles.len(), 1);
}

fn fault() -> impl Strategy<Value = Fault> {
    prop_oneof![
        Just(Fault::Silence),
        Just(Fault::HalfReply),
        Just(Fault::DropLastByte),
        any::<u8>().prop_map(Fault::Garbage),
        Just(Fault::Closed),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Over random targets (reachable or not), noise, dropouts, deadband, backlash and the
    /// link's injected faults: every pulse the board is told stays inside the calibrated
    /// range of the model's servos (0–180° = 1000–2000 µs), every run ends with a stated
    /// reason, and a failed board ends the run at once.
    #[test]
    fn no_command_leaves_the_calibrated_range(
        x in -250.0..250.0f64, y in -250.0..250.0f64, z in -50.0..320.0f64,
        noise in 0.0..0.5f64, dropout in 0.0..0.2f64,
        deadband in 0.0..1.0f64, backlash in 0.0..1.0f64,
        faults in proptest::collection::vec((0usize..40, fault()), 0..3),
        seed in 0u64..1000, ssc32 in any::<bool>(),
    ) {
        let mut robot = plant(PlantOptions {
            sensor: SensorModel { noise_mm: noise, dropout_probability: dropout, ..SensorModel::default() },
            deadband_deg: deadband,
            backlash_deg: backlash,
            protocol: if ssc32 { "ssc32" } else { "maestro" },
            seed,
            ..PlantOptions::default()
        });
        let target = Vector3::new(x, y, z);
        let mut c = broyden();
        let mut faulty = Watched::new(&mut robot);
        faulty.faults = faults;
        let run = c.reach(&mut faulty, &target, None, &RunOptions::default(), |_| true).unwrap();
        assert_in_range(&run);
        prop_assert!(faulty.pulses_ok);
        let stop = run.stop.as_str();
        prop_assert!(!stop.is_empty());
        // An injected fault fails the robot, never the model.
        if let Stop::Failed(failure) = &run.stop {
            prop_assert!(matches!(failure, Failure::Robot(m) if !m.is_empty()), "{failure}");
        }
    }
}

/// A latency in seconds: readings 50 ms late at a 20 ms period arrive 3 periods after the
/// tip was there. A controller told of 3 cycles of latency reaches the target (Broyden, the
/// Smith predictor); one told of none stops at once on the stale reading.
#[test]
fn a_latency_in_seconds_is_three_periods_of_twenty_milliseconds() {
    let model = Robot::paper();
    let target = model.tip_position(&Config::<2>::from_flat(&[1.0, 0.6, 2.0, 0.5]).unwrap());
    let late = || {
        plant(PlantOptions {
            sensor: SensorModel {
                latency_s: 0.05,
                ..SensorModel::default()
            },
            ..PlantOptions::default()
        })
    };
    // The first reading is taken at 20 ms: 40 ms old at 60 ms, delivered at 80 ms.
    let mut robot = late();
    for _ in 0..3 {
        robot.wait(0.02).unwrap();
    }
    assert!(robot.measure().unwrap().is_none(), "60 ms: not yet");
    robot.wait(0.02).unwrap();
    let r = robot.measure().unwrap().expect("80 ms: the first reading");
    assert!((r.time_s - 0.02).abs() < 1e-12);
    let told = ControllerOptions {
        jacobian: JacobianSource::Broyden,
        latency_cycles: 3,
        ..ControllerOptions::default()
    };
    let run = TipController::new(model.clone(), told)
        .unwrap()
        .reach(
            &mut late(),
            &target,
            None,
            &RunOptions {
                cycles: 40,
                ..RunOptions::default()
            },
            |_| true,
        )
        .unwrap();
    assert_eq!(run.stop, Stop::Reached, "{:?}", run.cycles.last());
    let run = broyden()
        .reach(&mut late(), &target, None, &RunOptions::default(), |_| true)
        .unwrap();
    assert_eq!(run.stop, Stop::Held(Hold::SensorTimeout));
}

/// The simulated robot with a test's hooks: faults injected into the board's next reply at
/// given cycles, the sensor silenced after a cycle, and after every command the board's
/// targets checked against the calibrated range (1000–2000 µs) and counted once the sensor
/// is quiet.
struct Watched<'a> {
    robot: &'a mut SimulatedRobot<2>,
    cycle: usize,
    faults: Vec<(usize, Fault)>,
    quiet_after: Option<usize>,
    commands_after_quiet: usize,
    pulses_ok: bool,
}

impl<'a> Watched<'a> {
    fn new(robot: &'a mut SimulatedRobot<2>) -> Self {
        Self {
            robot,
            cycle: 0,
            faults: Vec::new(),
            quiet_after: None,
            commands_after_quiet: 0,
            pulses_ok: true,
        }
    }

    fn quiet(&self) -> bool {
        self.quiet_after.is_some_and(|q| self.cycle > q)
    }
}

impl ControlledRobot for Watched<'_> {
    type Error = servo_link::plant::PlantError;
    fn command(&mut self, angles_deg: &[f64]) -> Result<(), Self::Error> {
        for &(at, f) in &self.faults {
            if at == self.cycle {
                self.robot.inject_fault(f);
            }
        }
        if self.quiet() {
            self.commands_after_quiet += 1;
        }
        let result = self.robot.command(angles_deg);
        for us in self.robot.target_pulses_us() {
            self.pulses_ok &= (1000.0..=2000.0).contains(&us);
        }
        result
    }
    fn wait(&mut self, period_s: f64) -> Result<(), Self::Error> {
        self.cycle += 1;
        if self.quiet() {
            self.robot.set_sensor_answering(false);
        }
        self.robot.wait(period_s)
    }
    fn measure(&mut self) -> Result<Option<contikin::TipReading>, Self::Error> {
        self.robot.measure()
    }
    fn now_s(&self) -> f64 {
        self.robot.now_s()
    }
    fn moving(&mut self) -> Result<bool, Self::Error> {
        self.robot.moving()
    }
}

/// Rule 3: "reached" means the robot is there. Each case was seen to report reached with the
/// true tip outside the tolerance.
mod rule3 {
    use super::*;

    /// The four reach targets of `reach_through_the_board_gets_within_half_a_millimetre`.
    fn targets() -> Vec<Vector3<f64>> {
        common::reach_targets()
    }

    /// Reach `target` on a plant with `sensor` and a controller told `latency_cycles`; the
    /// stop and the true tip's error (mm).
    fn reach(
        sensor: SensorModel,
        latency_cycles: usize,
        options: RunOptions,
        target: &Vector3<f64>,
        seed: u64,
    ) -> (Stop, f64) {
        let mut robot = plant(PlantOptions {
            sensor,
            seed,
            ..PlantOptions::default()
        });
        let o = ControllerOptions {
            jacobian: JacobianSource::Broyden,
            latency_cycles,
            ..ControllerOptions::default()
        };
        let run = TipController::new(Robot::paper(), o)
            .unwrap()
            .reach(&mut robot, target, None, &options, |_| true)
            .unwrap();
        (run.stop, (robot.true_tip_mm() - target).norm())
    }

    /// Readings 60 ms (3 periods) late and a controller told 3 cycles, or 50 ms late and
    /// told 5: every "reached" has the true tip within the 0.5 mm tolerance. On one reading
    /// that was within it, target 3 was "reached" 0.94 mm off (the reading of the tip before
    /// the last move); told the latency, every target is reached; told twice too much, the
    /// loop is unstable and holds for a growing error (it said reached 10 mm off).
    #[test]
    fn reached_under_latency_means_the_true_tip_is_there() {
        let mut reached = 0;
        for (latency_s, told, count) in [(0.06, 3, 4), (0.05, 5, 2)] {
            for (i, target) in targets().iter().enumerate().take(count) {
                let sensor = SensorModel {
                    latency_s,
                    noise_mm: 0.0,
                    ..SensorModel::default()
                };
                let options = RunOptions {
                    cycles: 60,
                    sensor_timeout_s: Some(0.2),
                    ..RunOptions::default()
                };
                let (stop, truth) = reach(sensor, told, options, target, i as u64);
                if stop == Stop::Reached {
                    reached += 1;
                    assert!(
                        truth <= 0.5,
                        "latency {latency_s} s, told {told}: target {i} reached {truth} mm off"
                    );
                }
            }
        }
        assert!(reached >= 4, "only {reached} of 6 reached");
    }

    /// Sensor noise of 0.1 and 0.3 mm, told to the loop: every "reached" has the true tip
    /// within the tolerance (9 of 59 and 16 of 60 were outside it, on one reading each).
    #[test]
    fn reached_under_noise_holds_for_the_true_tip() {
        let mut reached = 0;
        let mut runs = 0;
        for (noise_mm, confirm_readings) in [(0.1, 3), (0.3, 9)] {
            for (i, target) in targets().iter().enumerate() {
                for seed in 0..3 {
                    let sensor = SensorModel {
                        noise_mm,
                        ..SensorModel::default()
                    };
                    let options = RunOptions {
                        cycles: 60,
                        confirm_readings,
                        sensor_noise_mm: noise_mm,
                        ..RunOptions::default()
                    };
                    let (stop, truth) =
                        reach(sensor, 0, options, target, 100 + 10 * i as u64 + seed);
                    runs += 1;
                    if stop == Stop::Reached {
                        reached += 1;
                        assert!(
                            truth <= 0.5,
                            "noise {noise_mm} mm: target {i} seed {seed} reached {truth} mm off"
                        );
                    }
                }
            }
        }
        assert!(reached * 2 >= runs, "only {reached} of {runs} reached");
    }

    /// A tolerance the noise margin eats up is refused before anything moves.
    #[test]
    fn a_tolerance_below_the_noise_margin_is_refused() {
        let mut robot = plant(PlantOptions::default());
        let options = RunOptions {
            tolerance_mm: 0.2,
            sensor_noise_mm: 0.3,
            ..RunOptions::default()
        };
        let e = broyden()
            .reach(&mut robot, &targets()[0], None, &options, |_| true)
            .unwrap_err();
        assert!(e.to_string().contains("noise margin"), "{e}");
    }

    /// A reading stamped 100 s after the robot's clock is not fresh: the robot stops with
    /// its reason, no command after it.
    #[test]
    fn a_reading_from_the_future_stops_the_robot() {
        /// The simulated robot with its readings stamped 100 s ahead; counts the commands.
        struct Ahead<'a>(&'a mut SimulatedRobot<2>, usize);
        impl ControlledRobot for Ahead<'_> {
            type Error = servo_link::plant::PlantError;
            fn command(&mut self, a: &[f64]) -> Result<(), Self::Error> {
                self.1 += 1;
                self.0.command(a)
            }
            fn wait(&mut self, p: f64) -> Result<(), Self::Error> {
                self.0.wait(p)
            }
            fn measure(&mut self) -> Result<Option<contikin::TipReading>, Self::Error> {
                Ok(self.0.measure()?.map(|mut r| {
                    r.time_s += 100.0;
                    r
                }))
            }
            fn now_s(&self) -> f64 {
                self.0.now_s()
            }
        }
        let mut robot = plant(PlantOptions::default());
        let mut ahead = Ahead(&mut robot, 0);
        let run = broyden()
            .reach(
                &mut ahead,
                &targets()[0],
                None,
                &RunOptions::default(),
                |_| true,
            )
            .unwrap();
        assert_eq!(run.stop, Stop::Held(Hold::SensorFromFuture));
        assert_eq!(run.cycles.len(), 1);
        // Only the open-loop start was sent.
        assert_eq!(ahead.1, 1);
    }

    /// A path tracked far off its points is not "tracked": a 20-point line played open loop
    /// ends off the path, by its worst point (it said tracked 16.7 mm off).
    #[test]
    fn a_path_tracked_far_off_is_not_tracked() {
        let points: Vec<Vector3<f64>> = fig8_line().into_iter().step_by(5).collect();
        let mut robot = plant(PlantOptions::default());
        let options = RunOptions {
            feedback: false,
            ..RunOptions::default()
        };
        let run = broyden()
            .track(&mut robot, &points, None, &options, |_| true)
            .unwrap();
        let worst = run
            .cycles
            .iter()
            .filter(|c| c.point.is_some())
            .filter_map(|c| c.error_mm)
            .fold(0.0, f64::max);
        assert!(worst > 5.0);
        assert!(
            matches!(run.stop, Stop::OffPath { error_mm, .. } if error_mm == worst),
            "{:?}",
            run.stop
        );
        assert!(!run.converged());
    }
}

/// A simulated robot's unusable setting is refused when it is built, naming the setting
/// (the kind a caller can match) and its value; a wait of no time likewise.
#[test]
fn simulated_robot_settings_are_refused_by_name() {
    for (options, name, text) in [
        (
            PlantOptions {
                sensor: SensorModel {
                    noise_mm: -1.0,
                    ..SensorModel::default()
                },
                ..PlantOptions::default()
            },
            "noise_mm",
            "noise_mm must be finite and >= 0 (mm), got -1",
        ),
        (
            PlantOptions {
                backlash_deg: f64::NAN,
                ..PlantOptions::default()
            },
            "backlash_deg",
            "backlash_deg must be within [0, 10] deg, got NaN",
        ),
        (
            PlantOptions {
                acceleration_deg_per_s2: Some(0.0),
                ..PlantOptions::default()
            },
            "acceleration_deg_per_s2",
            "acceleration_deg_per_s2 must be finite and > 0 (deg/s^2), got 0",
        ),
    ] {
        let Err(e) = SimulatedRobot::new(truth(), options) else {
            panic!("{name}: accepted");
        };
        assert!(
            matches!(&e, servo_link::plant::PlantError::Setting { name: n, message }
                if *n == name && message == text),
            "{e}"
        );
        assert_eq!(e.to_string(), format!("simulated robot: {text}"));
    }
    let mut robot = plant(PlantOptions::default());
    let e = robot.wait(0.0).unwrap_err();
    assert!(
        matches!(
            e,
            servo_link::plant::PlantError::Setting {
                name: "period_s",
                ..
            }
        ),
        "{e}"
    );
}

/// The simulated robot keeps its tendons' friction history: with friction in the true robot,
/// servo 1's angle reached after an overshoot holds its tendon at less tension than the same
/// angle reached from below (the tendon sticks on the way back), and without friction the
/// two are the same.
#[test]
fn a_true_robot_with_friction_remembers_the_way_its_servos_came() {
    let holding = |mu: f64, overshoot: bool| {
        let mut d = RobotDescription::from(truth());
        for t in d.segments.iter_mut().flat_map(|s| s.tendons.iter_mut()) {
            t.friction_coefficient = mu;
        }
        let mut robot =
            SimulatedRobot::new(Robot::<2>::try_from(d).unwrap(), PlantOptions::default()).unwrap();
        let mut angles = vec![90.0; 6];
        let mut go = |robot: &mut SimulatedRobot<2>, a: f64| {
            angles[0] = a;
            robot.command(&angles).unwrap();
            robot.wait(1.0).unwrap();
        };
        if overshoot {
            go(&mut robot, 130.0);
        }
        go(&mut robot, 110.0);
        robot.true_statics().unwrap().tensions_n[0]
    };
    let (from_below, from_above) = (holding(0.3, false), holding(0.3, true));
    assert!(
        from_above < from_below - 0.05,
        "{from_above} N vs {from_below} N"
    );
    let (plain_below, plain_above) = (holding(0.0, false), holding(0.0, true));
    assert!(
        (plain_above - plain_below).abs() < 1e-6,
        "{plain_above} vs {plain_below}"
    );
}
