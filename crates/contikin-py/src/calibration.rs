//! `contikin.calibrate`: the robot's parameters fitted to measured tips, from Python.

use contikin::nalgebra::Vector3;
use contikin::{Calibration, CalibrationOptions, Group, Loss};

use crate::loads::LoadsArg;
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::IntoPyObjectExt;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{RealArray, python_shape, value_error};
use crate::robot::PyRobot;
use crate::segments::{AnyRobot, dispatch};

/// Reads `(M, width)` values (NaN allowed: such rows are skipped), row-major.
fn table(argument: &str, a: &RealArray<'_>, width: usize) -> PyResult<(Vec<f64>, usize)> {
    let view = a.as_array();
    let shape = view.shape();
    if shape.len() != 2 || shape[1] != width {
        return Err(value_error(
            argument,
            format!("expected shape (M, {width}), got {}", python_shape(shape)),
        ));
    }
    Ok((view.iter().copied().collect(), shape[0]))
}

/// What `contikin.calibrate` found.
#[pyclass(name = "CalibrationResult", module = "contikin", frozen, get_all)]
pub struct PyCalibrationResult {
    /// The calibrated robot (servo offsets as shifted neutral angles): what `Robot.to_toml`
    /// writes and every command takes with `--robot`.
    robot: Py<PyRobot>,
    /// Base frame to measurement frame (4 x 4, mm): identity unless "base_pose" was fitted.
    base_pose: Py<PyArray2<f64>>,
    /// Fitted values by group name: a float ("pulley_radius_mm", "friction_coefficient") or an array (per segment or
    /// tendon; "base_pose": its 6 parameters, the rotation vector in rad then the translation
    /// in mm, whose transform is `base_pose`).
    values: Py<PyDict>,
    /// Standard deviations by group name (the same shapes); inf where the data cannot see it.
    std: Py<PyDict>,
    /// The values the fit started from (the robot's; 0 for offsets and the base pose).
    nominal: Py<PyDict>,
    /// RMS tip error of the fitted samples with the nominal parameters (mm).
    rms_mm_before: f64,
    /// RMS tip error of the fitted samples with the fitted parameters (mm), outliers left out.
    rms_mm: f64,
    /// RMS tip error of the held-out samples (mm, outliers left out), None without `holdout`.
    holdout_rms_mm: Option<f64>,
    /// Each sample's tip error, model minus measured `(M, 3)` (mm); NaN rows were skipped.
    residuals_mm: Py<PyArray2<f64>>,
    /// The same with the nominal parameters `(M, 3)` (mm).
    residuals_mm_before: Py<PyArray2<f64>>,
    /// Rows whose error is beyond 4 robust standard deviations.
    outliers: Py<PyArray1<i64>>,
    /// Rows held out of the fit.
    held_out: Py<PyArray1<i64>>,
    /// What the data could not determine, by parameter name.
    warnings: Vec<String>,
    /// Rows skipped for values that are not finite.
    skipped: usize,
    /// Levenberg-Marquardt iterations.
    iterations: u32,
    /// How the fit ended: "converged", "max-iterations", "interrupted" or "poor-fit".
    status: &'static str,
    /// True when the fit converged within `max_rms_mm`: the only calibration to use.
    converged: bool,
}

#[pymethods]
impl PyCalibrationResult {
    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "CalibrationResult(status='{}', rms_mm_before={:.4}, rms_mm={:.4}, holdout_rms_mm={}, outliers={}, warnings={})",
            self.status,
            self.rms_mm_before,
            self.rms_mm,
            self.holdout_rms_mm
                .map_or("None".to_string(), |v| format!("{v:.4}")),
            self.outliers.bind(py).len().unwrap_or(0),
            self.warnings.len()
        )
    }
}

