//! The control loop: reach a point or track a path on a robot that takes servo commands and
//! answers with tip readings, one cycle per control period, with a log of every cycle.
//!
//! A cycle: wait one period with the last command in force, read the tip, log the error, stop
//! if the target is reached (reach) or the path is done (track), else ask the
//! [`TipController`] for the next command and send it. A reading that is missing or older
//! than the timeout, or any hold of the controller, ends the run with the last command in
//! force (a safe stop): no command is sent after it.

use std::string::{String, ToString};
use std::vec::Vec;

use nalgebra::Vector3;

use super::{Command, Hold, TipController};
use crate::{Error, OutOfReach, TendonValues, TipModel};

/// A tip position measured at a time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TipReading {
    /// When the tip was where it was measured, on the robot's clock (s).
    pub time_s: f64,
    /// The measured tip (mm, base frame).
    pub tip_mm: Vector3<f64>,
}

/// A robot the loop drives: servo commands out, tip readings in.
pub trait ControlledRobot {
    /// What goes wrong on the way (a board that does not answer, a failed simulation).
    type Error: core::fmt::Display;
    /// Sends servo angles (deg, robot order); the loop has checked them against the model's
    /// servo ranges.
    fn command(&mut self, angles_deg: &[f64]) -> Result<(), Self::Error>;
    /// Lets `period_s` pass: hardware waits, a simulation advances its clock.
    fn wait(&mut self, period_s: f64) -> Result<(), Self::Error>;
    /// The newest tip reading, or None when the sensor has nothing.
    fn measure(&mut self) -> Result<Option<TipReading>, Self::Error>;
    /// The robot's clock (s).
    fn now_s(&self) -> f64;
    /// True while the servos are still on their way to the last command. Default: never.
    fn moving(&mut self) -> Result<bool, Self::Error> {
        Ok(false)
    }
}

/// Settings of a run.
///
/// What "reached" guarantees: after a reading within `tolerance_mm`, the command is held and
/// `confirm_readings` consecutive readings are taken, each of the tip after the servos
/// arrived at that command (its timestamp after the command was sent plus the servos' travel
/// at their rated speed: a late reading of the tip before the move never counts); their mean
/// must be within `tolerance_mm` less a noise margin of 2.8·σ/√n (σ =
/// `sensor_noise_mm`, n = `confirm_readings`; 2.8σ is the 95 % point of the error of 3-D
/// Gaussian noise). With the sensor's σ given, the true tip is then within the tolerance with
/// about 95 % confidence, on a robot that has come to rest.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunOptions {
    /// Reach: done when the tip is confirmed within this (mm). Default 0.5.
    pub tolerance_mm: f64,
    /// Reach: readings that confirm a target reached (1 to 100). Default 3.
    pub confirm_readings: usize,
    /// The sensor's noise σ per axis (mm, ≥ 0): the confirmation's margin. Default 0.
    pub sensor_noise_mm: f64,
    /// Track: a path is tracked when the reading at every point is within this of the point
    /// (mm); else the run ends [`Stop::OffPath`]. Default 5.
    pub track_tolerance_mm: f64,
    /// Reach: the most feedback cycles. Default 30.
    pub cycles: usize,
    /// A reading older than this (s) counts as none. Default: the controller's latency plus
    /// 1.5 periods.
    pub sensor_timeout_s: Option<f64>,
    /// How long the loop waits for the servos to arrive at the start command (s) before it
    /// starts anyway. Default 2.
    pub settle_timeout_s: f64,
    /// False: play the start (reach) or the planned commands (track) without feedback, to see
    /// what open loop does. Default true.
    pub feedback: bool,
    /// Reach, on a robot that goes on moving after its servos stop (it overshoots and rings):
    /// after the start command and after each correction, wait (a period at a time, up to
    /// `settle_timeout_s`, the periods not logged) until `confirm_readings` successive
    /// readings differ by at most this (mm): each correction then sees the tip at rest, as on
    /// a robot that settles at once. Above the sensor's noise (successive readings of a
    /// still tip differ by about 2.5·σ). None (default): the servos' arrival is the robot's.
    pub rest_mm: Option<f64>,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            tolerance_mm: 0.5,
            confirm_readings: 3,
            sensor_noise_mm: 0.0,
            track_tolerance_mm: 5.0,
            cycles: 30,
            sensor_timeout_s: None,
            settle_timeout_s: 2.0,
            feedback: true,
            rest_mm: None,
        }
    }
}

