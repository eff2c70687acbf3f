//! Inverse kinematics from Python: solver options, and the result classes.

use contikin::{
    Config, G, IkOptions, IkResult, PaperOptions, Robot, Solver, Steps, TrajectorySolution,
};
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::arrays::{count_arg, value_error};
use crate::renamed;

/// The solver a call asked for (`"robust"` or `"paper"`), with its options checked by the
/// core's `validate` for a robot of reach `reach_mm` (tolerance within a band relative to the
/// reach, at least one iteration); every message names the Python argument.
pub fn solver(
    name: &str,
    tol: f64,
    max_iter: i64,
    max_restarts: i64,
    reach_mm: f64,
) -> PyResult<Solver> {
    let max_iter = count_arg("max_iterations", max_iter, 1, u32::MAX as usize)? as u32;
    let max_restarts = count_arg("max_restarts", max_restarts, 0, 1000)? as u32;
    let check = |r: Result<(), contikin::Error>| {
        r.map_err(|e| match e {
            contikin::Error::BadOption {
                name: "tolerance_mm",
                min,
                max,
                value,
            } => value_error(
                "tolerance_mm",
                format!(
                    "must be within [{}, {}] mm for this robot (1e-10 to 1e-2 of its reach), got {}",
                    G(min),
                    G(max),
                    G(value)
                ),
            ),
            e => value_error("options", e),
        })
    };
    match name {
        "robust" => {
            let o = IkOptions {
                tolerance_mm: tol,
                max_iterations: max_iter,
                max_restarts,
                ..IkOptions::default()
            };
            check(o.validate(reach_mm))?;
            Ok(Solver::Robust(o))
        }
        "paper" => {
            let o = PaperOptions {
                tolerance_mm: tol,
                max_iterations: max_iter,
            };
            check(o.validate(reach_mm))?;
            Ok(Solver::Paper(o))
        }
        other => Err(PyValueError::new_err(format!(
            "solver: expected 'robust' or 'paper', got '{other}'"
        ))),
    }
}

/// The robust solver's options (batches use no other), checked as [`solver`] does.
pub fn robust_options(
    tol: f64,
    max_iter: i64,
    max_restarts: i64,
    reach_mm: f64,
) -> PyResult<IkOptions> {
    match solver("robust", tol, max_iter, max_restarts, reach_mm)? {
        Solver::Robust(o) => Ok(o),
        Solver::Paper(_) => unreachable!("asked for the robust solver"),
    }
}

/// Solves `targets` in order with one warm-started solver (no thread of the GIL held), and
/// every [`contikin::CHUNK_POINTS`] points takes the GIL to call `progress(done, total)` and
/// check for Ctrl-C: an exception from either stops the solve and is raised.
pub fn trajectory_with_progress<const N: usize>(
    robot: &Robot<N>,
    targets: &[contikin::nalgebra::Vector3<f64>],
    q0: Option<&Config<N>>,
    solver: Solver,
    progress: Option<&Py<PyAny>>,
) -> PyResult<Vec<IkResult<N>>> {
    let mut s = contikin::TrajectorySolver::new(robot, q0, solver);
    let mut points = Vec::with_capacity(targets.len());
    for chunk in targets.chunks(contikin::CHUNK_POINTS) {
        points.extend(chunk.iter().map(|t| s.step(t)));
        Python::attach(|py| {
            py.check_signals()?;
            if let Some(f) = progress {
                f.call1(py, (points.len(), targets.len()))?;
            }
            Ok::<_, PyErr>(())
        })?;
    }
    Ok(points)
}

fn flat<const N: usize>(q: &Config<N>) -> Vec<f64> {
    let mut out = vec![0.0; 2 * N];
    q.write_flat(&mut out).expect("2N values");
    out
}

/// What one inverse-kinematics solve found.
#[pyclass(name = "IkResult", module = "contikin", frozen, get_all)]
pub struct PyIkResult {
    /// The configuration found `(dof,)` (rad; phi in [0, 2 pi)); the best one when not
    /// converged.
    q: Py<PyArray1<f64>>,
    /// True when the residual is below the tolerance inside the bend limits.
    converged: bool,
    /// Iterations used, over every attempt.
    iterations: u32,
    /// Restarts used.
    restarts: u32,
    /// Distance from the tip of `q` to the target (mm).
    residual_mm: f64,
    /// "converged", "max-iterations", "unreachable", "non-finite-input", "diverged" or
    /// "outside-limits".
    status: &'static str,
}

impl PyIkResult {
    pub fn new<const N: usize>(py: Python<'_>, r: &IkResult<N>) -> Self {
        Self {
            q: flat(&r.q).into_pyarray(py).unbind(),
            converged: r.converged(),
            iterations: r.iterations,
            restarts: r.restarts,
            residual_mm: r.residual_mm,
            status: r.status.as_str(),
        }
    }
}

