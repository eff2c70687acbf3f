//! `Robot.simulate`: the dynamics (the Cosserat rod with tendons in time) over a sampled
//! command, and its `DynamicsResult`.

use contikin::nalgebra::Vector3;
use contikin::{
    Damping, DynamicsOptions, Loads, Robot, Rod, Simulation, TendonCommand, TendonValues,
};
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArrayMethods, PyUntypedArrayMethods};
use numpy::{PyArray1, PyArray2, PyArray3};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{MAX_POINTS, RealArray, value_error};
use crate::loads::NAMES;

/// Steps between two looks at Ctrl-C and the progress callback.
const STEPS_PER_CHUNK: usize = 100;

/// The most time steps one call takes (each keeps its backbone).
pub const MAX_STEPS: usize = 1_000_000;

/// How the tendons are driven over the samples.
enum Kind {
    Tensions,
    Displacements,
}

/// A per-sample quantity as given: `(width,)` for every sample, `(T, width)`, or a callable
/// of time (s) returning `(width,)`; sampled at `times`.
pub fn sampled(
    py: Python<'_>,
    name: &str,
    value: &Bound<'_, PyAny>,
    width: usize,
    times: &[f64],
) -> PyResult<Vec<Vec<f64>>> {
    let row = |array: RealArray<'_>, at: Option<f64>| -> PyResult<Vec<f64>> {
        let view = array.as_array();
        let where_ = at.map_or(String::new(), |t| format!(" (returned at t = {t} s)"));
        if view.ndim() != 1 || view.len() != width {
            return Err(value_error(
                name,
                format!("expected shape ({width},){where_}, got {:?}", view.shape()),
            ));
        }
        let out: Vec<f64> = view.iter().copied().collect();
        if let Some(bad) = out.iter().find(|v| !v.is_finite()) {
            return Err(value_error(
                name,
                format!("must be finite{where_}, got {bad}"),
            ));
        }
        Ok(out)
    };
    if value.is_callable() {
        return times
            .iter()
            .map(|&t| {
                let returned = value.call1((t,)).map_err(|e| {
                    PyValueError::new_err(format!(
                        "{name}: the callable failed at t = {t} s: {}",
                        e.value(py)
                    ))
                })?;
                let array: RealArray<'_> = returned.extract().map_err(|e: PyErr| {
                    value_error(name, format!("at t = {t} s: {}", e.value(py)))
                })?;
                row(array, Some(t))
            })
            .collect();
    }
    let array: RealArray<'_> = value
        .extract()
        .map_err(|e: PyErr| PyTypeError::new_err(format!("{name}: {}", e.value(py))))?;
    let view = array.as_array();
    match view.shape() {
        [w] if *w == width => {
            let one = row(array, None)?;
            Ok(vec![one; times.len()])
        }
        [t, w] if *t == times.len() && *w == width => {
            let rows: Vec<Vec<f64>> = view
                .rows()
                .into_iter()
                .map(|r| r.iter().copied().collect())
                .collect();
            if let Some(bad) = rows.iter().flatten().find(|v| !v.is_finite()) {
                return Err(value_error(name, format!("must be finite, got {bad}")));
            }
            Ok(rows)
        }
        shape => Err(value_error(
            name,
            format!(
                "expected ({width},), ({}, {width}) (one row per sample, T = duration_s / dt_s + 1) or a callable of t (s), got shape {shape:?}",
                times.len()
            ),
        )),
    }
}

/// The loads at every sample from `loads=` (each entry `(3,)`, `(T, 3)` or a callable).
pub fn sampled_loads(
    py: Python<'_>,
    loads: Option<&Bound<'_, PyAny>>,
    times: &[f64],
) -> PyResult<Vec<Loads>> {
    let mut out = vec![Loads::default(); times.len()];
    let Some(loads) = loads.filter(|l| !l.is_none()) else {
        return Ok(out);
    };
    let dict = loads.cast::<PyDict>().map_err(|_| {
        PyTypeError::new_err(format!("loads: expected a dict of {}", NAMES.join(", ")))
    })?;
    for (key, value) in dict.iter() {
        let (slot, key) = crate::loads::load_slot(&key)?;
        let rows = sampled(py, &format!("loads[{key:?}]"), &value, 3, times)?;
        for (l, r) in out.iter_mut().zip(rows) {
            let v = Vector3::new(r[0], r[1], r[2]);
            match slot {
                0 => l.tip_force_n = v,
                1 => l.tip_moment_nmm = v,
                _ => l.gravity_mps2 = v,
            }
        }
    }
    Ok(out)
}

