//! `contikin.Robot`: the robot description and its per-configuration kinematics.

use contikin::{
    Actuator, Error, MAX_SEGMENTS, MAX_TENDONS_PER_SEGMENT, Robot, RobotDescription, Segment,
    Tendon,
};
use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{IntoPyArray, PyArray2, PyArrayDyn};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::arrays::{
    self, MAX_POINTS, RealArray, copy, count_arg, inverse_map, one_config, per_config, start,
    value_error,
};
use crate::loads::LoadsArg;
use crate::renamed;
use crate::segments::{AnyRobot, dispatch};
use crate::solve::{self, PyBatchResult, PyIkResult, PyTrajectoryResult};

/// Parses a robot file's text with `parse`, naming the format; an unknown key gets the
/// nearest known one.
fn from_text<E: core::fmt::Display>(
    format: &str,
    parsed: Result<RobotDescription, E>,
) -> PyResult<PyRobot> {
    let d = parsed.map_err(|e| {
        value_error(
            &format!("robot {format}"),
            servo_link::text::did_you_mean(&e.to_string()),
        )
    })?;
    let inner =
        AnyRobot::from_description(d).map_err(|e| value_error(&format!("robot {format}"), e))?;
    Ok(PyRobot { inner })
}

/// Parses a setting's name (`"paper"`, `"pass-through"`, ...) with the core's `FromStr`; the
/// message names the setting, its names and the value given.
fn parse_name<T: core::str::FromStr<Err = Error>>(s: &str) -> PyResult<T> {
    s.parse()
        .map_err(|e| PyValueError::new_err(format!("{e}, got '{s}'")))
}

/// Refuses a boolean anywhere in a robot description's dict (`length_mm=True` would read as
/// 1 mm: the schema has no boolean field), naming where: a `TypeError`.
fn no_booleans(path: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
    if value.is_instance_of::<pyo3::types::PyBool>() {
        return Err(pyo3::exceptions::PyTypeError::new_err(format!(
            "{path}: expected a number, got {}",
            value.repr()?
        )));
    }
    if let Ok(d) = value.cast::<PyDict>() {
        for (k, v) in d.iter() {
            no_booleans(&format!("{path}.{k}"), &v)?;
        }
    } else if let Ok(l) = value.cast::<PyList>() {
        for (i, v) in l.iter().enumerate() {
            no_booleans(&format!("{path}[{i}]"), &v)?;
        }
    } else if let Ok(t) = value.cast::<pyo3::types::PyTuple>() {
        for (i, v) in t.iter().enumerate() {
            no_booleans(&format!("{path}[{i}]"), &v)?;
        }
    }
    Ok(())
}

/// One segment of the `Robot(...)` keyword form, read through the same serde schema as the
/// robot files (unknown keys name the nearest known one). The shorthand `hole_angles_rad`
/// (a list of angles, every tendon on `actuator`) stands for the schema's `tendons` list.
fn segment_from_dict(
    index: usize,
    d: &Bound<'_, PyDict>,
    actuator: &Actuator,
    max_tension_n: Option<f64>,
) -> PyResult<Segment> {
    let at = |e: &dyn core::fmt::Display| {
        PyValueError::new_err(format!(
            "segments[{index}]: {}",
            servo_link::text::did_you_mean(&e.to_string())
        ))
    };
    no_booleans(&format!("segments[{index}]"), d.as_any())?;
    let d = d.copy()?;
    if let Some(holes) = d.get_item("hole_angles_rad")? {
        if d.contains("tendons")? {
            return Err(at(
                &"give either 'hole_angles_rad' (every tendon on the robot-wide actuator) or 'tendons', not both",
            ));
        }
        let holes: Vec<f64> = holes
            .extract()
            .map_err(|_| at(&"hole_angles_rad: expected a list of angles (rad)"))?;
        if holes.len() > MAX_TENDONS_PER_SEGMENT {
            let e = Error::TendonCount {
                segment: index,
                count: holes.len(),
                max: MAX_TENDONS_PER_SEGMENT,
            };
            return Err(value_error("robot", e));
        }
        let tendons: Vec<Tendon> = holes
            .into_iter()
            .map(|hole_angle_rad| Tendon {
                max_tension_n,
                ..Tendon::new(hole_angle_rad, *actuator)
            })
            .collect();
        d.del_item("hole_angles_rad")?;
        d.set_item(
            "tendons",
            pythonize::pythonize(d.py(), &tendons).map_err(|e| at(&e))?,
        )?;
    }
    // Validated with the segment's index by Robot::new.
    pythonize::depythonize(d.as_any()).map_err(|e| at(&e))
}

/// A tendon-driven continuum robot of 1 to 4 constant-curvature segments (mm, rad).
#[pyclass(name = "Robot", module = "contikin", frozen)]
pub struct PyRobot {
    pub inner: AnyRobot,
}

impl PyRobot {
    fn dof(&self) -> usize {
        dispatch!(&self.inner, r => r.dof())
    }

