//! Closed-loop tip control: resolved-rate steps on the measured tip error, in servo angles.
//!
//! Each cycle takes the measured tip (mm) and the servo angles now commanded (deg), and
//! returns the next command: Δa = g·Jᵀ(JJᵀ + λ²I)⁻¹·e (damped least squares on the error e to
//! the target), with J = d tip / d servo angle either from the model (constant curvature, by
//! forward differences at the current angles) or estimated online (Broyden's update from each
//! measured move, started from the model's; Yip & Camarillo 2014). The step is shrunk so that
//! no servo turns faster than its `speed_deg_per_s` allows in one period and no command leaves
//! its servo's range. A missing measurement, an error growing for several cycles, or a step
//! the range leaves no room for holds the last command and says why.
//!
//! The gain rule: with a measurement `L` cycles late and no compensation, the loop
//! x ← x − g·x(k−L) is stable for g < 2·sin(π / (2(2L + 1))): 2 with no latency, 0.62 with 2
//! cycles. Give the latency ([`ControllerOptions::latency_cycles`]) and the error is predicted
//! forward through the Jacobian instead, which kept the default gain 0.5 converging with 2
//! cycles in the tests. Gains in (0, 1] are accepted.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

use crate::statics::Differences;
use crate::{
    Error, Linearization, Loads, MAX_TENDONS, Robot, Rod, StaticsOptions, StaticsResult,
    TendonValues,
};

#[cfg(feature = "std")]
mod run;
#[cfg(feature = "std")]
pub use run::{ControlledRobot, Cycle, CycleState, Run, RunOptions, Stop, TipReading};

/// The model the controller steps with: its Jacobian, and the open-loop commands reach and
/// track start from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ControllerModel {
    /// Constant curvature: the tip Jacobian by forward differences (about 1 µs).
    ConstantCurvature,
    /// The load-aware statics under these loads: the Jacobian at the displacement-controlled
    /// equilibrium of the commanded angles, through the taut tendons' compliance
    /// ([`Rod::linearize`]). From one cycle to the next the equilibrium is moved along by
    /// the tendons' linear response ([`Rod::relinearize`], no solve) while its error stays
    /// below 1e-3 of the load scale, else solved again (warm); the open loop comes from the
    /// inverse statics. Needs the model robot's backbone stiffness.
    Statics(Loads),
}

/// Where the controller's Jacobian comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JacobianSource {
    /// The model's, at the current angles, every cycle.
    Model,
    /// Estimated from the measured moves (Broyden), started from the model's.
    Broyden,
}

/// Settings of a [`TipController`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerOptions {
    /// The share of the error corrected per cycle, in (0, 1]. Default 0.5: stable with up to
    /// 2 cycles of latency (limit 0.62).
    pub gain: f64,
    /// Damping λ of the least-squares step (mm): steps stay bounded near singular poses.
    /// Default 0.1: the weakest direction of the tip (along the arc, about 0.26 mm/deg on the paper robot) must not be damped away.
    pub damping_mm: f64,
    /// The control period (s): with each servo's speed, the largest step per cycle. Default
    /// 0.02.
    pub period_s: f64,
    /// Integral action: the share of the sum of past errors added to each cycle's move, in
    /// [0, 0.5]. Default 0 (the resolved-rate step already integrates the error into the
    /// angles; a share removes the lag behind a target that keeps moving). Not summed while a
    /// range or a speed limits the step.
    pub integral_gain: f64,
    /// The model. Default constant curvature.
    pub model: ControllerModel,
    /// The Jacobian. Default the model's.
    pub jacobian: JacobianSource,
    /// Cycles the error may stay grown (more than `growth_mm` above the best so far) before the
    /// controller holds. Default 5.
    pub growth_cycles: u32,
    /// How far above the best error so far (mm) the error counts as grown. Default 1; a
    /// path whose end the robot reaches less well than its start needs more.
    pub growth_mm: f64,
    /// The load-aware model: its Jacobian is recomputed once the servos have moved this far
    /// (deg, the norm over all servos) from where it was last computed, and reused until
    /// then. Default 0.25.
    pub relinearize_deg: f64,
    /// Broyden: the servos must have moved this far (deg, the norm over all servos) since
    /// the last update before the next one, so that the tip's motion stands out of the
    /// sensor's noise and the servos' deadband. Default 1.
    pub broyden_min_step_deg: f64,
    /// How many cycles old each measurement is (0 to [`MAX_LATENCY_CYCLES`]): the error is
    /// taken from the measured tip moved by what the model says the commands since then do
    /// (a Smith predictor). Default 0.
    pub latency_cycles: usize,
}

