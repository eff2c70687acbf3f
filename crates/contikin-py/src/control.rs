//! `contikin.SimulatedRobot`, `contikin.TipController` and `ControlRun`: the closed loop from
//! Python, on a simulated robot or a real board with the caller's tip sensor.

use std::sync::{Mutex, MutexGuard, PoisonError};
use std::time::{Duration, Instant};

use contikin::nalgebra::Vector3;
use contikin::{
    Command, ControlledRobot, ControllerOptions, Cycle, JacobianSource, Run, RunOptions, Stop,
    TendonValues, TipController, TipReading,
};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::exceptions::{PyIOError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use servo_link::plant::{PlantError, PlantOptions, SensorModel, SimulatedRobot};
use servo_link::sim::Fault;

use crate::arrays::{RealArray, count_arg, point, points, rows, value_error};
use crate::board::PyBoard;
use crate::loads::LoadsArg;
use crate::robot::{PyRobot, with_friction_coefficients};
use crate::segments::{Controllers, PerSegments, Simulated, dispatch, map_segments};

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    // Nothing inside panics; a poisoned lock still holds a usable value.
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

fn plant_error(e: PlantError) -> PyErr {
    match e {
        PlantError::Board(ref b)
            if matches!(
                b,
                servo_link::Error::Io { .. }
                    | servo_link::Error::Timeout { .. }
                    | servo_link::Error::ShortReply { .. }
                    | servo_link::Error::Garbage { .. }
                    | servo_link::Error::Unconfirmed { .. }
            ) =>
        {
            PyIOError::new_err(e.to_string())
        }
        e => PyValueError::new_err(e.to_string()),
    }
}

/// A simulated robot of whichever segment count its true robot has.
type AnySim = PerSegments<Simulated>;

impl AnySim {
    fn robot(&mut self) -> &mut dyn ControlledRobot<Error = PlantError> {
        dispatch!(self, s => s)
    }
    fn true_tip(&self) -> Vector3<f64> {
        dispatch!(self, s => s.true_tip_mm())
    }
    fn horns(&self) -> Vec<f64> {
        dispatch!(self, s => s.horn_angles_deg().to_vec())
    }
    fn set_answering(&mut self, answering: bool) {
        dispatch!(self, s => s.set_sensor_answering(answering))
    }
    fn inject(&mut self, fault: Fault) {
        dispatch!(self, s => s.inject_fault(fault))
    }
    fn pulses(&mut self) -> Vec<f64> {
        dispatch!(self, s => s.target_pulses_us())
    }
    fn n_tendons(&self) -> usize {
        dispatch!(self, s => s.truth().n_tendons())
    }
    fn clock(&self) -> f64 {
        dispatch!(self, s => ControlledRobot::now_s(s))
    }
}

fn vector(name: &str, a: Option<&RealArray<'_>>) -> PyResult<Vector3<f64>> {
    a.map_or(Ok(Vector3::zeros()), |a| point(name, a))
}

/// A robot for developing closed-loop control without hardware: servo angles go through the
/// real board protocol's bytes (range checks and all) to a simulated Maestro (its speed limit
/// from each actuator's `speed_deg_per_s`, an optional acceleration limit) or SSC-32; the
/// servos have deadband and backlash; the tip is where the load-aware statics of
/// `true_robot` (which needs a backbone stiffness) puts it under the loads; a sensor reads it
/// with noise (σ per coordinate, mm), a latency (control periods and/or seconds), dropouts
/// and an offset. With `dynamics=True` the true robot moves: its rod (inertia, the robot's
/// `damping=`) in steps of `dt_s` (a whole number of ms) with `steps_per_segment` arc-length
/// steps, the servos' ramps driving its tendons, so that it lags, overshoots and rings.
/// With `friction` (the default) the true robot's tendons rub on their guides with its own
/// friction coefficients, their history kept from one period to the next; `friction=False`
/// lets them slide freely. Its clock advances only by `wait`.
#[pyclass(name = "SimulatedRobot", module = "contikin", frozen)]
pub struct PySimulatedRobot {
    inner: Mutex<AnySim>,
    description: String,
}

#[pymethods]
impl PySimulatedRobot {
    #[new]
    #[pyo3(signature = (true_robot, loads = None, sensor_noise_mm = 0.1, latency_cycles = 0, latency_s = 0.0, dropout_probability = 0.0, sensor_offset_mm = None, deadband_deg = 0.0, backlash_deg = 0.0, acceleration_deg_per_s2 = None, protocol = "maestro", seed = 0, dynamics = false, dt_s = 0.001, steps_per_segment = 6, *, friction = true, gravity_mps2 = None, tip_force_n = None, tip_moment_nmm = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        true_robot: &PyRobot,
        loads: Option<Bound<'_, PyAny>>,
        sensor_noise_mm: f64,
        latency_cycles: i64,
        latency_s: f64,
        dropout_probability: f64,
        sensor_offset_mm: Option<RealArray<'_>>,
        deadband_deg: f64,
        backlash_deg: f64,
        acceleration_deg_per_s2: Option<f64>,
        protocol: &str,
        seed: u64,
        dynamics: bool,
        dt_s: f64,
        steps_per_segment: i64,
        friction: bool,
        gravity_mps2: Option<RealArray<'_>>,
        tip_force_n: Option<RealArray<'_>>,
        tip_moment_nmm: Option<RealArray<'_>>,
    ) -> PyResult<Self> {
        let loads = LoadsArg::read(
            py,
            loads.as_ref(),
            [tip_force_n, tip_moment_nmm, gravity_mps2],
        )?
        .one()?;
        let protocol: &'static str = match protocol {
            "maestro" => "maestro",
            "ssc32" => "ssc32",
            other => {
                return Err(value_error(
                    "protocol",
                    format!("unknown protocol {other:?}: expected \"maestro\" or \"ssc32\""),
                ));
            }
        };
        let offset = vector("sensor_offset_mm", sensor_offset_mm.as_ref())?;
        let options = PlantOptions {
            loads,
            sensor: SensorModel {
                noise_mm: sensor_noise_mm,
                latency_cycles: count_arg("latency_cycles", latency_cycles, 0, 1000)?,
                latency_s,
                dropout_probability,
                offset_mm: [offset.x, offset.y, offset.z],
            },
            protocol,
            acceleration_deg_per_s2,
            deadband_deg,
            backlash_deg,
            seed,
            dynamics: if dynamics {
                Some(contikin::DynamicsOptions {
                    dt_s,
                    steps_per_segment: count_arg(
                        "steps_per_segment",
                        steps_per_segment,
                        1,
                        contikin::MAX_DYNAMICS_STEPS,
                    )?,
                    ..contikin::DynamicsOptions::default()
                })
            } else {
                None
            },
        };
        // friction=False: the true robot's tendons slide freely on their guides.
        let plant = if friction {
            true_robot.inner.clone()
        } else {
            with_friction_coefficients(&true_robot.inner, &[0.0; contikin::MAX_TENDONS])?
        };
        let inner: AnySim = map_segments!(&plant, r => {
            SimulatedRobot::new(r.clone(), options).map_err(plant_error)?
        });
        Ok(Self {
            inner: Mutex::new(inner),
            description: format!(
                "SimulatedRobot(protocol={protocol:?}, sensor_noise_mm={sensor_noise_mm}, latency_cycles={latency_cycles}, seed={seed}, dynamics={})",
                if dynamics { "True" } else { "False" }
            ),
        })
    }

    fn __repr__(&self) -> String {
        self.description.clone()
    }

    /// Sends servo angles (deg, tendon order) through the board's bytes; an angle outside a
    /// channel's calibrated range is a ValueError and nothing is sent.
    fn command(&self, servo_angles_deg: RealArray<'_>) -> PyResult<()> {
        let mut sim = lock(&self.inner);
        let n = sim.n_tendons();
        let view = servo_angles_deg.as_array();
        let r = rows("servo_angles_deg", &view, n)?;
        if !r.single {
            return Err(value_error(
                "servo_angles_deg",
                format!("expected one row of {n} angles (deg)"),
            ));
        }
        let angles: Vec<f64> = r.view.iter().copied().collect();
        sim.robot().command(&angles).map_err(plant_error)
    }

    /// Lets `period_s` pass: the board ramps its servos, the statics moves the tip, the sensor
    /// takes a reading.
    fn wait(&self, py: Python<'_>, period_s: f64) -> PyResult<()> {
        py.detach(|| lock(&self.inner).robot().wait(period_s))
            .map_err(plant_error)
    }

    /// The newest tip reading as `(time_s, tip_mm)`, or None when the sensor has none (a
    /// dropout, the latency not yet passed, or the sensor stopped).
    fn measure<'py>(&self, py: Python<'py>) -> PyResult<Option<(f64, Bound<'py, PyArray1<f64>>)>> {
        let reading = lock(&self.inner).robot().measure().map_err(plant_error)?;
        Ok(reading.map(|r| (r.time_s, r.tip_mm.as_slice().to_vec().into_pyarray(py))))
    }

    /// The true tip now (mm): what a perfect sensor would read.
    #[getter]
    fn true_tip_mm<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        lock(&self.inner)
            .true_tip()
            .as_slice()
            .to_vec()
            .into_pyarray(py)
    }

    /// Where the servo horns are now (deg, tendon order): what pulls the tendons.
    #[getter]
    fn horn_angles_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        lock(&self.inner).horns().into_pyarray(py)
    }

    /// The simulation's clock (s).
    #[getter]
    fn time_s(&self) -> f64 {
        lock(&self.inner).clock()
    }

    /// The pulses (us) the board was last told to put out, tendon order.
    fn target_pulses_us<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        lock(&self.inner).pulses().into_pyarray(py)
    }

    /// Makes the sensor stop answering (False) or answer again (True).
    fn set_sensor_answering(&self, answering: bool) {
        lock(&self.inner).set_answering(answering);
    }

    /// Spoils the board's next reply: "silence", "half-reply", "drop-last-byte", "garbage"
    /// (a stray byte first) or "closed" (the port vanishes).
    fn inject_fault(&self, fault: &str) -> PyResult<()> {
        let f = match fault {
            "silence" => Fault::Silence,
            "half-reply" => Fault::HalfReply,
            "drop-last-byte" => Fault::DropLastByte,
            "garbage" => Fault::Garbage(0x55),
            "closed" => Fault::Closed,
            other => {
                return Err(value_error(
                    "fault",
                    format!(
                        "unknown fault {other:?}: expected \"silence\", \"half-reply\", \"drop-last-byte\", \"garbage\" or \"closed\""
                    ),
                ));
            }
        };
        lock(&self.inner).inject(f);
        Ok(())
    }
}