#[pymethods]
impl PyIkResult {
    /// Deprecated name of `residual_mm`.
    #[getter]
    fn residual(&self, py: Python<'_>) -> PyResult<f64> {
        renamed::warn(py, "residual", "residual_mm")?;
        Ok(self.residual_mm)
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "IkResult(status={:?}, residual_mm={:.3e}, iterations={}, restarts={}, q={})",
            self.status,
            self.residual_mm,
            self.iterations,
            self.restarts,
            self.q
                .bind(py)
                .repr()
                .map(|r| r.to_string())
                .unwrap_or_default()
        )
    }
}

/// Independently solved targets: one row per point.
#[pyclass(name = "BatchResult", module = "contikin", frozen, subclass)]
pub struct PyBatchResult {
    /// Configurations `(N, dof)` (rad).
    #[pyo3(get)]
    q: Py<PyArray2<f64>>,
    /// Which points converged `(N,)`.
    #[pyo3(get)]
    converged: Py<PyArray1<bool>>,
    /// Iterations per point `(N,)`.
    #[pyo3(get)]
    iterations: Py<PyArray1<i64>>,
    /// Restarts per point `(N,)`.
    #[pyo3(get)]
    restarts: Py<PyArray1<i64>>,
    /// Distance from each tip to its target `(N,)` (mm).
    #[pyo3(get)]
    residual_mm: Py<PyArray1<f64>>,
    /// Status of each point, as in `IkResult.status` (an array on first use).
    status: Vec<&'static str>,
    /// Servo angles at every point `(N, n_tendons)` (deg), not range-checked.
    #[pyo3(get)]
    servo_angles_deg: Py<PyArray2<f64>>,
    /// Whether each point's servo angles are all inside their actuators' ranges `(N,)`.
    #[pyo3(get)]
    servo_angles_in_range: Py<PyArray1<bool>>,
}

/// A solved path: the per-point rows of a [`PyBatchResult`] and how far the solution moves
/// between neighbouring points (which means nothing for independent targets).
#[pyclass(name = "TrajectoryResult", module = "contikin", frozen, get_all, extends = PyBatchResult)]
pub struct PyTrajectoryResult {
    /// Largest change of one segment's bending vector between neighbouring points (rad).
    max_joint_step_rad: f64,
    /// Largest change of one servo angle between neighbouring points (deg).
    max_servo_step_deg: f64,
}

/// Solved points packed into arrays, before they become Python objects: built without the
/// GIL, on the caller's rayon pool.
pub struct Packed {
    q: Array2<f64>,
    converged: Array1<bool>,
    iterations: Array1<i64>,
    restarts: Array1<i64>,
    residual: Array1<f64>,
    status: Vec<&'static str>,
    servo: Array2<f64>,
    in_range: Array1<bool>,
    steps: Steps,
}

/// Packs the results into arrays in parallel chunks of points (on the caller's rayon pool):
/// the per-point values, then the servo angles and steps
/// ([`TrajectorySolution::servo_angles_into`]).
pub fn pack<const N: usize>(
    robot: &Robot<N>,
    points: Vec<IkResult<N>>,
) -> Result<Packed, contikin::Error> {
    use contikin::CHUNK_POINTS as CHUNK;
    use rayon::prelude::*;
    let n = points.len();
    let mut q = Array2::zeros((n, 2 * N));
    let mut converged = Array1::from_elem(n, false);
    let mut iterations = Array1::zeros(n);
    let mut restarts = Array1::zeros(n);
    let mut residual = Array1::zeros(n);
    let mut status = vec![""; n];
    let contiguous = "a new array is contiguous";
    let columns = (
        converged.as_slice_mut().expect(contiguous),
        iterations.as_slice_mut().expect(contiguous),
        restarts.as_slice_mut().expect(contiguous),
        residual.as_slice_mut().expect(contiguous),
    );
    q.as_slice_mut()
        .expect(contiguous)
        .par_chunks_mut(2 * N * CHUNK)
        .zip(columns.0.par_chunks_mut(CHUNK))
        .zip(columns.1.par_chunks_mut(CHUNK))
        .zip(columns.2.par_chunks_mut(CHUNK))
        .zip(columns.3.par_chunks_mut(CHUNK))
        .zip(status.par_chunks_mut(CHUNK))
        .zip(points.par_chunks(CHUNK))
        .try_for_each(|chunk| {
            let ((((((q, converged), iterations), restarts), residual), status), points) = chunk;
            for (k, r) in points.iter().enumerate() {
                r.q.write_flat(&mut q[2 * N * k..2 * N * (k + 1)])?;
                converged[k] = r.converged();
                iterations[k] = i64::from(r.iterations);
                restarts[k] = i64::from(r.restarts);
                residual[k] = r.residual_mm;
                status[k] = r.status.as_str();
            }
            Ok::<_, contikin::Error>(())
        })?;
    let mut servo = Array2::zeros((n, robot.n_tendons()));
    let solution = TrajectorySolution { points };
    let steps = solution.servo_angles_into(robot, servo.as_slice_mut().expect(contiguous))?;
    let mut in_range = Array1::from_elem(n, false);
    in_range
        .as_slice_mut()
        .expect(contiguous)
        .par_iter_mut()
        .zip(
            servo
                .as_slice()
                .expect(contiguous)
                .par_chunks(robot.n_tendons().max(1)),
        )
        .for_each(|(ok, angles)| *ok = robot.check_servo_angles(angles).is_ok());
    Ok(Packed {
        q,
        converged,
        iterations,
        restarts,
        residual,
        status,
        servo,
        in_range,
        steps,
    })
}

