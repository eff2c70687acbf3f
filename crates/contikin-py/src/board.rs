//! `contikin.Board`: servo angles to a real or simulated servo board (servo-link).

use numpy::{IntoPyArray, PyArray1};
use pyo3::exceptions::{PyIOError, PyValueError};
use pyo3::prelude::*;
use servo_link::sim::{MaestroSim, SimLink, Ssc32Sim};
use servo_link::{Board, ChannelMap, Error, Protocol, SettingKind, Timing};

use crate::arrays::{RealArray, count_arg, rows};

/// The board behind a Python `Board`: a serial port or an in-memory simulator.
#[allow(clippy::large_enum_variant)] // one board per Python object: size does not matter
enum AnyBoard {
    Serial(Board<Box<dyn serialport::SerialPort>>),
    Maestro(Board<SimLink<MaestroSim>>),
    Ssc32(Board<SimLink<Ssc32Sim>>),
}

macro_rules! with_board {
    ($any:expr, $b:ident => $body:expr) => {
        match $any {
            AnyBoard::Serial($b) => $body,
            AnyBoard::Maestro($b) => $body,
            AnyBoard::Ssc32($b) => $body,
        }
    };
}

fn board_error(e: Error) -> PyErr {
    match e {
        Error::Io { .. }
        | Error::Timeout { .. }
        | Error::ShortReply { .. }
        | Error::Garbage { .. }
        | Error::Unconfirmed { .. }
        | Error::BoardErrors { .. } => PyIOError::new_err(e.to_string()),
        Error::InRow { ref error, .. }
            if matches!(
                **error,
                Error::Io { .. } | Error::Timeout { .. } | Error::Unconfirmed { .. }
            ) =>
        {
            PyIOError::new_err(e.to_string())
        }
        _ => PyValueError::new_err(e.to_string()),
    }
}

fn protocol(name: &str, model: &str, crc: bool, device: Option<u8>) -> PyResult<Protocol> {
    Protocol::from_names(name, model, crc, device).map_err(|e| match e {
        Error::Setting {
            kind: SettingKind::Protocol,
            message,
        } => PyValueError::new_err(format!("protocol: {message}")),
        Error::Setting {
            kind: SettingKind::Model,
            message,
        } => PyValueError::new_err(format!("model: {message}")),
        e => PyValueError::new_err(format!("device: {e}")),
    })
}

fn channel_map(calibration: Option<&str>, channels: i64) -> PyResult<ChannelMap> {
    let channels = count_arg("channels", channels, 1, 32)?;
    ChannelMap::load(calibration.map(std::path::Path::new), channels).map_err(|e| match e {
        Error::CalibrationFile(m) if m.starts_with("cannot read") => PyIOError::new_err(m),
        e => PyValueError::new_err(e.to_string()),
    })
}