/// A controller of whichever segment count the model robot has.
type AnyController = PerSegments<Controllers>;

/// What the loop drives: a simulated robot, or a board with the caller's sensor.
enum Driven<'a, 'py> {
    /// Locked for each operation only, so that a progress callback may look at it.
    Sim(&'a PySimulatedRobot),
    Board {
        board: &'a PyBoard,
        sensor: Bound<'py, PyAny>,
        started: Instant,
        /// Python's `time.monotonic()` when the run started: a sensor's timestamps are on
        /// that clock.
        monotonic_at_start: f64,
        /// The next tick of the fixed schedule.
        next: Instant,
    },
}

/// The loop's robot: what it drives, the Python error that stopped it (re-raised after the
/// run), and the true tips a simulation had when each reading was taken.
struct LoopRobot<'a, 'py> {
    py: Python<'py>,
    driven: Driven<'a, 'py>,
    error: Option<PyErr>,
    true_tips: Vec<Vector3<f64>>,
}

impl LoopRobot<'_, '_> {
    fn keep(&mut self, e: PyErr) -> String {
        let message = e.to_string();
        self.error.get_or_insert(e);
        message
    }
}

/// Reads a sensor's answer: None, `(time_s, xyz)` with `time_s` the `time.monotonic()` at
/// which the tip was there (put on the run's clock by `monotonic_at_start`), or `xyz` (mm;
/// timed now).
fn reading(
    answer: &Bound<'_, PyAny>,
    now_s: f64,
    monotonic_at_start: f64,
) -> PyResult<Option<TipReading>> {
    if answer.is_none() {
        return Ok(None);
    }
    let (time_s, xyz): (f64, Vec<f64>) = match answer.extract::<(f64, Vec<f64>)>() {
        Ok((t, xyz)) => (t - monotonic_at_start, xyz),
        Err(_) => (
            now_s,
            answer.extract().map_err(|_| {
                PyTypeError::new_err("sensor: expected None, (time_s, [x, y, z]) or [x, y, z] (mm)")
            })?,
        ),
    };
    let [x, y, z] = xyz[..] else {
        return Err(PyValueError::new_err(format!(
            "sensor: expected 3 coordinates (mm), got {}",
            xyz.len()
        )));
    };
    let tip = Vector3::new(x, y, z);
    // A reading with NaN is no reading (a tracker that lost the marker).
    Ok(
        (tip.iter().all(|v| v.is_finite()) && time_s.is_finite()).then_some(TipReading {
            time_s,
            tip_mm: tip,
        }),
    )
}

impl ControlledRobot for LoopRobot<'_, '_> {
    type Error = String;