/// What happened in one cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CycleState {
    /// A new command was sent.
    Moved,
    /// The measured error was within the tolerance: nothing was sent (reach ends here; track
    /// goes on to the path).
    Reached,
    /// A reading within the tolerance, or one of the readings after it: the command is held
    /// while the readings confirm it (or a reading of the tip from before the servos arrived).
    Confirming,
    /// Nothing was sent: the run is done (path ended, cycles used up).
    Done,
    /// Nothing was sent, for this reason; the run stops.
    Held(Hold),
}

impl CycleState {
    /// `"moved"`, `"reached"`, `"done"` or the hold's name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Moved => "moved",
            Self::Reached => "reached",
            Self::Confirming => "confirming",
            Self::Done => "done",
            Self::Held(h) => h.as_str(),
        }
    }
}

/// One cycle of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct Cycle {
    /// The robot's clock when the tip was read (s).
    pub time_s: f64,
    /// Track: the path point of this cycle; None while approaching the first (and for
    /// reach).
    pub point: Option<usize>,
    /// The target of this cycle (mm).
    pub target_mm: Vector3<f64>,
    /// The tip read (mm), None when there was no (fresh) reading.
    pub measured_mm: Option<Vector3<f64>>,
    /// ‖target − measured‖ (mm), None without a reading.
    pub error_mm: Option<f64>,
    /// The command in force during the period before the reading (deg, robot order).
    pub commanded_deg: TendonValues,
    /// What the cycle did.
    pub state: CycleState,
}

/// How a run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Stop {
    /// Reach: the measured error came within the tolerance.
    Reached,
    /// Reach: the cycles ran out first.
    CyclesUsedUp,
    /// Track: every point was visited, each within the track tolerance.
    Tracked,
    /// Track: every point was visited, but the reading at `point` was `error_mm` from it, the
    /// worst of the path and beyond the track tolerance.
    OffPath {
        /// The path point.
        point: usize,
        /// Its measured error (mm).
        error_mm: f64,
    },
    /// The controller or the loop held (a safe stop), for this reason.
    Held(Hold),
    /// The open-loop start has no answer within the servo ranges: point `index` of the path
    /// (0 for reach) is `residual_mm` from the tip of the model's best answer, or the model
    /// reaches it only with a servo past its range (`servo_out_of_range`). Nothing was sent.
    OutsideWorkspace {
        /// The point (0 for reach).
        index: usize,
        /// The model's best miss (mm): about 0 when only a servo range is in the way.
        residual_mm: f64,
        /// The first servo angle past its range ([`Error::ServoOutOfRange`]) that the model's
        /// answer needs, when that is what is in the way.
        servo_out_of_range: Option<Error>,
    },
    /// The robot (board, sensor, simulation) or the model failed.
    Failed(Failure),
    /// The progress callback asked to stop.
    Interrupted,
}

impl Stop {
    /// A short name: `"reached"`, `"cycles-used-up"`, `"tracked"`, `"off-path"`, a hold's
    /// name, `"outside-workspace"`, `"failed"` or `"interrupted"`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Reached => "reached",
            Self::CyclesUsedUp => "cycles-used-up",
            Self::Tracked => "tracked",
            Self::OffPath { .. } => "off-path",
            Self::Held(h) => h.as_str(),
            Self::OutsideWorkspace { .. } => "outside-workspace",
            Self::Failed(_) => "failed",
            Self::Interrupted => "interrupted",
        }
    }
}

/// What failed in a run: the robot, with its error's message (its type is the robot's own),
/// or the controller's model, with the core's error.
#[derive(Clone, Debug, PartialEq)]
pub enum Failure {
    /// The robot (board, sensor, simulation) failed: its message.
    Robot(String),
    /// The controller's model failed (e.g. a statics solve with no answer).
    Model(Error),
}

impl Failure {
    /// The robot's error, by its message.
    fn robot(e: impl core::fmt::Display) -> Self {
        Self::Robot(e.to_string())
    }
}

impl core::fmt::Display for Failure {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Robot(message) => write!(f, "the robot failed: {message}"),
            Self::Model(e) => write!(f, "the controller's model failed: {e}"),
        }
    }
}