    /// Inverse statics of `targets` with the robot's rod: a path (warm-started, with its
    /// progress callback) or an independent batch; the GIL released while solving.
    fn inverse_statics_rows(
        &self,
        py: Python<'_>,
        targets: &[contikin::nalgebra::Vector3<f64>],
        loads: &[contikin::Loads],
        options: &contikin::InverseStaticsOptions,
        single: bool,
        (path, previous): (Option<Option<&Py<PyAny>>>, Option<&Bound<'_, PyAny>>),
    ) -> PyResult<crate::statics::PyInverseStaticsResult> {
        use crate::statics::{PyInverseStaticsResult, solve_inverse_rows};
        let along_path = path.is_some();
        dispatch!(&self.inner, r => {
            // The core checks the options and the robot's rod here.
            let inverse = contikin::InverseStatics::new(r, *options).map_err(|e| match e {
                contikin::Error::BadOption { .. } => crate::arrays::option_error(e),
                e => value_error("robot", e),
            })?;
            let start = crate::statics::Previous::read(previous, targets.len(), r.n_tendons())?;
            let found = py.detach(|| solve_inverse_rows(&inverse, targets, loads, path, &start))?;
            let limits = crate::statics::tension_limits(r);
            let what = if along_path { "solve_trajectory" } else { "inverse_statics" };
            // Each tendon's largest tension along it: with friction, inside a let-out one.
            let largest: Vec<_> = found.iter().map(|f| f.statics.largest_tensions_n()).collect();
            let rows = largest
                .iter()
                .zip(&found)
                .map(|(l, f)| (l.as_slice(), f.statics.over_limit.as_slice()));
            crate::statics::warn_over_limit(py, what, rows, &limits)?;
            PyInverseStaticsResult::new(py, r, &found, single, along_path)
        })
    }
}

/// A robot file's table given as a dict (`backbone=`, `damping=`), read by the files' own
/// schema: booleans refused, an unknown key named with the nearest one.
fn schema_dict<T: serde::de::DeserializeOwned>(
    name: &str,
    dict: Option<&Bound<'_, PyDict>>,
) -> PyResult<Option<T>> {
    let Some(d) = dict else {
        return Ok(None);
    };
    no_booleans(name, d.as_any())?;
    pythonize::depythonize::<T>(d.as_any())
        .map(Some)
        .map_err(|e| {
            PyValueError::new_err(format!(
                "{name}: {}",
                servo_link::text::did_you_mean(&e.to_string())
            ))
        })
}

#[pymethods]
impl PyRobot {
    /// A robot from segment descriptions (the robot files' schema, see `contikin.schema`):
    /// each a dict with `length_mm`, `tendon_radius_mm`, `bend_limit_rad` (in (0, pi]),
    /// `tendons` or the shorthand `hole_angles_rad` (3 to 8 angles, every tendon on the
    /// actuator the other arguments give: pulley radius in mm, servo neutral, range in deg,
    /// speed in deg/s, rated load `max_tension_n` in N), and optionally `mass_g` and its own
    /// `backbone`. `backbone` (a dict: `youngs_modulus_mpa`, `poisson_ratio`, `radius_mm`, or
    /// the four stiffnesses) is every other segment's, for the statics. `damping` (a dict:
    /// `bending_torsion_nmm2s` in N mm^2 s, `shear_extension_ns` in N s, `drag_kg_per_m2` in
    /// kg/m^2; each 0 when left out) is the damping of its motion, for `simulate`.
    #[new]
    #[pyo3(signature = (segments, convention = "paper", coupling = "uncoupled", pulley_radius_mm = 25.5, servo_neutral_deg = 90.0, servo_range_deg = (0.0, 180.0), servo_speed_deg_per_s = contikin::MG996R_SPEED_DEG_PER_S, backbone = None, max_tension_n = None, damping = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        segments: &Bound<'_, PyList>,
        convention: &str,
        coupling: &str,
        pulley_radius_mm: f64,
        servo_neutral_deg: f64,
        servo_range_deg: (f64, f64),
        servo_speed_deg_per_s: f64,
        backbone: Option<&Bound<'_, PyDict>>,
        max_tension_n: Option<f64>,
        damping: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let actuator = Actuator {
            pulley_radius_mm,
            neutral_deg: servo_neutral_deg,
            direction: Default::default(),
            min_deg: servo_range_deg.0,
            max_deg: servo_range_deg.1,
            speed_deg_per_s: servo_speed_deg_per_s,
        };
        if segments.is_empty() || segments.len() > MAX_SEGMENTS {
            let e = Error::SegmentsOutOfRange {
                found: segments.len(),
                max: MAX_SEGMENTS,
            };
            return Err(value_error("segments", e));
        }
        let backbone = schema_dict::<contikin::BackboneDescription>("backbone", backbone)?;
        let damping = schema_dict::<contikin::Damping>("damping", damping)?;
        let mut description = RobotDescription {
            segments: Default::default(),
            convention: parse_name(convention)?,
            coupling: parse_name(coupling)?,
            backbone,
            damping,
        };
        for (i, item) in segments.iter().enumerate() {
            let d = item.cast::<PyDict>().map_err(|_| {
                pyo3::exceptions::PyTypeError::new_err(format!("segments[{i}]: expected a dict"))
            })?;
            let _ = description
                .segments
                .push(segment_from_dict(i, d, &actuator, max_tension_n)?);
        }
        let inner = AnyRobot::from_description(description).map_err(|e| value_error("robot", e))?;
        Ok(Self { inner })
    }

    /// This robot as built with actuator errors: every pulley `pulley_factor` times its
    /// radius, servo `i` (tendon order) turned `servo_offsets_deg[i]` (deg) more than
    /// commanded (its neutral angle that much lower; servos past the list left alone). For
    /// simulated robots and calibration tests.
    fn with_actuator_errors(
        &self,
        pulley_factor: f64,
        servo_offsets_deg: Vec<f64>,
    ) -> PyResult<Self> {
        let built = self
            .inner
            .description()
            .with_actuator_errors(pulley_factor, &servo_offsets_deg);
        let inner = AnyRobot::from_description(built).map_err(|e| value_error("robot", e))?;
        Ok(Self { inner })
    }

    /// The paper's robot: two 155 mm segments, tendons 22 mm from the axis at 90/210/330 deg,
    /// theta in [0, pi/2], 25.5 mm pulleys, servos neutral at 90 deg, the paper's conventions.
    #[staticmethod]
    fn paper() -> Self {
        Self {
            inner: AnyRobot::S2(Robot::paper()),
        }
    }