    fn command(&mut self, angles_deg: &[f64]) -> Result<(), String> {
        match &mut self.driven {
            Driven::Sim(s) => lock(&s.inner)
                .robot()
                .command(angles_deg)
                .map_err(|e| e.to_string()),
            Driven::Board { board, .. } => {
                let r = board.send_angles(self.py, angles_deg);
                r.map_err(|e| self.keep(e))
            }
        }
    }

    fn wait(&mut self, period_s: f64) -> Result<(), String> {
        let py = self.py;
        match &mut self.driven {
            Driven::Sim(s) => lock(&s.inner)
                .robot()
                .wait(period_s)
                .map_err(|e| e.to_string()),
            Driven::Board { next, .. } => {
                // A fixed schedule: a late cycle does not push the later ones back.
                *next += Duration::from_secs_f64(period_s);
                let now = Instant::now();
                if *next > now {
                    let pause = *next - now;
                    py.detach(|| std::thread::sleep(pause));
                } else {
                    *next = now;
                }
                Ok(())
            }
        }
    }

    fn measure(&mut self) -> Result<Option<TipReading>, String> {
        let now = self.now_s();
        let result = match &mut self.driven {
            Driven::Sim(s) => {
                let mut sim = lock(&s.inner);
                let r = sim.robot().measure().map_err(|e| e.to_string());
                self.true_tips.push(sim.true_tip());
                return r;
            }
            Driven::Board {
                sensor,
                monotonic_at_start,
                ..
            } => sensor
                .call0()
                .and_then(|answer| reading(&answer, now, *monotonic_at_start)),
        };
        result.map_err(|e| self.keep(e))
    }

