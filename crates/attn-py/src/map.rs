//! `AttentionMap`: the engine's attention map from Python.

use attn_core::{Accumulation, AttentionMap, FrameStats, HeadAxes, MapParams, OcclusionParams};
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArrayLike1, PyArrayLike2, PyReadwriteArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::core_err;
use crate::geometry::{PyPointCloud, field_of_view, many_poses, one_pose};

/// One frame's statistics, as returned by ``AttentionMap.update``.
#[pyclass(module = "attn._attn", name = "FrameStats", frozen)]
#[derive(Debug, Clone)]
pub struct PyFrameStats {
    /// The frame's time, ns.
    #[pyo3(get)]
    timestamp_ns: u64,
    /// ``"ok"``, ``"no_pose"`` or ``"empty_view"``.
    #[pyo3(get)]
    status: &'static str,
    /// Points inside the envelope (and not occluded).
    #[pyo3(get)]
    points_in_view: u32,
    /// Σ v over the frame's points.
    #[pyo3(get)]
    attention_mass: f64,
    /// BVH leaves scored.
    #[pyo3(get)]
    leaves_visited: u32,
    /// Time the engine took, seconds.
    #[pyo3(get)]
    compute_seconds: f64,
}

#[pymethods]
impl PyFrameStats {
    fn __repr__(&self) -> String {
        format!(
            "FrameStats(timestamp_ns={}, status='{}', points_in_view={}, attention_mass={})",
            self.timestamp_ns, self.status, self.points_in_view, self.attention_mass
        )
    }
}

impl From<FrameStats> for PyFrameStats {
    fn from(s: FrameStats) -> Self {
        PyFrameStats {
            timestamp_ns: s.timestamp_ns,
            status: s.status.name(),
            points_in_view: s.points_in_view,
            attention_mass: s.attention_mass,
            leaves_visited: s.leaves_visited,
            compute_seconds: s.compute_time.as_secs_f64(),
        }
    }
}

/// An attention map over a point cloud, fed one head pose at a time.
///
/// ``AttentionMap(cloud, fov, *, kernel=Gaussian(8), mode="cumulative")``. ``mode`` is
/// ``"cumulative"`` (V += v), ``"immediate"`` (V = v of the last frame), ``"decay"`` (needs
/// ``half_life`` seconds) or ``"window"`` (needs ``window`` seconds). ``occlusion=True`` gives no
/// attention to points hidden behind a nearer surface (about 10× slower per frame).
#[pyclass(module = "attn._attn", name = "AttentionMap")]
#[derive(Debug)]
pub struct PyAttentionMap {
    inner: AttentionMap,
}

