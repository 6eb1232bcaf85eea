//! `read_poses`, `read_cloud` and `run`: attn's file formats and its pipeline
//! ([`attn_io::pipeline::run`], the call `attn run` makes), without any command-line layer.

use std::path::PathBuf;

use attn_core::pipeline::RunOptions;
use attn_core::{FrameStatus, HeadAxes};
use attn_io::pipeline::{FaceRun, Outputs, RunRequest, StartFrom, TrackFormat};
use attn_io::poses::{PoseOptions, TimeSource};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use crate::errors::io_err;
use crate::model::PyGaussianMixture;

/// The pose-reading keyword arguments shared by `read_poses` and `run`.
#[derive(Debug)]
struct PoseKw<'a> {
    topic: Option<String>,
    frame: Option<String>,
    world_frame: Option<String>,
    time: &'a str,
    head_axes: Option<String>,
    camera_pose: Option<String>,
    min_confidence: f64,
    face_id: Option<u32>,
    time_offset: f64,
    axis: &'a str,
    gaze: Option<PathBuf>,
}

/// The pose options of ``attn.meeting`` (its people's topics and frames are set per person).
pub(crate) fn pose_options(
    world_frame: Option<String>,
    time: &str,
    head_axes: Option<String>,
    camera_pose: Option<String>,
    min_confidence: f64,
    time_offset: f64,
) -> PyResult<PoseOptions> {
    PoseKw {
        topic: None,
        frame: None,
        world_frame,
        time,
        head_axes,
        camera_pose,
        min_confidence,
        face_id: None,
        time_offset,
        axis: "head",
        gaze: None,
    }
    .options()
}

