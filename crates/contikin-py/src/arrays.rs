//! numpy in and out: real-number arrays of any layout, shape checks that name the argument,
//! and configurations read and evaluated row by row.

use contikin::nalgebra::Vector3;
use contikin::{Config, Error};
use numpy::ndarray::{ArrayD, ArrayViewD, Axis, Ix2, IxDyn};
use numpy::{IntoPyArray, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn};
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
        // A list mixing booleans with integers becomes an integer array: look at its items.
        if kind == "i" {
            let items = py
                .import("numpy")?
                .call_method1("asarray", (ob, "object"))?
                .call_method0("ravel")?;
            for item in items.try_iter()? {
                if item?.is_instance_of::<pyo3::types::PyBool>() {
                    return Err(PyTypeError::new_err(
                        "expected real numbers, got booleans (True/False are not numbers here)",
                    ));
                }
            }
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

/// Rows from which [`per_config`] releases the GIL: a few hundred µs of work, far above the
/// release's cost.
const DETACH_FROM_ROWS: usize = 1024;

/// Evaluates `f` for every configuration row of `q` into an array of shape `out` per row:
/// `out` alone for one configuration `(dof,)`, `(N, *out)` for a batch (from
/// `DETACH_FROM_ROWS` rows on, with the GIL released).
pub fn per_config<'py, const N: usize>(
    py: Python<'py>,
    q: &RealArray<'py>,
    out: &[usize],
    f: impl Fn(&Config<N>, &mut [f64]) -> Result<(), Error> + Sync,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let view = q.as_array();
    let r = rows("q", &view, 2 * N)?;
    let width: usize = out.iter().product();
    let mut data = vec![0.0; r.view.nrows() * width];
    let each = |configs: &[f64], data: &mut [f64]| -> PyResult<()> {
        for (flat, chunk) in configs
            .chunks_exact(2 * N)
            .zip(data.chunks_exact_mut(width))
        {
            let config = Config::<N>::from_flat(flat).map_err(|e| value_error("q", e))?;
            f(&config, chunk).map_err(|e| value_error("q", e))?;
        }
        Ok(())
    };
    let configs: Vec<f64> = r.view.iter().copied().collect();
    if r.view.nrows() >= DETACH_FROM_ROWS {
        // Long batches run with the GIL released, so other Python threads (a threaded Dask
        // scheduler's) work meanwhile.
        py.detach(|| each(&configs, &mut data))?;
    } else {
        each(&configs, &mut data)?;
    }
    let mut shape = Vec::with_capacity(out.len() + 1);
    if !r.single {
        shape.push(r.view.nrows());
    }
    shape.extend_from_slice(out);
    let array = ArrayD::from_shape_vec(IxDyn(&shape), data).expect("shape matches data");
    Ok(array.into_pyarray(py))
}

pub fn copy(dst: &mut [f64], src: &[f64]) -> Result<(), Error> {
    dst.copy_from_slice(src);
    Ok(())
}

/// Parses one configuration `(dof,)`, naming `argument`.
pub fn one_config<const N: usize>(argument: &str, q: &RealArray<'_>) -> PyResult<Config<N>> {
    let view = q.as_array();
    let r = rows(argument, &view, 2 * N)?;
    if !r.single {
        return Err(value_error(
            argument,
            format!("expected one configuration of shape ({},)", 2 * N),
        ));
    }
    let flat: Vec<f64> = r.view.iter().copied().collect();
    Config::from_flat(&flat).map_err(|e| value_error(argument, e))
}

/// Parses an optional start configuration `(dof,)`.
pub fn start<const N: usize>(q0: Option<&RealArray<'_>>) -> PyResult<Option<Config<N>>> {
    q0.map(|q0| one_config("q0", q0)).transpose()
}

/// Applies an inverse map row by row: `(width,)` → `(dof,)`, `(N, width)` → `(N, dof)`.
pub fn inverse_map<'py, const N: usize>(
    py: Python<'py>,
    width: usize,
    argument: &str,
    input: &RealArray<'py>,
    f: impl Fn(&[f64]) -> Result<Config<N>, Error>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let view = input.as_array();
    let r = rows(argument, &view, width)?;
    let dof = 2 * N;
    let mut data = vec![0.0; r.view.nrows() * dof];
    for (row, out) in r.view.rows().into_iter().zip(data.chunks_exact_mut(dof)) {
        let values: Vec<f64> = row.iter().copied().collect();
        let config = f(&values).map_err(|e| value_error(argument, e))?;
        config
            .write_flat(out)
            .map_err(|e| value_error(argument, e))?;
    }
    let shape: Vec<usize> = if r.single {
        vec![dof]
    } else {
        vec![r.view.nrows(), dof]
    };
    Ok(ArrayD::from_shape_vec(IxDyn(&shape), data)
        .expect("shape matches")
        .into_pyarray(py))
}

/// A core option error as Python's ValueError naming the argument: "name: must be within
/// [min, max], got value"; any other error as it reads.
pub fn option_error(e: contikin::Error) -> PyErr {
    match e {
        contikin::Error::BadOption {
            name,
            value,
            min,
            max,
        } => value_error(
            name,
            format!(
                "must be within [{}, {}], got {}",
                contikin::G(min),
                contikin::G(max),
                contikin::G(value)
            ),
        ),
        e => value_error("options", e),
    }
}

/// Names as a numpy array of strings `(N,)` (dtype `str`), so that `status == "converged"`
/// compares element by element (a list would compare whole, to False).
pub fn names_array<'py>(py: Python<'py>, names: &[&str]) -> PyResult<Bound<'py, PyAny>> {
    let kwargs = pyo3::types::PyDict::new(py);
    kwargs.set_item("dtype", "str")?;
    py.import("numpy")?.call_method(
        "array",
        (pyo3::types::PyList::new(py, names)?,),
        Some(&kwargs),
    )
}
