//! `attn.meeting`: who looks at whom, as `attn meeting` (the same library call).

use std::path::PathBuf;

use attn_core::meeting::{MeetingMethod, MeetingParams};
use attn_core::tracker::HmmParams;
use attn_io::meeting::{MeetingOutputs, MeetingRequest, MeetingRun, meeting_summary, run_meeting};
use numpy::IntoPyArray;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::errors::io_err;

/// What ``attn.meeting`` returns.
#[pyclass(module = "attn._attn", name = "MeetingResult", frozen)]
#[derive(Debug)]
pub struct PyMeetingResult {
    request: MeetingRequest,
    run: MeetingRun,
}

/// A serialisable value as Python's `json.loads` of its JSON.
pub(crate) fn json<'py, T: serde::Serialize>(py: Python<'py>, value: &T) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).map_err(|e| PyValueError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

#[pymethods]
impl PyMeetingResult {
    /// The per-frame track as a dict of columns, as track.csv (``pandas.DataFrame(r.track)``):
    /// ``timestamp_ns``, ``time_s``, ``person``, ``target`` (``none`` for nobody, empty without a
    /// pose), ``confidence``, ``state``, then ``p_<name>`` per person and target and ``p_none``.
    #[getter]
    fn track<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let r = &self.run.result;
        let (mut t, mut time_s, mut person, mut target, mut confidence, mut state) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut p: Vec<Vec<f64>> = vec![Vec::new(); r.columns()];
        for row in attn_io::meeting::track_rows(r) {
            t.push(row.timestamp_ns);
            time_s.push(row.time_s);
            person.push(row.person);
            target.push(row.target);
            confidence.push(row.confidence);
            state.push(row.state);
            for (col, &v) in p.iter_mut().zip(row.posterior) {
                col.push(v);
            }
        }
        let d = PyDict::new(py);
        d.set_item("timestamp_ns", t.into_pyarray(py))?;
        d.set_item("time_s", time_s.into_pyarray(py))?;
        d.set_item("person", person)?;
        d.set_item("target", target)?;
        d.set_item("confidence", confidence.into_pyarray(py))?;
        d.set_item("state", state)?;
        for (c, col) in p.into_iter().enumerate() {
            let name = r.names.get(c).map_or("none", String::as_str);
            d.set_item(format!("p_{name}"), col.into_pyarray(py))?;
        }
        Ok(d)
    }

    /// The people, then the static targets.
    #[getter]
    fn names(&self) -> Vec<String> {
        self.run.result.names.clone()
    }

    /// The people.
    #[getter]
    fn people(&self) -> Vec<String> {
        self.run.result.people.iter().map(|p| p.name.clone()).collect()
    }

    /// summary.json as a dict: per person the fitted head model and attention (``attention``),
    /// the group's looking-at matrix, mutual gaze and attention received (``group``).
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json(py, &meeting_summary(&self.request, &self.run))
    }

    /// The looking-at matrix: ``{person: {name: share of the person's time with a pose}}``.
    #[getter]
    fn looking_at<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let g = &self.run.result.group;
        let d = PyDict::new(py);
        for (row, shares) in g.rows.iter().zip(&g.looking_at) {
            let inner = PyDict::new(py);
            for (col, share) in g.columns.iter().zip(shares) {
                if col != row {
                    inner.set_item(col, share)?;
                }
            }
            d.set_item(row, inner)?;
        }
        Ok(d)
    }

    /// Every mutual-gaze episode: dicts with ``a``, ``b``, ``start_s``, ``end_s``, ``duration_s``.
    #[getter]
    fn mutual_gaze<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        Ok(json(py, &self.run.result.group.mutual_gaze)?.cast_into::<PyList>()?)
    }

    /// The files written (empty unless ``out`` was given).
    #[getter]
    fn written(&self) -> Vec<PathBuf> {
        self.run.written.clone()
    }

    /// Whether some input was skipped (the CLI's exit code 3).
    #[getter]
    fn lost_data(&self) -> bool {
        self.run.report.lost_data()
    }

    fn __repr__(&self) -> String {
        let r = &self.run.result;
        format!("MeetingResult({} people, {} frames, names={:?})", r.people_count, r.timeline.times.len(), r.names)
    }
}

/// Tracks who looks at whom, as ``attn meeting`` does; see its ``--help`` for every option.
#[pyfunction]
#[pyo3(signature = (poses, *, targets = None, out = None, viz = true, pictures = true, topics = None, person = None, frames = None, world_frame = None, time = "header", head_axes = None, camera_pose = None, min_confidence = 0.5, time_offset = 0.0, method = "model", tilt = true, hmm = true, dwell = 0.5, cone_deg = 15.0, period = None, settle_speed_deg_s = 0.0, smooth = true))]
#[allow(clippy::too_many_arguments)]
pub fn meeting(
    py: Python<'_>,
    poses: PathBuf,
    targets: Option<PathBuf>,
    out: Option<PathBuf>,
    viz: bool,
    pictures: bool,
    topics: Option<Vec<String>>,
    person: Option<std::collections::BTreeMap<String, String>>,
    frames: Option<Vec<String>>,
    world_frame: Option<String>,
    time: &str,
    head_axes: Option<String>,
    camera_pose: Option<String>,
    min_confidence: f64,
    time_offset: f64,
    method: &str,
    tilt: bool,
    hmm: bool,
    dwell: f64,
    cone_deg: f64,
    period: Option<f64>,
    settle_speed_deg_s: f64,
    smooth: bool,
) -> PyResult<PyMeetingResult> {
    let pose_options = crate::io::pose_options(world_frame, time, head_axes, camera_pose, min_confidence, time_offset)?;
    let method = match method {
        "model" => MeetingMethod::Model,
        "gmm" => MeetingMethod::Gmm,
        "cone" => MeetingMethod::Cone,
        other => return Err(PyValueError::new_err(format!("method must be 'model', 'gmm' or 'cone', got {other:?}"))),
    };
    let mut named: Vec<(Option<String>, String)> = topics.unwrap_or_default().into_iter().map(|t| (None, t)).collect();
    named.extend(person.unwrap_or_default().into_iter().map(|(n, t)| (Some(n), t)));
    let frames = frames
        .unwrap_or_default()
        .into_iter()
        .map(|f| match f.split_once('=') {
            Some((n, fr)) => (Some(n.to_owned()), fr.to_owned()),
            None => (None, f),
        })
        .collect();
    let params = MeetingParams {
        method,
        tilt,
        hmm: hmm.then_some(HmmParams { dwell, max_evidence: 1.0 }),
        cone_deg,
        period_s: period,
        settle_speed_deg_s,
        smooth,
    };
    params.check().map_err(|e| PyValueError::new_err(e.to_string()))?;
    let request = MeetingRequest { poses, targets, pose_options, topics: named, frames, params };
    let outputs = out.map(|dir| MeetingOutputs { dir, pictures, viz });
    let run = py.detach(|| crate::threads::run(|| run_meeting(&request, outputs.as_ref(), &mut ()))).map_err(io_err)?;
    Ok(PyMeetingResult { request, run })
}