impl PoseKw<'_> {
    fn options(&self) -> PyResult<PoseOptions> {
        let time = match self.time {
            "header" => TimeSource::Header,
            "log" => TimeSource::Log,
            other => return Err(PyValueError::new_err(format!("time must be 'header' or 'log', got {other:?}"))),
        };
        let camera_pose = match &self.camera_pose {
            Some(text) => Some(
                attn_io::targets::parse_camera_pose(text)
                    .map_err(|e| PyValueError::new_err(format!("camera_pose: {e}")))?,
            ),
            None => None,
        };
        let offset_ns = (self.time_offset * 1e9).round();
        if !(offset_ns.is_finite() && offset_ns.abs() < 9.2e18) {
            return Err(PyValueError::new_err(format!(
                "time_offset must be finite seconds within ±9.2e9, got {}",
                self.time_offset
            )));
        }
        Ok(PoseOptions {
            topic: self.topic.clone(),
            frame: self.frame.clone(),
            world_frame: self.world_frame.clone(),
            time,
            head_axes: self.head_axes.as_deref().map(crate::geometry::head_axes).transpose()?,
            camera_pose,
            min_confidence: self.min_confidence,
            time_offset_ns: offset_ns as i64,
            face_id: self.face_id,
            axis: match self.axis {
                "head" => attn_io::poses::SightAxis::Head,
                "gaze" => attn_io::poses::SightAxis::Gaze,
                other => return Err(PyValueError::new_err(format!("axis must be 'head' or 'gaze', got {other:?}"))),
            },
            gaze_file: self.gaze.clone(),
            ..PoseOptions::default()
        })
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
/// topic or TF tree, or a rosbag2 folder), an OpenFace CSV, or a pose table (.csv/.jsonl).
///
/// Returns a dict of numpy arrays: ``timestamp_ns`` (T,) uint64, ``position`` (T, 3) float64
/// metres, ``orientation`` (T, 4) float64 ``[x, y, z, w]``, ``valid`` (T,) bool; rows without a
/// pose are NaN. Whatever the source, the orientation is in REP 103 head axes (x forward, y
/// left, z up), ``head_axes="rep103"``, the default of ``AttentionMap.update_many`` and
/// ``Tracker``, so the poses can be passed straight on. Also ``source_head_axes`` (the
/// convention the file was read in), ``source`` and ``face_id``. ``time_offset`` (seconds) is
/// added to every frame's time, as ``attn run --time-offset``.
#[pyfunction]
#[pyo3(signature = (path, *, topic = None, frame = None, world_frame = None, time = "header", head_axes = None, camera_pose = None, min_confidence = 0.5, face_id = None, time_offset = 0.0, axis = "head", gaze = None))]
#[allow(clippy::too_many_arguments)]
pub fn read_poses<'py>(
    py: Python<'py>,
    path: PathBuf,
    topic: Option<String>,
    frame: Option<String>,
    world_frame: Option<String>,
    time: &str,
    head_axes: Option<String>,
    camera_pose: Option<String>,
    min_confidence: f64,
    face_id: Option<u32>,
    time_offset: f64,
    axis: &str,
    gaze: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let kw = PoseKw {
        topic,
        frame,
        world_frame,
        time,
        head_axes,
        camera_pose,
        min_confidence,
        face_id,
        time_offset,
        axis,
        gaze,
    };
    let options = kw.options()?;
    let logs = py.detach(|| attn_io::poses::read_poses(&path, &options)).map_err(io_err)?;
    let log = one_log(logs, |l| l.face_id)?;
    // attn's head frame H (z forward) back to REP 103: R_H = R · C, so R = R_H · C⁻¹
    let to_rep103 = HeadAxes::Rep103.source_from_head().inverse();
    let n = log.poses.len();
    let mut position = Vec::with_capacity(n * 3);
    let mut orientation = Vec::with_capacity(n * 4);
    let mut valid = Vec::with_capacity(n);
    for p in &log.poses {
        match &p.world_from_head {
            Some(iso) => {
                let t = iso.translation.vector;
                let q = (iso.rotation * to_rep103).coords;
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
    d.set_item("head_axes", HeadAxes::Rep103.name())?;
    d.set_item("source_head_axes", log.head_axes.name())?;
    d.set_item("source", &log.source)?;
    d.set_item("face_id", log.face_id)?;
    Ok(d)
}

/// Reads a point cloud (.ply, .pcd, .xyz, or an .mcap with a PointCloud2 / foxglove.PointCloud)
/// as an (N, 3) float32 array of x, y, z; a mesh (.obj, .gltf, .glb, a PLY with faces) is
/// sampled uniformly by area at ``points_per_m2``, reproducibly.
#[pyfunction]
#[pyo3(signature = (path, *, points_per_m2 = 2500.0))]
pub fn read_cloud<'py>(py: Python<'py>, path: PathBuf, points_per_m2: f64) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let cloud = py.detach(|| attn_io::cloud::read_cloud_with(&path, points_per_m2)).map_err(io_err)?;
    let n = cloud.points.len();
    let flat: Vec<f32> = cloud.points.into_iter().flatten().collect();
    PyArray1::from_vec(py, flat).reshape([n, 3])
}

/// What ``attn.run`` returns.
#[pyclass(module = "attn._attn", name = "RunResult", frozen)]
#[derive(Debug)]
pub struct PyRunResult {
    run: FaceRun,
}

#[pymethods]
impl PyRunResult {
    /// The per-frame track as a dict (pandas-ready: ``pandas.DataFrame(result.track)``), the
    /// columns of track.csv: ``timestamp_ns``, ``time_s`` (seconds from the first frame),
    /// ``target`` (empty for a frame without a pose or with nothing in view), ``confidence``,
    /// ``state``, then ``p_<name>`` per output name.
    #[getter]
    fn track<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let t = self.run.track();
        let d = PyDict::new(py);
        d.set_item("timestamp_ns", t.rows.iter().map(|r| r.timestamp_ns).collect::<Vec<_>>().into_pyarray(py))?;
        let first = t.rows.first().map_or(0, |r| r.timestamp_ns);
        let time_s: Vec<f64> = t.rows.iter().map(|r| (r.timestamp_ns - first) as f64 * 1e-9).collect();
        d.set_item("time_s", time_s.into_pyarray(py))?;
        d.set_item("target", t.rows.iter().map(|r| r.target.as_str()).collect::<Vec<_>>())?;
        d.set_item("confidence", t.rows.iter().map(|r| r.confidence).collect::<Vec<_>>().into_pyarray(py))?;
        d.set_item("state", t.rows.iter().map(|r| r.state.as_str()).collect::<Vec<_>>())?;
        for (j, name) in t.names.iter().enumerate() {
            let col: Vec<f64> = t.rows.iter().map(|r| r.posterior[j]).collect();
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

    /// Every visit to a target, as visits.csv: a list of dicts with ``target``, ``start_s``,
    /// ``end_s``, ``duration_s``, ``frames``, ``mean_confidence``
    /// (``pandas.DataFrame(result.visits)``).
    #[getter]
    fn visits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let text =
            serde_json::to_string(&self.run.result.ledger.visits).map_err(|e| PyValueError::new_err(e.to_string()))?;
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
        self.run.lost_data()
    }

    /// Pickles as JSON, for the workers of a process pool or a distributed engine.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let text = serde_json::to_string(&self.run).map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok((py.get_type::<PyRunResult>().getattr("_from_json")?, (text,)))
    }

    /// Unpickles (see ``__reduce__``).
    #[staticmethod]
    fn _from_json(text: &str) -> PyResult<Self> {
        let run =
            serde_json::from_str(text).map_err(|e| PyValueError::new_err(format!("not a pickled RunResult: {e}")))?;
        Ok(PyRunResult { run })
    }

    fn __repr__(&self) -> String {
        format!("RunResult({} frames, names={:?})", self.run.result.frames.len(), self.run.result.names)
    }
}