    /// The tendon robot of Till, Aloi & Rucker's public dynamics example (IJRR 2019): one
    /// 714.4 mm steel rod (E = 207 GPa, radius 0.675 mm, 34 g), its tendon 15.06 mm from the
    /// axis at hole angle 0 (EA 9324 N), two more holes at 120 and 240 deg (let them out: his
    /// robot has none), and his damping (bending_torsion_nmm2s 500, drag_kg_per_m2 1e-4).
    #[staticmethod]
    fn till_tendon_robot() -> Self {
        Self {
            inner: AnyRobot::S1(Robot::till_tendon_robot()),
        }
    }

    /// The robot of tdcr-modeling (Rao et al. 2021), the published reference of the
    /// statics: two 100 mm segments, tendons at 8 mm and 6 mm, holes at 90, -30 and 210 deg,
    /// a weightless NiTi backbone (E = 60 GPa, nu = 0.3, radius 0.5 mm).
    #[staticmethod]
    fn tdcr_modeling() -> Self {
        Self {
            inner: AnyRobot::S2(Robot::tdcr_modeling()),
        }
    }

    /// A robot from a TOML description (the format `to_toml` writes).
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<Self> {
        // toml's own message draws the line with a caret under it; one line is kept: the
        // message and where it is.
        let parsed = toml::from_str::<RobotDescription>(text).map_err(|e| {
            let line = e
                .span()
                .map(|s| text[..s.start.min(text.len())].lines().count().max(1));
            match line {
                Some(line) => format!("line {line}: {}", e.message().trim()),
                None => e.message().trim().to_string(),
            }
        });
        from_text("TOML", parsed)
    }

