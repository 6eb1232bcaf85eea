//! `Live`: attention tracked while it happens, a pose at a time ([`attn_core::LiveTracker`],
//! what `attn live` runs).

use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::Arc;

use attn_core::{FrameStatus, LiveFrame, LiveTracker};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyIterator, PyList, PyString};

use crate::errors::{core_err, io_err};
use crate::geometry::one_pose;

/// Tracks named targets as poses arrive, with the answers of ``attn.run(..., no_gmm=True,
/// refit_every=0)`` on the same poses (what ``attn live`` runs); with ``model=`` (a model.json),
/// the model's components, with the answers of ``attn.run(..., model=..., refit_every=0)``;
/// with ``learn=True`` (the default without targets and model), a model learned as ``attn.run``
/// learns it: fitted when the training window closes (the answers of ``attn.run(...,
/// refit_every=0)``), then refitted every ``refit_every`` seconds on a thread of its own, the
/// new model taken between two frames (``names`` may then grow).
///
/// ``Live(scene, targets=None, *, model=None, learn=False, head_axes="optical",
/// points_per_m2=2500.0, **options)`` takes the options of ``attn.run``
/// (``attn.default_options()``). ``push`` gives the frames a pose
/// completes, oldest first: none while the eye lead and the head-turn rule wait for the poses
/// they look ahead to (``lag_s``, 0.7 s with the defaults), and the whole training window at
/// once when it closes (``train_seconds``, with the head–eye calibration); ``finish`` gives the
/// frames still waiting at the end. Each frame is a dict: ``timestamp_ns``, ``target`` (a name,
/// ``"none"``, or ``None`` for a frame without a pose or with nothing in view),
/// ``confidence``, ``state`` and ``posterior`` (name → probability). ``stream(poses)`` does
/// both over any iterable of ``(position, quaternion_xyzw, timestamp_ns)``, yielding each frame
/// as it is answered. The work runs with the GIL released.
#[pyclass(module = "attn._attn", name = "Live")]
#[derive(Debug)]
pub struct PyLive {
    inner: LiveTracker,
    axes: attn_core::HeadAxes,
    /// The output names of the last frame answered, shared by the answers until they change.
    names: Arc<[String]>,
    /// The same names as Python strings, built once per set of names.
    py_names: Option<PyNames>,
}

/// A set of output names and the same as Python strings.
type PyNames = (Arc<[String]>, Vec<Py<PyString>>);

/// A frame's answer in Python's terms.
#[derive(Debug, Clone)]
struct Answer {
    timestamp_ns: u64,
    target: Option<usize>,
    confidence: f64,
    status: FrameStatus,
    /// The output names at the frame (a learned model's refit may add one).
    names: Arc<[String]>,
    posterior: Vec<f64>,
}

impl Answer {
    /// The answer of `f`; `names` holds the names of the frame before, replaced when they change
    /// (names are only ever added, so a change is a longer list).
    fn of(f: &LiveFrame<'_>, names: &mut Arc<[String]>) -> Answer {
        if names.len() != f.names.len() {
            *names = Arc::from(f.names);
        }
        Answer {
            timestamp_ns: f.timestamp_ns,
            target: f.target,
            confidence: f.confidence,
            status: f.status,
            names: names.clone(),
            posterior: f.posterior.to_vec(),
        }
    }
}

impl PyLive {
    fn answers_to_python<'py>(&mut self, py: Python<'py>, answers: &[Answer]) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for a in answers {
            if !self.py_names.as_ref().is_some_and(|(names, _)| Arc::ptr_eq(names, &a.names)) {
                let strings = a.names.iter().map(|n| PyString::new(py, n).unbind()).collect();
                self.py_names = Some((a.names.clone(), strings));
            }
            let names = self.py_names.as_ref().map_or(&[][..], |(_, s)| &s[..]);
            let d = PyDict::new(py);
            d.set_item("timestamp_ns", a.timestamp_ns)?;
            d.set_item("target", a.target.and_then(|k| names.get(k)).map(|n| n.bind(py)))?;
            d.set_item("confidence", a.confidence)?;
            d.set_item("state", a.status.name())?;
            let p = PyDict::new(py);
            for (name, v) in names.iter().zip(&a.posterior) {
                p.set_item(name.bind(py), v)?;
            }
            d.set_item("posterior", p)?;
            list.append(d)?;
        }
        Ok(list)
    }
}