/// attn's default options, as a dict: the keyword arguments of ``run`` and their defaults
/// (the defaults of ``attn run``'s flags, chosen by evaluation).
#[pyfunction]
pub fn default_options(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let text = serde_json::to_string(&RunOptions::default()).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let v = py.import("json")?.call_method1("loads", (text,))?;
    let d = v.cast_into::<PyDict>()?;
    // a pair reads back as a list from JSON; the keyword takes a tuple
    let k_range =
        d.get_item("k_range")?.map(|r| PyTuple::new(py, r.try_iter()?.collect::<PyResult<Vec<_>>>()?)).transpose()?;
    if let Some(k) = k_range {
        d.set_item("k_range", k)?;
    }
    Ok(d)
}

/// One keyword argument as JSON, for [`RunOptions`]'s deserialiser.
fn json_value(name: &str, v: &Bound<'_, PyAny>) -> PyResult<serde_json::Value> {
    use serde_json::Value;
    if v.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = v.cast::<pyo3::types::PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if let Ok(s) = v.extract::<String>() {
        return Ok(Value::String(s));
    }
    if let Ok(i) = v.extract::<i64>() {
        return Ok(Value::from(i));
    }
    if let Ok(f) = v.extract::<f64>() {
        return serde_json::Number::from_f64(f)
            .map(Value::Number)
            .ok_or_else(|| PyValueError::new_err(format!("{name} must be finite, got {f}")));
    }
    if let Ok(pair) = v.extract::<(i64, i64)>() {
        return Ok(Value::from(vec![pair.0, pair.1]));
    }
    Err(PyTypeError::new_err(format!("{name}: unsupported value of type {}", v.get_type().name()?)))
}

