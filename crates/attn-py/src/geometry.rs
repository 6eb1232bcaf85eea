//! `PointCloud`, the envelopes (`Pyramid`, `Cone`, `Cylinder`), the kernels (`Gaussian`,
//! `Uniform`, `Taper`) and head poses from numpy.

use std::sync::Arc;

use attn_core::{Envelope, FovParams, HeadAxes, HeadPose, Kernel, PointCloud};
use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArrayLike1, PyArrayLike2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

use crate::errors::core_err;

/// What `PointCloud.__reduce__` returns: the class and its constructor's argument.
type Reduced<'py> = (Bound<'py, PyAny>, (Bound<'py, PyArray2<f32>>,));

/// A scene's points, indexed for attention queries.
///
/// ``PointCloud(points)`` takes an (N, 3) array of x, y, z in metres (float32, or anything numpy
/// can convert to it, such as float64 or a list). The points are copied once into BVH leaf
/// order; every result is given back in the order of ``points``. Points with a non-finite
/// coordinate are dropped from the index (their attention reads 0).
#[pyclass(module = "attn._attn", name = "PointCloud", frozen)]
#[derive(Debug)]
pub struct PyPointCloud {
    pub inner: Arc<PointCloud>,
}

#[pymethods]
impl PyPointCloud {
    #[new]
    fn new(py: Python<'_>, points: &Bound<'_, PyAny>) -> PyResult<Self> {
        let points: PyArrayLike2<'_, f32, AllowTypeChange> = points.extract().map_err(|_| {
            let shape = shape_of(points);
            PyValueError::new_err(format!("points must be an (N, 3) array of x, y, z, got {shape}"))
        })?;
        let a = points.as_array();
        if a.ncols() != 3 {
            return Err(PyValueError::new_err(format!("points must have shape (N, 3), got {:?}", points.shape())));
        }
        let rows: Vec<[f32; 3]> = a.rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect();
        let cloud = py.detach(|| crate::threads::run(|| PointCloud::new(&rows))).map_err(core_err)?;
        Ok(PyPointCloud { inner: Arc::new(cloud) })
    }

    /// Points given (including dropped non-finite ones).
    fn __len__(&self) -> usize {
        self.inner.input_len()
    }

    /// Points indexed (finite ones).
    #[getter]
    fn n_finite(&self) -> usize {
        self.inner.len()
    }

    /// Points dropped for a non-finite coordinate.
    #[getter]
    fn n_dropped(&self) -> usize {
        self.inner.dropped_non_finite()
    }

    /// BVH leaves.
    #[getter]
    fn leaf_count(&self) -> usize {
        self.inner.leaf_count()
    }

    /// ``(mins, maxs)``: the bounding box of the finite points, metres.
    #[getter]
    fn bounds(&self) -> ([f32; 3], [f32; 3]) {
        self.inner.bounds()
    }

    /// The indexed points as an (N, 3) float32 array in the order they were given (dropped
    /// points are NaN).
    fn points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let c = &self.inner;
        let mut flat = vec![f32::NAN; 3 * c.input_len()];
        for (i, &orig) in c.original_index().iter().enumerate() {
            let p = c.point(i);
            flat[3 * orig as usize..][..3].copy_from_slice(&[p.x, p.y, p.z]);
        }
        PyArray1::from_vec(py, flat).reshape([c.input_len(), 3])
    }

    /// Pickles as the points in their given order; unpickling indexes them again (the same
    /// leaves: the order is deterministic), so a cloud can go to the workers of a process pool.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py>> {
        Ok((py.get_type::<PyPointCloud>().into_any(), (self.points(py)?,)))
    }

    fn __repr__(&self) -> String {
        let (lo, hi) = self.inner.bounds();
        format!(
            "PointCloud({} points, {} leaves, bounds {:?} – {:?})",
            self.inner.input_len(),
            self.inner.leaf_count(),
            lo,
            hi
        )
    }
}

/// A rectangular pyramid field of view (Veronese et al.): full horizontal aperture
/// ``aperture_deg``, vertical ``vertical_deg`` (default: the same), between ``near`` and ``far``
/// metres along the line of sight.
#[pyclass(module = "attn._attn", name = "Pyramid", frozen)]
#[derive(Debug, Clone)]
pub struct PyPyramid {
    #[pyo3(get)]
    aperture_deg: f64,
    #[pyo3(get)]
    vertical_deg: f64,
    /// Near plane, metres.
    #[pyo3(get)]
    near: f64,
    /// Far plane, metres.
    #[pyo3(get)]
    far: f64,
}

