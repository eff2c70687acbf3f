//! numpy in and out: shape checks that name the argument, any memory layout, and the
//! trajectory generators.

use contikin::nalgebra::Vector3;
use numpy::ndarray::{Array2, ArrayViewD, Axis, Ix2};
use numpy::{IntoPyArray, PyArray2, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

/// The most points (or frames) one call builds: a larger request is a `ValueError`, not an
/// allocation that aborts the interpreter. Split longer paths into calls of this size.
pub const MAX_POINTS: usize = 10_000_000;

/// An argument read as an array of real numbers (float64, any shape and layout). Strings,
/// booleans, complex numbers, `None` and other objects are a `TypeError` (which pyo3 prefixes
/// with the argument's name), never silently converted or truncated.
pub struct RealArray<'py>(PyReadonlyArrayDyn<'py, f64>);

impl<'py> core::ops::Deref for RealArray<'py> {
    type Target = PyReadonlyArrayDyn<'py, f64>;
    fn deref(&self) -> &Self::Target {
        &self.0
    }
}

impl<'a, 'py> FromPyObject<'a, 'py> for RealArray<'py> {
    type Error = PyErr;

    fn extract(ob: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        if let Ok(array) = ob.cast::<PyArrayDyn<f64>>() {
            return Ok(Self(array.readonly()));
        }
        let py = ob.py();
        if ob.is_none() {
            return Err(PyTypeError::new_err("expected real numbers, got None"));
        }
        let array = py
            .import("numpy")?
            .call_method1("asarray", (ob,))
            .map_err(|e| PyTypeError::new_err(format!("expected real numbers: {e}")))?;
        let dtype = array.getattr("dtype")?;
        let kind: String = dtype.getattr("kind")?.extract()?;
        if !matches!(kind.as_str(), "f" | "i" | "u") {
            let what = match kind.as_str() {
                "b" => "booleans".to_string(),
                "c" => "complex numbers".to_string(),
                "U" | "S" => "strings".to_string(),
                _ => format!("values of dtype {}", dtype.str()?),
            };
            return Err(PyTypeError::new_err(format!(
                "expected real numbers, got {what}"
            )));
        }
        let array = array.call_method1("astype", ("float64",))?;
        Ok(Self(array.cast_into::<PyArrayDyn<f64>>()?.readonly()))
    }
}

/// Checks a count argument: at least `min`, at most `max`, naming it.
pub fn count_arg(argument: &str, value: i64, min: usize, max: usize) -> PyResult<usize> {
    match usize::try_from(value) {
        Ok(v) if (min..=max).contains(&v) => Ok(v),
        _ if value < min as i64 => Err(value_error(
            argument,
            format!("must be at least {min}, got {value}"),
        )),
        _ => Err(value_error(
            argument,
            format!("must be at most {max}, got {value}"),
        )),
    }
}

/// A contikin error as a Python `ValueError`, prefixed with the argument it concerns.
pub fn value_error(argument: &str, e: impl core::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("{argument}: {e}"))
}

/// One row `(width,)` or a batch `(N, width)` of float64, read in any layout.
pub struct Rows<'a> {
    /// The rows as a 2-D view (a single row is a batch of one).
    pub view: numpy::ndarray::ArrayView2<'a, f64>,
    /// True when the input was one row: results drop the batch axis.
    pub single: bool,
}

/// A shape as Python prints it: `(3,)`, `(2, 4)`.
pub fn python_shape(shape: &[usize]) -> String {
    match shape {
        [one] => format!("({one},)"),
        _ => {
            let parts: Vec<String> = shape.iter().map(usize::to_string).collect();
            format!("({})", parts.join(", "))
        }
    }
}

/// Checks that `array` is `(width,)` or `(N, width)` and finite.
pub fn rows<'a>(
    argument: &str,
    array: &'a ArrayViewD<'a, f64>,
    width: usize,
) -> PyResult<Rows<'a>> {
    let shape = array.shape();
    let bad = || {
        value_error(
            argument,
            format!(
                "expected shape ({width},) or (N, {width}), got {}",
                python_shape(shape)
            ),
        )
    };
    let (view, single) = match shape.len() {
        1 if shape[0] == width => (array.view().insert_axis(Axis(0)), true),
        2 if shape[1] == width => (array.view(), false),
        _ => return Err(bad()),
    };
    let view = view.into_dimensionality::<Ix2>().map_err(|_| bad())?;
    let first_non_finite = match view.as_slice() {
        Some(flat) => flat.iter().position(|v| !v.is_finite()),
        None => view.iter().position(|v| !v.is_finite()),
    };
    if let Some(index) = first_non_finite {
        let (row, col) = (index / width, index % width);
        let at = if single {
            format!("[{col}]")
        } else {
            format!("[{row}, {col}]")
        };
        return Err(value_error(
            argument,
            format!("value at {at} is not finite"),
        ));
    }
    Ok(Rows { view, single })
}