/// [`RunOptions`] from keyword arguments named as its fields; each is checked on its own, so a
/// bad one is named.
pub(crate) fn run_options(options: Option<&Bound<'_, PyDict>>) -> PyResult<RunOptions> {
    let mut all = serde_json::Map::new();
    if let Some(options) = options {
        let known = serde_json::to_value(RunOptions::default()).map_err(|e| PyValueError::new_err(e.to_string()))?;
        for (key, value) in options.iter() {
            let name: String = key.extract()?;
            if known.get(&name).is_none() {
                return Err(PyTypeError::new_err(format!(
                    "run() got an unexpected keyword argument '{name}' (the options are those of attn.default_options())"
                )));
            }
            let value = json_value(&name, &value)?;
            let one = serde_json::json!({ name.clone(): value.clone() });
            serde_json::from_value::<RunOptions>(one).map_err(|e| {
                PyValueError::new_err(format!("{name}: {}", e.to_string().split(" at line").next().unwrap_or("")))
            })?;
            all.insert(name, value);
        }
    }
    serde_json::from_value(serde_json::Value::Object(all)).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// Runs attn's pipeline, the one ``attn run`` runs: fit a GMM on the first ``train_seconds`` of
/// the log (default 60) or start from ``model`` (a model.json path), or track the ``targets``
/// directly with ``no_gmm=True``; then track every frame. With ``out`` (a folder), also writes
/// what ``attn run`` writes there. Every option of ``attn run --help`` is a keyword argument of
/// the same name (``--eye-lead`` is ``eye_lead=``) and the same default; see
/// ``attn.default_options()``. ``paper=True`` is Veronese et al.'s configuration.
#[pyfunction]
#[pyo3(signature = (poses, scene, *, targets = None, model = None, no_gmm = false, out = None, format = "csv", viz = true, pictures = true, topic = None, frame = None, world_frame = None, time = "header", head_axes = None, camera_pose = None, min_confidence = 0.5, face_id = None, time_offset = 0.0, axis = "head", gaze = None, points_per_m2 = 2500.0, **options))]
#[allow(clippy::too_many_arguments)]
pub fn run(
    py: Python<'_>,
    poses: PathBuf,
    scene: PathBuf,
    targets: Option<PathBuf>,
    model: Option<PathBuf>,
    no_gmm: bool,
    out: Option<PathBuf>,
    format: &str,
    viz: bool,
    pictures: bool,
    topic: Option<String>,
    frame: Option<String>,
    world_frame: Option<String>,
    time: &str,
    head_axes: Option<String>,
    camera_pose: Option<String>,
    min_confidence: f64,
    face_id: Option<u32>,
    time_offset: f64,
    axis: &str,
    gaze: Option<PathBuf>,
    points_per_m2: f64,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<PyRunResult> {
    let kw = PoseKw {
        topic,
        frame,
        world_frame,
        time,
        head_axes,
        camera_pose,
        min_confidence,
        face_id,
        time_offset,
        axis,
        gaze,
    };
    let start = match (model, no_gmm) {
        (Some(_), true) => return Err(PyValueError::new_err("model= and no_gmm=True exclude each other")),
        (Some(m), false) => StartFrom::Model(m),
        (None, true) if targets.is_none() => {
            return Err(PyValueError::new_err("no_gmm=True tracks the targets: give targets="));
        }
        (None, true) => StartFrom::NamedTargets,
        (None, false) => StartFrom::Train,
    };
    let format = match format {
        "csv" => TrackFormat::Csv,
        "jsonl" => TrackFormat::Jsonl,
        other => return Err(PyValueError::new_err(format!("format must be 'csv' or 'jsonl', got {other:?}"))),
    };
    let request = RunRequest {
        poses,
        pose_options: kw.options()?,
        scene,
        points_per_m2,
        targets,
        start,
        options: run_options(options)?,
    };
    let outputs = out.map(|dir| Outputs { dir, format, viz, pictures });
    let runs = py
        .detach(|| crate::threads::run(|| attn_io::pipeline::run(&request, outputs.as_ref(), &mut ())))
        .map_err(io_err)?;
    let run = one_log(runs, |r| r.face_id)?;
    Ok(PyRunResult { run })
}