#[pymethods]
impl PyPyramid {
    #[new]
    #[pyo3(signature = (aperture_deg = 60.0, *, vertical_deg = None, near = 0.05, far = 5.0))]
    fn new(aperture_deg: f64, vertical_deg: Option<f64>, near: f64, far: f64) -> PyResult<Self> {
        let p = PyPyramid { aperture_deg, vertical_deg: vertical_deg.unwrap_or(aperture_deg), near, far };
        fov_params(&p.envelope(), near, far, Kernel::default())?;
        Ok(p)
    }

    fn __repr__(&self) -> String {
        format!(
            "Pyramid(aperture_deg={}, vertical_deg={}, near={}, far={})",
            self.aperture_deg, self.vertical_deg, self.near, self.far
        )
    }
}

impl PyPyramid {
    fn envelope(&self) -> Envelope {
        Envelope::pyramid_deg(self.aperture_deg, self.vertical_deg)
    }
}

/// A circular cone field of view of full aperture ``aperture_deg``.
#[pyclass(module = "attn._attn", name = "Cone", frozen)]
#[derive(Debug, Clone)]
pub struct PyCone {
    #[pyo3(get)]
    aperture_deg: f64,
    /// Near plane, metres.
    #[pyo3(get)]
    near: f64,
    /// Far plane, metres.
    #[pyo3(get)]
    far: f64,
}

#[pymethods]
impl PyCone {
    #[new]
    #[pyo3(signature = (aperture_deg = 60.0, *, near = 0.05, far = 5.0))]
    fn new(aperture_deg: f64, near: f64, far: f64) -> PyResult<Self> {
        fov_params(&Envelope::cone_deg(aperture_deg), near, far, Kernel::default())?;
        Ok(PyCone { aperture_deg, near, far })
    }

    fn __repr__(&self) -> String {
        format!("Cone(aperture_deg={}, near={}, far={})", self.aperture_deg, self.near, self.far)
    }
}

/// A cylinder of ``radius`` metres along the line of sight (STAM's gaze envelope).
#[pyclass(module = "attn._attn", name = "Cylinder", frozen)]
#[derive(Debug, Clone)]
pub struct PyCylinder {
    #[pyo3(get)]
    radius: f64,
    /// Near plane, metres.
    #[pyo3(get)]
    near: f64,
    /// Far plane, metres.
    #[pyo3(get)]
    far: f64,
}

#[pymethods]
impl PyCylinder {
    #[new]
    #[pyo3(signature = (radius = 0.15, *, near = 0.05, far = 5.0))]
    fn new(radius: f64, near: f64, far: f64) -> PyResult<Self> {
        fov_params(&Envelope::cylinder(radius), near, far, Kernel::default())?;
        Ok(PyCylinder { radius, near, far })
    }

    fn __repr__(&self) -> String {
        format!("Cylinder(radius={}, near={}, far={})", self.radius, self.near, self.far)
    }
}

/// The Gaussian kernel of Veronese et al. (eq. 1): ``σ(z) = z·tan(α/(2τ))``; ``τ`` (default 8)
/// says how much narrower the Gaussian is than the envelope.
#[pyclass(module = "attn._attn", name = "Gaussian", frozen)]
#[derive(Debug, Clone)]
pub struct PyGaussian {
    #[pyo3(get)]
    tau: f64,
}

#[pymethods]
impl PyGaussian {
    #[new]
    #[pyo3(signature = (tau = 8.0))]
    fn new(tau: f64) -> PyResult<Self> {
        if !(tau.is_finite() && tau > 0.0) {
            return Err(PyValueError::new_err(format!("tau must be a positive number, got {tau}")));
        }
        Ok(PyGaussian { tau })
    }

    fn __repr__(&self) -> String {
        format!("Gaussian(tau={})", self.tau)
    }
}

/// Uniform attention (1) everywhere inside the envelope (STAM-Basic).
#[pyclass(module = "attn._attn", name = "Uniform", frozen)]
#[derive(Debug, Clone)]
pub struct PyUniform;

#[pymethods]
impl PyUniform {
    #[new]
    fn new() -> Self {
        PyUniform
    }

    fn __repr__(&self) -> &'static str {
        "Uniform()"
    }
}

/// Attention falling linearly from 1 on the axis to 0 at the envelope's edge (STAM-Heat).
#[pyclass(module = "attn._attn", name = "Taper", frozen)]
#[derive(Debug, Clone)]
pub struct PyTaper;

#[pymethods]
impl PyTaper {
    #[new]
    fn new() -> Self {
        PyTaper
    }

    fn __repr__(&self) -> &'static str {
        "Taper()"
    }
}