/// Group name -> value: a float for a one-parameter group, an array otherwise.
fn by_group<'py>(
    py: Python<'py>,
    fit: &[contikin::FittedParameter],
    value: impl Fn(&contikin::FittedParameter) -> f64,
) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    let mut groups: Vec<Group> = Vec::new();
    for p in fit {
        if !groups.contains(&p.group) {
            groups.push(p.group);
        }
    }
    for g in groups {
        let values: Vec<f64> = fit.iter().filter(|p| p.group == g).map(&value).collect();
        let item = match g {
            Group::PulleyRadiusMm | Group::FrictionCoefficient => values[0].into_py_any(py)?,
            _ => Array1::from_vec(values).into_pyarray(py).into_py_any(py)?,
        };
        out.set_item(g.as_str(), item)?;
    }
    Ok(out)
}

fn result<const N: usize>(py: Python<'_>, found: Calibration<N>) -> PyResult<PyCalibrationResult> {
    let table = |rows: &[Option<Vector3<f64>>]| {
        let mut out = Array2::from_elem((rows.len(), 3), f64::NAN);
        for (row, e) in rows.iter().enumerate() {
            if let Some(e) = e {
                for k in 0..3 {
                    out[(row, k)] = e[k];
                }
            }
        }
        out
    };
    let residuals = table(&found.residuals_mm);
    let residuals_before = table(&found.residuals_mm_before);
    let pose = found.base_pose;
    let converged = found.converged();
    Ok(PyCalibrationResult {
        robot: Py::new(
            py,
            PyRobot {
                inner: AnyRobot::from_description(found.robot.clone().into())
                    .map_err(|e| value_error("robot", e))?,
            },
        )?,
        base_pose: Array2::from_shape_fn((4, 4), |(r, c)| pose[(r, c)])
            .into_pyarray(py)
            .unbind(),
        values: by_group(py, &found.parameters, |p| p.value)?.unbind(),
        std: by_group(py, &found.parameters, |p| p.std)?.unbind(),
        nominal: by_group(py, &found.parameters, |p| p.nominal)?.unbind(),
        rms_mm_before: found.rms_mm_before,
        rms_mm: found.rms_mm,
        holdout_rms_mm: found.holdout_rms_mm,
        residuals_mm: residuals.into_pyarray(py).unbind(),
        residuals_mm_before: residuals_before.into_pyarray(py).unbind(),
        outliers: indices(&found.outliers).into_pyarray(py).unbind(),
        held_out: indices(&found.held_out).into_pyarray(py).unbind(),
        warnings: found.warnings,
        skipped: found.skipped,
        iterations: found.iterations,
        status: found.status.as_str(),
        converged,
    })
}

