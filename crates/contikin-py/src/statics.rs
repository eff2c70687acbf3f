//! `Robot.statics`: the load-aware Cosserat statics from Python, one row or a batch in
//! parallel with the GIL released.

use contikin::nalgebra::{Matrix3, Vector3};
use contikin::{
    Error, InverseStatics, InverseStaticsResult, Loads, Robot, Rod, StaticsOptions, StaticsResult,
};
use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{IntoPyArray, PyArrayDyn};
use pyo3::IntoPyObjectExt;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

use crate::arrays::{MAX_POINTS, RealArray, rows, value_error};

/// What drives the tendons, one row per solve.
pub enum Drive {
    /// Tensions (N).
    Tensions(Vec<Vec<f64>>),
    /// Shortenings (mm), from the argument of that name or from servo angles.
    Displacements(Vec<Vec<f64>>),
}

impl Drive {
    /// The rows, whatever drives them.
    pub fn rows(&self) -> &[Vec<f64>] {
        match self {
            Self::Tensions(rows) | Self::Displacements(rows) => rows,
        }
    }
}

/// Reads the one tendon input given, `(n_tendons,)` or `(N, n_tendons)`: the rows, whether
/// it was a single row, and the drive. Servo angles become shortenings through eq. (8),
/// range-checked.
pub fn drive<const N: usize>(
    robot: &Robot<N>,
    tensions_n: Option<&RealArray<'_>>,
    tendon_displacements_mm: Option<&RealArray<'_>>,
    servo_angles_deg: Option<&RealArray<'_>>,
) -> PyResult<(Drive, bool)> {
    let width = robot.n_tendons();
    let read = |name: &str, a: &RealArray<'_>| -> PyResult<(Vec<Vec<f64>>, bool)> {
        let view = a.as_array();
        let r = rows(name, &view, width)?;
        // Each row returns its backbone: the points of all rows are held to MAX_POINTS.
        let most = MAX_POINTS / (N * StaticsOptions::default().steps_per_segment + 1);
        if r.view.nrows() > most {
            return Err(value_error(
                name,
                format!("at most {most} rows per call (each returns its backbone)"),
            ));
        }
        Ok((
            r.view.rows().into_iter().map(|row| row.to_vec()).collect(),
            r.single,
        ))
    };
    match (tensions_n, tendon_displacements_mm, servo_angles_deg) {
        (Some(t), None, None) => {
            let (rows, single) = read("tensions_n", t)?;
            Ok((Drive::Tensions(rows), single))
        }
        (None, Some(d), None) => {
            let (rows, single) = read("tendon_displacements_mm", d)?;
            Ok((Drive::Displacements(rows), single))
        }
        (None, None, Some(a)) => {
            let (rows, single) = read("servo_angles_deg", a)?;
            let shortenings = rows
                .iter()
                .map(|row| {
                    robot
                        .tendon_displacements_from_servo_angles(row)
                        .map(|d| d.to_vec())
                        .map_err(|e| value_error("servo_angles_deg", e))
                })
                .collect::<PyResult<_>>()?;
            Ok((Drive::Displacements(shortenings), single))
        }
        _ => Err(PyTypeError::new_err(
            "statics() takes exactly one of tensions_n, tendon_displacements_mm and servo_angles_deg",
        )),
    }
}

/// Reads a load `(3,)` (every row) or `(rows, 3)` (one per row), naming it; None is zero.
pub fn load(name: &str, a: Option<&RealArray<'_>>, count: usize) -> PyResult<Vec<Vector3<f64>>> {
    let Some(a) = a else {
        return Ok(vec![Vector3::zeros(); count]);
    };
    let view = a.as_array();
    let r = rows(name, &view, 3)?;
    let each: Vec<Vector3<f64>> = r
        .view
        .rows()
        .into_iter()
        .map(|p| Vector3::new(p[0], p[1], p[2]))
        .collect();
    match each.len() {
        1 => Ok(vec![each[0]; count]),
        n if n == count => Ok(each),
        n => Err(value_error(
            name,
            format!("expected shape (3,) or ({count}, 3) to match the tendon rows, got ({n}, 3)"),
        )),
    }
}