    fn now_s(&self) -> f64 {
        match &self.driven {
            Driven::Sim(s) => lock(&s.inner).clock(),
            Driven::Board { started, .. } => started.elapsed().as_secs_f64(),
        }
    }

    fn moving(&mut self) -> Result<bool, String> {
        match &mut self.driven {
            Driven::Sim(s) => lock(&s.inner).robot().moving().map_err(|e| e.to_string()),
            Driven::Board { board, .. } => {
                let r = board.is_moving(self.py);
                r.map_err(|e| self.keep(e))
            }
        }
    }
}

/// A tip controller: resolved-rate damped least squares on the measured tip error, in servo
/// angles, with the model's Jacobian (`model="cc"`, constant curvature; or `"statics"`, the
/// load-aware rod under `loads`, a dict of `tip_force_n`, `tip_moment_nmm` and
/// `gravity_mps2`, which needs the model robot's backbone) or one estimated online
/// (`jacobian="broyden"`, started from the model's). `gain` in (0, 1] is the share of the
/// error corrected per cycle of `period_s`; no servo turns faster than its
/// `speed_deg_per_s`, no command leaves the model's servo ranges; `integral_gain` in
/// [0, 0.5] adds that share of the summed errors (less lag behind a moving target). With `latency_cycles` of
/// sensor delay the error is predicted forward through the Jacobian; without compensation
/// the loop is stable for gain < 2 sin(pi / (2 (2L + 1))) (0.62 for L = 2).
#[pyclass(name = "TipController", module = "contikin", frozen)]
pub struct PyTipController {
    inner: Mutex<AnyController>,
    description: String,
}

/// The run options shared by reach and track.
#[allow(clippy::too_many_arguments)]
fn run_options(
    cycles: i64,
    tolerance_mm: f64,
    confirm_readings: i64,
    sensor_noise_mm: f64,
    track_tolerance_mm: f64,
    feedback: bool,
    sensor_timeout_s: Option<f64>,
    settle_timeout_s: f64,
) -> PyResult<RunOptions> {
    // Translation only: the counts become unsigned here, the core checks every range.
    Ok(RunOptions {
        tolerance_mm,
        confirm_readings: count_arg("confirm_readings", confirm_readings, 0, 1_000_000)?,
        sensor_noise_mm,
        track_tolerance_mm,
        cycles: count_arg("cycles", cycles, 0, 1_000_000)?,
        sensor_timeout_s,
        settle_timeout_s,
        feedback,
        rest_mm: None,
    })
}

impl PyTipController {
    /// The controller, unless a run is using it (a progress callback calling back in).
    fn busy(&self) -> PyResult<MutexGuard<'_, AnyController>> {
        match self.inner.try_lock() {
            Ok(c) => Ok(c),
            Err(std::sync::TryLockError::Poisoned(p)) => Ok(p.into_inner()),
            Err(std::sync::TryLockError::WouldBlock) => {
                Err(pyo3::exceptions::PyRuntimeError::new_err(
                    "TipController: a reach or track is running on it (called from its progress callback?)",
                ))
            }
        }
    }

