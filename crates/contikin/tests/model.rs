//! Adding a model is one type: a test-only model (constant curvature with the tip moved by a
//! constant offset) that calibration and the tip controller take through [`TipModel`] alone.

use contikin::nalgebra::Vector3;
use contikin::{
    CalibrationOptions, ConstantCurvature, ControlledRobot, ControllerOptions, Error, Failure,
    Group, JacobianSource, OutOfReach, Robot, RobotDescription, RunOptions, Stop, TipController,
    TipModel, TipReading, calibrate,
};

/// Constant curvature with the tip `0` mm away: a tracker's offset, say.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Offset(Vector3<f64>);

impl<const N: usize> TipModel<N> for Offset {
    type Warm = ();
    fn name(&self) -> &'static str {
        "offset"
    }
    fn tip_mm(
        &self,
        robot: &Robot<N>,
        angles_deg: &[f64],
        _: &mut (),
    ) -> Result<Vector3<f64>, Error> {
        Ok(ConstantCurvature.tip_mm(robot, angles_deg, &mut ())? + self.0)
    }
}

const OFFSET_MM: Vector3<f64> = Vector3::new(4.0, -3.0, 2.0);

/// The paper's robot with pulleys 4 % larger.
fn truth() -> Robot<2> {
    Robot::try_from(RobotDescription::from(Robot::paper()).with_actuator_errors(1.04, &[0.0; 6]))
        .unwrap()
}

#[test]
fn calibration_fits_through_a_new_model() {
    let truth = truth();
    let mut angles = Vec::new();
    let mut tips = Vec::new();
    for k in 0..30 {
        let row: Vec<f64> = (0..6)
            .map(|i| 90.0 + 25.0 * ((k * 7 + i * 3) as f64).sin())
            .collect();
        tips.push(Offset(OFFSET_MM).tip_mm(&truth, &row, &mut ()).unwrap());
        angles.extend(row);
    }
    let groups = vec![Group::PulleyRadiusMm];
    let with_offset = CalibrationOptions {
        groups: groups.clone(),
        ..CalibrationOptions::for_model(Offset(OFFSET_MM))
    };
    let fit = calibrate(&Robot::paper(), &angles, &tips, &with_offset).unwrap();
    assert!(fit.converged(), "{:?}", fit.status);
    assert!(
        (fit.parameters[0].value - 25.5 * 1.04).abs() < 1e-6,
        "{:?}",
        fit.parameters
    );
    assert!(fit.rms_mm < 1e-6);
    // Constant curvature alone cannot explain the offset.
    let cc = CalibrationOptions {
        groups,
        ..CalibrationOptions::default()
    };
    let plain = calibrate(&Robot::paper(), &angles, &tips, &cc).unwrap();
    assert!(plain.rms_mm > 1.0, "{}", plain.rms_mm);
}

/// A robot whose tip is where `Offset` says, read exactly, servos instant.
struct Exact {
    robot: Robot<2>,
    angles: Vec<f64>,
    t: f64,
}

impl ControlledRobot for Exact {
    type Error = Error;
    fn command(&mut self, angles_deg: &[f64]) -> Result<(), Error> {
        self.angles = angles_deg.to_vec();
        Ok(())
    }
    fn wait(&mut self, period_s: f64) -> Result<(), Error> {
        self.t += period_s;
        Ok(())
    }
    fn measure(&mut self) -> Result<Option<TipReading>, Error> {
        let tip = Offset(OFFSET_MM).tip_mm(&self.robot, &self.angles, &mut ())?;
        Ok(Some(TipReading {
            time_s: self.t,
            tip_mm: tip,
        }))
    }
    fn now_s(&self) -> f64 {
        self.t
    }
}

#[test]
fn the_controller_steps_and_plans_with_a_new_model() {
    let robot = Robot::paper();
    let target = Vector3::new(100.0, -100.0, 230.0);
    let mut first_errors = Vec::new();
    for with_offset in [true, false] {
        let mut plant = Exact {
            robot: robot.clone(),
            angles: vec![90.0; 6],
            t: 0.0,
        };
        let run = if with_offset {
            let o = ControllerOptions {
                jacobian: JacobianSource::Model,
                ..ControllerOptions::for_model(Offset(OFFSET_MM))
            };
            TipController::new(robot.clone(), o)
                .unwrap()
                .reach(&mut plant, &target, None, &RunOptions::default(), |_| true)
                .unwrap()
        } else {
            TipController::new(robot.clone(), ControllerOptions::default())
                .unwrap()
                .reach(&mut plant, &target, None, &RunOptions::default(), |_| true)
                .unwrap()
        };
        assert_eq!(run.stop, Stop::Reached, "{:?}", run.cycles.last());
        first_errors.push(run.first_error_mm().unwrap());
    }
    // The new model's open loop already knows the offset; constant curvature's misses by it.
    assert!(first_errors[0] < 0.05, "{first_errors:?}");
    assert!(
        (first_errors[1] - OFFSET_MM.norm()).abs() < 0.5,
        "{first_errors:?}"
    );
}

/// A model that has no answer anywhere (a solver that always fails).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Failing;

const NO_ANSWER: Error = Error::ModelFailed {
    model: "failing",
    reason: "no answer",
};

impl<const N: usize> TipModel<N> for Failing {
    type Warm = ();
    fn name(&self) -> &'static str {
        "failing"
    }
    fn tip_mm(&self, _: &Robot<N>, _: &[f64], _: &mut ()) -> Result<Vector3<f64>, Error> {
        Err(NO_ANSWER)
    }
}

/// Errors by what happened: a model that fails while planning stops the run as the model's
/// failure, with its error (not "outside the workspace"), and nothing is sent; an unreachable
/// target is a miss by its distance.
#[test]
fn a_failing_model_is_a_model_failure_not_a_miss() {
    let robot = Robot::paper();
    let mut plant = Exact {
        robot: robot.clone(),
        angles: vec![90.0; 6],
        t: 0.0,
    };
    let run = TipController::new(robot.clone(), ControllerOptions::for_model(Failing))
        .unwrap()
        .reach(
            &mut plant,
            &Vector3::new(100.0, -100.0, 230.0),
            None,
            &RunOptions::default(),
            |_| true,
        )
        .unwrap();
    assert_eq!(run.stop, Stop::Failed(Failure::Model(NO_ANSWER)));
    assert!(run.cycles.is_empty() && plant.t == 0.0);
    let unreachable = Error::UnreachableTarget { residual_mm: 2.5 };
    assert_eq!(
        OutOfReach::failed(3, unreachable),
        OutOfReach::missed(3, 2.5)
    );
}