/// Rows solved at a time: each chunk in parallel, packed into the columns and dropped before
/// the next (a solve's full answer is about 2 KB, its packed row a tenth of that plus its
/// backbone), with Ctrl-C checked between chunks.
const CHUNK_ROWS: usize = 4096;

/// Every row's answer, packed row-major into the columns `Robot.statics` returns.
#[derive(Default)]
pub struct Solved {
    rows: usize,
    /// Backbone points per row.
    points: usize,
    tip: Vec<f64>,
    rotation: Vec<f64>,
    backbone: Vec<f64>,
    tensions: Vec<f64>,
    displacements: Vec<f64>,
    over_limit: Vec<bool>,
    converged: Vec<bool>,
    status: Vec<&'static str>,
    stability: Vec<&'static str>,
    conjugate_at_mm: Vec<f64>,
    residual: Vec<f64>,
    iterations: Vec<i64>,
    /// Row-major 3 x 3 per row, when asked for.
    compliance: Option<Vec<f64>>,
    /// Each tendon's tension where it is tied (N), `width` per row.
    distal_tensions: Vec<f64>,
    /// Each tendon's wrap angle (rad), `width` per row: with friction only.
    wrap_angles: Vec<f64>,
    /// Each row's friction history (`None` for a rod without friction).
    history: Vec<Option<contikin::FrictionState>>,
    /// Each tendon's largest tension along it (N), `width` per row: what the rated loads are
    /// checked against (the tensions without friction).
    largest: Vec<f64>,
}

impl Solved {
    /// Appends one answer and its backbone.
    fn push(
        &mut self,
        result: &StaticsResult,
        backbone: &[Vector3<f64>],
        compliance: Option<&Matrix3<f64>>,
    ) {
        if let Some(c) = compliance {
            let out = self.compliance.get_or_insert_with(Vec::new);
            for r in 0..3 {
                for k in 0..3 {
                    out.push(c[(r, k)]);
                }
            }
        }
        self.rows += 1;
        self.points = backbone.len();
        self.tip.extend(result.tip_mm.iter());
        for r in 0..3 {
            for c in 0..3 {
                self.rotation.push(result.tip_rotation[(r, c)]);
            }
        }
        self.backbone
            .extend(backbone.iter().flat_map(|p| [p.x, p.y, p.z]));
        self.tensions.extend(result.tensions_n.iter());
        self.displacements
            .extend(result.tendon_displacements_mm.iter());
        self.over_limit.extend(result.over_limit.iter());
        self.converged.push(result.converged());
        self.status.push(result.status.as_str());
        self.stability.push(result.stability.as_str());
        self.conjugate_at_mm
            .push(conjugate_at_mm(&result.stability));
        self.residual.push(result.residual_n);
        self.iterations.push(i64::from(result.iterations));
        match &result.friction {
            Some(f) => {
                self.distal_tensions.extend(f.distal_tensions_n.iter());
                self.wrap_angles.extend(f.wrap_angles_rad.iter());
            }
            None => self.distal_tensions.extend(result.tensions_n.iter()),
        }
        self.history.push(result.friction.clone());
        self.largest.extend(result.largest_tensions_n().iter());
    }

    /// Each row's largest tensions along the tendons (N) and over-limit flags, `width` per row.
    pub fn tendon_rows(&self, width: usize) -> impl Iterator<Item = (&[f64], &[bool])> {
        self.largest
            .chunks(width.max(1))
            .zip(self.over_limit.chunks(width.max(1)))
    }
}