/// The most cycles of latency a [`TipController`] compensates.
pub const MAX_LATENCY_CYCLES: usize = 8;

impl Default for ControllerOptions {
    fn default() -> Self {
        Self {
            gain: 0.5,
            damping_mm: 0.1,
            period_s: 0.02,
            integral_gain: 0.0,
            model: ControllerModel::ConstantCurvature,
            jacobian: JacobianSource::Model,
            growth_cycles: 5,
            growth_mm: 1.0,
            broyden_min_step_deg: 1.0,
            relinearize_deg: 0.25,
            latency_cycles: 0,
        }
    }
}

/// Why the controller holds the last command.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Hold {
    /// No measurement this cycle.
    SensorDropout,
    /// The error grew for [`ControllerOptions::growth_cycles`] cycles.
    ErrorGrowing,
    /// The servo ranges leave no room for a step toward the target.
    AtServoLimit,
    /// The run loop's reading was older than its timeout (a sensor that stopped answering).
    SensorTimeout,
    /// The run loop's reading was stamped after the robot's clock: a sensor on another clock,
    /// whose age cannot be told.
    SensorFromFuture,
}

impl Hold {
    /// `"sensor-dropout"`, `"error-growing"`, `"at-servo-limit"`, `"sensor-timeout"` or
    /// `"sensor-from-future"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Hold::SensorDropout => "sensor-dropout",
            Hold::ErrorGrowing => "error-growing",
            Hold::AtServoLimit => "at-servo-limit",
            Hold::SensorTimeout => "sensor-timeout",
            Hold::SensorFromFuture => "sensor-from-future",
        }
    }
}

/// One cycle's decision.
#[derive(Clone, Debug, PartialEq)]
// The angles live inline (no heap on a microcontroller); one command is made per cycle.
#[allow(clippy::large_enum_variant)]
pub enum Command {
    /// Send these servo angles (deg, robot order): inside every servo's range, no faster
    /// than its speed.
    Move(TendonValues),
    /// Keep the last command, for this reason.
    Hold(Hold),
}

/// The load-aware model's state between cycles.
#[derive(Clone, Debug)]
struct ModelStatics<const N: usize> {
    rod: Rod<N>,
    /// The angles and tendon displacements the rod was last linearized at, and that
    /// linearization.
    linearized: Option<(SVector<f64, MAX_TENDONS>, TendonValues, Linearization)>,
}

/// Runge–Kutta steps per segment of the load-aware model's statics in the controller.
/// Measured on the paper robot on the demo's spring under gravity, against 32 steps, over 20
/// servo-angle sets within ±15° of the control bench's: the tip within 0.41 µm, the Jacobian
/// within 2.9e-4 (relative; as close as 6 steps get, the finite differences' own error; test
/// `three_steps_keep_the_controllers_model_within_a_micrometre`). Measured once on strong bends
/// (the first segment at 0.6 to 3 rad, the same weight): 3 steps within 0.6 mm of 12, where 2
/// miss by 11 mm and classic Runge–Kutta at 4, the integrator here before, by 2.1 mm.
const STATICS_STEPS: usize = 3;

/// How the controller's load-aware Jacobian differences the rod: forward, one shot a column.
/// It only steers a loop that measures where the tip went, where the public
/// [`Rod::linearize`] is an answer and takes central differences: where every tendon is taut
/// (the tendons' compliance is ill-conditioned there) those were 4e-4 off on a case where
/// forward ones were 1 % off, but took a fresh cycle from 176 to 277 µs (control bench,
/// 2026-12-13), past its 200 µs target.
const CONTROL_DIFFERENCES: Differences = Differences::Forward;