#[pymethods]
impl PyLive {
    #[new]
    #[pyo3(signature = (scene, targets = None, *, model = None, learn = false, head_axes = "optical", points_per_m2 = 2500.0, **options))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scene: PathBuf,
        targets: Option<PathBuf>,
        model: Option<PathBuf>,
        learn: bool,
        head_axes: &str,
        points_per_m2: f64,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let axes = crate::geometry::head_axes(head_axes)?;
        let options = crate::io::run_options(options)?;
        if learn && model.is_some() {
            return Err(pyo3::exceptions::PyValueError::new_err(
                "Live: learn=True learns the model; give it or model=",
            ));
        }
        let learn = learn || (targets.is_none() && model.is_none());
        let targets = match &targets {
            Some(path) => attn_io::targets::read_targets(path).map_err(io_err)?.targets,
            None => Vec::new(),
        };
        let model = model.as_deref().map(attn_io::pipeline::read_model).transpose().map_err(io_err)?;
        let (_, index) = py.detach(|| attn_io::pipeline::read_scene(&scene, points_per_m2, &mut ())).map_err(io_err)?;
        let refit_every = if learn { options.refit_every } else { 0.0 };
        let options = attn_core::RunOptions { refit_every, ..options };
        let pipeline = options.build(index.bounds()).map_err(core_err)?;
        let fov = pipeline.fov.check().map_err(core_err)?;
        let inner = match &model {
            Some(model) => LiveTracker::with_model(index, fov, model, &targets, &pipeline.protocol),
            None if learn => LiveTracker::learning(index, fov, &targets, &pipeline.protocol),
            None => LiveTracker::named(index, fov, &targets, &pipeline.protocol),
        }
        .map_err(core_err)?;
        let names = Arc::from(inner.names());
        Ok(PyLive { inner, axes, names, py_names: None })
    }

    /// The output names: the targets, a model's other component names, then ``none`` (a
    /// learned model's come when the training window closes).
    #[getter]
    fn names(&self) -> Vec<String> {
        self.inner.names().to_vec()
    }

    /// The refits a learned model has taken: ``(timestamp_ns, components)`` each.
    #[getter]
    fn refits(&self) -> Vec<(u64, usize)> {
        self.inner.refits().iter().map(|r| (r.timestamp_ns, r.k)).collect()
    }

    /// How long after a frame a pose must arrive for the frame to be answered, seconds.
    #[getter]
    fn lag_s(&self) -> f64 {
        self.inner.lag_ns() as f64 * 1e-9
    }

    /// Adds a pose (position in metres, orientation ``[qx, qy, qz, qw]`` in the head axes given
    /// to the constructor; NaN for a frame without a pose) and returns the frames it completes.
    /// A pose older than the one before raises ``ValueError`` and changes nothing.
    fn push<'py>(
        &mut self,
        py: Python<'py>,
        position: [f64; 3],
        quaternion_xyzw: [f64; 4],
        timestamp_ns: i64,
    ) -> PyResult<Bound<'py, PyList>> {
        let pose = one_pose(position, quaternion_xyzw, timestamp_ns, self.axes)?;
        let (inner, names) = (&mut self.inner, &mut self.names);
        let answers = py
            .detach(|| {
                let mut answers = Vec::new();
                inner.push(pose, &mut |f| answers.push(Answer::of(f, names))).map(|()| answers)
            })
            .map_err(core_err)?;
        self.answers_to_python(py, &answers)
    }

    /// The end of the stream: the frames still waiting.
    fn finish<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let (inner, names) = (&mut self.inner, &mut self.names);
        let answers = py
            .detach(|| {
                let mut answers = Vec::new();
                inner.finish(&mut |f| answers.push(Answer::of(f, names))).map(|()| answers)
            })
            .map_err(core_err)?;
        self.answers_to_python(py, &answers)
    }

    /// The frames of ``poses`` (any iterable of ``(position, quaternion_xyzw, timestamp_ns)``),
    /// each yielded as soon as it is answered, then those still waiting at the end: ``push`` on
    /// each pose, then ``finish``.
    fn stream(slf: Bound<'_, Self>, poses: &Bound<'_, PyAny>) -> PyResult<LiveStream> {
        Ok(LiveStream { live: slf.unbind(), poses: poses.try_iter()?.unbind(), pending: VecDeque::new(), done: false })
    }

    fn __repr__(&self) -> String {
        format!("Live({} names, lag {:.2} s)", self.inner.names().len(), self.lag_s())
    }
}

/// The frames of ``Live.stream(poses)``, as they are answered.
#[pyclass(module = "attn._attn", name = "LiveStream")]
#[derive(Debug)]
pub struct LiveStream {
    live: Py<PyLive>,
    poses: Py<PyIterator>,
    /// Answered frames not yet yielded (a pose may complete several).
    pending: VecDeque<Py<PyAny>>,
    /// The poses are exhausted and `finish` has run.
    done: bool,
}

#[pymethods]
impl LiveStream {
    fn __iter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    fn __next__(&mut self, py: Python<'_>) -> PyResult<Option<Py<PyAny>>> {
        while self.pending.is_empty() && !self.done {
            // the next pose first: the iterable's own code may use the Live
            let item = self.poses.bind(py).clone().next();
            let mut live = self.live.bind(py).borrow_mut();
            let frames = match item {
                Some(item) => {
                    let (position, quaternion_xyzw, timestamp_ns): ([f64; 3], [f64; 4], i64) = item?.extract()?;
                    live.push(py, position, quaternion_xyzw, timestamp_ns)?
                }
                None => {
                    self.done = true;
                    live.finish(py)?
                }
            };
            self.pending.extend(frames.iter().map(Bound::unbind));
        }
        Ok(self.pending.pop_front())
    }
}