/// Solves every row (each chunk of rows in parallel on rayon's pool): tension or
/// displacement control, with the tip compliance at each converged displacement-controlled
/// answer when `compliance` (NaN elsewhere). Ctrl-C between chunks stops it
/// (KeyboardInterrupt).
pub fn solve_rows<const N: usize>(
    rod: &Rod<N>,
    drive: &Drive,
    loads: &[Loads],
    compliance: bool,
    previous: &Previous,
) -> PyResult<Solved> {
    use rayon::prelude::*;
    let options = StaticsOptions::default();
    let by_tension = matches!(drive, Drive::Tensions(_));
    let mut solved = Solved::default();
    for (chunk_index, (rows, loads)) in drive
        .rows()
        .chunks(CHUNK_ROWS)
        .zip(loads.chunks(CHUNK_ROWS))
        .enumerate()
    {
        // On rayon's pool for the chunk only: this loop stays on the calling thread, the one
        // Python delivers Ctrl-C to.
        type Row = (StaticsResult, Vec<Vector3<f64>>, Option<Matrix3<f64>>);
        let chunk: Vec<Row> = contikin::on_threads(None, || {
            rows.par_iter()
                .zip(loads)
                .enumerate()
                .map(|(i, (row, loads))| {
                    let history = previous.row(chunk_index * CHUNK_ROWS + i);
                    let with_history;
                    let rod = match history {
                        Some(h) => {
                            with_history = rod.with_friction_state(h);
                            &with_history
                        }
                        None => rod,
                    };
                    let result = if by_tension {
                        rod.solve(row, loads, None, &options)?
                    } else {
                        rod.solve_displacements(row, loads, None, &options)?
                    };
                    let mut backbone = Vec::with_capacity(N * options.steps_per_segment + 1);
                    rod.backbone(
                        &result.tensions_n,
                        loads,
                        &result,
                        options.steps_per_segment,
                        |_, p| backbone.push(p),
                    )?;
                    let c = compliance.then(|| {
                        if result.converged() {
                            rod.tip_compliance(&result, loads, &options)
                        } else {
                            Matrix3::from_element(f64::NAN)
                        }
                    });
                    Ok((result, backbone, c))
                })
                .collect::<Result<_, Error>>()
        })
        .map_err(statics_error)?;
        for (result, backbone, c) in &chunk {
            solved.push(result, backbone, c.as_ref());
        }
        if drive.rows().len() > CHUNK_ROWS {
            Python::attach(|py| py.check_signals())?;
        }
    }
    Ok(solved)
}

/// Solves the rows in order on one thread, each with the last one's friction history and
/// warm start (the first from `start`): a path. Ctrl-C is checked every 256 rows.
pub fn solve_path<const N: usize>(
    rod: &Rod<N>,
    drive: &Drive,
    loads: &[Loads],
    start: &Previous,
) -> PyResult<Solved> {
    let options = StaticsOptions::default();
    let by_tension = matches!(drive, Drive::Tensions(_));
    let mut solved = Solved::default();
    let mut last: Option<StaticsResult> = None;
    for (i, (row, loads)) in drive.rows().iter().zip(loads).enumerate() {
        let here = match (&last, start.row(0)) {
            // Every row from the last converged one's history (or the start's).
            (Some(l), _) => rod.with_history(l),
            (None, Some(h)) => rod.with_friction_state(h),
            (None, None) => rod.clone(),
        };
        // A failed row is no start for the next: that one starts cold, from the last history
        // that converged.
        let warm = last.as_ref().filter(|l| l.converged());
        let result = if by_tension {
            here.solve(row, loads, warm, &options)
        } else {
            here.solve_displacements(row, loads, warm, &options)
        }
        .map_err(statics_error)?;
        let mut backbone = Vec::with_capacity(N * options.steps_per_segment + 1);
        here.backbone(
            &result.tensions_n,
            loads,
            &result,
            options.steps_per_segment,
            |_, p| {
                backbone.push(p);
            },
        )
        .map_err(statics_error)?;
        solved.push(&result, &backbone, None);
        if result.converged() {
            last = Some(result);
        }
        if i % 256 == 255 {
            Python::attach(|py| py.check_signals())?;
        }
    }
    Ok(solved)
}

/// The friction histories a batch starts from (`previous=`): none, one for every row, or
/// one per row.
pub enum Previous {
    None,
    Every(Box<contikin::FrictionState>),
    PerRow(Vec<Option<contikin::FrictionState>>),
}