    /// Runs `f` (reach or track) on `robot` (a SimulatedRobot, or a Board with `sensor`),
    /// with `progress(cycle, error_mm, state)` called after every cycle and Ctrl-C checked;
    /// a Python error from the sensor, the board or the callback is raised after the robot
    /// has been left holding its last command.
    fn drive<'py>(
        &self,
        py: Python<'py>,
        robot: &Bound<'py, PyAny>,
        sensor: Option<Bound<'py, PyAny>>,
        progress: Option<Bound<'py, PyAny>>,
        f: impl FnOnce(
            &mut AnyController,
            &mut LoopRobot<'_, 'py>,
            &mut dyn FnMut(&Cycle) -> bool,
        ) -> Result<Run, contikin::Error>,
    ) -> PyResult<PyControlRun> {
        let mut controller = self.busy()?;
        let n = dispatch!(&*controller, c => c.model().n_tendons());
        // Whatever the model may command must fit the board: refused now, not mid-run.
        let actuators: Vec<contikin::Actuator> =
            dispatch!(&*controller, c => c.model().tendons().map(|t| t.actuator).collect());
        let board_ref;
        let driven = if let Ok(sim) = robot.cast::<PySimulatedRobot>() {
            if sensor.is_some() {
                return Err(value_error(
                    "sensor",
                    "a SimulatedRobot has its own sensor (sensor_noise_mm, latency_cycles, ...)",
                ));
            }
            let sim = sim.get();
            let tendons = lock(&sim.inner).n_tendons();
            if tendons != n {
                return Err(value_error(
                    "robot",
                    format!(
                        "the simulated robot has {tendons} tendons, the controller's model {n}"
                    ),
                ));
            }
            dispatch!(&*lock(&sim.inner), s => s.channel_map().check_actuators(actuators.iter()))
                .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
            Driven::Sim(sim)
        } else if let Ok(board) = robot.cast::<PyBoard>() {
            let Some(sensor) = sensor else {
                return Err(value_error(
                    "sensor",
                    "a Board needs a tip sensor: a callable returning None, (time_s, [x, y, z]) or [x, y, z] (mm)",
                ));
            };
            if !sensor.is_callable() {
                return Err(PyTypeError::new_err("sensor: expected a callable"));
            }
            board_ref = board.get();
            board_ref.check_actuators(actuators.iter())?;
            let monotonic_at_start: f64 =
                py.import("time")?.call_method0("monotonic")?.extract()?;
            let now = Instant::now();
            Driven::Board {
                board: board_ref,
                sensor,
                started: now,
                monotonic_at_start,
                next: now,
            }
        } else {
            return Err(PyTypeError::new_err(
                "robot: expected a contikin.SimulatedRobot or a contikin.Board",
            ));
        };
        let mut loop_robot = LoopRobot {
            py,
            driven,
            error: None,
            true_tips: Vec::new(),
        };
        let mut callback_error: Option<PyErr> = None;
        let mut count = 0usize;
        let mut on_cycle = |cycle: &Cycle| -> bool {
            let outcome = py.check_signals().and_then(|()| match &progress {
                Some(p) => p
                    .call1((count, cycle.error_mm, cycle.state.as_str()))
                    .map(|_| ()),
                None => Ok(()),
            });
            count += 1;
            match outcome {
                Ok(()) => true,
                Err(e) => {
                    callback_error.get_or_insert(e);
                    false
                }
            }
        };
        let run = f(&mut controller, &mut loop_robot, &mut on_cycle)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        if let Some(e) = callback_error.or(loop_robot.error) {
            return Err(e);
        }
        let truths = (!loop_robot.true_tips.is_empty()).then_some(loop_robot.true_tips);
        Ok(PyControlRun::new(py, run, truths, n))
    }
}