    /// A robot from a JSON description (the format `to_json` writes).
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        from_text("JSON", serde_json::from_str::<RobotDescription>(text))
    }

    /// The description as TOML.
    fn to_toml(&self) -> PyResult<String> {
        toml::to_string(&self.inner.description()).map_err(|e| value_error("robot", e))
    }

    /// Pickling (for worker processes, e.g. a Dask cluster): the robot travels as its TOML,
    /// which round-trips every number exactly.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let from_toml = py.get_type::<PyRobot>().getattr("from_toml")?;
        Ok((from_toml, (self.to_toml()?,)))
    }

    /// The description as JSON.
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(&self.inner.description()).map_err(|e| value_error("robot", e))
    }

    /// Number of segments.
    #[getter]
    fn n_segments(&self) -> usize {
        self.dof() / 2
    }

    /// Number of configuration variables (phi, theta per segment).
    #[getter(dof)]
    fn dof_py(&self) -> usize {
        self.dof()
    }

    /// Number of tendons (and servos).
    #[getter]
    fn n_tendons(&self) -> usize {
        dispatch!(&self.inner, r => r.n_tendons())
    }

    /// `"paper"` or `"torsion-free"`.
    #[getter]
    fn convention(&self) -> &'static str {
        dispatch!(&self.inner, r => r.convention()).as_str()
    }

    /// `"uncoupled"` or `"pass-through"`.
    #[getter]
    fn coupling(&self) -> &'static str {
        dispatch!(&self.inner, r => r.coupling()).as_str()
    }

    /// Segment lengths added up (mm): nothing farther from the base is reachable.
    #[getter]
    fn reach_mm(&self) -> f64 {
        dispatch!(&self.inner, r => r.reach_mm())
    }

    /// The segments, base first, as the robot files hold them: dicts with `length_mm`,
    /// `tendon_radius_mm`, `bend_limit_rad` and `tendons` (each with `hole_angle_rad` and its
    /// `actuator`). `Robot(robot.segments, robot.convention, robot.coupling)` rebuilds the robot.
    #[getter]
    fn segments<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        pythonize::pythonize(py, &self.inner.description().segments)
            .map_err(|e| value_error("segments", e))
    }

    /// The robot-wide backbone (for the statics) as a dict, or None: what `backbone=` took.
    #[getter]
    fn backbone_description<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.inner
            .description()
            .backbone
            .map(|b| pythonize::pythonize(py, &b).map_err(|e| value_error("backbone", e)))
            .transpose()
    }

    /// The damping of its motion (for `simulate`) as a dict, or None: what `damping=` took.
    #[getter]
    fn damping<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.inner
            .description()
            .damping
            .map(|d| pythonize::pythonize(py, &d).map_err(|e| value_error("damping", e)))
            .transpose()
    }

    /// The dynamics (the Cosserat rod with tendons in time, Till, Aloi & Rucker 2019):
    /// `duration_s` (s, a whole number of steps) in implicit BDF-alpha steps of `dt_s` (s),
    /// from the static equilibrium of the first commands and loads. Give exactly one of
    /// `tensions_n` (N), `tendon_displacements_mm` (mm, positive = pulled in; each tendon
    /// taut or slack) or `servo_angles_deg` (deg), each `(n_tendons,)` held, `(T,
    /// n_tendons)` with T = duration_s / dt_s + 1 (one row per sample time t = i dt_s) or a
    /// callable of t (s) returning `(n_tendons,)`. `loads`: the dict `statics` takes, each
    /// `(3,)`, `(T, 3)` or a callable of t. The damping is the robot's (`damping=`).
    /// `alpha` in [-0.3, 0] (0: BDF2), `steps_per_segment` arc-length steps (order 6).
    /// `progress(done, total)` is called every 100 steps and Ctrl-C checked; the GIL is
    /// released while stepping. Needs a backbone stiffness. At most 10 million backbone points
    /// per call (samples times the backbone's points).
    #[pyo3(signature = (duration_s, dt_s, tensions_n = None, tendon_displacements_mm = None, servo_angles_deg = None, loads = None, alpha = 0.0, steps_per_segment = 12, progress = None))]
    #[allow(clippy::too_many_arguments)]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        duration_s: f64,
        dt_s: f64,
        tensions_n: Option<Bound<'py, PyAny>>,
        tendon_displacements_mm: Option<Bound<'py, PyAny>>,
        servo_angles_deg: Option<Bound<'py, PyAny>>,
        loads: Option<Bound<'py, PyAny>>,
        alpha: f64,
        steps_per_segment: i64,
        progress: Option<Bound<'py, PyAny>>,
    ) -> PyResult<crate::dynamics::PyDynamicsResult> {
        let times = crate::dynamics::sample_times(duration_s, dt_s)?;
        let steps_per_segment = crate::arrays::count_arg(
            "steps_per_segment",
            steps_per_segment,
            1,
            contikin::MAX_DYNAMICS_STEPS,
        )?;
        let options = contikin::DynamicsOptions {
            dt_s,
            alpha,
            steps_per_segment,
            ..contikin::DynamicsOptions::default()
        };
        options.validate().map_err(|e| value_error("simulate", e))?;
        let loads = crate::dynamics::sampled_loads(py, loads.as_ref(), &times)?;
        let (name, given) = match (tensions_n, tendon_displacements_mm, servo_angles_deg) {
            (Some(t), None, None) => ("tensions_n", t),
            (None, Some(d), None) => ("tendon_displacements_mm", d),
            (None, None, Some(a)) => ("servo_angles_deg", a),
            _ => {
                return Err(pyo3::exceptions::PyTypeError::new_err(
                    "simulate() takes exactly one of tensions_n, tendon_displacements_mm and servo_angles_deg",
                ));
            }
        };
        dispatch!(&self.inner, r => {
            let rod = contikin::Rod::from_robot(r).map_err(|e| value_error("robot", e))?;
            crate::dynamics::check_size(&rod, &options, times.len())?;
            let rows = crate::dynamics::sampled(py, name, &given, r.n_tendons(), &times)?;
            let (kind, rows) = if name == "servo_angles_deg" {
                let shortenings = rows
                    .iter()
                    .zip(&times)
                    .map(|(row, t)| {
                        r.tendon_displacements_from_servo_angles(row)
                            .map(|d| d.to_vec())
                            .map_err(|e| value_error(&format!("servo_angles_deg at t = {t} s"), e))
                    })
                    .collect::<PyResult<Vec<_>>>()?;
                ("tendon_displacements_mm", shortenings)
            } else {
                (name, rows)
            };
            crate::dynamics::simulate(py, r, kind, rows, loads, times, options, progress.as_ref())
        })
    }

    /// Load-aware statics (the Cosserat rod with tendons): give exactly one of `tensions_n`
    /// (N), `tendon_displacements_mm` (mm, positive = pulled in; the tensions are then found,
    /// each tendon taut or slack) or `servo_angles_deg` (deg, through the pulleys), of shape
    /// `(n_tendons,)` or `(N, n_tendons)`. `loads`: a dict of `tip_force_n` (N),
    /// `tip_moment_nmm` (N mm) and `gravity_mps2` (m/s^2, acting on each segment's `mass_g`),
    /// base frame, each `(3,)` for every row or `(N, 3)`. Needs a backbone stiffness
    /// (`backbone=` or the robot file's `[backbone]`). Rows are solved in parallel with the
    /// GIL released. `tip_compliance=True` also returns each answer's tip compliance (mm/N,
    /// the tendons held: displacements or servo angles only). With tendon friction
    /// (`friction_coefficient`), `previous=` (an earlier result: one solve for every row, or
    /// one per row) is where the tendons come from: they stick where their servos did not
    /// move and slide from there where they did; without it, each is pulled from rest (see
    /// `hysteresis` for a path). `turn_loads=False` solves Rucker & Webster's model as
    /// published (and as tdcr-modeling implements it), in which a tendon running on past a
    /// disk where the strains jump turns there without loading it: for comparisons with those
    /// references only (that model is not conservative). (The keywords `tip_force_n=` ... are
    /// deprecated: use `loads`.)
    #[pyo3(signature = (tensions_n = None, tendon_displacements_mm = None, servo_angles_deg = None, loads = None, *, tip_compliance = false, previous = None, turn_loads = true, tip_force_n = None, tip_moment_nmm = None, gravity_mps2 = None))]
    #[allow(clippy::too_many_arguments)]
    fn statics<'py>(
        &self,
        py: Python<'py>,
        tensions_n: Option<RealArray<'py>>,
        tendon_displacements_mm: Option<RealArray<'py>>,
        servo_angles_deg: Option<RealArray<'py>>,
        loads: Option<Bound<'py, PyAny>>,
        tip_compliance: bool,
        previous: Option<Bound<'py, PyAny>>,
        turn_loads: bool,
        tip_force_n: Option<RealArray<'py>>,
        tip_moment_nmm: Option<RealArray<'py>>,
        gravity_mps2: Option<RealArray<'py>>,
    ) -> PyResult<crate::statics::PyStaticsResult> {
        use crate::statics::{PyStaticsResult, drive, solve_rows};
        let loads = LoadsArg::read(
            py,
            loads.as_ref(),
            [tip_force_n, tip_moment_nmm, gravity_mps2],
        )?;
        dispatch!(&self.inner, r => {
            let rod = contikin::Rod::from_robot(r).map_err(|e| value_error("robot", e))?;
            let rod = if turn_loads { rod } else { rod.as_published() };
            let (drive, single) = drive(r, tensions_n.as_ref(), tendon_displacements_mm.as_ref(), servo_angles_deg.as_ref())?;
            if tip_compliance && matches!(drive, crate::statics::Drive::Tensions(_)) {
                return Err(pyo3::exceptions::PyValueError::new_err(
                    "tip_compliance: the compliance with the tendons holding their lengths needs tendon_displacements_mm or servo_angles_deg, not tensions_n",
                ));
            }
            let loads = loads.rows(drive.rows().len())?;
            let previous = crate::statics::Previous::read(previous.as_ref(), drive.rows().len(), r.n_tendons())?;
            let solved = py.detach(|| solve_rows(&rod, &drive, &loads, tip_compliance, &previous))?;
            let limits = crate::statics::tension_limits(r);
            let rows = solved.tendon_rows(r.n_tendons());
            crate::statics::warn_over_limit(py, "statics", rows, &limits)?;
            PyStaticsResult::new(py, solved, single, r.n_tendons())
        })
    }

    /// The statics along a path of commands `(T, n_tendons)` (exactly one of `tensions_n`,
    /// `tendon_displacements_mm`, `servo_angles_deg`, as in `statics`), in order, each row
    /// from the one before: with tendon friction, the hysteresis loop a back-and-forth path
    /// traces (the tendons stick and slip, each row's tensions depending on the way it was
    /// approached). `previous` is where the path starts from (a one-solve result; default:
    /// the tendons pulled from rest). `loads` as in `statics`, `(3,)` or `(T, 3)`. Returns
    /// the `StaticsResult` of every row; its last row's `friction_history` goes on.
    #[pyo3(signature = (tensions_n = None, tendon_displacements_mm = None, servo_angles_deg = None, loads = None, *, previous = None))]
    fn hysteresis<'py>(
        &self,
        py: Python<'py>,
        tensions_n: Option<RealArray<'py>>,
        tendon_displacements_mm: Option<RealArray<'py>>,
        servo_angles_deg: Option<RealArray<'py>>,
        loads: Option<Bound<'py, PyAny>>,
        previous: Option<Bound<'py, PyAny>>,
    ) -> PyResult<crate::statics::PyStaticsResult> {
        use crate::statics::{PyStaticsResult, drive, solve_path};
        let loads = LoadsArg::read(py, loads.as_ref(), [None, None, None])?;
        dispatch!(&self.inner, r => {
            let rod = contikin::Rod::from_robot(r).map_err(|e| value_error("robot", e))?;
            let (drive, _) = drive(r, tensions_n.as_ref(), tendon_displacements_mm.as_ref(), servo_angles_deg.as_ref())?;
            let loads = loads.rows(drive.rows().len())?;
            let start = crate::statics::Previous::read(previous.as_ref(), 1, r.n_tendons())?;
            if matches!(start, crate::statics::Previous::PerRow(_)) {
                return Err(value_error("previous", "a one-solve result: the path starts from one state"));
            }
            let solved = py.detach(|| solve_path(&rod, &drive, &loads, &start))?;
            let limits = crate::statics::tension_limits(r);
            crate::statics::warn_over_limit(py, "hysteresis", solved.tendon_rows(r.n_tendons()), &limits)?;
            PyStaticsResult::new(py, solved, false, r.n_tendons())
        })
    }

    /// This robot with friction coefficient `friction_coefficient` (dimensionless, 0 to 2)
    /// between every tendon and its guides: a number for all, or one per tendon (robot
    /// order). Robot files give it per tendon (`friction_coefficient`).
    fn with_friction(&self, friction_coefficient: &Bound<'_, PyAny>) -> PyResult<Self> {
        let n = self.n_tendons();
        let values: Vec<f64> = match friction_coefficient.extract::<f64>() {
            Ok(mu) if !friction_coefficient.is_instance_of::<pyo3::types::PyBool>() => vec![mu; n],
            _ => friction_coefficient.extract().map_err(|_| {
                pyo3::exceptions::PyTypeError::new_err(
                    "friction_coefficient: expected a number or a list of one per tendon",
                )
            })?,
        };
        if values.len() != n {
            return Err(value_error(
                "friction_coefficient",
                format!("expected {n} values (one per tendon), got {}", values.len()),
            ));
        }
        Ok(Self {
            inner: with_friction_coefficients(&self.inner, &values)?,
        })
    }

    /// The tendon commands (and servo angles) that put the tip on `target_mm` (mm, `(3,)` or
    /// `(N, 3)`, solved independently in parallel) under `loads` (the dict `statics` takes;
    /// each `(3,)` for every target or `(N, 3)`), every tendon at `min_tension_n` (N) or
    /// more: the least total tension for each segment's bend, the remaining freedom resolved
    /// by the least change from the constant-curvature answer, whose miss under the same loads
    /// is `cc_miss_mm`. Needs a backbone stiffness. With tendon friction, `previous=` (an
    /// earlier `StaticsResult` or `InverseStaticsResult`: one for every target, or one per
    /// target) is where the move starts: the commands then put the tip on target with each
    /// tendon sticking or sliding the way the move takes it (without it, pulled from rest).
    /// (The keywords `tip_force_n=` ... are deprecated: use `loads`.)
    #[pyo3(signature = (target_mm, loads = None, tolerance_mm = 1e-3, min_tension_n = 0.1, *, previous = None, tip_force_n = None, tip_moment_nmm = None, gravity_mps2 = None))]
    #[allow(clippy::too_many_arguments)]
    fn inverse_statics<'py>(
        &self,
        py: Python<'py>,
        target_mm: RealArray<'py>,
        loads: Option<Bound<'py, PyAny>>,
        tolerance_mm: f64,
        min_tension_n: f64,
        previous: Option<Bound<'py, PyAny>>,
        tip_force_n: Option<RealArray<'py>>,
        tip_moment_nmm: Option<RealArray<'py>>,
        gravity_mps2: Option<RealArray<'py>>,
    ) -> PyResult<crate::statics::PyInverseStaticsResult> {
        let loads = LoadsArg::read(
            py,
            loads.as_ref(),
            [tip_force_n, tip_moment_nmm, gravity_mps2],
        )?;
        let (targets, single) = arrays::points("target_mm", &target_mm)?;
        let loads = loads.rows(targets.len())?;
        let options = inverse_statics_options(tolerance_mm, min_tension_n, true);
        self.inverse_statics_rows(
            py,
            &targets,
            &loads,
            &options,
            single,
            (None, previous.as_ref()),
        )
    }

    /// Frames of the disks along the backbone of one configuration `(dof,)`, as 4 x 4
    /// matrices (mm): `(n_segments * disks_per_segment + 1, 4, 4)`, base first. Torsion-free:
    /// a tendon hole at angle psi and radius d sits at `frame @ (d cos psi, d sin psi, 0, 1)`.
    #[pyo3(signature = (q, disks_per_segment = 5))]
    fn disk_frames<'py>(
        &self,
        py: Python<'py>,
        q: RealArray<'py>,
        disks_per_segment: i64,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let per_segment = MAX_POINTS / 16 / self.n_segments();
        let disks_per_segment = count_arg("disks_per_segment", disks_per_segment, 1, per_segment)?;
        let frames = dispatch!(&self.inner, r => {
            let c = one_config("q", &q)?;
            r.disk_frames(&c, disks_per_segment).map(|f| f.to_homogeneous()).collect::<Vec<_>>()
        });
        let mut data = Vec::with_capacity(frames.len() * 16);
        for m in &frames {
            for i in 0..16 {
                data.push(m[(i / 4, i % 4)]);
            }
        }
        let array =
            ArrayD::from_shape_vec(IxDyn(&[frames.len(), 4, 4]), data).expect("16 per frame");
        Ok(array.into_pyarray(py))
    }

    /// Bend limits theta_max per segment (rad).
    #[getter]
    fn bend_limits_rad(&self) -> Vec<f64> {
        dispatch!(&self.inner, r => r.segments().iter().map(|s| s.bend_limit_rad).collect())
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot(n_segments={}, n_tendons={}, convention={:?}, coupling={:?})",
            self.n_segments(),
            self.n_tendons(),
            self.convention(),
            self.coupling()
        )
    }

    /// Tip position (mm): `(3,)` for one configuration `(dof,)`, `(N, 3)` for `(N, dof)`.
    fn position<'py>(
        &self,
        py: Python<'py>,
        q: RealArray<'py>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        dispatch!(&self.inner, r => per_config(py, &q, &[3], |c, out| copy(out, r.tip_position(c).as_slice())))
    }

    /// Tip frame as a 4 x 4 homogeneous matrix (mm): `(4, 4)` or `(N, 4, 4)`.
    fn pose<'py>(
        &self,
        py: Python<'py>,
        q: RealArray<'py>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        dispatch!(&self.inner, r => per_config(py, &q, &[4, 4], |c, out| {
            let m = r.tip_pose(c).to_homogeneous();
            for (i, v) in out.iter_mut().enumerate() {
                *v = m[(i / 4, i % 4)];
            }
            Ok(())
        }))
    }

    /// Position Jacobian d(tip)/d(q) (mm/rad) in the robot's convention, columns in the
    /// order (phi1, theta1, phi2, ...): `(3, dof)` or `(N, 3, dof)`.
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: RealArray<'py>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let dof = self.dof();
        dispatch!(&self.inner, r => per_config(py, &q, &[3, dof], |c, out| {
            let j = r.jacobian(c);
            for (i, v) in out.iter_mut().enumerate() {
                *v = j.get(i / dof, i % dof);
            }
            Ok(())
        }))
    }

    /// Tendon length changes l - l_i (mm, positive = shortened), paper eqs. (6)-(7):
    /// `(n_tendons,)` or `(N, n_tendons)`.
    fn tendon_displacements<'py>(
        &self,
        py: Python<'py>,
        q: RealArray<'py>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = self.n_tendons();
        dispatch!(&self.inner, r => per_config(py, &q, &[n], |c, out| copy(out, &r.tendon_displacements_mm(c))))
    }

    /// Servo angles (deg), paper eq. (8): `(n_tendons,)` or `(N, n_tendons)`. With `check`,
    /// an angle outside its servo's range raises ValueError naming the tendon.
    #[pyo3(signature = (q, check = true))]
    fn servo_angles<'py>(
        &self,
        py: Python<'py>,
        q: RealArray<'py>,
        check: bool,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = self.n_tendons();
        dispatch!(&self.inner, r => per_config(py, &q, &[n], |c, out| {
            if check {
                copy(out, &r.servo_angles_deg(c)?)
            } else {
                copy(out, &r.servo_angles_unchecked_deg(c))
            }
        }))
    }

    /// Points along the backbone (mm) of one configuration: `(n_segments * points_per_segment
    /// + 1, 3)`, base first.
    #[pyo3(signature = (q, points_per_segment = 20))]
    fn backbone<'py>(
        &self,
        py: Python<'py>,
        q: RealArray<'py>,
        points_per_segment: i64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let per_segment = MAX_POINTS / self.n_segments();
        let points_per_segment =
            count_arg("points_per_segment", points_per_segment, 1, per_segment)?;
        let config = dispatch!(&self.inner, r => {
            let c = one_config("q", &q)?;
            r.backbone(&c, points_per_segment).collect::<Vec<_>>()
        });
        let mut out = numpy::ndarray::Array2::zeros((config.len(), 3));
        for (mut row, p) in out.rows_mut().into_iter().zip(&config) {
            row[0] = p.x;
            row[1] = p.y;
            row[2] = p.z;
        }
        Ok(out.into_pyarray(py))
    }

    /// The configuration whose tendon length changes fit `displacements_mm` (mm) best:
    /// `(n_tendons,)` gives `(dof,)`, `(N, n_tendons)` gives `(N, dof)`. (`displacements` is
    /// the deprecated name.)
    #[pyo3(signature = (displacements_mm = None, *, displacements = None))]
    fn config_from_tendons<'py>(
        &self,
        py: Python<'py>,
        displacements_mm: Option<RealArray<'py>>,
        displacements: Option<RealArray<'py>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let displacements = renamed::required(
            py,
            "config_from_tendons",
            ("displacements_mm", displacements_mm),
            ("displacements", displacements),
        )?;
        let n = self.n_tendons();
        dispatch!(&self.inner, r => inverse_map(py, n, "displacements_mm", &displacements, |row| {
            r.config_from_tendon_displacements(row).map(|fit| fit.config)
        }))
    }

    /// The configuration that servo angles `angles_deg` (deg) produce: shapes as
    /// `config_from_tendons`. (`angles` is the deprecated name.)
    #[pyo3(signature = (angles_deg = None, *, angles = None))]
    fn config_from_servo_angles<'py>(
        &self,
        py: Python<'py>,
        angles_deg: Option<RealArray<'py>>,
        angles: Option<RealArray<'py>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let angles = renamed::required(
            py,
            "config_from_servo_angles",
            ("angles_deg", angles_deg),
            ("angles", angles),
        )?;
        let n = self.n_tendons();
        dispatch!(&self.inner, r => inverse_map(py, n, "angles_deg", &angles, |row| {
            r.config_from_servo_angles(row).map(|fit| fit.config)
        }))
    }

    /// Inverse kinematics of one target `target_mm` (mm). `solver`: `"robust"` (default;
    /// damped least squares with restarts, inside the bend limits) or `"paper"` (eq. 12 as
    /// published). (`target`, `tol` and `max_iter` are the deprecated names of `target_mm`,
    /// `tolerance_mm` and `max_iterations`.)
    #[pyo3(signature = (target_mm = None, q0 = None, solver = "robust", tolerance_mm = 1e-6, max_iterations = 100, max_restarts = 12, *, target = None, tol = None, max_iter = None))]
    #[allow(clippy::too_many_arguments)]
    fn ik<'py>(
        &self,
        py: Python<'py>,
        target_mm: Option<RealArray<'py>>,
        q0: Option<RealArray<'py>>,
        solver: &str,
        tolerance_mm: f64,
        max_iterations: i64,
        max_restarts: i64,
        target: Option<RealArray<'py>>,
        tol: Option<f64>,
        max_iter: Option<i64>,
    ) -> PyResult<PyIkResult> {
        let target = renamed::required(py, "ik", ("target_mm", target_mm), ("target", target))?;
        let target = arrays::point("target_mm", &target)?;
        let tol = renamed::keyword(py, ("tolerance_mm", tolerance_mm, 1e-6), ("tol", tol))?;
        let max_iterations = renamed::keyword(
            py,
            ("max_iterations", max_iterations, 100),
            ("max_iter", max_iter),
        )?;
        let solver = solve::solver(solver, tol, max_iterations, max_restarts, self.reach_mm())?;
        dispatch!(&self.inner, r => {
            let q0 = start(q0.as_ref())?;
            Ok(PyIkResult::new(py, &r.solve_with(&target, q0.as_ref(), &solver)))
        })
    }

    /// Solves `points_mm` `(N, 3)` (mm) in order, each warm-started from the previous answer
    /// (the paper's method for trajectories). The GIL is released while solving; every 1024
    /// points `progress(done, total)` is called (when given) and Ctrl-C is checked, so a long
    /// path can show a progress bar and be interrupted without changing the answer.
    ///
    /// `model="cc"` (default): constant-curvature inverse kinematics, a `TrajectoryResult`;
    /// `tolerance_mm` defaults to 1e-6. `model="statics"`: the load-aware inverse statics of
    /// `inverse_statics` at every point under the loads (`(3,)` or `(N, 3)`), each started from
    /// the point before, an `InverseStaticsResult` with `(N, ...)` rows (`cc_miss_mm` is
    /// None); `tolerance_mm` defaults to 1e-3, and `q0`, `solver`, `max_iterations` and
    /// `max_restarts` do not apply. Both results share the names of what both models answer
    /// (`converged`, `status`, `iterations`, `residual_mm`, `servo_angles_deg`,
    /// `servo_angles_in_range`, `max_servo_step_deg`, `all_converged`). (`points`, `tol` and
    /// `max_iter` are deprecated names.)
    #[pyo3(signature = (points_mm = None, q0 = None, solver = "robust", tolerance_mm = None, max_iterations = 100, max_restarts = 12, *, points = None, tol = None, max_iter = None, progress = None, model = "cc", loads = None, min_tension_n = 0.1, tip_force_n = None, tip_moment_nmm = None, gravity_mps2 = None))]
    #[allow(clippy::too_many_arguments)]
    fn solve_trajectory<'py>(
        &self,
        py: Python<'py>,
        points_mm: Option<RealArray<'py>>,
        q0: Option<RealArray<'py>>,
        solver: &str,
        tolerance_mm: Option<f64>,
        max_iterations: i64,
        max_restarts: i64,
        points: Option<RealArray<'py>>,
        tol: Option<f64>,
        max_iter: Option<i64>,
        progress: Option<Bound<'py, PyAny>>,
        model: &str,
        loads: Option<Bound<'py, PyAny>>,
        min_tension_n: f64,
        tip_force_n: Option<RealArray<'py>>,
        tip_moment_nmm: Option<RealArray<'py>>,
        gravity_mps2: Option<RealArray<'py>>,
    ) -> PyResult<Py<PyAny>> {
        let loads = LoadsArg::read(
            py,
            loads.as_ref(),
            [tip_force_n, tip_moment_nmm, gravity_mps2],
        )?;
        let points = renamed::required(
            py,
            "solve_trajectory",
            ("points_mm", points_mm),
            ("points", points),
        )?;
        let (targets, _) = arrays::points("points_mm", &points)?;
        let progress = progress.map(Bound::unbind);
        let statics = matches!(
            crate::loads::model(model, &loads)?,
            contikin::Model::Statics(_)
        );
        // Read once; its default depends on the model.
        let tolerance_mm = renamed::keyword(
            py,
            ("tolerance_mm", tolerance_mm, None),
            ("tol", tol.map(Some)),
        )?;
        let max_iterations = renamed::keyword(
            py,
            ("max_iterations", max_iterations, 100),
            ("max_iter", max_iter),
        )?;
        if statics {
            if q0.is_some() {
                return Err(value_error(
                    "q0",
                    "applies to model=\"cc\"; the statics start from the CC answer",
                ));
            }
            // Options of the CC solvers are refused, not ignored.
            for (name, given) in [
                ("solver", solver != "robust"),
                ("max_iterations", max_iterations != 100),
                ("max_restarts", max_restarts != 12),
            ] {
                if given {
                    return Err(value_error(
                        name,
                        "applies to model=\"cc\" (the statics' inverse has its own solver)",
                    ));
                }
            }
            let tolerance_mm = tolerance_mm.unwrap_or(1e-3);
            let loads = loads.rows(targets.len())?;
            let options = inverse_statics_options(tolerance_mm, min_tension_n, false);
            let found = self.inverse_statics_rows(
                py,
                &targets,
                &loads,
                &options,
                false,
                (Some(progress.as_ref()), None),
            )?;
            return Ok(Py::new(py, found)?.into_any());
        }
        let solver = solve::solver(
            solver,
            tolerance_mm.unwrap_or(1e-6),
            max_iterations,
            max_restarts,
            self.reach_mm(),
        )?;
        dispatch!(&self.inner, r => {
            let q0 = start(q0.as_ref())?;
            let solved = py.detach(|| solve::trajectory_with_progress(r, &targets, q0.as_ref(), solver, progress.as_ref()))?;
            let packed = py.detach(|| contikin::on_threads(None, || solve::pack(r, solved)));
            Ok(PyTrajectoryResult::new(py, packed)?.into_any())
        })
    }

    /// Solves every point of `targets_mm` `(N, 3)` (mm) independently from `q0` or the
    /// straight robot, in parallel on `threads` threads (all cores when None); the answers do
    /// not depend on the thread count. Robust solver only. The GIL is released while solving.
    /// (`points`, `tol` and `max_iter` are deprecated names.)
    #[pyo3(signature = (targets_mm = None, q0 = None, threads = None, tolerance_mm = 1e-6, max_iterations = 100, max_restarts = 12, *, points = None, tol = None, max_iter = None))]
    #[allow(clippy::too_many_arguments)]
    fn solve_batch<'py>(
        &self,
        py: Python<'py>,
        targets_mm: Option<RealArray<'py>>,
        q0: Option<RealArray<'py>>,
        threads: Option<i64>,
        tolerance_mm: f64,
        max_iterations: i64,
        max_restarts: i64,
        points: Option<RealArray<'py>>,
        tol: Option<f64>,
        max_iter: Option<i64>,
    ) -> PyResult<Py<PyBatchResult>> {
        let threads = threads
            .map(|t| {
                count_arg("threads", t, 1, usize::MAX).map_err(|_| {
                    value_error(
                        "threads",
                        format!("must be at least 1 (or None for all cores), got {t}"),
                    )
                })
            })
            .transpose()?;
        let points = renamed::required(
            py,
            "solve_batch",
            ("targets_mm", targets_mm),
            ("points", points),
        )?;
        let (targets, _) = arrays::points("targets_mm", &points)?;
        let tol = renamed::keyword(py, ("tolerance_mm", tolerance_mm, 1e-6), ("tol", tol))?;
        let max_iterations = renamed::keyword(
            py,
            ("max_iterations", max_iterations, 100),
            ("max_iter", max_iter),
        )?;
        let options = solve::robust_options(tol, max_iterations, max_restarts, self.reach_mm())?;
        dispatch!(&self.inner, r => {
            let q0 = start(q0.as_ref())?;
            let packed = py.detach(|| {
                contikin::on_threads(threads, || solve::pack(r, r.solve_batch(&targets, q0.as_ref(), &options, None)))
            });
            PyBatchResult::new(py, packed)
        })
    }
}