impl Previous {
    /// Reads `previous=`: a `StaticsResult` (or `InverseStaticsResult`) of one solve (for
    /// every row) or of as many rows as `rows`, from a robot with `n_tendons` tendons.
    pub fn read(
        previous: Option<&Bound<'_, PyAny>>,
        rows: usize,
        n_tendons: usize,
    ) -> PyResult<Self> {
        let Some(previous) = previous else {
            return Ok(Self::None);
        };
        let history = previous
            .getattr("friction_history")
            .ok()
            .and_then(|h| h.cast_into::<PyFrictionHistory>().ok())
            .ok_or_else(|| {
                PyTypeError::new_err(
                    "previous: expected a StaticsResult or InverseStaticsResult (an earlier answer)",
                )
            })?;
        let p = history.get();
        if p.n_tendons != n_tendons {
            return Err(value_error(
                "previous",
                format!(
                    "a result of a robot with {} tendons, this one has {n_tendons}",
                    p.n_tendons
                ),
            ));
        }
        if p.single {
            return Ok(match &p.history[0] {
                Some(h) => Self::Every(Box::new(h.clone())),
                None => Self::None,
            });
        }
        if p.history.len() != rows {
            return Err(value_error(
                "previous",
                format!(
                    "a batch of {} rows for {rows} rows: give one solve, or as many rows",
                    p.history.len()
                ),
            ));
        }
        Ok(Self::PerRow(p.history.clone()))
    }

    /// The history of row `i`.
    pub fn row(&self, i: usize) -> Option<&contikin::FrictionState> {
        match self {
            Self::None => None,
            Self::Every(h) => Some(h),
            Self::PerRow(rows) => rows.get(i).and_then(Option::as_ref),
        }
    }
}

/// The answer of `Robot.statics`: one solve, or a batch with a leading row axis.
#[pyclass(name = "StaticsResult", module = "contikin", frozen, get_all)]
pub struct PyStaticsResult {
    /// Tip position (mm, base frame): `(3,)` or `(N, 3)`.
    tip_mm: Py<PyArrayDyn<f64>>,
    /// Tip rotation (body to base): `(3, 3)` or `(N, 3, 3)`.
    tip_rotation: Py<PyArrayDyn<f64>>,
    /// Backbone points (mm, base frame), base first: `(M, 3)` or `(N, M, 3)`.
    backbone_mm: Py<PyArrayDyn<f64>>,
    /// Tendon tensions (N): the input, or the answer under displacement control.
    tensions_n: Py<PyArrayDyn<f64>>,
    /// Tendon shortenings (mm, positive = pulled in).
    tendon_displacements_mm: Py<PyArrayDyn<f64>>,
    /// Which tendons carry more than their `max_tension_n` (bool, like `tensions_n`): such
    /// a command is refused by `Board.play`, `contikin send` and the controller. All False
    /// without limits.
    over_limit: Py<PyArrayDyn<bool>>,
    /// Whether each solve converged: a bool, or `(N,)`.
    converged: Py<PyAny>,
    /// "converged", "max-iterations", "stalled", "non-finite" or "unstable" (an equilibrium
    /// the rod would leave if nudged: no answer): a str, or an array of str `(N,)` for a batch.
    status: Py<PyAny>,
    /// "stable", "unstable" or "not-checked" (not converged): the elastic stability of each
    /// equilibrium (Till & Rucker 2017), under fixed tensions for `tensions_n`, with the taut
    /// tendons' lengths held for displacements and servo angles; a str or an array of str.
    stability: Py<PyAny>,
    /// Arc length (mm) of the first point conjugate to the base of an unstable equilibrium,
    /// NaN otherwise: a float or `(N,)`.
    conjugate_at_mm: Py<PyAny>,
    /// Largest equilibrium error (N; moments per total length): a float or `(N,)`.
    residual_n: Py<PyAny>,
    /// Quasi-Newton iterations: an int or `(N,)` (int64).
    iterations: Py<PyAny>,
    /// With `tip_compliance=True`: how far the tip moves per newton of extra tip force
    /// (mm/N, base frame; column k for a force along axis k), the tendons holding their
    /// lengths: `(3, 3)` or `(N, 3, 3)`, NaN where a solve did not converge. None otherwise.
    tip_compliance_mm_per_n: Option<Py<PyArrayDyn<f64>>>,
    /// Each tendon's tension where it is tied, at its segment's end disk (N, like
    /// `tensions_n`): with friction the servo's tension less what the guides took on the way
    /// in (more, on the way out); `tensions_n` without.
    distal_tensions_n: Py<PyArrayDyn<f64>>,
    /// Each tendon's wrap angle (rad, like `tensions_n`), its turning from the servo to where
    /// it is tied, by which friction changes its tension; None for a robot without friction.
    wrap_angles_rad: Option<Py<PyArrayDyn<f64>>>,
    /// The tendons' friction history of each solve, for `statics(..., previous=result)`.
    friction_history: Py<PyFrictionHistory>,
    /// True when every solve converged.
    all_converged: bool,
}