#[pymethods]
impl PyTipController {
    #[new]
    #[pyo3(signature = (model_robot, model = "cc", jacobian = "model", gain = 0.5, damping_mm = 0.1, period_s = 0.02, latency_cycles = 0, loads = None, integral_gain = 0.0, growth_cycles = 5, growth_mm = 1.0, broyden_min_step_deg = 1.0, relinearize_deg = 0.25))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        model_robot: &PyRobot,
        model: &str,
        jacobian: &str,
        gain: f64,
        damping_mm: f64,
        period_s: f64,
        latency_cycles: i64,
        loads: Option<Bound<'_, PyAny>>,
        integral_gain: f64,
        growth_cycles: i64,
        growth_mm: f64,
        broyden_min_step_deg: f64,
        relinearize_deg: f64,
    ) -> PyResult<Self> {
        let model_kind = crate::loads::model(
            model,
            &LoadsArg::read(py, loads.as_ref(), Default::default())?,
        )?;
        let source = match jacobian {
            "model" => JacobianSource::Model,
            "broyden" => JacobianSource::Broyden,
            other => {
                return Err(value_error(
                    "jacobian",
                    format!("unknown Jacobian {other:?}: expected \"model\" or \"broyden\""),
                ));
            }
        };
        let options = ControllerOptions {
            gain,
            damping_mm,
            period_s,
            integral_gain,
            model: model_kind,
            jacobian: source,
            growth_cycles: u32::try_from(count_arg("growth_cycles", growth_cycles, 1, 1000)?)
                .expect("at most 1000"),
            growth_mm,
            broyden_min_step_deg,
            relinearize_deg,
            latency_cycles: count_arg(
                "latency_cycles",
                latency_cycles,
                0,
                contikin::MAX_LATENCY_CYCLES,
            )?,
        };
        let error = |e: contikin::Error| PyValueError::new_err(e.to_string());
        let inner: AnyController = map_segments!(&model_robot.inner, r => {
            TipController::new(r.clone(), options).map_err(error)?
        });
        Ok(Self {
            inner: Mutex::new(inner),
            description: format!(
                "TipController(model={model:?}, jacobian={jacobian:?}, gain={gain}, period_s={period_s})"
            ),
        })
    }

    fn __repr__(&self) -> String {
        self.description.clone()
    }

    /// Drives `robot` (a SimulatedRobot, or a Board with `sensor`, a callable returning None,
    /// `(time_s, [x, y, z])` with `time_s` the `time.monotonic()` at which the tip was there,
    /// or `[x, y, z]` in mm, taken as now) to `target_mm`: sends `start_deg` (None:
    /// the model's open-loop answer), waits for the servos, then corrects once a period until
    /// the measured error is within `tolerance_mm` (converged), `cycles` corrections are
    /// used, or a safe stop (sensor dropout or timeout, a growing error, a servo limit, a
    /// target outside the model's workspace: nothing more is sent). Returns a ControlRun.
    /// On a robot that rings after its servos stop (`SimulatedRobot(..., dynamics=True)`),
    /// `rest_mm` (mm) makes each correction wait until `confirm_readings` successive readings
    /// agree within it (up to `settle_timeout_s`), so that it corrects the tip at rest.
    #[pyo3(signature = (robot, target_mm, cycles = 30, tolerance_mm = 0.5, start_deg = None, sensor = None, feedback = true, sensor_timeout_s = None, settle_timeout_s = 2.0, progress = None, confirm_readings = 3, sensor_noise_mm = 0.0, rest_mm = None))]
    #[allow(clippy::too_many_arguments)]
    fn reach<'py>(
        &self,
        py: Python<'py>,
        robot: &Bound<'py, PyAny>,
        target_mm: RealArray<'py>,
        cycles: i64,
        tolerance_mm: f64,
        start_deg: Option<RealArray<'py>>,
        sensor: Option<Bound<'py, PyAny>>,
        feedback: bool,
        sensor_timeout_s: Option<f64>,
        settle_timeout_s: f64,
        progress: Option<Bound<'py, PyAny>>,
        confirm_readings: i64,
        sensor_noise_mm: f64,
        rest_mm: Option<f64>,
    ) -> PyResult<PyControlRun> {
        let target = point("target_mm", &target_mm)?;
        let options = RunOptions {
            rest_mm,
            ..run_options(
                cycles,
                tolerance_mm,
                confirm_readings,
                sensor_noise_mm,
                RunOptions::default().track_tolerance_mm,
                feedback,
                sensor_timeout_s,
                settle_timeout_s,
            )?
        };
        let start: Option<Vec<f64>> = start_deg.map(|a| a.as_array().iter().copied().collect());
        self.drive(py, robot, sensor, progress, |c, r, on_cycle| {
            dispatch!(c, c => c.reach(r, &target, start.as_deref(), &options, on_cycle))
        })
    }

    /// Tracks `points_mm` (N, 3), one point per control period: first to the first point by
    /// feedback (up to `cycles` corrections), then each command the planned one
    /// (`planned_deg` (N, n_tendons); None: the model's open-loop answers along the path)
    /// plus the feedback correction, which the controller updates from each point's measured
    /// error. `feedback=False` plays the plan open loop, for comparison. Returns a
    /// ControlRun whose `points` say which path point each cycle was at (-1 while
    /// approaching).
    #[pyo3(signature = (robot, points_mm, planned_deg = None, cycles = 30, tolerance_mm = 0.5, sensor = None, feedback = true, sensor_timeout_s = None, settle_timeout_s = 2.0, progress = None, track_tolerance_mm = 5.0, confirm_readings = 3, sensor_noise_mm = 0.0))]
    #[allow(clippy::too_many_arguments)]
    fn track<'py>(
        &self,
        py: Python<'py>,
        robot: &Bound<'py, PyAny>,
        points_mm: RealArray<'py>,
        planned_deg: Option<RealArray<'py>>,
        cycles: i64,
        tolerance_mm: f64,
        sensor: Option<Bound<'py, PyAny>>,
        feedback: bool,
        sensor_timeout_s: Option<f64>,
        settle_timeout_s: f64,
        progress: Option<Bound<'py, PyAny>>,
        track_tolerance_mm: f64,
        confirm_readings: i64,
        sensor_noise_mm: f64,
    ) -> PyResult<PyControlRun> {
        let (path, _) = points("points_mm", &points_mm)?;
        let options = run_options(
            cycles,
            tolerance_mm,
            confirm_readings,
            sensor_noise_mm,
            track_tolerance_mm,
            feedback,
            sensor_timeout_s,
            settle_timeout_s,
        )?;
        let n = dispatch!(&*self.busy()?, c => c.model().n_tendons());
        let plan: Option<Vec<TendonValues>> = match planned_deg {
            Some(a) => {
                let view = a.as_array();
                let r = rows("planned_deg", &view, n)?;
                Some(
                    r.view
                        .rows()
                        .into_iter()
                        .map(|row| row.iter().copied().collect())
                        .collect(),
                )
            }
            None => None,
        };
        self.drive(py, robot, sensor, progress, |c, r, on_cycle| {
            dispatch!(c, c => c.track(r, &path, plan.as_deref(), &options, on_cycle))
        })
    }

    /// One control cycle by hand: the next command toward `target_mm` from the tip
    /// `measured_mm` (None: no reading) with `servo_angles_deg` commanded now. Returns a
    /// `ControlStep`: `moved` with the next `servo_angles_deg`, or held with the reason in
    /// `state` ("sensor-dropout", "error-growing", "at-servo-limit").
    fn step<'py>(
        &self,
        py: Python<'py>,
        target_mm: RealArray<'py>,
        measured_mm: Option<RealArray<'py>>,
        servo_angles_deg: RealArray<'py>,
    ) -> PyResult<PyControlStep> {
        let target = point("target_mm", &target_mm)?;
        let measured = measured_mm.map(|m| point("measured_mm", &m)).transpose()?;
        let angles: Vec<f64> = servo_angles_deg.as_array().iter().copied().collect();
        let command =
            dispatch!(&mut *self.busy()?, c => c.step(&target, measured.as_ref(), &angles))
                .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(match command {
            Command::Move(next) => PyControlStep {
                servo_angles_deg: Some(next.to_vec().into_pyarray(py).unbind()),
                moved: true,
                state: "moved",
            },
            Command::Hold(h) => PyControlStep {
                servo_angles_deg: None,
                moved: false,
                state: h.as_str(),
            },
        })
    }
}