/// A finished run: every cycle, and why it ended.
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    /// The cycles, in order.
    pub cycles: Vec<Cycle>,
    /// Why the run ended.
    pub stop: Stop,
    /// The first command sent (deg): the open-loop answer for reach, the first planned
    /// command for track. Empty when nothing was sent.
    pub start_deg: TendonValues,
}

impl Run {
    /// A run that sent nothing, stopped before the first command by `stop`.
    fn refused(stop: Stop) -> Self {
        Self {
            cycles: Vec::new(),
            stop,
            start_deg: TendonValues::new(),
        }
    }

    /// A run that sent nothing: the model has no answer for a point (out of its reach, or
    /// the model failed there).
    fn unplanned(o: OutOfReach) -> Self {
        let stop = match o.cause {
            Some(e) if !o.past_servo_range => Stop::Failed(Failure::Model(e)),
            servo => Stop::OutsideWorkspace {
                index: o.index,
                residual_mm: o.residual_mm,
                servo_out_of_range: servo,
            },
        };
        Self {
            cycles: Vec::new(),
            stop,
            start_deg: TendonValues::new(),
        }
    }

    /// True when the run did what it was for: reached the target, or tracked the whole path.
    pub fn converged(&self) -> bool {
        matches!(self.stop, Stop::Reached | Stop::Tracked)
    }

    /// The measured error of the first cycle (mm): for reach, how far the open-loop command
    /// alone left the tip.
    pub fn first_error_mm(&self) -> Option<f64> {
        self.cycles.first().and_then(|c| c.error_mm)
    }

    /// The measured error of the last cycle with a reading (mm).
    pub fn final_error_mm(&self) -> Option<f64> {
        self.cycles.iter().rev().find_map(|c| c.error_mm)
    }

    /// The root mean square of the measured errors (mm) over the cycles with a reading: on
    /// the path's points for track, over every cycle for reach.
    pub fn rms_error_mm(&self) -> Option<f64> {
        let on_path = self.cycles.iter().any(|c| c.point.is_some());
        let e: Vec<f64> = self
            .cycles
            .iter()
            .filter(|c| !on_path || c.point.is_some())
            .filter_map(|c| c.error_mm)
            .collect();
        (!e.is_empty()).then(|| (e.iter().map(|v| v * v).sum::<f64>() / e.len() as f64).sqrt())
    }

    /// Writes the log as CSV: `cycle,point,time_s,target_x_mm,…,measured_z_mm,error_mm,servo1_deg,…,
    /// state`, one row per cycle; a missing reading leaves its cells empty.
    pub fn write_csv(&self, out: &mut impl std::io::Write) -> std::io::Result<()> {
        let n = self.cycles.first().map_or(0, |c| c.commanded_deg.len());
        let mut header = String::from(
            "cycle,point,time_s,target_x_mm,target_y_mm,target_z_mm,measured_x_mm,measured_y_mm,measured_z_mm,error_mm",
        );
        for i in 0..n {
            header.push_str(&std::format!(",servo{}_deg", i + 1));
        }
        writeln!(out, "{header},state")?;
        for (k, c) in self.cycles.iter().enumerate() {
            let t = c.target_mm;
            let point = c.point.map(|p| p.to_string()).unwrap_or_default();
            let mut row = std::format!("{k},{point},{},{},{},{}", c.time_s, t.x, t.y, t.z);
            match c.measured_mm {
                Some(m) => row.push_str(&std::format!(",{},{},{}", m.x, m.y, m.z)),
                None => row.push_str(",,,"),
            }
            match c.error_mm {
                Some(e) => row.push_str(&std::format!(",{e}")),
                None => row.push(','),
            }
            for a in &c.commanded_deg {
                row.push_str(&std::format!(",{a}"));
            }
            writeln!(out, "{row},{}", c.state.as_str())?;
        }
        Ok(())
    }
}

/// How feedback toward one target ended.
enum Approach {
    Reached,
    UsedUp,
    Stopped(Stop),
}