/// Fits the robot's parameters to measured tips: `servo_angles_deg` `(M, n_tendons)` (deg,
/// as commanded), `tips_mm` `(M, 3)` (mm, in the tracker's frame; rows with NaN are skipped
/// and counted). `fit` names the parameter groups: "length_mm", "tendon_radius_mm",
/// "hole_angle_offset_rad" (per segment), "pulley_radius_mm" (one for all) or
/// "pulley_radius_mm/tendon", "servo_offset_deg" (per servo: the angle it really turns to
/// minus the commanded one), "base_pose" (base frame to measurement frame). `loss`: "linear",
/// "huber" or "soft_l1" (robust beyond `loss_scale_mm`); `holdout`: the share of samples held
/// out of the fit and evaluated on its answer. `model="cc"` (constant curvature) or
/// `"statics"` (the load-aware rod under `loads`, a dict of `tip_force_n`, `tip_moment_nmm`
/// and `gravity_mps2`, each `(3,)` in the base frame; the tendons held at the servo angles'
/// shortenings), which also fits "bending_stiffness" (per segment, N mm^2) and
/// "friction_coefficient" (one μ for every tendon: the rows are then taken as commanded in
/// their order, each from the friction history the one before left; a warning says when no
/// servo reverses), and needs the robot's backbone. `progress(iteration, rms_mm)`, when given, is called before each
/// iteration (the GIL released between calls); Ctrl-C is checked there too. A settled fit
/// whose RMS error (mm, inliers) is above `max_rms_mm` has status "poor-fit", not converged.
#[pyfunction]
#[pyo3(signature = (robot, servo_angles_deg, tips_mm, fit = None, model = "cc", loads = None, holdout = 0.0, loss = "soft_l1", loss_scale_mm = 1.0, max_iterations = 100, progress = None, max_rms_mm = 5.0))]
#[allow(clippy::too_many_arguments)]
pub fn calibrate<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    servo_angles_deg: RealArray<'py>,
    tips_mm: RealArray<'py>,
    fit: Option<Bound<'py, PyAny>>,
    model: &str,
    loads: Option<Bound<'py, PyAny>>,
    holdout: f64,
    loss: &str,
    loss_scale_mm: f64,
    max_iterations: i64,
    progress: Option<Bound<'py, PyAny>>,
    max_rms_mm: f64,
) -> PyResult<PyCalibrationResult> {
    let progress = progress.map(Bound::unbind);
    let model = crate::loads::model(
        model,
        &LoadsArg::read(py, loads.as_ref(), Default::default())?,
    )?;
    // One name alone is a list of one; none given, the servo offsets and the pulley radius.
    let fit: Vec<String> = match fit {
        None => vec!["servo_offset_deg".into(), "pulley_radius_mm".into()],
        Some(fit) => match fit.extract::<String>() {
            Ok(one) => vec![one],
            Err(_) => fit.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "fit: expected a list of parameter group names, e.g. ['servo_offset_deg'], got {}",
                    fit.repr().map(|r| r.to_string()).unwrap_or_default()
                ))
            })?,
        },
    };
    let groups = fit
        .iter()
        .map(|name| {
            name.parse::<Group>()
                .map_err(|e| value_error("fit", format!("{e}, got '{name}'")))
        })
        .collect::<PyResult<Vec<Group>>>()?;
    if groups.is_empty() {
        return Err(PyTypeError::new_err(
            "fit: name at least one parameter group",
        ));
    }
    let loss: Loss = loss
        .parse()
        .map_err(|e| value_error("loss", format!("{e}, got '{loss}'")))?;
    let max_iterations =
        crate::arrays::count_arg("max_iterations", max_iterations, 1, 100_000)? as u32;
    let options = CalibrationOptions {
        groups,
        model,
        loss,
        loss_scale_mm,
        holdout,
        max_iterations,
        max_rms_mm,
    };
    dispatch!(&robot.inner, r => {
        let (angles, rows) = table("servo_angles_deg", &servo_angles_deg, r.n_tendons())?;
        let (flat_tips, tip_rows) = table("tips_mm", &tips_mm, 3)?;
        if rows != tip_rows {
            return Err(value_error(
                "tips_mm",
                format!("{tip_rows} rows for {rows} rows of servo angles"),
            ));
        }
        let tips: Vec<Vector3<f64>> = flat_tips
            .chunks_exact(3)
            .map(|p| Vector3::new(p[0], p[1], p[2]))
            .collect();
        // A Python error in the callback (or Ctrl-C) stops the fit and is raised.
        let mut raised: Option<PyErr> = None;
        let found = py.detach(|| {
            contikin::calibrate_with_progress(r, &angles, &tips, &options, |iteration, rms_mm| {
                Python::attach(|py| {
                    let outcome = py.check_signals().and_then(|()| match &progress {
                        Some(f) => f.call1(py, (iteration, rms_mm)).map(|_| ()),
                        None => Ok(()),
                    });
                    match outcome {
                        Ok(()) => true,
                        Err(e) => {
                            raised = Some(e);
                            false
                        }
                    }
                })
            })
        });
        if let Some(e) = raised {
            return Err(e);
        }
        result(py, found.map_err(|e| value_error("calibrate", e))?)
    })
}

/// Sample indices as numpy's index type (int64), as numpy's own functions return them.
fn indices(found: &[usize]) -> Array1<i64> {
    found.iter().map(|&k| k as i64).collect()
}