/// What one `TipController.step` decided.
#[pyclass(name = "ControlStep", module = "contikin", frozen, get_all)]
pub struct PyControlStep {
    /// The next command (deg), `(n_tendons,)`; None when the controller holds.
    servo_angles_deg: Option<Py<PyArray1<f64>>>,
    /// True when the controller moved (a command to send).
    moved: bool,
    /// "moved", or why it holds: "sensor-dropout", "error-growing", "at-servo-limit",
    /// "sensor-timeout", "sensor-from-future", "over-tension" (the command would pull a
    /// tendon over its max_tension_n).
    state: &'static str,
}

#[pymethods]
impl PyControlStep {
    /// Deprecated: `angles, state = controller.step(...)` unpacks into
    /// `(servo_angles_deg, state)`, as `step` returned before.
    fn __iter__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::renamed::warn(py, "unpacking step()", "its .servo_angles_deg and .state")?;
        let pair = (
            self.servo_angles_deg.as_ref().map(|a| a.clone_ref(py)),
            self.state,
        )
            .into_pyobject(py)?;
        pair.try_iter().map(Bound::into_any)
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        match &self.servo_angles_deg {
            Some(a) => format!(
                "ControlStep(state='moved', servo_angles_deg={})",
                a.bind(py).repr().map(|r| r.to_string()).unwrap_or_default()
            ),
            None => format!("ControlStep(state='{}')", self.state),
        }
    }
}

/// What a reach or track run did, cycle by cycle. A cycle without a (fresh) reading has NaN
/// in `measured_mm` and `tip_errors_mm` and False in `has_reading`.
#[pyclass(name = "ControlRun", module = "contikin", frozen)]
pub struct PyControlRun {
    run: Run,
    /// The robot's clock at each reading (s), (N,).
    #[pyo3(get)]
    time_s: Py<PyArray1<f64>>,
    /// Track: the path point of each cycle, -1 while approaching the first (reach: all -1).
    #[pyo3(get)]
    points: Py<PyArray1<i64>>,
    /// The target of each cycle (mm), (N, 3).
    #[pyo3(get)]
    targets_mm: Py<PyArray2<f64>>,
    /// The tip read in each cycle (mm), (N, 3).
    #[pyo3(get)]
    measured_mm: Py<PyArray2<f64>>,
    /// Whether each cycle had a reading, (N,).
    #[pyo3(get)]
    has_reading: Py<PyArray1<bool>>,
    /// ‖target − measured‖ of each cycle (mm), (N,).
    #[pyo3(get)]
    tip_errors_mm: Py<PyArray1<f64>>,
    /// A simulated robot's true tip error at each reading (mm), (N,); None on a board.
    #[pyo3(get)]
    true_errors_mm: Option<Py<PyArray1<f64>>>,
    /// The command in force before each reading (deg), (N, n_tendons).
    #[pyo3(get)]
    servo_angles_deg: Py<PyArray2<f64>>,
    /// What each cycle did: "moved", "reached", "done" or a hold's reason.
    #[pyo3(get)]
    states: Vec<&'static str>,
    /// How the run ended: "reached", "cycles-used-up", "tracked", "sensor-dropout",
    /// "sensor-timeout", "error-growing", "at-servo-limit", "outside-workspace", "failed"
    /// or "interrupted".
    #[pyo3(get)]
    status: &'static str,
    /// What failed (status "failed" or "outside-workspace"), else None.
    #[pyo3(get)]
    message: Option<String>,
    /// True when the target was reached, or the whole path tracked.
    #[pyo3(get)]
    converged: bool,
    /// The first command sent (deg): the open-loop answer (reach) or the first planned one.
    #[pyo3(get)]
    start_deg: Py<PyArray1<f64>>,
}