fn fov_params(envelope: &Envelope, near: f64, far: f64, kernel: Kernel) -> PyResult<FovParams> {
    let p = FovParams::new(*envelope).kernel(kernel).near(near).far(far);
    p.check().map_err(core_err)?;
    Ok(p)
}

/// The core's field of view from a Python envelope and kernel (default Gaussian τ = 8).
pub fn field_of_view(fov: &Bound<'_, PyAny>, kernel: Option<&Bound<'_, PyAny>>) -> PyResult<FovParams> {
    let kernel = match kernel {
        None => Kernel::default(),
        Some(k) => {
            if let Ok(g) = k.cast::<PyGaussian>() {
                Kernel::Gaussian { tau: g.get().tau }
            } else if k.cast::<PyUniform>().is_ok() {
                Kernel::Uniform
            } else if k.cast::<PyTaper>().is_ok() {
                Kernel::Taper
            } else {
                return Err(PyTypeError::new_err(format!(
                    "kernel must be attn.Gaussian, attn.Uniform or attn.Taper, got {}",
                    k.get_type().name()?
                )));
            }
        }
    };
    if let Ok(p) = fov.cast::<PyPyramid>() {
        let p = p.get();
        fov_params(&p.envelope(), p.near, p.far, kernel)
    } else if let Ok(c) = fov.cast::<PyCone>() {
        let c = c.get();
        fov_params(&Envelope::cone_deg(c.aperture_deg), c.near, c.far, kernel)
    } else if let Ok(c) = fov.cast::<PyCylinder>() {
        let c = c.get();
        fov_params(&Envelope::cylinder(c.radius), c.near, c.far, kernel)
    } else {
        Err(PyTypeError::new_err(format!(
            "fov must be attn.Pyramid, attn.Cone or attn.Cylinder, got {}",
            fov.get_type().name()?
        )))
    }
}

/// An argument's shape for an error message: `shape (6,)`, or its type when it is no array.
pub fn shape_of(v: &Bound<'_, PyAny>) -> String {
    let shape = v.py().import("numpy").and_then(|np| np.call_method1("shape", (v,))).and_then(|s| s.str());
    match shape {
        Ok(s) => format!("shape {s}"),
        Err(_) => v.get_type().name().map_or_else(|_| "another type".to_owned(), |n| format!("a {n}")),
    }
}

/// `rep103`, `optical` or `openface`.
pub fn head_axes(name: &str) -> PyResult<HeadAxes> {
    name.parse().map_err(|_| {
        PyValueError::new_err(format!("head_axes must be 'rep103', 'optical' or 'openface', got {name:?}"))
    })
}

/// A timestamp from Python (non-negative nanoseconds).
fn timestamp(t: i64) -> PyResult<u64> {
    u64::try_from(t).map_err(|_| PyValueError::new_err(format!("timestamp_ns must be ≥ 0, got {t}")))
}

/// One pose from a position, an `[x, y, z, w]` quaternion and a time.
pub fn one_pose(
    position: [f64; 3],
    quaternion_xyzw: [f64; 4],
    timestamp_ns: i64,
    axes: HeadAxes,
) -> PyResult<HeadPose> {
    HeadPose::from_position_xyzw(timestamp(timestamp_ns)?, position, quaternion_xyzw, axes).map_err(core_err)
}

/// Poses from a (T, 7) array `[x, y, z, qx, qy, qz, qw]` and (T,) times; a row with a NaN is a
/// frame without a pose.
pub fn many_poses(
    poses: &PyArrayLike2<'_, f64, AllowTypeChange>,
    timestamps_ns: &PyArrayLike1<'_, i64, AllowTypeChange>,
    axes: HeadAxes,
) -> PyResult<Vec<HeadPose>> {
    let p = poses.as_array();
    let t = timestamps_ns.as_array();
    if p.ncols() != 7 {
        return Err(PyValueError::new_err(format!(
            "poses must have shape (T, 7) = [x, y, z, qx, qy, qz, qw] per row, got {:?}",
            poses.shape()
        )));
    }
    if t.len() != p.nrows() {
        return Err(PyValueError::new_err(format!(
            "timestamps_ns has {} entries but poses has {} rows",
            t.len(),
            p.nrows()
        )));
    }
    p.rows()
        .into_iter()
        .zip(t.iter())
        .enumerate()
        .map(|(i, (r, &ts))| {
            one_pose([r[0], r[1], r[2]], [r[3], r[4], r[5], r[6]], ts, axes)
                .map_err(|e| PyValueError::new_err(format!("pose row {i}: {e}")))
        })
        .collect()
}
