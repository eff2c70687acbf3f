//! `contikin.Board`: servo angles to a real or simulated servo board (servo-link).

use std::time::{Duration, Instant};

use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArrayLikeDyn};
use pyo3::exceptions::{PyIOError, PyValueError};
use pyo3::prelude::*;
use servo_link::maestro::{Framing, Model};
use servo_link::sim::{MaestroSim, SimLink, Ssc32Sim};
use servo_link::{Board, CalibrationFile, ChannelCalibration, ChannelMap, Error, Protocol};

use crate::arrays::rows;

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
        | Error::Garbage { .. } => PyIOError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

fn protocol(name: &str, model: &str, crc: bool, device: Option<u8>) -> PyResult<Protocol> {
    let model = match model {
        "micro6" => Model::Micro6,
        "mini12" => Model::Mini12,
        "mini18" => Model::Mini18,
        "mini24" => Model::Mini24,
        other => {
            return Err(PyValueError::new_err(format!(
                "model: expected micro6, mini12, mini18 or mini24, got '{other}'"
            )));
        }
    };
    match name {
        "maestro" => Ok(Protocol::Maestro {
            model,
            framing: device.map_or(Framing::Compact, |device| Framing::Pololu { device }),
            crc,
        }),
        "ssc32" => Ok(Protocol::Ssc32 { move_time_ms: None }),
        other => Err(PyValueError::new_err(format!(
            "protocol: expected 'maestro' or 'ssc32', got '{other}'"
        ))),
    }
}

fn channel_map(calibration: Option<&str>, channels: usize) -> PyResult<ChannelMap> {
    match calibration {
        None => ChannelMap::identity(channels, ChannelCalibration::MG996R).map_err(board_error),
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| PyIOError::new_err(format!("calibration {path}: {e}")))?;
            let file: CalibrationFile = toml::from_str(&text).map_err(|e| {
                PyValueError::new_err(format!("calibration {path}: {}", e.message()))
            })?;
            Ok(file.into())
        }
    }
}

/// A servo controller board: Pololu Maestro or Lynxmotion SSC-32, over a serial port or
/// simulated in memory. Angles are servo degrees in the robot's tendon order; nothing outside
/// a channel's calibrated range is ever sent (ValueError naming the channel).
#[pyclass(name = "Board", module = "contikin", frozen)]
pub struct PyBoard {
    inner: std::sync::Mutex<AnyBoard>,
}

impl PyBoard {
    fn new(board: AnyBoard) -> Self {
        Self {
            inner: std::sync::Mutex::new(board),
        }
    }

    fn board(&self) -> std::sync::MutexGuard<'_, AnyBoard> {
        // A panic cannot happen inside; a poisoned lock still holds a usable board.
        self.inner
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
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
        channels: usize,
        crc: bool,
        device: Option<u8>,
        model: &str,
        timeout_ms: u64,
    ) -> PyResult<Self> {
        let protocol = self::protocol(protocol, model, crc, device)?;
        let map = channel_map(calibration, channels)?;
        let link = servo_link::link::open(port, baud, timeout_ms).map_err(board_error)?;
        let board = Board::new(link, protocol, map).map_err(board_error)?;
        Ok(Self::new(AnyBoard::Serial(board)))
    }

    /// A simulated board in memory, for trying things without hardware.
    #[staticmethod]
    #[pyo3(signature = (protocol = "maestro", channels = 6, calibration = None))]
    fn simulated(protocol: &str, channels: usize, calibration: Option<&str>) -> PyResult<Self> {
        let map = channel_map(calibration, channels)?;
        let inner = match self::protocol(protocol, "mini24", false, None)? {
            p @ Protocol::Maestro { .. } => AnyBoard::Maestro(
                Board::new(SimLink::new(MaestroSim::new(12, false)), p, map)
                    .map_err(board_error)?,
            ),
            p @ Protocol::Ssc32 { .. } => AnyBoard::Ssc32(
                Board::new(SimLink::new(Ssc32Sim::default()), p, map).map_err(board_error)?,
            ),
        };
        Ok(Self::new(inner))
    }

    /// Moves every servo to its angle (deg): all are checked before anything is sent.
    fn set_angles(&self, angles: PyArrayLikeDyn<'_, f64, AllowTypeChange>) -> PyResult<()> {
        let view = angles.as_array();
        let values: Vec<f64> = view.iter().copied().collect();
        if view.ndim() != 1 {
            return Err(PyValueError::new_err(
                "angles: expected one row of servo angles (deg)",
            ));
        }
        with_board!(&mut *self.board(), b => b.set_angles(&values)).map_err(board_error)
    }

    /// The pulse widths (us) the board reports, tendon order.
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let p = with_board!(&mut *self.board(), b => b.pulses_us()).map_err(board_error)?;
        Ok(p.into_pyarray(py))
    }

    /// The angles (deg) the reported pulses stand for, tendon order.
    fn angles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let a = with_board!(&mut *self.board(), b => b.angles_deg()).map_err(board_error)?;
        Ok(a.into_pyarray(py))
    }

    /// True while any servo is still moving.
    fn moving(&self) -> PyResult<bool> {
        with_board!(&mut *self.board(), b => b.moving()).map_err(board_error)
    }

    /// The board's error flags by name (reading clears them; the SSC-32 reports none).
    fn errors(&self) -> PyResult<Vec<&'static str>> {
        let flags = with_board!(&mut *self.board(), b => b.errors()).map_err(board_error)?;
        Ok(flags.names().collect())
    }

    /// Every servo to its home position.
    fn go_home(&self) -> PyResult<()> {
        with_board!(&mut *self.board(), b => b.go_home()).map_err(board_error)
    }

    /// Sends each row of servo angles (a TrajectoryResult's `servo_angles`, or an (N, n)
    /// array, deg) every `dt` seconds on a fixed schedule. Every row is checked before it is
    /// sent; Ctrl-C (KeyboardInterrupt) or an error stops the stream with the board holding
    /// the last row sent. Returns the number of rows sent.
    #[pyo3(signature = (trajectory, dt, wait = false))]
    fn play(
        &self,
        py: Python<'_>,
        trajectory: &Bound<'_, PyAny>,
        dt: f64,
        wait: bool,
    ) -> PyResult<usize> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(PyValueError::new_err(format!(
                "dt: must be finite and > 0 (s), got {dt}"
            )));
        }
        let source = match trajectory.getattr("servo_angles") {
            Ok(a) => a,
            Err(_) => trajectory.clone(),
        };
        let array: PyArrayLikeDyn<'_, f64, AllowTypeChange> = source.extract()?;
        let view = array.as_array();
        let width = view.shape().last().copied().unwrap_or(0);
        let r = rows("servo_angles", &view, width)?;
        let table: Vec<Vec<f64>> = r.view.rows().into_iter().map(|row| row.to_vec()).collect();
        let start = Instant::now();
        for (k, row) in table.iter().enumerate() {
            py.check_signals()?;
            let due = start + Duration::from_secs_f64(dt * k as f64);
            if let Some(wait) = due.checked_duration_since(Instant::now()) {
                py.detach(|| std::thread::sleep(wait));
            }
            with_board!(&mut *self.board(), b => b.set_angles(row)).map_err(board_error)?;
        }
        while wait && with_board!(&mut *self.board(), b => b.moving()).map_err(board_error)? {
            py.check_signals()?;
            py.detach(|| std::thread::sleep(Duration::from_millis(10)));
        }
        Ok(table.len())
    }
}