#[pymethods]
impl PyAttentionMap {
    #[new]
    #[pyo3(signature = (cloud, fov, *, kernel = None, mode = "cumulative", half_life = None, window = None, occlusion = false, parallel = true))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        cloud: &PyPointCloud,
        fov: &Bound<'_, PyAny>,
        kernel: Option<&Bound<'_, PyAny>>,
        mode: &str,
        half_life: Option<f64>,
        window: Option<f64>,
        occlusion: bool,
        parallel: bool,
    ) -> PyResult<Self> {
        let fov = field_of_view(fov, kernel)?.check().map_err(core_err)?;
        let accumulation = accumulation(mode, half_life, window)?;
        let mut params = MapParams::new(accumulation).parallel(parallel);
        if occlusion {
            params = params.occlusion(OcclusionParams::default());
        }
        let inner = AttentionMap::new(cloud.inner.clone(), fov, params).map_err(core_err)?;
        Ok(PyAttentionMap { inner })
    }

    /// Adds one frame: ``position`` (3,) metres, ``quaternion_xyzw`` (4,) the head's orientation
    /// in the world, ``timestamp_ns`` (non-decreasing), ``head_axes`` the pose's convention
    /// (``"rep103"``: x forward, ``"optical"``: z forward, ``"openface"``: −z forward). A NaN
    /// makes a frame without a pose. Returns the frame's ``FrameStats``.
    #[pyo3(signature = (position, quaternion_xyzw, timestamp_ns, *, head_axes = "rep103"))]
    fn update(
        &mut self,
        py: Python<'_>,
        position: [f64; 3],
        quaternion_xyzw: [f64; 4],
        timestamp_ns: i64,
        head_axes: &str,
    ) -> PyResult<PyFrameStats> {
        let pose = one_pose(position, quaternion_xyzw, timestamp_ns, crate::geometry::head_axes(head_axes)?)?;
        let inner = &mut self.inner;
        let stats = py.detach(|| crate::threads::run(|| inner.update(&pose))).map_err(core_err)?;
        Ok(stats.into())
    }

    /// Adds many frames: ``poses`` (T, 7) rows ``[x, y, z, qx, qy, qz, qw]`` (a row with a NaN
    /// is a frame without a pose), ``timestamps_ns`` (T,). The GIL is released while the engine
    /// runs. Returns a dict of (T,) arrays: ``points_in_view``, ``attention_mass``, ``ok`` (the
    /// frame had a pose and something in view). A cumulative map takes the frames in batches, one
    /// pass over the cloud per 32 frames, and ends as ``update`` on each frame would leave it, to
    /// the bit. Timestamps that go backwards raise ``ValueError`` before any frame is added.
    #[pyo3(signature = (poses, timestamps_ns, *, head_axes = "rep103"))]
    fn update_many<'py>(
        &mut self,
        py: Python<'py>,
        poses: PyArrayLike2<'py, f64, AllowTypeChange>,
        timestamps_ns: PyArrayLike1<'py, i64, AllowTypeChange>,
        head_axes: &str,
    ) -> PyResult<Bound<'py, PyDict>> {
        let axes: HeadAxes = crate::geometry::head_axes(head_axes)?;
        let frames = many_poses(&poses, &timestamps_ns, axes)?;
        let inner = &mut self.inner;
        let (in_view, mass, ok) = py
            .detach(|| {
                crate::threads::run(|| {
                    let mut in_view = Vec::with_capacity(frames.len());
                    let mut mass = Vec::with_capacity(frames.len());
                    let mut ok = Vec::with_capacity(frames.len());
                    // in batches of frames (one pass over the cloud per batch, in cumulative
                    // mode), each frame's statistics as update gives them
                    inner.update_many_with(&frames, |s| {
                        in_view.push(s.points_in_view);
                        mass.push(s.attention_mass);
                        ok.push(s.status == attn_core::FrameStatus::Ok);
                    })?;
                    Ok::<_, attn_core::Error>((in_view, mass, ok))
                })
            })
            .map_err(core_err)?;
        let d = PyDict::new(py);
        d.set_item("points_in_view", in_view.into_pyarray(py))?;
        d.set_item("attention_mass", mass.into_pyarray(py))?;
        d.set_item("ok", ok.into_pyarray(py))?;
        Ok(d)
    }

    /// The map V, an (N,) float32 array in the order of the cloud's points (a new array).
    fn values<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        let inner = &self.inner;
        py.detach(|| inner.values()).into_pyarray(py)
    }

    /// Writes V into ``out``, a writable contiguous (N,) float32 array (no allocation of a new
    /// array, for per-frame loops).
    fn values_into(&self, py: Python<'_>, mut out: PyReadwriteArray1<'_, f32>) -> PyResult<()> {
        let slice =
            out.as_slice_mut().map_err(|_| PyValueError::new_err("out must be a C-contiguous float32 array"))?;
        let inner = &self.inner;
        py.detach(|| inner.values_into(slice)).map_err(core_err)
    }

    /// Sets every value back to 0 and forgets the frames seen.
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// The accumulation mode's name.
    #[getter]
    fn mode(&self) -> &'static str {
        self.inner.params().accumulation.name()
    }

    /// Frames seen, frames without a pose, frames with nothing in view.
    #[getter]
    fn frames(&self) -> (u64, u64, u64) {
        let t = self.inner.totals();
        (t.frames, t.no_pose, t.empty_view)
    }

    /// Points in the cloud (as given).
    fn __len__(&self) -> usize {
        self.inner.cloud().input_len()
    }

    fn __repr__(&self) -> String {
        let t = self.inner.totals();
        format!("AttentionMap(mode='{}', {} points, {} frames)", self.mode(), self.__len__(), t.frames)
    }
}

fn accumulation(mode: &str, half_life: Option<f64>, window: Option<f64>) -> PyResult<Accumulation> {
    match (mode, half_life, window) {
        ("cumulative", None, None) => Ok(Accumulation::Cumulative),
        ("immediate", None, None) => Ok(Accumulation::Immediate),
        ("decay", Some(h), None) => Ok(Accumulation::Decay { half_life: h }),
        ("window", None, Some(w)) => Ok(Accumulation::Window { width: w }),
        ("decay", None, _) => Err(PyValueError::new_err("mode='decay' needs half_life=SECONDS")),
        ("window", _, None) => Err(PyValueError::new_err("mode='window' needs window=SECONDS")),
        ("cumulative" | "immediate" | "decay" | "window", _, _) => Err(PyValueError::new_err(format!(
            "half_life goes with mode='decay' and window with mode='window', not mode={mode:?}"
        ))),
        _ => Err(PyValueError::new_err(format!(
            "mode must be 'cumulative', 'immediate', 'decay' or 'window', got {mode:?}"
        ))),
    }
}