/// The largest equilibrium error (a share of the load scale) of a predicted linearization
/// point before the controller solves the statics again.
const MAX_PREDICTED_RESIDUAL: f64 = 1e-3;

/// A resolved-rate tip controller on a model robot.
#[derive(Clone, Debug)]
pub struct TipController<const N: usize> {
    model: Robot<N>,
    /// The load-aware model: its rod, last equilibrium and Jacobian.
    rod: Option<ModelStatics<N>>,
    options: ControllerOptions,
    /// The Broyden estimate (columns past `n_tendons` zero).
    estimate: Option<SMatrix<f64, 3, MAX_TENDONS>>,
    /// Broyden's reference: the angles a tip was measured at, and that tip.
    last: Option<(SVector<f64, MAX_TENDONS>, Vector3<f64>)>,
    best_error_mm: f64,
    /// The integral action's sum of errors (mm·cycles).
    integral_mm: Vector3<f64>,
    growing: u32,
    /// The commanded angles of the last cycles, newest last (for the latency).
    history: heapless::Deque<SVector<f64, MAX_TENDONS>, { MAX_LATENCY_CYCLES + 1 }>,
}

/// Relative step of the model Jacobian's differences (deg).
const FD_STEP_DEG: f64 = 1e-4;

impl<const N: usize> TipController<N> {
    /// A controller on `model` (its tendon map, servo ranges and speeds). Options out of range
    /// are errors.
    pub fn new(model: Robot<N>, options: ControllerOptions) -> Result<Self, Error> {
        for (what, value, ok) in [
            (
                "gain (0 < gain <= 1)",
                options.gain,
                options.gain > 0.0 && options.gain <= 1.0,
            ),
            (
                "damping_mm (finite, >= 0)",
                options.damping_mm,
                options.damping_mm.is_finite() && options.damping_mm >= 0.0,
            ),
            (
                "period_s (1e-4 to 10 s)",
                options.period_s,
                (1e-4..=10.0).contains(&options.period_s),
            ),
            (
                "integral_gain (0 to 0.5)",
                options.integral_gain,
                (0.0..=0.5).contains(&options.integral_gain),
            ),
            (
                "growth_mm (finite, > 0)",
                options.growth_mm,
                options.growth_mm.is_finite() && options.growth_mm > 0.0,
            ),
            (
                "relinearize_deg (finite, >= 0)",
                options.relinearize_deg,
                options.relinearize_deg.is_finite() && options.relinearize_deg >= 0.0,
            ),
            (
                "broyden_min_step_deg (finite, >= 0)",
                options.broyden_min_step_deg,
                options.broyden_min_step_deg.is_finite() && options.broyden_min_step_deg >= 0.0,
            ),
            (
                "latency_cycles (0 to 8)",
                options.latency_cycles as f64,
                options.latency_cycles <= MAX_LATENCY_CYCLES,
            ),
        ] {
            if !ok {
                return Err(Error::PathInput {
                    what: "controller options",
                    reason: what,
                    value,
                });
            }
        }
        let rod = match options.model {
            ControllerModel::ConstantCurvature => None,
            ControllerModel::Statics(_) => Some(ModelStatics {
                rod: Rod::from_robot(&model)?,
                linearized: None,
            }),
        };
        Ok(Self {
            model,
            rod,
            options,
            estimate: None,
            last: None,
            best_error_mm: f64::INFINITY,
            integral_mm: Vector3::zeros(),
            growing: 0,
            history: heapless::Deque::new(),
        })
    }

    /// The load-aware model's linearization: the statics solved at `displacements_mm`
    /// (warm-started from `start`), and linearized there.
    fn solve_and_linearize(
        rod: &Rod<N>,
        displacements_mm: &[f64],
        loads: &Loads,
        start: Option<&StaticsResult>,
        o: &StaticsOptions,
    ) -> Result<Linearization, Error> {
        let at = rod.solve_displacements(displacements_mm, loads, start, o)?;
        if !at.converged() {
            return Err(Error::UnreachableTarget {
                residual_mm: f64::INFINITY,
            });
        }
        Ok(rod.linearize_by(&at, loads, o, CONTROL_DIFFERENCES))
    }

