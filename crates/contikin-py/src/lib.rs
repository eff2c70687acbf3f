//! Python bindings for contikin: thin wrappers that convert numpy arrays and errors; the
//! kinematics live in the `contikin` crate. Imported as `contikin._contikin`.

mod arrays;
mod board;
mod robot;
mod solve;

use pyo3::prelude::*;

#[pymodule]
fn _contikin(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<robot::PyRobot>()?;
    m.add_class::<board::PyBoard>()?;
    m.add_class::<solve::PyIkResult>()?;
    m.add_class::<solve::PyTrajectoryResult>()?;
    m.add_function(wrap_pyfunction!(arrays::line, m)?)?;
    m.add_function(wrap_pyfunction!(arrays::circle, m)?)?;
    m.add_function(wrap_pyfunction!(arrays::polyline, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