/// What `Robot.simulate` returns: the rod at every sample time, the first the static
/// equilibrium of the first commands.
#[pyclass(name = "DynamicsResult", module = "contikin", frozen, get_all)]
pub struct PyDynamicsResult {
    /// Sample times (s): `(T,)`, 0, dt, 2 dt, ...
    time_s: Py<PyArray1<f64>>,
    /// Tip position (mm, base frame): `(T, 3)`.
    tip_mm: Py<PyArray2<f64>>,
    /// Tip velocity (mm/s, base frame): `(T, 3)`.
    tip_velocity_mm_per_s: Py<PyArray2<f64>>,
    /// Backbone points (mm, base frame), base to tip: `(T, M, 3)`.
    backbone_mm: Py<PyArray3<f64>>,
    /// Tendon tensions (N): the command, or found under displacement control: `(T, n_tendons)`.
    tensions_n: Py<PyArray2<f64>>,
    /// Each tendon's length change as the shape gives it (mm, positive = shortened):
    /// `(T, n_tendons)`.
    tendon_displacements_mm: Py<PyArray2<f64>>,
    /// Whether each step's solve converged: `(T,)` bool.
    converged: Py<PyArray1<bool>>,
    /// "converged", "max-iterations", "stalled" or "non-finite" per sample: `(T,)` str.
    status: Py<PyAny>,
    /// Newton iterations per step: `(T,)` int64.
    iterations: Py<PyArray1<i64>>,
    /// Largest equilibrium error per step (N): `(T,)`.
    residual_n: Py<PyArray1<f64>>,
    /// True when every step converged.
    all_converged: bool,
    /// The single-shooting exponent k L of the steps (`Simulation::shooting_exponent`): past
    /// about 13 steps may fail; a longer dt_s lowers it.
    shooting_exponent: f64,
}

#[pymethods]
impl PyDynamicsResult {
    fn __len__(&self, py: Python<'_>) -> usize {
        self.time_s.bind(py).len()
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        let t = self.time_s.bind(py).len();
        let ok = self
            .converged
            .bind(py)
            .to_vec()
            .map_or(0, |c| c.iter().filter(|c| **c).count());
        format!("DynamicsResult({t} samples, {ok} converged)")
    }
}

/// The rows recorded over a run.
#[derive(Default)]
struct Recorded {
    tip: Vec<f64>,
    velocity: Vec<f64>,
    backbone: Vec<f64>,
    points: usize,
    tensions: Vec<f64>,
    displacements: Vec<f64>,
    converged: Vec<bool>,
    status: Vec<&'static str>,
    iterations: Vec<i64>,
    residual: Vec<f64>,
}

impl Recorded {
    fn push<const N: usize>(&mut self, sim: &Simulation<N, Vec<contikin::Slot>>) {
        let s = sim.state();
        self.tip.extend(s.tip_mm.iter());
        self.velocity.extend(s.tip_velocity_mm_per_s.iter());
        let before = self.backbone.len();
        for p in sim.backbone_mm() {
            self.backbone.extend(p.iter());
        }
        self.points = (self.backbone.len() - before) / 3;
        self.tensions.extend(s.tensions_n.iter());
        self.displacements.extend(s.tendon_displacements_mm.iter());
        self.converged.push(s.converged());
        self.status.push(s.status.as_str());
        self.iterations.push(i64::from(s.iterations));
        self.residual.push(s.residual_n);
    }
}