    /// The model robot.
    pub fn model(&self) -> &Robot<N> {
        &self.model
    }

    /// The settings.
    pub fn options(&self) -> &ControllerOptions {
        &self.options
    }

    /// Forgets the run so far (the commands, the error history) but keeps a Broyden
    /// estimate: what it learned about the robot still holds.
    pub fn reset(&mut self) {
        self.last = None;
        self.best_error_mm = f64::INFINITY;
        self.integral_mm = Vector3::zeros();
        self.growing = 0;
        self.history.clear();
    }

    /// Checks a command: one angle per servo, each inside its range.
    pub fn check_command(&self, angles_deg: &[f64]) -> Result<(), Error> {
        let n = self.model.n_tendons();
        if angles_deg.len() != n {
            return Err(Error::WrongLength {
                what: "servo angles",
                expected: n,
                found: angles_deg.len(),
            });
        }
        self.model.check_servo_angles(angles_deg)
    }

    /// The model's tip Jacobian in the servo angles at `angles_deg` (mm/deg): by forward
    /// differences of constant curvature, or the load-aware one at the statics' equilibrium
    /// there (which becomes the next call's warm start).
    pub fn model_jacobian(
        &mut self,
        angles_deg: &[f64],
    ) -> Result<SMatrix<f64, 3, MAX_TENDONS>, Error> {
        let n = self.model.n_tendons();
        let mut a = [0.0; MAX_TENDONS];
        a[..n].copy_from_slice(angles_deg);
        if let (ControllerModel::Statics(loads), Some(statics)) =
            (self.options.model, self.rod.as_mut())
        {
            let mut now = SVector::<f64, MAX_TENDONS>::zeros();
            now.as_mut_slice()[..n].copy_from_slice(angles_deg);
            let d = self
                .model
                .tendon_displacements_from_servo_angles(angles_deg)?;
            let o = StaticsOptions {
                steps_per_segment: STATICS_STEPS,
                ..StaticsOptions::default()
            };
            let rod = &statics.rod;
            let lin = match &statics.linearized {
                Some((at, _, last)) if (now - at).norm() <= self.options.relinearize_deg => {
                    last.clone()
                }
                // Moved on from the last point by the tendons' linear response, unless its
                // equilibrium error has grown: then solved again.
                Some((_, commanded, last)) => {
                    let change: TendonValues =
                        d.iter().zip(commanded).map(|(a, b)| a - b).collect();
                    let next = rod.relinearize_by(last, &change, &loads, &o, CONTROL_DIFFERENCES);
                    if next.residual <= MAX_PREDICTED_RESIDUAL {
                        next
                    } else {
                        Self::solve_and_linearize(rod, &d, &loads, Some(&last.point), &o)?
                    }
                }
                None => Self::solve_and_linearize(rod, &d, &loads, None, &o)?,
            };
            let mut j = lin.jacobian;
            // Each displacement moves with its own servo only: direction·R·π/180 mm/deg.
            for (c, t) in self.model.tendons().enumerate() {
                let a = &t.actuator;
                let slope =
                    a.direction.sign() * a.pulley_radius_mm * (core::f64::consts::PI / 180.0);
                for r in 0..3 {
                    j[(r, c)] *= slope;
                }
            }
            let reused = matches!(&statics.linearized, Some((at, _, _)) if (now - at).norm() <= self.options.relinearize_deg);
            if !reused {
                statics.linearized = Some((now, d, lin));
            }
            return Ok(j);
        }
        let tip = |a: &[f64]| -> Result<Vector3<f64>, Error> {
            Ok(self
                .model
                .tip_position(&self.model.config_from_servo_angles(a)?.config))
        };
        let at = tip(angles_deg)?;
        let mut j = SMatrix::<f64, 3, MAX_TENDONS>::zeros();
        for c in 0..n {
            let actuator = &self.model.tendons().nth(c).expect("c < n").actuator;
            // Step inward from the range's edge.
            let h = if a[c] + FD_STEP_DEG <= actuator.max_deg {
                FD_STEP_DEG
            } else {
                -FD_STEP_DEG
            };
            a[c] += h;
            j.set_column(c, &((tip(&a[..n])? - at) / h));
            a[c] -= h;
        }
        Ok(j)
    }

