//! Python bindings for contikin.
//!
//! Placeholder crate: the pyo3 module is tracked in the Python package issue and is not
//! implemented yet.
