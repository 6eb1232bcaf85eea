//! attn's Python bindings: the `attn._attn` extension module of the `attn` wheel.
//!
//! The wrappers are thin: every algorithm lives in attn-core, every format in attn-io, and
//! `attn.run` calls the pipeline `attn run` calls ([`attn_io::pipeline::run`]), with
//! [`attn_core::pipeline::RunOptions`] built from its keyword arguments. Inputs are extracted while the
//! GIL is held; the engine then runs with the GIL released (`py.detach`). Errors are mapped in
//! `errors.rs` only.

mod batch;
mod errors;
mod geometry;
mod io;
mod live;
mod map;
mod meeting;
mod model;
mod screen;
mod threads;
mod tracker;

use pyo3::prelude::*;

/// attn: where a person's visual attention goes (the compiled core; import `attn`).
#[pymodule]
fn _attn(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("AttnError", py.get_type::<errors::AttnError>())?;
    m.add("FormatError", py.get_type::<errors::FormatError>())?;
    m.add("FitError", py.get_type::<errors::FitError>())?;
    m.add_class::<geometry::PyPointCloud>()?;
    m.add_class::<geometry::PyPyramid>()?;
    m.add_class::<geometry::PyCone>()?;
    m.add_class::<geometry::PyCylinder>()?;
    m.add_class::<geometry::PyGaussian>()?;
    m.add_class::<geometry::PyUniform>()?;
    m.add_class::<geometry::PyTaper>()?;
    m.add_class::<map::PyAttentionMap>()?;
    m.add_class::<map::PyFrameStats>()?;
    m.add_class::<model::PyGaussianMixture>()?;
    m.add_class::<tracker::PyTracker>()?;
    m.add_class::<live::PyLive>()?;
    m.add_class::<live::LiveStream>()?;
    m.add_class::<io::PyRunResult>()?;
    m.add_class::<meeting::PyMeetingResult>()?;
    m.add_class::<screen::PyScreenResult>()?;
    m.add_function(wrap_pyfunction!(model::fit_gmm, m)?)?;
    m.add_function(wrap_pyfunction!(io::read_poses, m)?)?;
    m.add_function(wrap_pyfunction!(io::read_cloud, m)?)?;
    m.add_function(wrap_pyfunction!(io::run, m)?)?;
    m.add_function(wrap_pyfunction!(meeting::meeting, m)?)?;
    m.add_function(wrap_pyfunction!(screen::screen, m)?)?;
    m.add_function(wrap_pyfunction!(io::default_options, m)?)?;
    m.add_function(wrap_pyfunction!(batch::read_manifest, m)?)?;
    m.add_function(wrap_pyfunction!(batch::check_batch_options, m)?)?;
    m.add_function(wrap_pyfunction!(batch::batch_session, m)?)?;
    m.add_function(wrap_pyfunction!(batch::batch_local, m)?)?;
    m.add_function(wrap_pyfunction!(batch::write_sessions, m)?)?;
    m.add_function(wrap_pyfunction!(threads::num_threads, m)?)?;
    m.add_function(wrap_pyfunction!(threads::_after_fork, m)?)?;
    Ok(())
}