/// Each solve's tendon tension profiles (`StaticsResult.friction_history`): what friction
/// makes the next solve depend on, passed back as `statics(..., previous=result)`.
#[pyclass(name = "FrictionHistory", module = "contikin", frozen)]
pub struct PyFrictionHistory {
    single: bool,
    n_tendons: usize,
    history: Vec<Option<contikin::FrictionState>>,
}

#[pymethods]
impl PyFrictionHistory {
    fn __repr__(&self) -> String {
        let with = self.history.iter().filter(|h| h.is_some()).count();
        let reversals: usize = self
            .history
            .iter()
            .flatten()
            .flat_map(|h| h.profiles.iter())
            .map(|p| p.reversals().len())
            .sum();
        format!(
            "FrictionHistory({} solve(s), {with} with friction, {reversals} reversal(s) remembered)",
            self.history.len()
        )
    }
}

/// `values` (row-major, `width` per solve) as an array of shape `inner` per solve, with a
/// leading axis for a batch.
fn stacked<T: numpy::Element>(
    py: Python<'_>,
    values: Vec<T>,
    inner: &[usize],
    rows: usize,
    single: bool,
) -> Py<PyArrayDyn<T>> {
    let mut shape = Vec::with_capacity(inner.len() + 1);
    if !single {
        shape.push(rows);
    }
    shape.extend_from_slice(inner);
    ArrayD::from_shape_vec(IxDyn(&shape), values)
        .expect("shape matches the values")
        .into_pyarray(py)
        .unbind()
}

impl PyStaticsResult {
    pub fn new(py: Python<'_>, solved: Solved, single: bool, n_tendons: usize) -> PyResult<Self> {
        let Solved {
            rows,
            points,
            tip,
            rotation,
            backbone,
            tensions,
            displacements,
            over_limit,
            converged,
            status,
            stability,
            conjugate_at_mm,
            residual,
            iterations,
            compliance,
            distal_tensions,
            wrap_angles,
            history,
            largest: _,
        } = solved;
        let all_converged = converged.iter().all(|c| *c);
        let with_friction = history.iter().any(Option::is_some);
        Ok(Self {
            tip_mm: stacked(py, tip, &[3], rows, single),
            tip_rotation: stacked(py, rotation, &[3, 3], rows, single),
            backbone_mm: stacked(py, backbone, &[points, 3], rows, single),
            tensions_n: stacked(py, tensions, &[n_tendons], rows, single),
            tendon_displacements_mm: stacked(py, displacements, &[n_tendons], rows, single),
            over_limit: stacked(py, over_limit, &[n_tendons], rows, single),
            converged: per_row(py, converged, single)?,
            status: names(py, &status, single)?,
            stability: names(py, &stability, single)?,
            conjugate_at_mm: per_row(py, conjugate_at_mm, single)?,
            residual_n: per_row(py, residual, single)?,
            iterations: per_row(py, iterations, single)?,
            tip_compliance_mm_per_n: compliance.map(|c| stacked(py, c, &[3, 3], rows, single)),
            distal_tensions_n: stacked(py, distal_tensions, &[n_tendons], rows, single),
            wrap_angles_rad: (with_friction && wrap_angles.len() == rows * n_tendons)
                .then(|| stacked(py, wrap_angles, &[n_tendons], rows, single)),
            friction_history: Py::new(
                py,
                PyFrictionHistory {
                    single,
                    n_tendons,
                    history,
                },
            )?,
            all_converged,
        })
    }
}