/// The loop's state between cycles.
struct Loop<'a, R: ControlledRobot, F: FnMut(&Cycle) -> bool> {
    robot: &'a mut R,
    period_s: f64,
    timeout_s: f64,
    latency_cycles: usize,
    cycles: Vec<Cycle>,
    progress: F,
    /// Each servo's rated speed (deg/s).
    speeds_deg_per_s: Vec<f64>,
    /// The command in force (deg), and when the servos are due at it on the robot's clock
    /// (s): a reading of the tip before then is of the move, not of the command.
    sent: Option<(Vec<f64>, f64)>,
    /// Waiting for rest after a command ([`RunOptions::rest_mm`]): the largest change between
    /// successive readings (mm), how many readings, for at most how long (s).
    rest: Option<(f64, usize, f64)>,
}

impl<R: ControlledRobot, F: FnMut(&Cycle) -> bool> Loop<'_, R, F> {
    /// Sends the first command and waits (a period at a time) until the servos arrive or
    /// `settle_s` passes, then the latency's periods, so that the first reading is of the
    /// settled robot.
    fn start(&mut self, angles: &[f64], settle_s: f64) -> Result<(), R::Error> {
        self.send(angles)?;
        let until = self.robot.now_s() + settle_s;
        self.robot.wait(self.period_s)?;
        while self.robot.moving()? && self.robot.now_s() < until {
            self.robot.wait(self.period_s)?;
        }
        self.rest()?;
        // Arrived (or as settled as the timeout lets it be): readings from now on count.
        let now = self.robot.now_s();
        if let Some(sent) = self.sent.as_mut() {
            sent.1 = now;
        }
        for _ in 0..self.latency_cycles {
            self.robot.wait(self.period_s)?;
        }
        Ok(())
    }

    /// With [`RunOptions::rest_mm`], waits a period at a time until successive readings agree
    /// within it (or the settle timeout passes), then one period more; the tip is at the
    /// command in force from then.
    fn rest(&mut self) -> Result<(), R::Error> {
        let Some((rest_mm, needed, timeout_s)) = self.rest else {
            return Ok(());
        };
        let until = self.robot.now_s() + timeout_s;
        let (mut last, mut agreeing) = (None::<Vector3<f64>>, 1);
        while agreeing < needed && self.robot.now_s() < until {
            self.robot.wait(self.period_s)?;
            let Some(reading) = self.robot.measure()? else {
                continue;
            };
            if !reading.tip_mm.iter().all(|v| v.is_finite()) {
                continue;
            }
            agreeing = match last {
                Some(before) if (reading.tip_mm - before).norm() <= rest_mm => agreeing + 1,
                _ => 1,
            };
            last = Some(reading.tip_mm);
        }
        let now = self.robot.now_s();
        if let Some(sent) = self.sent.as_mut() {
            sent.1 = sent.1.max(now);
        }
        // One period more: the reading the loop takes next is of the tip at rest.
        self.robot.wait(self.period_s)
    }

    /// Sends a command and notes when the servos are due at it: the largest change over its
    /// servo's rated speed after now (a servo without a finite speed counts as instant).
    fn send(&mut self, angles: &[f64]) -> Result<(), R::Error> {
        self.robot.command(angles)?;
        let travel_s = match &self.sent {
            Some((last, _)) => last
                .iter()
                .zip(angles)
                .zip(&self.speeds_deg_per_s)
                .map(|((a, b), v)| {
                    if *v > 0.0 && v.is_finite() {
                        (a - b).abs() / v
                    } else {
                        0.0
                    }
                })
                .fold(0.0, f64::max),
            // The first command: its arrival is set once `start` has waited for the servos.
            None => 0.0,
        };
        self.sent = Some((angles.to_vec(), self.robot.now_s() + travel_s));
        Ok(())
    }

    /// When the servos are due at the command in force (s, the robot's clock).
    fn arrival_s(&self) -> f64 {
        self.sent.as_ref().map_or(f64::NEG_INFINITY, |s| s.1)
    }

    /// The reading of this cycle, None when there is none, or it is older than the timeout
    /// (then `Some(SensorTimeout)`), or stamped after the robot's clock now (then
    /// `Some(SensorFromFuture)`: a sensor on another clock, never taken as fresh).
    fn read(&mut self) -> Result<(Option<TipReading>, Option<Hold>), R::Error> {
        let reading = self.robot.measure()?;
        let now = self.robot.now_s();
        Ok(match reading {
            Some(r) if r.tip_mm.iter().all(|v| v.is_finite()) && r.time_s.is_finite() => {
                if r.time_s > now + FUTURE_SLACK_S {
                    (None, Some(Hold::SensorFromFuture))
                } else if now - r.time_s > self.timeout_s {
                    (None, Some(Hold::SensorTimeout))
                } else {
                    (Some(r), None)
                }
            }
            _ => (None, None),
        })
    }

    /// Logs a cycle; false when the progress callback asks to stop.
    fn log(&mut self, cycle: Cycle) -> bool {
        let go_on = (self.progress)(&cycle);
        self.cycles.push(cycle);
        go_on
    }
}