/// A result's flags (`converged`, `over_limit`): a bool or an array of them, flattened.
fn flags(source: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<bool>> {
    let value = source.getattr(name).unwrap_or_else(|_| source.clone());
    if let Ok(one) = value.extract::<bool>() {
        return Ok(vec![one]);
    }
    let array: numpy::PyReadonlyArrayDyn<'_, bool> = value
        .extract()
        .map_err(|_| PyValueError::new_err(format!("trajectory: {name}: expected bools")))?;
    Ok(array.as_array().iter().copied().collect())
}

/// Refuses servo-angle rows (deg) that would pull a tendon of `robot` over its rated load,
/// by its statics under `loads` (or whose tensions the statics cannot find), naming the row.
fn check_tensions(
    py: Python<'_>,
    robot: &crate::robot::PyRobot,
    loads: Option<&Bound<'_, PyAny>>,
    rows: &[Vec<f64>],
    what: &str,
) -> PyResult<()> {
    use crate::segments::dispatch;
    let loads = crate::loads::LoadsArg::read(py, loads, [None, None, None])?.one()?;
    let refused = |k: usize, e: contikin::Error| {
        let at = if rows.len() > 1 {
            format!(" row {k}:")
        } else {
            String::new()
        };
        PyValueError::new_err(format!("{what}:{at} {e}; nothing was sent"))
    };
    dispatch!(&robot.inner, r => {
        let Some(mut guard) = contikin::TensionGuard::new(r, loads)
            .map_err(|e| PyValueError::new_err(format!("robot: {e}")))?
        else {
            return Ok(());
        };
        py.detach(|| {
            for (k, row) in rows.iter().enumerate() {
                guard.check(row).map_err(|e| (k, e))?;
            }
            Ok(())
        })
        .map_err(|(k, e)| refused(k, e))
    })
}

/// A servo controller board: Pololu Maestro or Lynxmotion SSC-32, over a serial port or
/// simulated in memory. Angles are servo degrees in the robot's tendon order; nothing outside
/// a channel's calibrated range is ever sent (ValueError naming the channel).
#[pyclass(name = "Board", module = "contikin", frozen)]
pub struct PyBoard {
    inner: std::sync::Mutex<AnyBoard>,
    /// What `repr` shows: where the board is and what it speaks.
    description: String,
}

impl PyBoard {
    fn new(board: AnyBoard, description: String) -> Self {
        Self {
            inner: std::sync::Mutex::new(board),
            description,
        }
    }

    /// Runs `f` on the board with the GIL released: board I/O blocks up to the port's
    /// timeout, and other Python threads keep running meanwhile.
    fn io<T: Send>(
        &self,
        py: Python<'_>,
        f: impl FnOnce(&mut AnyBoard) -> Result<T, Error> + Send,
    ) -> PyResult<T> {
        py.detach(|| f(&mut self.board())).map_err(board_error)
    }

    fn board(&self) -> std::sync::MutexGuard<'_, AnyBoard> {
        // A panic cannot happen inside; a poisoned lock still holds a usable board.
        self.inner
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

impl PyBoard {
    /// Checks that a robot with these actuators (robot order) fits this board
    /// (`ChannelMap::check_actuators`): ValueError naming the tendon and the channel.
    pub(crate) fn check_actuators<'a>(
        &self,
        actuators: impl Iterator<Item = &'a contikin::Actuator>,
    ) -> PyResult<()> {
        let board = self.board();
        with_board!(&*board, b => b.map().check_actuators(actuators))
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// Sends servo angles (deg, tendon order), checked against the calibration first.
    pub(crate) fn send_angles(&self, py: Python<'_>, angles_deg: &[f64]) -> PyResult<()> {
        self.io(py, |b| with_board!(b, b => b.set_angles(angles_deg)))
    }

    /// True while a servo is still moving.
    pub(crate) fn is_moving(&self, py: Python<'_>) -> PyResult<bool> {
        self.io(py, |b| with_board!(b, b => b.moving()))
    }
}

#[pymethods]
impl PyBoard {
    /// Opens a board on a serial port. `calibration`: a TOML file of `[[channels]]` (channel,
    /// min_us, max_us, min_deg, max_deg, reversed, offset_deg), else tendon i on channel i with
    /// the MG996R's nominal 1000-2000 us over 0-180 deg.
    #[staticmethod]
    #[pyo3(signature = (port, protocol = "maestro", baud = 115_200, calibration = None, channels = 6, crc = false, device = None, model = "mini12", timeout_ms = 200))]
    #[allow(clippy::too_many_arguments)]
    fn open(
        port: &str,
        protocol: &str,
        baud: u32,
        calibration: Option<&str>,
        channels: i64,
        crc: bool,
        device: Option<u8>,
        model: &str,
        timeout_ms: u64,
    ) -> PyResult<Self> {
        let name = protocol;
        let protocol = self::protocol(protocol, model, crc, device)?;
        let map = channel_map(calibration, channels)?;
        if baud == 0 {
            return Err(PyValueError::new_err("baud: must be > 0 (bits per second)"));
        }
        let link = servo_link::link::open(port, baud, timeout_ms).map_err(board_error)?;
        let n = map.channels.len();
        let board = Board::new(link, protocol, map).map_err(board_error)?;
        Ok(Self::new(
            AnyBoard::Serial(board),
            format!("Board.open({port:?}, {name:?}, baud={baud}, channels={n})"),
        ))
    }

    /// A simulated board in memory, for trying things without hardware.
    #[staticmethod]
    #[pyo3(signature = (protocol = "maestro", channels = 6, calibration = None))]
    fn simulated(protocol: &str, channels: i64, calibration: Option<&str>) -> PyResult<Self> {
        let map = channel_map(calibration, channels)?;
        let description = format!(
            "Board.simulated({protocol:?}, channels={})",
            map.channels.len()
        );
        let inner = match self::protocol(protocol, "mini24", false, None)? {
            p @ Protocol::Maestro { .. } => AnyBoard::Maestro(
                Board::new(SimLink::new(MaestroSim::new(12, false)), p, map)
                    .map_err(board_error)?,
            ),
            p @ Protocol::Ssc32 { .. } => AnyBoard::Ssc32(
                Board::new(SimLink::new(Ssc32Sim::default()), p, map).map_err(board_error)?,
            ),
        };
        Ok(Self::new(inner, description))
    }

    fn __repr__(&self) -> String {
        self.description.clone()
    }

    /// Moves every servo to its angle (deg): all are checked before anything is sent, and the
    /// board must then confirm it understood. With `robot`, the robot is checked against the
    /// board (`check_robot`) and, when its tendons have a `max_tension_n`, the tensions the
    /// angles cause (its statics under `loads`, the dict `Robot.statics` takes) must be
    /// within them: ValueError, nothing sent.
    #[pyo3(signature = (angles, *, robot = None, loads = None))]
    fn set_angles(
        &self,
        py: Python<'_>,
        angles: RealArray<'_>,
        robot: Option<&crate::robot::PyRobot>,
        loads: Option<Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let view = angles.as_array();
        if view.ndim() != 1 {
            return Err(PyValueError::new_err(
                "angles: expected one row of servo angles (deg)",
            ));
        }
        let values: Vec<f64> = view.iter().copied().collect();
        if let Some(robot) = robot {
            self.check_robot(robot)?;
            check_tensions(
                py,
                robot,
                loads.as_ref(),
                std::slice::from_ref(&values),
                "angles",
            )?;
        }
        self.io(py, |b| with_board!(b, b => b.set_angles(&values)))
    }

    /// The pulse widths (us) the board reports, tendon order.
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let p = self.io(py, |b| with_board!(b, b => b.pulses_us()))?;
        Ok(p.into_pyarray(py))
    }

    /// The angles (deg) the reported pulses stand for, tendon order.
    fn angles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let a = self.io(py, |b| with_board!(b, b => b.angles_deg()))?;
        Ok(a.into_pyarray(py))
    }

    /// True while any servo is still moving.
    fn moving(&self, py: Python<'_>) -> PyResult<bool> {
        self.io(py, |b| with_board!(b, b => b.moving()))
    }

    /// The board's error flags by name (reading clears them; the SSC-32 reports none).
    fn errors(&self, py: Python<'_>) -> PyResult<Vec<&'static str>> {
        let flags = self.io(py, |b| with_board!(b, b => b.errors()))?;
        Ok(flags.names().collect())
    }

    /// Checks that `robot` fits this board: one channel per tendon, and every actuator's
    /// servo range (the robot file's `min_deg`..`max_deg`, what the kinematics may ask for)
    /// inside its channel's calibrated range (what the board will send). The robot file is
    /// the source of the ranges; the calibration must cover them. ValueError naming the
    /// tendon and the channel otherwise.
    fn check_robot(&self, robot: &crate::robot::PyRobot) -> PyResult<()> {
        let description = robot.inner.description();
        let actuators = description
            .segments
            .iter()
            .flat_map(|s| s.tendons.iter().map(|t| &t.actuator));
        self.check_actuators(actuators)
    }

    /// Every servo to its home position.
    fn go_home(&self, py: Python<'_>) -> PyResult<()> {
        self.io(py, |b| with_board!(b, b => b.go_home()))
    }

    /// Sends each row of servo angles (a solved path's `servo_angles_deg` — a
    /// TrajectoryResult, an InverseStaticsResult — or an (N, n) array, deg) every `dt_s`
    /// seconds on a fixed schedule. Every row is checked before the first is sent: a result
    /// with unconverged points is refused unless `allow_unconverged`; one with a tendon over
    /// its `max_tension_n` (`over_limit`) is refused. With `robot`, the robot is checked
    /// against the board and, when its tendons have rated loads, every row's tensions by its
    /// statics under `loads`. Ctrl-C (KeyboardInterrupt) or an error stops the stream with
    /// the board holding the last row sent. The GIL is released while playing. Returns the
    /// number of rows sent. (`dt` is the deprecated name of `dt_s`.)
    #[pyo3(signature = (trajectory, dt_s = None, wait = false, allow_unconverged = false, *, robot = None, loads = None, dt = None))]
    #[allow(clippy::too_many_arguments)]
    fn play(
        &self,
        py: Python<'_>,
        trajectory: &Bound<'_, PyAny>,
        dt_s: Option<f64>,
        wait: bool,
        allow_unconverged: bool,
        robot: Option<&crate::robot::PyRobot>,
        loads: Option<Bound<'_, PyAny>>,
        dt: Option<f64>,
    ) -> PyResult<usize> {
        let dt_s = crate::renamed::required(py, "play", ("dt_s", dt_s), ("dt", dt))?;
        let timing = Timing::Every(dt_s);
        let source = match trajectory.getattr("servo_angles_deg") {
            Ok(a) => {
                let converged = flags(trajectory, "converged")?;
                if let Ok(over) = trajectory.getattr("over_limit") {
                    let over = flags(&over, "over_limit")?;
                    if let Some(k) = over.iter().position(|&o| o) {
                        let width = over.len() / converged.len().max(1);
                        return Err(PyValueError::new_err(format!(
                            "trajectory: point {} pulls tendon {} over its max_tension_n ({} of {} points over a limit); nothing was sent",
                            k / width.max(1),
                            k % width.max(1),
                            over.chunks(width.max(1))
                                .filter(|row| row.iter().any(|&o| o))
                                .count(),
                            converged.len()
                        )));
                    }
                }
                let failed: Vec<usize> = (0..converged.len()).filter(|&k| !converged[k]).collect();
                if !failed.is_empty() && !allow_unconverged {
                    return Err(PyValueError::new_err(format!(
                        "trajectory: {} of {} points did not converge (points {}); nothing was sent (allow_unconverged=True plays them anyway)",
                        failed.len(),
                        converged.len(),
                        servo_link::table::list(&failed, 10)
                    )));
                }
                a
            }
            Err(_) => trajectory.clone(),
        };
        let array: RealArray<'_> = source
            .extract()
            .map_err(|e| PyValueError::new_err(format!("trajectory: {e}")))?;
        let view = array.as_array();
        let width = view.shape().last().copied().unwrap_or(0);
        let r = rows("servo_angles_deg", &view, width)?;
        let table: Vec<Vec<f64>> = r.view.rows().into_iter().map(|row| row.to_vec()).collect();
        if let Some(robot) = robot {
            self.check_robot(robot)?;
            check_tensions(py, robot, loads.as_ref(), &table, "trajectory")?;
        }
        timing
            .times_s(table.len())
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let mut interrupted: Option<PyErr> = None;
        let report = py.detach(|| {
            let mut stop = || {
                Python::attach(|py| match py.check_signals() {
                    Ok(()) => false,
                    Err(e) => {
                        interrupted = Some(e);
                        true
                    }
                })
            };
            with_board!(&mut *self.board(), b => b.play(&table, &timing, wait, &mut stop))
        });
        if let Some(e) = interrupted {
            return Err(e);
        }
        Ok(report.map_err(board_error)?.sent)
    }
}