/// The first conjugate point (mm) of an unstable equilibrium, NaN otherwise.
fn conjugate_at_mm(stability: &contikin::Stability) -> f64 {
    match stability {
        contikin::Stability::Unstable { conjugate_at_mm } => *conjugate_at_mm,
        _ => f64::NAN,
    }
}

/// One name per row: the name itself for a single solve, else an array of str.
fn names(py: Python<'_>, names: &[&str], single: bool) -> PyResult<Py<PyAny>> {
    Ok(if single {
        names[0].into_py_any(py)?
    } else {
        crate::arrays::names_array(py, names)?.unbind()
    })
}

#[pymethods]
impl PyStaticsResult {
    fn __repr__(&self, py: Python<'_>) -> String {
        let status = self
            .status
            .bind(py)
            .repr()
            .map(|r| r.to_string())
            .unwrap_or_default();
        let tip = self
            .tip_mm
            .bind(py)
            .repr()
            .map(|r| r.to_string())
            .unwrap_or_default();
        format!("StaticsResult(status={status}, tip_mm={tip})")
    }
}

/// Warns (UserWarning) when some answer has a tendon over its rated load: which row (of
/// `rows`), which tendon, how hard, and how many rows.
pub fn warn_over_limit<'a>(
    py: Python<'_>,
    what: &str,
    rows: impl Iterator<Item = (&'a [f64], &'a [bool])>,
    robot_limits: &[f64],
) -> PyResult<()> {
    let mut first: Option<(usize, usize, f64)> = None;
    let mut count = 0;
    for (row, (tensions, over)) in rows.enumerate() {
        if let Some(tendon) = over.iter().position(|&o| o) {
            count += 1;
            first.get_or_insert((row, tendon, tensions[tendon]));
        }
    }
    let Some((row, tendon, tension)) = first else {
        return Ok(());
    };
    let rows = if count > 1 {
        format!(" (row {row}; {count} rows in all)")
    } else {
        String::new()
    };
    let message = format!(
        "{what}: tendon {tendon} carries {} N, above its max_tension_n {} N{rows}; Board.play, contikin send and the controller refuse such commands",
        servo_link::text::G(tension),
        servo_link::text::G(robot_limits.get(tendon).copied().unwrap_or(f64::INFINITY))
    );
    let message = std::ffi::CString::new(message).expect("no NUL in numbers");
    let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
    PyErr::warn(py, &category, &message, 1)
}

/// Each tendon's rated load (N, robot order; infinite where none).
pub fn tension_limits<const N: usize>(robot: &Robot<N>) -> Vec<f64> {
    robot
        .tendons()
        .map(|t| t.max_tension_n.unwrap_or(f64::INFINITY))
        .collect()
}

/// A statics error for Python: bad input is a ValueError naming the argument.
pub fn statics_error(e: Error) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// Solves the inverse statics of every target: in order on the calling thread, each from
/// the answer before (a path; `progress(done, total)` called and Ctrl-C checked every
/// `CHUNK_POINTS` points), or independently in parallel on rayon's pool (a batch; the
/// answers do not depend on the thread count).
pub fn solve_inverse_rows<const N: usize>(
    inverse: &InverseStatics<N>,
    targets: &[Vector3<f64>],
    loads: &[Loads],
    path: Option<Option<&Py<PyAny>>>,
    previous: &Previous,
) -> PyResult<Vec<InverseStaticsResult<N>>> {
    use rayon::prelude::*;
    let friction = inverse.rod().has_friction();
    // With friction, each answer from its start's history: row i's `previous` for
    // independent targets; along a path the start's, then each point's predecessor's.
    let solve = |i: usize,
                 target: &Vector3<f64>,
                 loads: &Loads,
                 start: Option<&InverseStaticsResult<N>>| {
        let from = match start {
            Some(s) if friction => Some(inverse.with_history(&s.statics)),
            _ => previous.row(i).map(|h| inverse.with_friction_state(h)),
        };
        from.as_ref()
            .unwrap_or(inverse)
            .solve_target(target, loads, start)
    };
    // An unreachable target is the argument's fault, named with its row along a path.
    let error = |e: Error, argument: &str| match e {
        Error::UnreachableTarget { .. } => value_error(argument, e),
        e => statics_error(e),
    };
    let Some(progress) = path else {
        return contikin::on_threads(None, || {
            targets
                .par_iter()
                .zip(loads)
                .enumerate()
                .map(|(i, (t, l))| solve(i, t, l, None).map_err(|e| error(e, "target_mm")))
                .collect()
        });
    };
    let mut out: Vec<InverseStaticsResult<N>> = Vec::with_capacity(targets.len());
    for (chunk, chunk_loads) in targets
        .chunks(contikin::CHUNK_POINTS)
        .zip(loads.chunks(contikin::CHUNK_POINTS))
    {
        for (t, l) in chunk.iter().zip(chunk_loads) {
            let next = solve(0, t, l, out.last())
                .map_err(|e| error(e, &format!("points[{}]", out.len())))?;
            out.push(next);
        }
        Python::attach(|py| {
            py.check_signals()?;
            if let Some(f) = progress {
                f.call1(py, (out.len(), targets.len()))?;
            }
            Ok::<_, PyErr>(())
        })?;
    }
    Ok(out)
}

