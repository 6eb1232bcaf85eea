//! `attn.batch`: the sessions of a manifest, through the library of `attn batch`
//! ([`attn_cli::batch`]): run here on attn's pool, or one session per task on a distributed
//! engine (the Python side, `attn/_batch.py`, sends [`batch_session`] to Dask's workers).

use std::path::PathBuf;

use attn_cli::batch::{BatchConfig, check_options, run_batch, run_session};
use attn_io::batch::{Session, SessionRow, read_manifest as read, write_sessions_csv};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::errors::io_err;
use crate::meeting::json;

fn config(out: PathBuf, options: Vec<String>, skip_seconds: Option<f64>, force: bool) -> BatchConfig {
    BatchConfig { out, run_options: options, skip_seconds, force }
}

fn from_json<T: serde::de::DeserializeOwned>(py: Python<'_>, value: &Bound<'_, PyAny>) -> PyResult<T> {
    let text: String = py.import("json")?.call_method1("dumps", (value,))?.extract()?;
    serde_json::from_str(&text).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// The sessions of a manifest (CSV or JSON lines) as dicts: ``id``, ``poses``, ``scene``,
/// ``targets``, ``labels`` (paths resolved against the manifest's folder; ``None`` when not
/// given) and ``options`` (a list of ``attn run`` options).
#[pyfunction]
pub fn read_manifest<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyAny>> {
    let sessions = read(&path).map_err(io_err)?;
    json(py, &sessions)
}

/// Checks ``attn run`` options for every session of a batch; raises ``ValueError`` naming a bad one.
#[pyfunction]
pub fn check_batch_options(options: Vec<String>) -> PyResult<()> {
    check_options(&config(PathBuf::new(), options, None, false)).map_err(|e| PyValueError::new_err(format!("{e:#}")))
}

/// Runs one session of a batch (a dict of :func:`read_manifest`) into ``out/<id>/``, or finds
/// its outputs complete; returns its rows of sessions.csv. Never raises for the session's own
/// failure: that is a row with ``status == "failed"``.
#[pyfunction]
#[pyo3(signature = (session, out, options = Vec::new(), skip_seconds = None, force = false))]
pub fn batch_session<'py>(
    py: Python<'py>,
    session: &Bound<'py, PyAny>,
    out: PathBuf,
    options: Vec<String>,
    skip_seconds: Option<f64>,
    force: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let session: Session = from_json(py, session)?;
    let config = config(out, options, skip_seconds, force);
    let rows = py.detach(|| crate::threads::run(|| run_session(&session, &config)));
    json(py, &rows)
}

/// Runs every session of a manifest on attn's pool, ``jobs`` threads (default: attn's), as
/// ``attn batch`` does; writes ``out/sessions.csv`` and returns its rows.
#[pyfunction]
#[pyo3(signature = (manifest, out, options = Vec::new(), jobs = None, skip_seconds = None, force = false))]
pub fn batch_local<'py>(
    py: Python<'py>,
    manifest: PathBuf,
    out: PathBuf,
    options: Vec<String>,
    jobs: Option<usize>,
    skip_seconds: Option<f64>,
    force: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let sessions = read(&manifest).map_err(io_err)?;
    let config = config(out, options, skip_seconds, force);
    let jobs = jobs.unwrap_or_else(crate::threads::num_threads);
    let rows = py
        .detach(|| run_batch(&sessions, &config, jobs, &|_, _| {}))
        .map_err(|e| PyValueError::new_err(format!("{e:#}")))?;
    json(py, &rows)
}

/// Writes sessions.csv from rows (dicts as :func:`batch_session` returns them).
#[pyfunction]
pub fn write_sessions(py: Python<'_>, path: PathBuf, rows: &Bound<'_, PyAny>) -> PyResult<()> {
    let rows: Vec<SessionRow> = from_json(py, rows)?;
    write_sessions_csv(&path, &rows).map_err(io_err)
}