/// The inverse-statics settings from Python's arguments (the core checks them when the solver
/// is built).
fn inverse_statics_options(
    tolerance_mm: f64,
    min_tension_n: f64,
    report_cc_miss: bool,
) -> contikin::InverseStaticsOptions {
    contikin::InverseStaticsOptions {
        tolerance_mm,
        min_tension_n,
        report_cc_miss,
        ..Default::default()
    }
}

/// The spring backbone assumed for the paper's robot, whose stiffness the paper does not give
/// (EI = 5e4 N mm^2, GJ = 4e4 N mm^2, EA = 2e4 N, GA = 1e4 N): an assumption, not a
/// measurement. A new dict on each call, for `Robot(..., backbone=...)`.
#[pyfunction]
pub fn assumed_paper_spring(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    pythonize::pythonize(py, &contikin::BackboneDescription::ASSUMED_PAPER_SPRING)
        .map_err(|e| PyValueError::new_err(e.to_string()))
}

/// The damping assumed for the paper's robot on its assumed spring, which the paper does not
/// give (bending_torsion_nmm2s = 740: Till's tendon robot's ratio of bending damping to
/// stiffness on EI = 5e4 N mm^2; drag_kg_per_m2 = 1e-4, his): an assumption, not a
/// measurement. A new dict on each call, for `Robot(..., damping=...)`.
#[pyfunction]
pub fn assumed_paper_damping(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    pythonize::pythonize(py, &contikin::Damping::ASSUMED_PAPER_SPRING)
        .map_err(|e| PyValueError::new_err(e.to_string()))
}

/// `robot` with friction coefficient `values[i]` on tendon i (robot order; values past the
/// last tendon unused), checked as a robot file's are.
pub(crate) fn with_friction_coefficients(robot: &AnyRobot, values: &[f64]) -> PyResult<AnyRobot> {
    let mut d = robot.description();
    for (t, mu) in d
        .segments
        .iter_mut()
        .flat_map(|s| s.tendons.iter_mut())
        .zip(values)
    {
        t.friction_coefficient = *mu;
    }
    AnyRobot::from_description(d).map_err(|e| value_error("robot", e))
}