/// The answer of `Robot.inverse_statics` (and of `Robot.solve_trajectory(model="statics")`):
/// the tendon commands for targets under load, one or a batch with a leading row axis.
#[pyclass(name = "InverseStaticsResult", module = "contikin", frozen, get_all)]
pub struct PyInverseStaticsResult {
    /// Servo angles (deg) that hold the commands, eq. (8): `(n_tendons,)` or `(N, n_tendons)`;
    /// see `servo_angles_in_range`.
    servo_angles_deg: Py<PyArrayDyn<f64>>,
    /// Whether every servo angle is inside its actuator's range: a bool or `(N,)`.
    servo_angles_in_range: Py<PyAny>,
    /// Commanded tendon shortenings (mm, positive = pulled in).
    tendon_displacements_mm: Py<PyArrayDyn<f64>>,
    /// Tendon tensions at those commands (N), each at least `min_tension_n`.
    tensions_n: Py<PyArrayDyn<f64>>,
    /// Which tendons carry more than their `max_tension_n` (bool, like `tensions_n`):
    /// `Board.play` refuses such a result.
    over_limit: Py<PyArrayDyn<bool>>,
    /// The loaded tip (mm): `(3,)` or `(N, 3)`.
    tip_mm: Py<PyArrayDyn<f64>>,
    /// The constant-curvature answer for the target (rad, the robot's convention): `(dof,)`
    /// or `(N, dof)`; the start of the solve.
    cc_q: Py<PyArrayDyn<f64>>,
    /// Distance from the loaded tip to the target (mm): a float or `(N,)`.
    residual_mm: Py<PyAny>,
    /// How far the constant-curvature answer's commands put the loaded tip from the target
    /// (mm): a float or `(N,)`; None along a path (`solve_trajectory`), where it is not solved.
    cc_miss_mm: Py<PyAny>,
    /// True when the residual is within the tolerance and the statics converged: a bool or
    /// `(N,)`.
    converged: Py<PyAny>,
    /// How each solve ended: "converged", "max-iterations", "stalled" (no change of the
    /// commands brought the tip closer) or the forward statics' failure ("non-finite",
    /// "unstable": the commands held, the rod would not stay there, ...): a str, or an array
    /// of str `(N,)`.
    status: Py<PyAny>,
    /// "stable", "unstable" or "not-checked": the held answer's elastic stability, as
    /// `StaticsResult.stability`.
    stability: Py<PyAny>,
    /// Newton iterations: an int or `(N,)` (int64).
    iterations: Py<PyAny>,
    /// True when every solve converged.
    all_converged: bool,
    /// Along a path (`solve_trajectory`): the largest change of one servo angle between
    /// neighbouring points (deg); None for independent targets.
    max_servo_step_deg: Option<f64>,
    /// The tendons' friction history of each answer, for `previous=` of the next move.
    friction_history: Py<PyFrictionHistory>,
}