impl PyBatchResult {
    /// The per-point rows of packed results (no copy of the arrays), and the steps.
    fn from_packed(py: Python<'_>, p: Packed) -> (Self, Steps) {
        let rows = Self {
            q: p.q.into_pyarray(py).unbind(),
            converged: p.converged.into_pyarray(py).unbind(),
            iterations: p.iterations.into_pyarray(py).unbind(),
            restarts: p.restarts.into_pyarray(py).unbind(),
            residual_mm: p.residual.into_pyarray(py).unbind(),
            status: p.status,
            servo_angles_deg: p.servo.into_pyarray(py).unbind(),
            servo_angles_in_range: p.in_range.into_pyarray(py).unbind(),
        };
        (rows, p.steps)
    }

    /// The Python object of independently solved points.
    pub fn new(py: Python<'_>, packed: Result<Packed, contikin::Error>) -> PyResult<Py<Self>> {
        let p = packed.map_err(|e| PyValueError::new_err(e.to_string()))?;
        Py::new(py, Self::from_packed(py, p).0)
    }

    fn converged_count(&self) -> usize {
        self.status.iter().filter(|s| **s == "converged").count()
    }
}

impl PyTrajectoryResult {
    /// The Python object of a solved path.
    pub fn new(py: Python<'_>, packed: Result<Packed, contikin::Error>) -> PyResult<Py<Self>> {
        let p = packed.map_err(|e| PyValueError::new_err(e.to_string()))?;
        let (rows, steps) = PyBatchResult::from_packed(py, p);
        let path = Self {
            max_joint_step_rad: steps.max_joint_step_rad,
            max_servo_step_deg: steps.max_servo_step_deg,
        };
        Py::new(py, PyClassInitializer::from(rows).add_subclass(path))
    }
}

#[pymethods]
impl PyBatchResult {
    /// Status of each point `(N,)`, a numpy array of strings as in `IkResult.status`.
    #[getter]
    fn status<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::arrays::names_array(py, &self.status)
    }

    /// Deprecated name of `residual_mm`.
    #[getter]
    fn residual(&self, py: Python<'_>) -> PyResult<Py<PyArray1<f64>>> {
        renamed::warn(py, "residual", "residual_mm")?;
        Ok(self.residual_mm.clone_ref(py))
    }

    /// Deprecated name of `servo_angles_deg`.
    #[getter]
    fn servo_angles(&self, py: Python<'_>) -> PyResult<Py<PyArray2<f64>>> {
        renamed::warn(py, "servo_angles", "servo_angles_deg")?;
        Ok(self.servo_angles_deg.clone_ref(py))
    }

    fn __len__(&self) -> usize {
        self.status.len()
    }

    /// True when every point converged.
    #[getter]
    fn all_converged(&self) -> bool {
        self.converged_count() == self.status.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "BatchResult({} of {} points converged)",
            self.converged_count(),
            self.status.len()
        )
    }
}

#[pymethods]
impl PyTrajectoryResult {
    /// Deprecated name of `max_joint_step_rad`.
    #[getter]
    fn max_joint_step(&self, py: Python<'_>) -> PyResult<f64> {
        renamed::warn(py, "max_joint_step", "max_joint_step_rad")?;
        Ok(self.max_joint_step_rad)
    }

    /// Deprecated name of `max_servo_step_deg`.
    #[getter]
    fn max_servo_step(&self, py: Python<'_>) -> PyResult<f64> {
        renamed::warn(py, "max_servo_step", "max_servo_step_deg")?;
        Ok(self.max_servo_step_deg)
    }

    fn __repr__(slf: PyRef<'_, Self>) -> String {
        let rows = slf.as_super();
        format!(
            "TrajectoryResult({} of {} points converged, max_joint_step_rad={:.4}, max_servo_step_deg={:.2})",
            rows.converged_count(),
            rows.status.len(),
            slf.max_joint_step_rad,
            slf.max_servo_step_deg
        )
    }
}
