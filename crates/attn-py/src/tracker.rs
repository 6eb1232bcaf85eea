//! `Tracker`: which target the person attends to, frame by frame.

use std::path::PathBuf;

use attn_core::{Evidence, HmmParams, TrackFrame, Tracker, TrackerParams};
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLike1, PyArrayLike2, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::core_err;
use crate::geometry::{PyPointCloud, field_of_view, many_poses, one_pose};
use crate::model::{PyGaussianMixture, read_targets};

/// Tracks, per frame, the posterior over the model's components (and ``"none"``).
///
/// ``Tracker(cloud, model, fov, *, kernel=Gaussian(8), evidence="sight", hmm=True, dwell=0.25)``
/// has the tracker defaults of ``attn run`` and ``attn.run``: sight evidence (how far the line
/// of sight passes from each region, in angle) and a sticky HMM (dwell time ``dwell`` seconds)
/// that suppresses brief glances. It sees one frame at a time, so it has neither the eye lead
/// nor the head–eye model that ``attn.run`` fits to the training window: the eyes are taken to
/// look where the head points. ``evidence="vote"``: each point in view votes for the component
/// whose region holds it; ``evidence="raw", hmm=False`` is Veronese et al.'s eq. 15 exactly.
/// ``targets`` (a targets.json path) adds per-target "in view" bookkeeping;
/// ``Tracker.from_targets`` tracks named targets without a GMM.
#[pyclass(module = "attn._attn", name = "Tracker")]
#[derive(Debug)]
pub struct PyTracker {
    inner: Tracker,
    last: Option<TrackFrame>,
}

fn tracker_params(
    evidence: &str,
    hmm: bool,
    dwell: f64,
    max_evidence: f64,
    background: bool,
    parallel: bool,
) -> PyResult<TrackerParams> {
    let evidence = match evidence {
        "vote" => Evidence::Vote,
        "sight" => Evidence::Sight,
        "normalized" | "normalised" => Evidence::Normalized,
        "raw" => Evidence::Raw,
        other => {
            return Err(PyValueError::new_err(format!(
                "evidence must be 'sight', 'vote', 'normalized' or 'raw', got {other:?}"
            )));
        }
    };
    Ok(TrackerParams::paper()
        .evidence(evidence)
        .background(background)
        .hmm(hmm.then_some(HmmParams { dwell, max_evidence }))
        .parallel(parallel))
}

