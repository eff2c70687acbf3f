//! Python bindings for contikin: thin wrappers that convert numpy arrays and errors; the
//! kinematics live in the `contikin` crate. Imported as `contikin._contikin`.

mod arrays;
mod board;
mod calibration;
mod control;
mod dynamics;
mod loads;
mod paths;
mod renamed;
mod robot;
mod segments;
mod solve;
mod statics;

use pyo3::prelude::*;

/// The extension's Rust allocations (solver results, the arrays handed to numpy) come from
/// mimalloc, which keeps freed pages for reuse: with the system allocator every large result
/// was a fresh mmap, page-faulted in and unmapped again on each call.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

#[pymodule]
fn _contikin(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<robot::PyRobot>()?;
    m.add_class::<board::PyBoard>()?;
    m.add_class::<solve::PyIkResult>()?;
    m.add_class::<solve::PyBatchResult>()?;
    m.add_class::<solve::PyTrajectoryResult>()?;
    m.add_class::<statics::PyStaticsResult>()?;
    m.add_class::<statics::PyFrictionHistory>()?;
    m.add_class::<statics::PyInverseStaticsResult>()?;
    m.add_class::<dynamics::PyDynamicsResult>()?;
    m.add_class::<calibration::PyCalibrationResult>()?;
    m.add_class::<control::PySimulatedRobot>()?;
    m.add_class::<control::PyTipController>()?;
    m.add_class::<control::PyControlRun>()?;
    m.add_class::<control::PyControlStep>()?;
    m.add_function(wrap_pyfunction!(calibration::calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(paths::line, m)?)?;
    m.add_function(wrap_pyfunction!(paths::circle, m)?)?;
    m.add_function(wrap_pyfunction!(paths::polyline, m)?)?;
    m.add_function(wrap_pyfunction!(robot::assumed_paper_spring, m)?)?;
    m.add_function(wrap_pyfunction!(robot::assumed_paper_damping, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