impl PyControlRun {
    fn new(py: Python<'_>, run: Run, truths: Option<Vec<Vector3<f64>>>, n: usize) -> Self {
        let count = run.cycles.len();
        let mut targets = Array2::<f64>::zeros((count, 3));
        let mut measured = Array2::<f64>::from_elem((count, 3), f64::NAN);
        let mut angles = Array2::<f64>::zeros((count, n));
        for (k, c) in run.cycles.iter().enumerate() {
            for i in 0..3 {
                targets[(k, i)] = c.target_mm[i];
                if let Some(m) = c.measured_mm {
                    measured[(k, i)] = m[i];
                }
            }
            for (i, a) in c.commanded_deg.iter().enumerate().take(n) {
                angles[(k, i)] = *a;
            }
        }
        let true_errors = truths.map(|t| {
            run.cycles
                .iter()
                .zip(t)
                .map(|(c, tip)| (c.target_mm - tip).norm())
                .collect::<Vec<f64>>()
                .into_pyarray(py)
                .unbind()
        });
        let message = match &run.stop {
            Stop::Failed(f) => Some(f.to_string()),
            Stop::OutsideWorkspace {
                index,
                servo_out_of_range: Some(e),
                ..
            } => Some(format!(
                "the model reaches point {index} only with a servo past its range ({e}); nothing was sent"
            )),
            Stop::OutsideWorkspace {
                index, residual_mm, ..
            } => Some(format!(
                "point {index} is out of the model's reach: its best answer's tip is {} mm from it; nothing was sent",
                contikin::G(*residual_mm)
            )),
            Stop::OffPath { point, error_mm } => Some(format!(
                "point {point} was read {} mm from its place on the path, beyond the track tolerance",
                contikin::G(*error_mm)
            )),
            _ => None,
        };
        Self {
            time_s: run
                .cycles
                .iter()
                .map(|c| c.time_s)
                .collect::<Vec<_>>()
                .into_pyarray(py)
                .unbind(),
            points: run
                .cycles
                .iter()
                .map(|c| c.point.map_or(-1, |p| p as i64))
                .collect::<Vec<_>>()
                .into_pyarray(py)
                .unbind(),
            targets_mm: targets.into_pyarray(py).unbind(),
            measured_mm: measured.into_pyarray(py).unbind(),
            has_reading: run
                .cycles
                .iter()
                .map(|c| c.measured_mm.is_some())
                .collect::<Vec<_>>()
                .into_pyarray(py)
                .unbind(),
            tip_errors_mm: run
                .cycles
                .iter()
                .map(|c| c.error_mm.unwrap_or(f64::NAN))
                .collect::<Vec<_>>()
                .into_pyarray(py)
                .unbind(),
            true_errors_mm: true_errors,
            servo_angles_deg: angles.into_pyarray(py).unbind(),
            states: run.cycles.iter().map(|c| c.state.as_str()).collect(),
            status: run.stop.as_str(),
            message,
            converged: run.converged(),
            start_deg: run.start_deg.to_vec().into_pyarray(py).unbind(),
            run,
        }
    }
}

#[pymethods]
impl PyControlRun {
    /// The number of cycles logged.
    #[getter]
    fn cycles(&self) -> usize {
        self.run.cycles.len()
    }

    /// The measured error of the first cycle (mm): for reach, the open-loop command's miss.
    #[getter]
    fn open_loop_error_mm(&self) -> Option<f64> {
        self.run.first_error_mm()
    }

    /// The measured error of the last cycle with a reading (mm).
    #[getter]
    fn final_error_mm(&self) -> Option<f64> {
        self.run.final_error_mm()
    }

    /// The RMS of the measured errors (mm): over the path's points for track, every cycle
    /// for reach.
    #[getter]
    fn rms_error_mm(&self) -> Option<f64> {
        self.run.rms_error_mm()
    }

    /// Writes the log as CSV (cycle, point, time_s, target, measured, error_mm, servo angles,
    /// state).
    fn write_csv(&self, path: std::path::PathBuf) -> PyResult<()> {
        let mut file = std::fs::File::create(&path)
            .map_err(|e| PyIOError::new_err(format!("{}: {e}", path.display())))?;
        self.run
            .write_csv(&mut file)
            .map_err(|e| PyIOError::new_err(format!("{}: {e}", path.display())))
    }

    fn __len__(&self) -> usize {
        self.run.cycles.len()
    }

    fn __repr__(&self) -> String {
        let e = |v: Option<f64>| v.map_or("None".into(), |v| format!("{v:.3}"));
        format!(
            "ControlRun(status={:?}, cycles={}, first_error_mm={}, final_error_mm={})",
            self.status,
            self.run.cycles.len(),
            e(self.run.first_error_mm()),
            e(self.run.final_error_mm())
        )
    }
}