#[pymethods]
impl PyTracker {
    #[new]
    #[pyo3(signature = (cloud, model, fov, *, kernel = None, evidence = "sight", hmm = true, dwell = 0.25, max_evidence = 1.0, background = false, targets = None, parallel = true))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        cloud: &PyPointCloud,
        model: &PyGaussianMixture,
        fov: &Bound<'_, PyAny>,
        kernel: Option<&Bound<'_, PyAny>>,
        evidence: &str,
        hmm: bool,
        dwell: f64,
        max_evidence: f64,
        background: bool,
        targets: Option<PathBuf>,
        parallel: bool,
    ) -> PyResult<Self> {
        let fov = field_of_view(fov, kernel)?.check().map_err(core_err)?;
        let params = tracker_params(evidence, hmm, dwell, max_evidence, background, parallel)?;
        let targets = read_targets(targets)?;
        let (c, m) = (cloud.inner.clone(), &model.inner);
        let inner = py
            .detach(|| {
                crate::threads::run(|| {
                    let mut t = Tracker::new(c, fov, m, params)?;
                    if !targets.is_empty() {
                        t.set_regions(&targets)?;
                    }
                    Ok::<_, attn_core::Error>(t)
                })
            })
            .map_err(core_err)?;
        Ok(PyTracker { inner, last: None })
    }

    /// A tracker over the named targets of a targets.json file, without a GMM: each target's
    /// posterior is its share of the frame's attention; the last state is ``"none"``.
    #[staticmethod]
    #[pyo3(signature = (cloud, targets, fov, *, kernel = None, hmm = true, dwell = 0.25, max_evidence = 1.0, parallel = true))]
    #[allow(clippy::too_many_arguments)]
    fn from_targets(
        py: Python<'_>,
        cloud: &PyPointCloud,
        targets: PathBuf,
        fov: &Bound<'_, PyAny>,
        kernel: Option<&Bound<'_, PyAny>>,
        hmm: bool,
        dwell: f64,
        max_evidence: f64,
        parallel: bool,
    ) -> PyResult<Self> {
        let fov = field_of_view(fov, kernel)?.check().map_err(core_err)?;
        let params = tracker_params("normalized", hmm, dwell, max_evidence, false, parallel)?;
        let targets = read_targets(Some(targets))?;
        let c = cloud.inner.clone();
        let inner = py.detach(|| crate::threads::run(|| Tracker::named(c, fov, &targets, params))).map_err(core_err)?;
        Ok(PyTracker { inner, last: None })
    }

    /// Tracks one frame (arguments as ``AttentionMap.update``); returns the posterior over
    /// ``state_names``, a (S,) float64 array.
    #[pyo3(signature = (position, quaternion_xyzw, timestamp_ns, *, head_axes = "rep103"))]
    fn update<'py>(
        &mut self,
        py: Python<'py>,
        position: [f64; 3],
        quaternion_xyzw: [f64; 4],
        timestamp_ns: i64,
        head_axes: &str,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let pose = one_pose(position, quaternion_xyzw, timestamp_ns, crate::geometry::head_axes(head_axes)?)?;
        let inner = &mut self.inner;
        let frame = py.detach(|| crate::threads::run(|| inner.update(&pose))).map_err(core_err)?;
        self.last = Some(frame);
        Ok(PyArray1::from_slice(py, self.inner.posterior()))
    }

    /// Tracks many frames (arguments as ``AttentionMap.update_many``; the GIL is released).
    /// Returns a dict: ``timestamp_ns`` (T,), ``target`` (list of names, ``"none"`` when no
    /// target), ``confidence`` (T,), ``state`` (list of ``"ok"``/``"no_pose"``/``"empty_view"``),
    /// ``posterior`` (T, S).
    #[pyo3(signature = (poses, timestamps_ns, *, head_axes = "rep103"))]
    fn update_many<'py>(
        &mut self,
        py: Python<'py>,
        poses: PyArrayLike2<'py, f64, AllowTypeChange>,
        timestamps_ns: PyArrayLike1<'py, i64, AllowTypeChange>,
        head_axes: &str,
    ) -> PyResult<Bound<'py, PyDict>> {
        let frames = many_poses(&poses, &timestamps_ns, crate::geometry::head_axes(head_axes)?)?;
        let inner = &mut self.inner;
        let s = inner.state_names().len();
        let (track, post) = py
            .detach(|| {
                crate::threads::run(|| {
                    let mut track = Vec::with_capacity(frames.len());
                    let mut post = Vec::with_capacity(frames.len() * s);
                    for f in &frames {
                        track.push(inner.update(f)?);
                        post.extend_from_slice(inner.posterior());
                    }
                    Ok::<_, attn_core::Error>((track, post))
                })
            })
            .map_err(core_err)?;
        self.last = track.last().copied();
        let names = self.inner.state_names();
        let d = PyDict::new(py);
        d.set_item("timestamp_ns", track.iter().map(|f| f.timestamp_ns).collect::<Vec<_>>().into_pyarray(py))?;
        d.set_item("target", track.iter().map(|f| target_name(names, f)).collect::<Vec<_>>())?;
        d.set_item("confidence", track.iter().map(|f| f.confidence).collect::<Vec<_>>().into_pyarray(py))?;
        d.set_item("state", track.iter().map(|f| f.status.name()).collect::<Vec<_>>())?;
        let post: Bound<'py, PyArray2<f64>> = PyArray1::from_vec(py, post).reshape([track.len(), s])?;
        d.set_item("posterior", post)?;
        Ok(d)
    }

    /// The states: the components' (or targets') names, then ``"none"`` where there is one.
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.inner.state_names().to_vec()
    }

    /// The last frame's posterior over ``state_names``.
    #[getter]
    fn posterior<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.posterior())
    }

    /// The last frame's target name, or ``None`` (no pose, nothing in view, or "none" won).
    #[getter]
    fn target(&self) -> Option<String> {
        let f = self.last?;
        f.target.map(|j| self.inner.state_names()[j].clone())
    }

    /// The last frame's winning posterior (0 without evidence).
    #[getter]
    fn confidence(&self) -> f64 {
        self.last.map_or(0.0, |f| f.confidence)
    }

    /// The last frame's status: ``"ok"``, ``"no_pose"`` or ``"empty_view"`` (``None`` before the first).
    #[getter]
    fn status(&self) -> Option<&'static str> {
        self.last.map(|f| f.status.name())
    }

    /// Forgets the frames seen (the HMM restarts from a uniform prior).
    fn reset(&mut self) {
        self.inner.reset();
        self.last = None;
    }

    fn __repr__(&self) -> String {
        format!("Tracker(states={:?})", self.inner.state_names())
    }
}

fn target_name<'a>(names: &'a [String], f: &TrackFrame) -> &'a str {
    f.target.map_or("none", |j| names[j].as_str())
}
