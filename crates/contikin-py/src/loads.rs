//! `loads=`: the one way every function takes the loads of the load-aware model, a dict of
//! `tip_force_n` (N), `tip_moment_nmm` (N mm) and `gravity_mps2` (m/s^2), each in the base
//! frame, `(3,)` for every row or `(rows, 3)` where the function solves rows; a missing one
//! is zero (gravity too). The keyword arrays some functions took before warn and still work.

use contikin::{Loads, Model};
use pyo3::exceptions::{PyDeprecationWarning, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{RealArray, value_error};

/// The loads' names, in the order of [`LoadsArg`]'s arrays.
pub const NAMES: [&str; 3] = ["tip_force_n", "tip_moment_nmm", "gravity_mps2"];

/// A `loads=` dict's key: its place in [`NAMES`] and the name; a key that names no load is a
/// `ValueError` with the nearest name.
pub fn load_slot(key: &Bound<'_, PyAny>) -> PyResult<(usize, String)> {
    let key: String = key
        .extract()
        .map_err(|_| value_error("loads", "keys must be strings"))?;
    match NAMES.iter().position(|n| *n == key) {
        Some(slot) => Ok((slot, key)),
        None => {
            let expected = NAMES.map(|n| format!("`{n}`")).join(", ");
            let message = format!("unknown field `{key}`, expected one of {expected}");
            Err(value_error(
                "loads",
                servo_link::text::did_you_mean(&message),
            ))
        }
    }
}

/// The loads as given, not yet shaped to the rows.
#[derive(Default)]
pub struct LoadsArg<'py> {
    arrays: [Option<RealArray<'py>>; 3],
}

impl<'py> LoadsArg<'py> {
    /// Reads `loads` (None: none), refusing keys that name no load (with the nearest name),
    /// and the deprecated keyword arrays `keywords` (in [`NAMES`] order; each given one
    /// warns; a load given both ways is a TypeError).
    pub fn read(
        py: Python<'py>,
        loads: Option<&Bound<'py, PyAny>>,
        keywords: [Option<RealArray<'py>>; 3],
    ) -> PyResult<Self> {
        let mut arrays: [Option<RealArray<'py>>; 3] = Default::default();
        if let Some(loads) = loads.filter(|l| !l.is_none()) {
            let dict = loads.cast::<PyDict>().map_err(|_| {
                PyTypeError::new_err(format!(
                    "loads: expected a dict of {}, got {}",
                    NAMES.join(", "),
                    loads
                        .get_type()
                        .name()
                        .map_or("?".into(), |n| n.to_string())
                ))
            })?;
            for (key, value) in dict.iter() {
                let (slot, key) = load_slot(&key)?;
                let array: RealArray<'py> = value.extract().map_err(|e: PyErr| {
                    value_error(&format!("loads[{key:?}]"), e.value(py).to_string())
                })?;
                arrays[slot] = Some(array);
            }
        }
        for (slot, (name, keyword)) in NAMES.iter().zip(keywords).enumerate() {
            let Some(array) = keyword else { continue };
            if arrays[slot].is_some() {
                return Err(PyTypeError::new_err(format!(
                    "give {name} in loads= or as the deprecated keyword {name}=, not both"
                )));
            }
            let category = py.get_type::<PyDeprecationWarning>();
            let message = format!(
                "the keyword {name}= is deprecated, use loads={{\"{name}\": ...}} (one dict of loads for every function); {name}= goes in the next release"
            );
            let message = std::ffi::CString::new(message).expect("no NUL in the names");
            PyErr::warn(py, &category, &message, 1)?;
            arrays[slot] = Some(array);
        }
        Ok(Self { arrays })
    }

    /// True when any load was given.
    pub fn given(&self) -> bool {
        self.arrays.iter().any(Option::is_some)
    }

    /// The loads of `count` rows: each given one `(3,)` for all or `(count, 3)`.
    pub fn rows(&self, count: usize) -> PyResult<Vec<Loads>> {
        let [f, m, g] = &self.arrays;
        let each = |slot: usize, a: &Option<RealArray<'_>>| {
            crate::statics::load(&format!("loads[{:?}]", NAMES[slot]), a.as_ref(), count)
        };
        let (forces, moments, gravity) = (each(0, f)?, each(1, m)?, each(2, g)?);
        Ok((0..count)
            .map(|k| Loads {
                tip_force_n: forces[k],
                tip_moment_nmm: moments[k],
                gravity_mps2: gravity[k],
            })
            .collect())
    }

    /// The loads of a function that takes one set: each given one `(3,)`.
    pub fn one(&self) -> PyResult<Loads> {
        for (name, a) in NAMES.iter().zip(&self.arrays) {
            if let Some(a) = a
                && a.as_array().shape() != [3]
            {
                return Err(value_error(
                    &format!("loads[{name:?}]"),
                    format!("expected shape (3,), got {:?}", a.as_array().shape()),
                ));
            }
        }
        Ok(self.rows(1)?[0])
    }
}

/// The model named `name` (the core's names) under the loads: constant curvature takes
/// none, so loads given with it are refused, not ignored.
pub fn model(name: &str, loads: &LoadsArg<'_>) -> PyResult<Model> {
    let model = Model::from_name(name, loads.one()?)
        .map_err(|e| PyValueError::new_err(format!("{e}, got '{name}'")))?;
    if matches!(model, Model::ConstantCurvature) && loads.given() {
        return Err(value_error("loads", "apply to model=\"statics\""));
    }
    Ok(model)
}