/// How far after the robot's clock a reading may be stamped (s): clocks that round.
const FUTURE_SLACK_S: f64 = 1e-6;

/// The 95 % point of the error norm of 3-D Gaussian noise of σ per axis, in σ (the Maxwell
/// distribution's).
const MAXWELL_95: f64 = 2.796;

/// A reading within the tolerance but of the tip before the servos arrived is waited out for
/// at most this many times the confirmation's (or the latency's) periods; then the controller
/// steps again (servos slower than their rated speed never hold the loop for ever).
const ARRIVAL_WAIT_FACTOR: usize = 4;

/// The most readings a reach confirms a target with.
pub const MAX_CONFIRM_READINGS: usize = 100;

fn check_target(what: &'static str, p: &Vector3<f64>) -> Result<(), Error> {
    match p.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(Error::NonFiniteInput { what, index }),
        None => Ok(()),
    }
}

/// The confirmation's noise margin (mm): 2.8·σ/√n.
fn noise_margin_mm(options: &RunOptions) -> f64 {
    MAXWELL_95 * options.sensor_noise_mm / (options.confirm_readings.max(1) as f64).sqrt()
}

impl<const N: usize, M: TipModel<N>> TipController<N, M> {
    fn begin<'a, R: ControlledRobot, F: FnMut(&Cycle) -> bool>(
        &mut self,
        robot: &'a mut R,
        options: &RunOptions,
        progress: F,
    ) -> Result<Loop<'a, R, F>, Error> {
        let (latency_cycles, period_s) = (self.options().latency_cycles, self.options().period_s);
        let timeout_s = options
            .sensor_timeout_s
            .unwrap_or((latency_cycles as f64 + 1.5) * period_s);
        Error::check_options(&[
            ("tolerance_mm", options.tolerance_mm, 0.0, 1e6),
            ("sensor_timeout_s", timeout_s, 1e-6, 3600.0),
            ("settle_timeout_s", options.settle_timeout_s, 0.0, 3600.0),
            (
                "confirm_readings",
                options.confirm_readings as f64,
                1.0,
                MAX_CONFIRM_READINGS as f64,
            ),
            ("sensor_noise_mm", options.sensor_noise_mm, 0.0, 1e3),
            ("track_tolerance_mm", options.track_tolerance_mm, 0.0, 1e6),
            ("rest_mm", options.rest_mm.unwrap_or(1.0), 1e-9, 1e3),
        ])?;
        // A tolerance the noise margin eats up could never be confirmed.
        let margin = noise_margin_mm(options);
        if options.tolerance_mm <= margin && margin > 0.0 {
            return Err(Error::BadOption {
                name: "tolerance_mm (above the noise margin 2.8·sensor_noise_mm/√confirm_readings)",
                value: options.tolerance_mm,
                min: margin,
                max: 1e6,
            });
        }
        self.reset();
        let speeds_deg_per_s = self
            .model()
            .tendons()
            .map(|t| t.actuator.speed_deg_per_s)
            .collect();
        Ok(Loop {
            robot,
            period_s,
            timeout_s,
            latency_cycles,
            cycles: Vec::new(),
            progress,
            speeds_deg_per_s,
            sent: None,
            rest: options
                .rest_mm
                .map(|r| (r, options.confirm_readings, options.settle_timeout_s)),
        })
    }

    /// Feedback cycles toward `target` from `angles` (the command in force) until the tip is
    /// confirmed within the tolerance (see [`RunOptions`]) or `cycles` corrections are used;
    /// each cycle logged against `point`. Cycles that confirm send nothing and do not count
    /// as corrections; there are at most `confirm_readings` of them per correction.
    #[allow(clippy::too_many_arguments)]
    fn approach<R: ControlledRobot, F: FnMut(&Cycle) -> bool>(
        &mut self,
        l: &mut Loop<'_, R, F>,
        target: &Vector3<f64>,
        angles: &mut TendonValues,
        cycles: usize,
        options: &RunOptions,
        point: Option<usize>,
    ) -> Result<Approach, Failure> {
        let margin = noise_margin_mm(options);
        let mut corrections = 0;
        // Readings of the tip at rest at the command in force, since one came within the
        // tolerance.
        let mut confirming: Vec<Vector3<f64>> = Vec::new();
        let mut waits = 0;
        loop {
            let (reading, hold) = l.read().map_err(Failure::robot)?;
            let measured = reading.map(|r| r.tip_mm);
            let error_mm = measured.map(|m| (target - m).norm());
            let mut cycle = Cycle {
                time_s: l.robot.now_s(),
                point,
                target_mm: *target,
                measured_mm: measured,
                error_mm,
                commanded_deg: angles.clone(),
                state: CycleState::Done,
            };
            if let Some(h) = hold {
                cycle.state = CycleState::Held(h);
                l.log(cycle);
                return Ok(Approach::Stopped(Stop::Held(h)));
            }
            let at_rest = reading.is_some_and(|r| r.time_s >= l.arrival_s());
            let within = error_mm.is_some_and(|e| e <= options.tolerance_mm);
            if let Some(m) = measured.filter(|_| at_rest && (within || !confirming.is_empty())) {
                confirming.push(m);
            }
            let waiting = within && !at_rest;
            // A cycle without a reading goes on to the controller, which holds on it: the
            // loop never waits for a sensor that stopped.
            if measured.is_some()
                && ((!confirming.is_empty() && confirming.len() < options.confirm_readings)
                    || (waiting
                        && waits
                            < options.confirm_readings.max(l.latency_cycles + 1)
                                * ARRIVAL_WAIT_FACTOR))
            {
                // Hold the command while the readings confirm it, or while a reading within
                // the tolerance is of the tip before the servos arrived.
                waits += usize::from(waiting);
                cycle.state = CycleState::Confirming;
                if !l.log(cycle) {
                    return Ok(Approach::Stopped(Stop::Interrupted));
                }
                l.robot.wait(l.period_s).map_err(Failure::robot)?;
                continue;
            }
            if confirming.len() >= options.confirm_readings {
                let mean = confirming.iter().fold(Vector3::zeros(), |a, b| a + b)
                    / confirming.len() as f64;
                confirming.clear();
                if (target - mean).norm() + margin <= options.tolerance_mm {
                    cycle.state = CycleState::Reached;
                    l.log(cycle);
                    return Ok(Approach::Reached);
                }
            }
            if corrections >= cycles || !options.feedback {
                l.log(cycle);
                return Ok(Approach::UsedUp);
            }
            match self
                .step(target, measured.as_ref(), angles)
                .map_err(Failure::Model)?
            {
                Command::Hold(h) => {
                    cycle.state = CycleState::Held(h);
                    l.log(cycle);
                    return Ok(Approach::Stopped(Stop::Held(h)));
                }
                Command::Move(next) => {
                    cycle.state = CycleState::Moved;
                    if !l.log(cycle) {
                        return Ok(Approach::Stopped(Stop::Interrupted));
                    }
                    l.send(&next).map_err(Failure::robot)?;
                    *angles = next;
                    corrections += 1;
                    waits = 0;
                    if point.is_none() && l.rest.is_some() {
                        // Reach (and track's approach to its first point): at rest first.
                        l.rest().map_err(Failure::robot)?;
                    } else {
                        l.robot.wait(l.period_s).map_err(Failure::robot)?;
                    }
                }
            }
        }
    }

    /// Drives `robot` to `target_mm`: sends `start_deg` (None: the model's open-loop answer,
    /// constant curvature), waits for the servos, then corrects from the measured tip once a
    /// period until the error is within `options.tolerance_mm`, `options.cycles` corrections
    /// are used, or a hold stops it. `progress` sees every cycle and may stop the run by
    /// returning false.
    ///
    /// Errors are for bad input (a non-finite target, a start outside the servo ranges); what
    /// happens on the robot is in the run's [`Stop`].
    pub fn reach<R: ControlledRobot>(
        &mut self,
        robot: &mut R,
        target_mm: &Vector3<f64>,
        start_deg: Option<&[f64]>,
        options: &RunOptions,
        progress: impl FnMut(&Cycle) -> bool,
    ) -> Result<Run, Error> {
        check_target("target_mm", target_mm)?;
        let start: TendonValues = match start_deg {
            Some(a) => {
                self.check_command(a)?;
                a.iter().copied().collect()
            }
            None => match self.plan(core::slice::from_ref(target_mm)) {
                Ok(mut a) => a.remove(0),
                Err(o) => return Ok(Run::unplanned(o)),
            },
        };
        if let Some(stop) = self.refuse_over_tension(core::slice::from_ref(&start)) {
            return Ok(Run::refused(stop));
        }
        let mut l = self.begin(robot, options, progress)?;
        let mut angles = start.clone();
        let stop = l
            .start(&start, options.settle_timeout_s)
            .map_err(Failure::robot)
            .and_then(|()| {
                self.approach(
                    &mut l,
                    target_mm,
                    &mut angles,
                    options.cycles,
                    options,
                    None,
                )
            })
            .map_or_else(Stop::Failed, |a| match a {
                Approach::Reached => Stop::Reached,
                Approach::UsedUp => Stop::CyclesUsedUp,
                Approach::Stopped(s) => s,
            });
        Ok(Run {
            cycles: l.cycles,
            stop,
            start_deg: start,
        })
    }

    /// Tracks `points_mm`, one point per control period. The robot is first brought to the
    /// first planned command and from there, by feedback (up to `options.cycles`
    /// corrections), to the first point; then each command is the planned one (`planned_deg`,
    /// one row per point; None: the model's open-loop answers, constant curvature,
    /// warm-started along the path) plus the feedback correction so far, which the controller
    /// updates from each point's measured error. No servo turns faster than its speed, none
    /// leaves its range. With `options.feedback` false the plan is played open loop.
    pub fn track<R: ControlledRobot>(
        &mut self,
        robot: &mut R,
        points_mm: &[Vector3<f64>],
        planned_deg: Option<&[TendonValues]>,
        options: &RunOptions,
        progress: impl FnMut(&Cycle) -> bool,
    ) -> Result<Run, Error> {
        for p in points_mm {
            check_target("points_mm", p)?;
        }
        let plan: Vec<TendonValues> = match planned_deg {
            Some(rows) => {
                if rows.len() != points_mm.len() {
                    return Err(Error::WrongLength {
                        what: "planned servo angles (rows, one per point)",
                        expected: points_mm.len(),
                        found: rows.len(),
                    });
                }
                for r in rows {
                    self.check_command(r)?;
                }
                rows.to_vec()
            }
            None => match self.plan(points_mm) {
                Ok(plan) => plan,
                Err(o) => return Ok(Run::unplanned(o)),
            },
        };
        let Some(first) = plan.first().cloned() else {
            return Err(Error::WrongLength {
                what: "points_mm (at least one point)",
                expected: 1,
                found: 0,
            });
        };
        if let Some(stop) = self.refuse_over_tension(&plan) {
            return Ok(Run::refused(stop));
        }
        let mut l = self.begin(robot, options, progress)?;
        let stop = self
            .follow(&mut l, points_mm, &plan, options)
            .unwrap_or_else(Stop::Failed);
        Ok(Run {
            cycles: l.cycles,
            stop,
            start_deg: first,
        })
    }

    /// The tracking loop of [`track`](Self::track).
    fn follow<R: ControlledRobot, F: FnMut(&Cycle) -> bool>(
        &mut self,
        l: &mut Loop<'_, R, F>,
        points: &[Vector3<f64>],
        plan: &[TendonValues],
        options: &RunOptions,
    ) -> Result<Stop, Failure> {
        let n = plan[0].len();
        let model = self.model().clone();
        let most_deg: Vec<f64> = model
            .tendons()
            .map(|t| t.actuator.speed_deg_per_s * self.options().period_s)
            .collect();
        l.start(&plan[0], options.settle_timeout_s)
            .map_err(Failure::robot)?;
        let mut angles = plan[0].clone();
        if options.feedback {
            if let Approach::Stopped(stop) =
                self.approach(l, &points[0], &mut angles, options.cycles, options, None)?
            {
                return Ok(stop);
            }
            // The approach read the last reading: the first point's comes a period later.
            l.robot.wait(l.period_s).map_err(Failure::robot)?;
        }
        let mut correction: Vec<f64> = (0..n).map(|i| angles[i] - plan[0][i]).collect();
        // The path point read farthest from its point, and how far (mm).
        let mut worst: Option<(usize, f64)> = None;
        for (k, target) in points.iter().enumerate() {
            if k > 0 {
                // What the controller's Jacobian says the plan's move misses of the path's.
                if options.feedback {
                    let planned: Vec<f64> = (0..n).map(|i| plan[k][i] - plan[k - 1][i]).collect();
                    let fix = self
                        .plan_correction_deg(&angles, &planned, &(target - points[k - 1]))
                        .map_err(Failure::Model)?;
                    for i in 0..n {
                        correction[i] += fix[i];
                    }
                }
                // The planned command plus the correction, inside the ranges, no faster than
                // the servos: the whole change shrunk alike.
                let wanted: Vec<f64> = model
                    .tendons()
                    .enumerate()
                    .map(|(i, t)| {
                        let a = &t.actuator;
                        (plan[k][i] + correction[i]).clamp(a.min_deg, a.max_deg)
                    })
                    .collect();
                let mut share: f64 = 1.0;
                for i in 0..n {
                    let change = (wanted[i] - angles[i]).abs();
                    if change > most_deg[i] {
                        share = share.min(most_deg[i] / change);
                    }
                }
                angles = (0..n)
                    .map(|i| angles[i] + (wanted[i] - angles[i]) * share)
                    .collect();
                if let Some(h) = self.check_tensions(&angles).map_err(Failure::Model)? {
                    return Ok(Stop::Held(h));
                }
                l.send(&angles).map_err(Failure::robot)?;
                l.robot.wait(l.period_s).map_err(Failure::robot)?;
            }
            let (reading, hold) = l.read().map_err(Failure::robot)?;
            let measured = reading.map(|r| r.tip_mm);
            let mut cycle = Cycle {
                time_s: l.robot.now_s(),
                point: Some(k),
                target_mm: *target,
                measured_mm: measured,
                error_mm: measured.map(|m| (target - m).norm()),
                commanded_deg: angles.clone(),
                state: CycleState::Done,
            };
            if let Some(h) = hold {
                cycle.state = CycleState::Held(h);
                l.log(cycle);
                return Ok(Stop::Held(h));
            }
            if let Some(e) = cycle.error_mm
                && worst.is_none_or(|(_, w)| e > w)
            {
                worst = Some((k, e));
            }
            if k + 1 == points.len() {
                l.log(cycle);
                break;
            }
            if options.feedback {
                match self
                    .step(target, measured.as_ref(), &angles)
                    .map_err(Failure::Model)?
                {
                    Command::Hold(h) => {
                        cycle.state = CycleState::Held(h);
                        l.log(cycle);
                        return Ok(Stop::Held(h));
                    }
                    // What the controller would command here, as a change to the plan.
                    Command::Move(next) => {
                        for i in 0..n {
                            correction[i] = next[i] - plan[k][i];
                        }
                    }
                }
            }
            cycle.state = CycleState::Moved;
            if !l.log(cycle) {
                return Ok(Stop::Interrupted);
            }
        }
        Ok(match worst {
            Some((point, error_mm)) if error_mm > options.track_tolerance_mm => {
                Stop::OffPath { point, error_mm }
            }
            _ => Stop::Tracked,
        })
    }
    /// The stop of a run whose commands (planned, before any is sent) would pull a tendon
    /// over its rated load, or whose tensions the statics cannot find; None when all are
    /// safe.
    fn refuse_over_tension(&mut self, commands: &[TendonValues]) -> Option<Stop> {
        for c in commands {
            match self.check_tensions(c) {
                Ok(None) => {}
                Ok(Some(h)) => return Some(Stop::Held(h)),
                Err(e) => return Some(Stop::Failed(Failure::Model(e))),
            }
        }
        None
    }

    /// The open-loop commands for `points` on the tip model ([`TipModel::plan_deg`]): where a
    /// point has no answer inside the servo ranges, its index and the model's miss (mm).
    fn plan(&self, points: &[Vector3<f64>]) -> Result<Vec<TendonValues>, OutOfReach> {
        self.options().model.plan_deg(self.model(), points)
    }
}