/// Runs the simulation of `robot` over `commands` and `loads` (one per sample), calling
/// `progress(done, total)` and checking Ctrl-C every [`STEPS_PER_CHUNK`] steps.
#[allow(clippy::too_many_arguments)]
pub fn simulate<const N: usize>(
    py: Python<'_>,
    robot: &Robot<N>,
    kind_name: &str,
    commands: Vec<Vec<f64>>,
    loads: Vec<Loads>,
    times: Vec<f64>,
    options: DynamicsOptions,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyDynamicsResult> {
    let rod = Rod::from_robot(robot).map_err(|e| value_error("robot", e))?;
    let kind = if kind_name == "tensions_n" {
        Kind::Tensions
    } else {
        Kind::Displacements
    };
    let command = |row: &[f64]| -> TendonCommand {
        let values: TendonValues = row.iter().copied().collect();
        match kind {
            Kind::Tensions => TendonCommand::TensionsN(values),
            Kind::Displacements => TendonCommand::DisplacementsMm(values),
        }
    };
    let damping: Damping = robot.damping();
    let mut sim = py
        .detach(|| Simulation::new(&rod, damping, options, &command(&commands[0]), &loads[0]))
        .map_err(|e| value_error(kind_name, e))?;
    let mut recorded = Recorded::default();
    recorded.push(&sim);
    let total = times.len() - 1;
    let mut done = 0;
    while done < total {
        let chunk = STEPS_PER_CHUNK.min(total - done);
        py.detach(|| -> Result<(), contikin::Error> {
            for i in done + 1..=done + chunk {
                sim.step(&command(&commands[i]), &loads[i])?;
                recorded.push(&sim);
            }
            Ok(())
        })
        .map_err(|e| value_error(kind_name, e))?;
        done += chunk;
        py.check_signals()?;
        if let Some(p) = progress {
            p.call1((done, total))?;
        }
    }
    let t = times.len();
    let n = robot.n_tendons();
    let m = recorded.points;
    let all_converged = recorded.converged.iter().all(|c| *c);
    let shape2 = |v: Vec<f64>, w: usize| -> Py<PyArray2<f64>> {
        Array2::from_shape_vec((t, w), v)
            .expect("one row per sample")
            .into_pyarray(py)
            .unbind()
    };
    Ok(PyDynamicsResult {
        time_s: Array1::from_vec(times).into_pyarray(py).unbind(),
        tip_mm: shape2(recorded.tip, 3),
        tip_velocity_mm_per_s: shape2(recorded.velocity, 3),
        backbone_mm: Array3::from_shape_vec((t, m, 3), recorded.backbone)
            .expect("one backbone per sample")
            .into_pyarray(py)
            .unbind(),
        tensions_n: shape2(recorded.tensions, n),
        tendon_displacements_mm: shape2(recorded.displacements, n),
        converged: Array1::from_vec(recorded.converged)
            .into_pyarray(py)
            .unbind(),
        status: crate::arrays::names_array(py, &recorded.status)?.unbind(),
        iterations: Array1::from_vec(recorded.iterations)
            .into_pyarray(py)
            .unbind(),
        residual_n: Array1::from_vec(recorded.residual)
            .into_pyarray(py)
            .unbind(),
        all_converged,
        shooting_exponent: sim.shooting_exponent(),
    })
}

/// Refuses a run whose backbones would exceed [`MAX_POINTS`] points (samples times the
/// backbone's points): a `ValueError` saying how many samples fit, not an allocation that
/// aborts the interpreter.
pub fn check_size<const N: usize>(
    rod: &Rod<N>,
    options: &DynamicsOptions,
    samples: usize,
) -> PyResult<()> {
    let points = Simulation::<N, Vec<contikin::Slot>>::backbone_points(rod, options);
    if samples.saturating_mul(points) > MAX_POINTS {
        return Err(value_error(
            "duration_s",
            format!(
                "at most {} samples per call with {points} backbone points each ({MAX_POINTS} points; {samples} asked): split the run, or fewer steps_per_segment",
                MAX_POINTS / points
            ),
        ));
    }
    Ok(())
}

/// The sample times of `duration_s` at `dt_s`: T = duration / dt + 1 (the duration a whole
/// number of steps, to a millionth of a step), at most [`MAX_STEPS`] steps.
pub fn sample_times(duration_s: f64, dt_s: f64) -> PyResult<Vec<f64>> {
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(value_error(
            "dt_s",
            format!("must be finite and > 0 s, got {dt_s}"),
        ));
    }
    if !(duration_s.is_finite() && duration_s >= 0.0) {
        return Err(value_error(
            "duration_s",
            format!("must be finite and >= 0 s, got {duration_s}"),
        ));
    }
    let steps = duration_s / dt_s;
    if steps > MAX_STEPS as f64 {
        return Err(value_error(
            "duration_s",
            format!("at most {MAX_STEPS} steps of dt_s per call, got {steps:.0}"),
        ));
    }
    let whole = steps.round();
    if (steps - whole).abs() > 1e-6 {
        return Err(value_error(
            "duration_s",
            format!("must be a whole number of steps of dt_s = {dt_s} s, got {steps} steps"),
        ));
    }
    Ok((0..=whole as usize).map(|i| i as f64 * dt_s).collect())
}
