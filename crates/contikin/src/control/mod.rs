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

use crate::{Error, MAX_TENDONS, Model, Robot, TendonValues, TensionGuard, TipModel};

#[cfg(feature = "std")]
mod run;
#[cfg(feature = "std")]
pub use run::{ControlledRobot, Cycle, CycleState, Failure, Run, RunOptions, Stop, TipReading};

/// The model the controller steps with, by name: the old name of [`Model`](crate::Model).
#[deprecated(note = "renamed Model: one model choice for calibration and control")]
pub type ControllerModel = crate::Model;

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
pub struct ControllerOptions<M = Model> {
    /// The share of the error corrected per cycle, in [1e-6, 1]. Default 0.5: stable with up to
    /// 2 cycles of latency (limit 0.62).
    pub gain: f64,
    /// Damping λ of the least-squares step (mm, 0 to 1e6): steps stay bounded near singular
    /// poses.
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
    /// The model the controller steps with: its Jacobian, and the open-loop commands reach
    /// and track start from (any [`TipModel`]). Default constant curvature.
    pub model: M,
    /// The Jacobian. Default the model's.
    pub jacobian: JacobianSource,
    /// Cycles the error may stay grown (more than `growth_mm` above the best so far) before the
    /// controller holds. Default 5.
    pub growth_cycles: u32,
    /// How far above the best error so far (mm, 1e-6 to 1e6) the error counts as grown.
    /// Default 1; a
    /// path whose end the robot reaches less well than its start needs more.
    pub growth_mm: f64,
    /// A model whose Jacobian is costly (the load-aware one) recomputes it once the servos
    /// have moved this far (deg, the norm over all servos, 0 to 360) from where it was last
    /// computed, and reuses it until then. Default 0.25.
    pub relinearize_deg: f64,
    /// Broyden: the servos must have moved this far (deg, the norm over all servos, 0 to 360) since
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

impl<M> ControllerOptions<M> {
    /// The default settings with another tip model.
    pub fn for_model(model: M) -> Self {
        let d = ControllerOptions::<Model>::default();
        ControllerOptions {
            gain: d.gain,
            damping_mm: d.damping_mm,
            period_s: d.period_s,
            integral_gain: d.integral_gain,
            model,
            jacobian: d.jacobian,
            growth_cycles: d.growth_cycles,
            growth_mm: d.growth_mm,
            broyden_min_step_deg: d.broyden_min_step_deg,
            relinearize_deg: d.relinearize_deg,
            latency_cycles: d.latency_cycles,
        }
    }
}

impl Default for ControllerOptions {
    fn default() -> Self {
        Self {
            gain: 0.5,
            damping_mm: 0.1,
            period_s: 0.02,
            integral_gain: 0.0,
            model: Model::ConstantCurvature,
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
    /// The next command would pull `tendon` (robot order) above its rated load
    /// ([`Tendon::max_tension_n`](crate::Tendon::max_tension_n)), by the statics under the
    /// model's loads: it is not sent.
    OverTension {
        /// The tendon.
        tendon: usize,
    },
}

impl Hold {
    /// `"sensor-dropout"`, `"error-growing"`, `"at-servo-limit"`, `"sensor-timeout"`,
    /// `"sensor-from-future"` or `"over-tension"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Hold::SensorDropout => "sensor-dropout",
            Hold::ErrorGrowing => "error-growing",
            Hold::AtServoLimit => "at-servo-limit",
            Hold::SensorTimeout => "sensor-timeout",
            Hold::SensorFromFuture => "sensor-from-future",
            Hold::OverTension { .. } => "over-tension",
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

/// A resolved-rate tip controller on a model robot, stepping with a [`TipModel`] (by default
/// the named [`Model`]s).
#[derive(Clone, Debug)]
pub struct TipController<const N: usize, M: TipModel<N> = Model> {
    model: Robot<N>,
    /// The tip model's state between cycles (the load-aware model's last linearization).
    warm: M::Warm,
    options: ControllerOptions<M>,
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
    /// The tendons' rated loads under the model's loads, when the robot has any.
    tension_guard: Option<TensionGuard<N>>,
}

impl<const N: usize, M: TipModel<N>> TipController<N, M> {
    /// A controller on `model` (its tendon map, servo ranges and speeds) with the tip model
    /// of `options.model`. Options out of range, and a robot the tip model cannot use (no
    /// backbone for the statics), are errors.
    pub fn new(model: Robot<N>, options: ControllerOptions<M>) -> Result<Self, Error> {
        // Ranges that mean something: a gain above 0 (1e-6 at least), damping and growth
        // below a kilometre, angles below a turn.
        Error::check_options(&[
            ("gain", options.gain, 1e-6, 1.0),
            ("damping_mm", options.damping_mm, 0.0, 1e6),
            ("period_s", options.period_s, 1e-4, 10.0),
            ("integral_gain", options.integral_gain, 0.0, 0.5),
            ("growth_mm", options.growth_mm, 1e-6, 1e6),
            ("relinearize_deg", options.relinearize_deg, 0.0, 360.0),
            (
                "broyden_min_step_deg",
                options.broyden_min_step_deg,
                0.0,
                360.0,
            ),
            (
                "latency_cycles",
                options.latency_cycles as f64,
                0.0,
                MAX_LATENCY_CYCLES as f64,
            ),
        ])?;
        options.model.check(&model)?;
        let tension_guard = TensionGuard::new(&model, options.model.loads())?;
        Ok(Self {
            tension_guard,
            model,
            warm: M::Warm::default(),
            options,
            estimate: None,
            last: None,
            best_error_mm: f64::INFINITY,
            integral_mm: Vector3::zeros(),
            growing: 0,
            history: heapless::Deque::new(),
        })
    }

    /// The model robot.
    pub fn model(&self) -> &Robot<N> {
        &self.model
    }

    /// The settings.
    pub fn options(&self) -> &ControllerOptions<M> {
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

    /// Checks a command against the tendons' rated loads (when the robot has any), by the
    /// statics under the model's loads: `Some(Hold::OverTension)` for a command that must not
    /// be sent. A command whose tensions the statics cannot find is an error (not known to
    /// be safe).
    pub fn check_tensions(&mut self, angles_deg: &[f64]) -> Result<Option<Hold>, Error> {
        let Some(guard) = self.tension_guard.as_mut() else {
            return Ok(None);
        };
        match guard.check(angles_deg) {
            Ok(_) => Ok(None),
            Err(Error::OverTension { tendon, .. }) => Ok(Some(Hold::OverTension { tendon })),
            Err(e) => Err(e),
        }
    }

    /// The tip model's Jacobian in the servo angles at `angles_deg` (mm/deg): for constant
    /// curvature by forward differences, for the load-aware model at the statics'
    /// equilibrium there (kept for the next call: [`TipModel::jacobian_mm_per_deg`]).
    pub fn model_jacobian(
        &mut self,
        angles_deg: &[f64],
    ) -> Result<SMatrix<f64, 3, MAX_TENDONS>, Error> {
        self.options.model.jacobian_mm_per_deg(
            &self.model,
            angles_deg,
            self.options.relinearize_deg,
            &mut self.warm,
        )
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
        if let Some(hold) = self.check_tensions(&next)? {
            return Ok(Command::Hold(hold));
        }
        Ok(Command::Move(next))
    }
}
