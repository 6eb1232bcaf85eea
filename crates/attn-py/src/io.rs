//! `read_poses`, `read_cloud` and `run`: attn's file formats and the CLI's pipeline.

use std::path::{Path, PathBuf};

use attn_core::FrameStatus;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::errors::{io_err, to_py_err};
use crate::model::PyGaussianMixture;

/// Command-line arguments from keyword arguments.
#[derive(Debug, Default)]
struct Argv(Vec<String>);

impl Argv {
    fn path(&mut self, flag: &str, p: &Path) {
        self.0.push(flag.to_owned());
        self.0.push(p.to_string_lossy().into_owned());
    }
    fn opt<T: ToString>(&mut self, flag: &str, v: Option<T>) {
        if let Some(v) = v {
            self.0.push(flag.to_owned());
            self.0.push(v.to_string());
        }
    }
    fn flag(&mut self, flag: &str, on: bool) {
        if on {
            self.0.push(flag.to_owned());
        }
    }
}

/// The pose-reading options shared by `read_poses` and `run`.
#[derive(Debug)]
struct PoseKw {
    topic: Option<String>,
    frame: Option<String>,
    world_frame: Option<String>,
    time: Option<String>,
    head_axes: Option<String>,
    camera_pose: Option<String>,
    min_confidence: Option<f64>,
    face_id: Option<u32>,
    time_offset: Option<f64>,
}

impl PoseKw {
    fn push(&self, a: &mut Argv) {
        a.opt("--topic", self.topic.as_ref());
        a.opt("--frame", self.frame.as_ref());
        a.opt("--world-frame", self.world_frame.as_ref());
        a.opt("--time", self.time.as_ref());
        a.opt("--head-axes", self.head_axes.as_ref());
        a.opt("--camera-pose", self.camera_pose.as_ref());
        a.opt("--min-confidence", self.min_confidence);
        a.opt("--face-id", self.face_id);
        // nine decimals: the CLI reads decimal seconds exactly, and rejects exponents
        a.opt("--time-offset", self.time_offset.map(|s| format!("{s:.9}")));
    }
}

fn one_log<T>(mut logs: Vec<T>, face_ids: impl Fn(&T) -> Option<u32>) -> PyResult<T> {
    if logs.len() == 1 {
        return Ok(logs.remove(0));
    }
    let ids: Vec<String> = logs.iter().map(|l| face_ids(l).map_or("?".to_owned(), |f| f.to_string())).collect();
    Err(PyValueError::new_err(format!("the log tracks several faces ({}); choose one with face_id=", ids.join(", "))))
}