    /// Tracking's model correction of a planned move: the change of servo angles (deg) that,
    /// added to `planned_move_deg` (the plan's change from one path point to the next), makes
    /// the controller's Jacobian (the Broyden estimate when there is one, else the model's at
    /// `angles_deg`) predict the path's move `path_move_mm`, by damped least squares. With the
    /// model's own Jacobian and a plan from the same model it is about zero; with an estimate
    /// learned on the robot it removes what the model's plan would miss.
    pub fn plan_correction_deg(
        &mut self,
        angles_deg: &[f64],
        planned_move_deg: &[f64],
        path_move_mm: &Vector3<f64>,
    ) -> Result<TendonValues, Error> {
        let n = self.model.n_tendons();
        self.check_command(angles_deg)?;
        if planned_move_deg.len() != n {
            return Err(Error::WrongLength {
                what: "planned move",
                expected: n,
                found: planned_move_deg.len(),
            });
        }
        let j = match (self.options.jacobian, self.estimate) {
            (JacobianSource::Broyden, Some(j)) => j,
            _ => self.model_jacobian(angles_deg)?,
        };
        let mut planned = SVector::<f64, MAX_TENDONS>::zeros();
        planned.as_mut_slice()[..n].copy_from_slice(planned_move_deg);
        let miss = path_move_mm - j * planned;
        let lambda = self.options.damping_mm * self.options.damping_mm;
        let y = (j * j.transpose() + Matrix3::identity() * lambda)
            .cholesky()
            .map_or_else(Vector3::zeros, |c| c.solve(&miss));
        let change = j.transpose() * y;
        Ok(change.as_slice()[..n].iter().copied().collect())
    }