/// One value per row: the value itself for a single solve, else a 1-D array.
fn per_row<'py, T>(py: Python<'py>, values: Vec<T>, single: bool) -> PyResult<Py<PyAny>>
where
    T: numpy::Element + IntoPyObject<'py> + Copy,
{
    Ok(if single {
        values[0].into_py_any(py)?
    } else {
        numpy::PyArray1::from_vec(py, values).into_any().unbind()
    })
}

impl PyInverseStaticsResult {
    pub fn new<const N: usize>(
        py: Python<'_>,
        robot: &Robot<N>,
        found: &[InverseStaticsResult<N>],
        single: bool,
        path: bool,
    ) -> PyResult<Self> {
        let rows = found.len();
        let width = robot.n_tendons();
        let (mut angles, mut in_range) = (Vec::with_capacity(rows * width), Vec::new());
        let (mut displacements, mut tensions, mut over) = (Vec::new(), Vec::new(), Vec::new());
        let (mut tip, mut cc_q) = (Vec::new(), Vec::new());
        for r in found {
            let a = robot.servo_angles_from_displacements_deg(&r.tendon_displacements_mm);
            in_range.push(robot.check_servo_angles(&a).is_ok());
            angles.extend(a.iter());
            displacements.extend(r.tendon_displacements_mm.iter());
            tensions.extend(r.statics.tensions_n.iter());
            over.extend(r.statics.over_limit.iter());
            tip.extend(r.statics.tip_mm.iter());
            let mut q = [0.0; 2 * contikin::MAX_SEGMENTS];
            r.cc_config
                .write_flat(&mut q[..2 * N])
                .expect("2N values for 2N slots");
            cc_q.extend_from_slice(&q[..2 * N]);
        }
        let misses: Option<Vec<f64>> = found
            .iter()
            .map(|r| r.cc_miss_mm)
            .collect::<Option<Vec<f64>>>();
        let cc_miss_mm = match misses {
            Some(m) if !m.is_empty() => per_row(py, m, single)?,
            _ => py.None(),
        };
        let max_servo_step_deg = path.then(|| contikin::max_servo_step_deg(&angles, width));
        Ok(Self {
            servo_angles_deg: stacked(py, angles, &[width], rows, single),
            servo_angles_in_range: per_row(py, in_range, single)?,
            tendon_displacements_mm: stacked(py, displacements, &[width], rows, single),
            tensions_n: stacked(py, tensions, &[width], rows, single),
            over_limit: stacked(py, over, &[width], rows, single),
            tip_mm: stacked(py, tip, &[3], rows, single),
            cc_q: stacked(py, cc_q, &[2 * N], rows, single),
            residual_mm: per_row(py, found.iter().map(|r| r.residual_mm).collect(), single)?,
            cc_miss_mm,
            converged: per_row(py, found.iter().map(|r| r.converged).collect(), single)?,
            status: names(
                py,
                &found.iter().map(|r| r.status.as_str()).collect::<Vec<_>>(),
                single,
            )?,
            iterations: per_row(
                py,
                found.iter().map(|r| i64::from(r.iterations)).collect(),
                single,
            )?,
            stability: names(
                py,
                &found
                    .iter()
                    .map(|r| r.statics.stability.as_str())
                    .collect::<Vec<_>>(),
                single,
            )?,
            all_converged: found.iter().all(|r| r.converged),
            max_servo_step_deg,
            friction_history: Py::new(
                py,
                PyFrictionHistory {
                    single,
                    n_tendons: width,
                    history: found.iter().map(|r| r.statics.friction.clone()).collect(),
                },
            )?,
        })
    }
}

#[pymethods]
impl PyInverseStaticsResult {
    fn __repr__(&self, py: Python<'_>) -> String {
        let show = |v: &Py<PyAny>| v.bind(py).repr().map(|r| r.to_string()).unwrap_or_default();
        format!(
            "InverseStaticsResult(converged={}, residual_mm={}, cc_miss_mm={}, iterations={})",
            show(&self.converged),
            show(&self.residual_mm),
            show(&self.cc_miss_mm),
            show(&self.iterations)
        )
    }
}