/// Points `(N, 3)` (mm) copied once into a vector, after the checks of [`rows`].
pub fn points(argument: &str, array: &RealArray<'_>) -> PyResult<(Vec<Vector3<f64>>, bool)> {
    let view = array.as_array();
    let r = rows(argument, &view, 3)?;
    let out = match r.view.as_slice() {
        // C-contiguous (the usual case): one pass over the flat data.
        Some(flat) => flat
            .chunks_exact(3)
            .map(|p| Vector3::new(p[0], p[1], p[2]))
            .collect(),
        None => r
            .view
            .rows()
            .into_iter()
            .map(|p| Vector3::new(p[0], p[1], p[2]))
            .collect(),
    };
    Ok((out, r.single))
}

/// One point `(3,)` (mm), checked.
pub fn point(argument: &str, array: &RealArray<'_>) -> PyResult<Vector3<f64>> {
    let a = array.as_array();
    if a.shape() != [3] {
        return Err(value_error(
            argument,
            format!(
                "expected 3 coordinates (mm) of shape (3,), got shape {}",
                python_shape(a.shape())
            ),
        ));
    }
    if let Some(i) = a.iter().position(|v| !v.is_finite()) {
        return Err(value_error(
            argument,
            format!("value at [{i}] is not finite"),
        ));
    }
    Ok(Vector3::new(a[0], a[1], a[2]))
}

fn to_array(
    py: Python<'_>,
    points: impl ExactSizeIterator<Item = Vector3<f64>>,
) -> Bound<'_, PyArray2<f64>> {
    let n = points.len();
    let mut out = Array2::zeros((n, 3));
    for (mut row, p) in out.rows_mut().into_iter().zip(points) {
        row.assign(&numpy::ndarray::arr1(&[p.x, p.y, p.z]));
    }
    out.into_pyarray(py)
}

fn count(n: i64) -> PyResult<usize> {
    count_arg("n", n, 1, MAX_POINTS)
}

/// `n` points evenly spaced from `a` to `b` (mm), both ends included: `(n, 3)`.
#[pyfunction]
pub fn line<'py>(
    py: Python<'py>,
    a: RealArray<'py>,
    b: RealArray<'py>,
    n: i64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (a, b) = (point("a", &a)?, point("b", &b)?);
    let points = contikin::line(a, b, count(n)?).map_err(|e| value_error("line", e))?;
    Ok(to_array(py, points))
}

/// `n` points evenly around the circle of `radius` (mm) about `center` (mm), in the plane
/// normal to `normal`: `(n, 3)`.
#[pyfunction]
#[pyo3(signature = (center, radius, n, normal = None))]
pub fn circle<'py>(
    py: Python<'py>,
    center: RealArray<'py>,
    radius: f64,
    n: i64,
    normal: Option<RealArray<'py>>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let center = point("center", &center)?;
    let normal = match normal {
        Some(n) => point("normal", &n)?,
        None => Vector3::z(),
    };
    if !(radius.is_finite() && radius > 0.0) {
        return Err(value_error(
            "radius",
            format!(
                "must be finite and > 0 (mm), got {}",
                servo_link::text::G(radius)
            ),
        ));
    }
    let points = contikin::circle(center, radius, normal, count(n)?)
        .map_err(|e| value_error("circle", e))?;
    Ok(to_array(py, points))
}

/// `n` points evenly spaced by arc length along the polyline through `points` `(M, 3)` (mm).
#[pyfunction]
pub fn polyline<'py>(
    py: Python<'py>,
    points: RealArray<'py>,
    n: i64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let view = points.as_array();
    if view.ndim() != 2 {
        return Err(value_error(
            "points",
            format!("expected shape (M, 3), got {}", python_shape(view.shape())),
        ));
    }
    let r = rows("points", &view, 3)?;
    let waypoints: Vec<_> = r
        .view
        .rows()
        .into_iter()
        .map(|p| Vector3::new(p[0], p[1], p[2]))
        .collect();
    let out = contikin::polyline(&waypoints, count(n)?).map_err(|e| value_error("polyline", e))?;
    Ok(to_array(py, out))
}