/// Reads head poses from a log, exactly as ``attn run`` does: an MCAP (ROS 2 or Foxglove, pose
/// topic or TF tree), an OpenFace CSV, or a pose table (.csv/.jsonl).
///
/// Returns a dict of numpy arrays: ``timestamp_ns`` (T,) uint64, ``position`` (T, 3) float64
/// metres, ``orientation`` (T, 4) float64 ``[x, y, z, w]``, ``valid`` (T,) bool; rows without a
/// pose are NaN. The orientation is in attn's head frame (z forward, x right, y down), which is
/// ``head_axes="optical"``: feed it back with ``update_many(..., head_axes="optical")``. Also
/// ``head_axes`` (the source's convention), ``source`` and ``face_id``. ``time_offset``
/// (seconds) is added to every frame's time, as ``attn run --time-offset``.
#[pyfunction]
#[pyo3(signature = (path, *, topic = None, frame = None, world_frame = None, time = None, head_axes = None, camera_pose = None, min_confidence = None, face_id = None, time_offset = None))]
#[allow(clippy::too_many_arguments)]
pub fn read_poses<'py>(
    py: Python<'py>,
    path: PathBuf,
    topic: Option<String>,
    frame: Option<String>,
    world_frame: Option<String>,
    time: Option<String>,
    head_axes: Option<String>,
    camera_pose: Option<String>,
    min_confidence: Option<f64>,
    face_id: Option<u32>,
    time_offset: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let kw = PoseKw { topic, frame, world_frame, time, head_axes, camera_pose, min_confidence, face_id, time_offset };
    let mut a = Argv::default();
    a.path("--poses", &path);
    kw.push(&mut a);
    let logs = py.detach(|| attn_cli::read_pose_logs(&a.0)).map_err(|e| to_py_err(&e))?;
    let log = one_log(logs, |l| l.face_id)?;
    let n = log.poses.len();
    let mut position = Vec::with_capacity(n * 3);
    let mut orientation = Vec::with_capacity(n * 4);
    let mut valid = Vec::with_capacity(n);
    for p in &log.poses {
        match &p.world_from_head {
            Some(iso) => {
                let t = iso.translation.vector;
                let q = iso.rotation.coords;
                position.extend([t.x, t.y, t.z].map(f64::from));
                orientation.extend([q.x, q.y, q.z, q.w].map(f64::from));
                valid.push(true);
            }
            None => {
                position.extend([f64::NAN; 3]);
                orientation.extend([f64::NAN; 4]);
                valid.push(false);
            }
        }
    }
    let d = PyDict::new(py);
    d.set_item("timestamp_ns", log.poses.iter().map(|p| p.timestamp_ns).collect::<Vec<_>>().into_pyarray(py))?;
    d.set_item("position", PyArray1::from_vec(py, position).reshape([n, 3])?)?;
    d.set_item("orientation", PyArray1::from_vec(py, orientation).reshape([n, 4])?)?;
    d.set_item("valid", valid.into_pyarray(py))?;
    d.set_item("head_axes", log.head_axes.name())?;
    d.set_item("source", &log.source)?;
    d.set_item("face_id", log.face_id)?;
    Ok(d)
}

/// Reads a point cloud (.ply, .pcd, .xyz, or an .mcap with a PointCloud2 / foxglove.PointCloud)
/// as an (N, 3) float32 array of x, y, z.
#[pyfunction]
pub fn read_cloud<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let cloud = py.detach(|| attn_io::cloud::read_cloud(&path)).map_err(io_err)?;
    let n = cloud.points.len();
    let flat: Vec<f32> = cloud.points.into_iter().flatten().collect();
    PyArray1::from_vec(py, flat).reshape([n, 3])
}

/// What ``attn.run`` returns.
#[pyclass(module = "attn._attn", name = "RunResult", frozen)]
#[derive(Debug)]
pub struct PyRunResult {
    run: attn_cli::FaceRun,
}

