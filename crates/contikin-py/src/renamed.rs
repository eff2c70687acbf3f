//! Keyword arguments and attributes renamed to carry their unit (`tol` → `tolerance_mm`, ...):
//! the old names keep working for one release with a `DeprecationWarning`.

use pyo3::exceptions::{PyDeprecationWarning, PyTypeError};
use pyo3::prelude::*;

/// Warns that `old` is now `new`.
pub fn warn(py: Python<'_>, old: &str, new: &str) -> PyResult<()> {
    let category = py.get_type::<PyDeprecationWarning>();
    let message = format!(
        "'{old}' is deprecated, use '{new}' (the name carries the unit); '{old}' goes in the next release"
    );
    let message = std::ffi::CString::new(message).expect("no NUL in the names");
    PyErr::warn(py, &category, &message, 1)
}

/// The value of a keyword renamed from `old` to `new`: the old one (with a warning) when
/// given, else the new one. Both given, with the new one not at its default, is a TypeError.
pub fn keyword<T: PartialEq + Copy>(
    py: Python<'_>,
    (new, value, default): (&str, T, T),
    (old, old_value): (&str, Option<T>),
) -> PyResult<T> {
    match old_value {
        None => Ok(value),
        Some(_) if value != default => Err(PyTypeError::new_err(format!(
            "give '{new}' or its old name '{old}', not both"
        ))),
        Some(v) => {
            warn(py, old, new)?;
            Ok(v)
        }
    }
}

/// The value of a required argument renamed from `old` to `new` (so both are optional in
/// the signature): exactly one must be given; the old one warns.
pub fn required<T>(
    py: Python<'_>,
    function: &str,
    (new, value): (&str, Option<T>),
    (old, old_value): (&str, Option<T>),
) -> PyResult<T> {
    match (value, old_value) {
        (Some(v), None) => Ok(v),
        (None, Some(v)) => {
            warn(py, old, new)?;
            Ok(v)
        }
        (Some(_), Some(_)) => Err(PyTypeError::new_err(format!(
            "give '{new}' or its old name '{old}', not both"
        ))),
        (None, None) => Err(PyTypeError::new_err(format!(
            "{function}() missing required argument '{new}'"
        ))),
    }
}