    /// One control cycle: the next command toward `target_mm` from the tip `measured_mm`
    /// (None when the sensor gave nothing) with `angles_deg` commanded now (robot order, each
    /// inside its range).
    ///
    /// # Examples
    /// ```
    /// use contikin::{Command, ControllerOptions, Hold, Robot, TipController};
    /// use nalgebra::Vector3;
    /// let robot = Robot::paper();
    /// let mut c = TipController::new(robot.clone(), ControllerOptions::default())?;
    /// let mut angles = vec![100.0, 85.0, 80.0, 95.0, 75.0, 110.0];
    /// let tip = |a: &[f64]| robot.tip_position(&robot.config_from_servo_angles(a).unwrap().config);
    /// let target = tip(&angles) + Vector3::new(2.0, -1.0, 0.5);
    /// for _ in 0..20 {
    ///     match c.step(&target, Some(&tip(&angles)), &angles)? {
    ///         Command::Move(next) => angles = next.to_vec(),
    ///         Command::Hold(why) => panic!("{why:?}"),
    ///     }
    /// }
    /// assert!((tip(&angles) - target).norm() < 1e-3);
    /// // No measurement: hold.
    /// assert_eq!(c.step(&target, None, &angles)?, Command::Hold(Hold::SensorDropout));
    /// # Ok::<(), contikin::Error>(())
    /// ```
    pub fn step(
        &mut self,
        target_mm: &Vector3<f64>,
        measured_mm: Option<&Vector3<f64>>,
        angles_deg: &[f64],
    ) -> Result<Command, Error> {
        let n = self.model.n_tendons();
        self.check_command(angles_deg)?;
        let Some(measured) = measured_mm else {
            return Ok(Command::Hold(Hold::SensorDropout));
        };
        if let Some(index) = target_mm
            .iter()
            .chain(measured.iter())
            .position(|v| !v.is_finite())
        {
            return Err(Error::NonFiniteInput {
                what: "target and measured tip",
                index,
            });
        }
        let mut now = SVector::<f64, MAX_TENDONS>::zeros();
        now.as_mut_slice()[..n].copy_from_slice(angles_deg);
        if self.history.is_full() {
            self.history.pop_front();
        }
        let _ = self.history.push_back(now);
        // The angles the measurement was taken at: `latency_cycles` commands ago.
        let lag = self.options.latency_cycles.min(self.history.len() - 1);
        let measured_at = *self
            .history
            .iter()
            .rev()
            .nth(lag)
            .expect("lag < history length");
        let mut error = target_mm - measured;
        let size = error.norm();
        if size > self.best_error_mm + self.options.growth_mm {
            self.growing += 1;
            if self.growing >= self.options.growth_cycles {
                return Ok(Command::Hold(Hold::ErrorGrowing));
            }
        } else {
            self.growing = 0;
        }
        self.best_error_mm = self.best_error_mm.min(size);
        let j = match self.options.jacobian {
            JacobianSource::Model => self.model_jacobian(angles_deg)?,
            JacobianSource::Broyden => {
                let mut j = match self.estimate {
                    Some(j) => j,
                    None => self.model_jacobian(angles_deg)?,
                };
                // The secant from the reference pair, once the servos have moved far enough
                // from it that the tip's motion stands out of the sensor noise (and a
                // servo's deadband); the reference moves on with each update.
                match self.last {
                    Some((before, tip_before)) => {
                        let da = measured_at - before;
                        let norm = da.norm_squared();
                        let min = self.options.broyden_min_step_deg;
                        if norm >= min * min && norm > 0.0 {
                            j += (measured - tip_before - j * da) * (da.transpose() / norm);
                            self.last = Some((measured_at, *measured));
                        }
                    }
                    None => self.last = Some((measured_at, *measured)),
                }
                self.estimate = Some(j);
                j
            }
        };
        // What the commands since the measurement do, by the Jacobian: the error now.
        error -= j * (now - measured_at);
        // Damped least squares over the servos that can move: one at its range's edge and
        // pushed past it is held there and the step solved again without it.
        let lambda = self.options.damping_mm * self.options.damping_mm;
        // The move asked of the tip this cycle: a share of the error, plus the integral
        // action's share of the errors so far (with this one).
        let integral = self.integral_mm + error;
        let wanted = error * self.options.gain + integral * self.options.integral_gain;
        let mut free = j;
        let mut step = SVector::<f64, MAX_TENDONS>::zeros();
        let mut limited = false;
        for _ in 0..=n {
            let gram = free * free.transpose();
            let Some(y) = (gram + Matrix3::identity() * lambda)
                .cholesky()
                .map(|c| c.solve(&wanted))
            else {
                return Ok(Command::Hold(Hold::AtServoLimit));
            };
            step = free.transpose() * y;
            let mut pinned = false;
            for (i, t) in self.model.tendons().enumerate() {
                let a = &t.actuator;
                let to = now[i] + step[i];
                if (to > a.max_deg || to < a.min_deg) && free.column(i).amax() > 0.0 {
                    free.column_mut(i).fill(0.0);
                    pinned = true;
                }
            }
            if !pinned {
                break;
            }
            limited = true;
        }
        // No servo faster than its speed: the whole step shrunk alike, keeping its direction.
        let mut share: f64 = 1.0;
        for (i, t) in self.model.tendons().enumerate() {
            let most = t.actuator.speed_deg_per_s * self.options.period_s;
            if step[i].abs() > most {
                share = share.min(most / step[i].abs());
            }
        }
        step *= share;
        // No winding up while a range or a speed limits the step.
        if !limited && share == 1.0 {
            self.integral_mm = integral;
        }
        if step.amax() == 0.0 && size > 0.0 {
            return Ok(Command::Hold(Hold::AtServoLimit));
        }
        let next: TendonValues = (0..n)
            .map(|i| {
                let a = &self.model.tendons().nth(i).expect("i < n").actuator;
                (now[i] + step[i]).clamp(a.min_deg, a.max_deg)
            })
            .collect();
        self.model.check_servo_angles(&next)?;
        Ok(Command::Move(next))
    }
}
