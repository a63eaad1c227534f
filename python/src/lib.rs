//! `navfield._native`: the compiled half of the Python package `navfield`. Every function
//! here converts Python values to the core crate's types, calls the core's public API and
//! converts the results to numpy arrays and plain Python values; the algorithms, formats and
//! messages are the core's.

mod analysis;
mod basin;
mod convert;
mod long;
mod sweep;
mod world;

use pyo3::prelude::*;

pyo3::create_exception!(
    navfield,
    GpuError,
    pyo3::exceptions::PyRuntimeError,
    "The GPU failed while working, or ``backend=\"gpu\"`` found no usable adapter."
);

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // numpy's C API is fetched on its first use, by running numpy's Python code: were that
    // first use the arrays a call returns, a Ctrl-C pending then would fail the fetch, and
    // the numpy crate panics on that ("Failed to access NumPy array API capsule"). Fetched
    // here, at import, it is never fetched again.
    numpy::PyArray1::<u8>::from_slice(m.py(), &[]);
    // Before any thread of ours exists: see `quiet_vulkan_layers`.
    navfield::engine::quiet_vulkan_layers();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("GpuError", m.py().get_type::<GpuError>())?;
    let outcomes: Vec<&str> = navfield::Outcome::ALL.iter().map(|o| o.name()).collect();
    m.add("OUTCOMES", pyo3::types::PyTuple::new(m.py(), outcomes)?)?;
    m.add_class::<world::World>()?;
    m.add_class::<basin::BasinMap>()?;
    m.add_function(wrap_pyfunction!(analysis::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::eval, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::equilibria, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::continuation, m)?)?;
    m.add_function(wrap_pyfunction!(basin::basin, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::merge_sweeps, m)?)?;
    Ok(())
}