#[pymethods]
impl PyRunResult {
    /// The per-frame track as a dict (pandas-ready: ``pandas.DataFrame(result.track)``), the
    /// columns of track.csv: ``timestamp_ns``, ``target``, ``confidence``, ``state``, then
    /// ``p_<name>`` per output name.
    #[getter]
    fn track<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let r = &self.run.result;
        let d = PyDict::new(py);
        d.set_item("timestamp_ns", r.frames.iter().map(|f| f.timestamp_ns).collect::<Vec<_>>().into_pyarray(py))?;
        d.set_item("target", r.target_names.iter().map(|&j| r.names[j].as_str()).collect::<Vec<_>>())?;
        d.set_item("confidence", r.frames.iter().map(|f| f.confidence).collect::<Vec<_>>().into_pyarray(py))?;
        d.set_item("state", r.frames.iter().map(|f| f.status.name()).collect::<Vec<_>>())?;
        let w = r.names.len();
        for (j, name) in r.names.iter().enumerate() {
            let col: Vec<f64> = (0..r.frames.len()).map(|i| r.posteriors[i * w + j]).collect();
            d.set_item(format!("p_{name}"), col.into_pyarray(py))?;
        }
        Ok(d)
    }

    /// The output names (the targets, then ``none``).
    #[getter]
    fn names(&self) -> Vec<String> {
        self.run.result.names.clone()
    }

    /// The final model (``None`` when tracking named targets without a GMM).
    #[getter]
    fn model(&self) -> Option<PyGaussianMixture> {
        self.run.result.model.clone().map(|inner| PyGaussianMixture { inner })
    }

    /// The cumulative attention map over the whole log, (N,) float32 in the scene's point order.
    #[getter]
    fn attention_map<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, &self.run.result.full_map)
    }

    /// The attention map of the training window, (N,) float32.
    #[getter]
    fn training_map<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, &self.run.result.training_map)
    }

    /// Per target: dwell seconds, visits, first view, share of time (as in summary.json).
    #[getter]
    fn targets<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let text =
            serde_json::to_string(&self.run.result.ledger.targets).map_err(|e| PyValueError::new_err(e.to_string()))?;
        let v = py.import("json")?.call_method1("loads", (text,))?;
        Ok(v.cast_into::<PyList>()?)
    }

    /// Frames: total, with a pose, without a pose, with nothing in view.
    #[getter]
    fn frames(&self) -> (usize, usize, usize, usize) {
        let f = &self.run.result.frames;
        let count = |s: FrameStatus| f.iter().filter(|x| x.status == s).count();
        (f.len(), f.len() - count(FrameStatus::NoPose), count(FrameStatus::NoPose), count(FrameStatus::EmptyView))
    }

    /// OpenFace's face id, when the log tracks several faces.
    #[getter]
    fn face_id(&self) -> Option<u32> {
        self.run.face_id
    }

    /// The files written (empty unless ``out`` was given).
    #[getter]
    fn written(&self) -> Vec<PathBuf> {
        self.run.written.clone()
    }

    /// Whether some input was skipped (the CLI's exit code 3).
    #[getter]
    fn lost_data(&self) -> bool {
        self.run.lost
    }

    fn __repr__(&self) -> String {
        format!("RunResult({} frames, names={:?})", self.run.result.frames.len(), self.run.result.names)
    }
}

/// Runs the CLI's pipeline (``attn run``) in-process: fit a GMM on the first ``train_seconds``
/// of the log (default 60) or start from ``model`` (a model.json path), then track every frame.
/// With ``out`` (a folder), also writes what ``attn run`` writes there. Any other option of
/// ``attn run --help`` goes in ``options``, e.g. ``options=["--envelope", "cone", "--paper"]``.
#[pyfunction]
#[pyo3(signature = (poses, scene, *, targets = None, train_seconds = None, model = None, paper = false, out = None, topic = None, frame = None, world_frame = None, time = None, head_axes = None, camera_pose = None, min_confidence = None, face_id = None, time_offset = None, options = Vec::new()))]
#[allow(clippy::too_many_arguments)]
pub fn run(
    py: Python<'_>,
    poses: PathBuf,
    scene: PathBuf,
    targets: Option<PathBuf>,
    train_seconds: Option<f64>,
    model: Option<PathBuf>,
    paper: bool,
    out: Option<PathBuf>,
    topic: Option<String>,
    frame: Option<String>,
    world_frame: Option<String>,
    time: Option<String>,
    head_axes: Option<String>,
    camera_pose: Option<String>,
    min_confidence: Option<f64>,
    face_id: Option<u32>,
    time_offset: Option<f64>,
    options: Vec<String>,
) -> PyResult<PyRunResult> {
    let kw = PoseKw { topic, frame, world_frame, time, head_axes, camera_pose, min_confidence, face_id, time_offset };
    let mut a = Argv::default();
    a.path("--poses", &poses);
    a.path("--scene", &scene);
    kw.push(&mut a);
    if let Some(t) = &targets {
        a.path("--targets", t);
    }
    a.opt("--train-seconds", train_seconds);
    if let Some(m) = &model {
        a.path("--model", m);
    }
    a.flag("--paper", paper);
    if let Some(o) = &out {
        a.path("--out", o);
    }
    a.0.extend(options);
    let write = out.is_some();
    let runs = py.detach(|| crate::threads::run(|| attn_cli::run_pipeline(&a.0, write))).map_err(|e| to_py_err(&e))?;
    let run = one_log(runs, |r| r.face_id)?;
    Ok(PyRunResult { run })
}
