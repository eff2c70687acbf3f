//! The path generators (`contikin.line`, `circle`, `polyline`): points as `(n, 3)` arrays (mm).

use contikin::nalgebra::Vector3;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;

use crate::arrays::{MAX_POINTS, RealArray, count_arg, point, python_shape, rows, value_error};
use crate::renamed;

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

/// `n` points evenly spaced from `start_mm` to `end_mm` (mm), both ends included: `(n, 3)`.
/// (`a` and `b` are the deprecated names.)
#[pyfunction]
#[pyo3(signature = (start_mm = None, end_mm = None, n = None, *, a = None, b = None))]
pub fn line<'py>(
    py: Python<'py>,
    start_mm: Option<RealArray<'py>>,
    end_mm: Option<RealArray<'py>>,
    n: Option<i64>,
    a: Option<RealArray<'py>>,
    b: Option<RealArray<'py>>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let a = renamed::required(py, "line", ("start_mm", start_mm), ("a", a))?;
    let b = renamed::required(py, "line", ("end_mm", end_mm), ("b", b))?;
    let n = n.ok_or_else(|| PyTypeError::new_err("line() missing required argument 'n'"))?;
    let (a, b) = (point("start_mm", &a)?, point("end_mm", &b)?);
    let points = contikin::line(a, b, count(n)?).map_err(|e| value_error("line", e))?;
    Ok(to_array(py, points))
}

/// `n` points evenly around the circle of `radius_mm` about `center_mm` (mm), in the plane
/// normal to `normal`: `(n, 3)`. (`center` and `radius` are the deprecated names.)
#[pyfunction]
#[pyo3(signature = (center_mm = None, radius_mm = None, n = None, normal = None, *, center = None, radius = None))]
pub fn circle<'py>(
    py: Python<'py>,
    center_mm: Option<RealArray<'py>>,
    radius_mm: Option<f64>,
    n: Option<i64>,
    normal: Option<RealArray<'py>>,
    center: Option<RealArray<'py>>,
    radius: Option<f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let center = renamed::required(py, "circle", ("center_mm", center_mm), ("center", center))?;
    let radius = renamed::required(py, "circle", ("radius_mm", radius_mm), ("radius", radius))?;
    let n = n.ok_or_else(|| PyTypeError::new_err("circle() missing required argument 'n'"))?;
    let center = point("center_mm", &center)?;
    let normal = match normal {
        Some(n) => point("normal", &n)?,
        None => Vector3::z(),
    };
    // The core checks the radius and the normal, naming them.
    let points = contikin::circle(center, radius, normal, count(n)?)
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    Ok(to_array(py, points))
}

/// `n` points evenly spaced by arc length along the polyline through `points_mm` `(M, 3)`
/// (mm). (`points` is the deprecated name.)
#[pyfunction]
#[pyo3(signature = (points_mm = None, n = None, *, points = None))]
pub fn polyline<'py>(
    py: Python<'py>,
    points_mm: Option<RealArray<'py>>,
    n: Option<i64>,
    points: Option<RealArray<'py>>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let points = renamed::required(py, "polyline", ("points_mm", points_mm), ("points", points))?;
    let n = n.ok_or_else(|| PyTypeError::new_err("polyline() missing required argument 'n'"))?;
    let view = points.as_array();
    if view.ndim() != 2 {
        return Err(value_error(
            "points_mm",
            format!("expected shape (M, 3), got {}", python_shape(view.shape())),
        ));
    }
    let r = rows("points_mm", &view, 3)?;
    let waypoints: Vec<_> = r
        .view
        .rows()
        .into_iter()
        .map(|p| Vector3::new(p[0], p[1], p[2]))
        .collect();
    let out = contikin::polyline(&waypoints, count(n)?).map_err(|e| value_error("polyline", e))?;
    Ok(to_array(py, out))
}
