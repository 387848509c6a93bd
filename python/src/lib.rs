//! `hyperstat._hyperstat`: the compiled half of the Python package `hyperstat`.
//!
//! It calls the library directly (no files, no CLI): numpy arrays or a file in, a report with
//! the CLI's JSON and numpy arrays out. Library errors become `hyperstat.InputError` (a
//! `ValueError`) with the CLI's one-line message; outcomes stay values, as in the JSON. Every
//! long call releases the GIL and asks Python for pending signals between its stages, so
//! Ctrl-C interrupts it (`KeyboardInterrupt`).

mod arrays;
mod checks;
mod cluster;
mod packing;
mod report;
mod work;

use pyo3::create_exception;
use pyo3::prelude::*;

create_exception!(
    hyperstat,
    InputError,
    pyo3::exceptions::PyValueError,
    "Bad input or a bad parameter: the message is the command line's one line, naming the file or argument and the field."
);

/// A library error as an `InputError` (an interrupt as `KeyboardInterrupt`).
pub fn input_err(e: hyperstat::Error) -> PyErr {
    match e {
        hyperstat::Error::Interrupted { .. } => {
            pyo3::exceptions::PyKeyboardInterrupt::new_err(e.to_string())
        }
        e => InputError::new_err(e.to_string()),
    }
}

#[pymodule]
fn _hyperstat(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("InputError", m.py().get_type::<InputError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<packing::PyPacking>()?;
    m.add_class::<report::PyReport>()?;
    m.add_function(wrap_pyfunction!(work::read, m)?)?;
    m.add_function(wrap_pyfunction!(work::read_trajectory, m)?)?;
    m.add_function(wrap_pyfunction!(work::embedded, m)?)?;
    m.add_function(wrap_pyfunction!(work::generate, m)?)?;
    m.add_function(wrap_pyfunction!(work::analyze, m)?)?;
    m.add_function(wrap_pyfunction!(work::analyze_many, m)?)?;
    m.add_function(wrap_pyfunction!(work::ring_lesson, m)?)?;
    m.add_function(wrap_pyfunction!(work::settle, m)?)?;
    m.add_function(wrap_pyfunction!(work::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(work::ensemble, m)?)?;
    m.add_function(wrap_pyfunction!(work::ensemble_combine, m)?)?;
    m.add_function(wrap_pyfunction!(work::jam_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(checks::verify, m)?)?;
    m.add_function(wrap_pyfunction!(checks::failure_table, m)?)?;
    m.add_function(wrap_pyfunction!(cluster::frame_starts, m)?)?;
    m.add_function(wrap_pyfunction!(cluster::series_header, m)?)?;
    m.add_function(wrap_pyfunction!(cluster::analyze_frames, m)?)?;
    m.add_function(wrap_pyfunction!(cluster::analyze_rows, m)?)?;
    m.add_function(wrap_pyfunction!(cluster::packing_from_json, m)?)?;
    m.add_function(wrap_pyfunction!(cluster::chosen_frames, m)?)?;
    Ok(())
}
