//! `GaussianMixture` and `fit_gmm`: targets of attention.

use std::path::PathBuf;

use attn_core::gmm::WeightModel;
use attn_core::targets::name_components;
use attn_core::{Components, GaussianMixture, GmmParams, NamedTarget};
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayLike1, PyArrayLike2, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::errors::{FormatError, core_err, io_err};
use crate::geometry::PyPointCloud;

/// A fitted 3-D Gaussian mixture: the targets of attention.
///
/// ``means`` (K, 3), ``covariances`` (K, 3, 3), ``weights`` (K,) (with a background component,
/// ``weights`` plus ``background_weight`` sum to 1), ``names`` (one per component). ``to_json()``
/// gives the same text as the CLI's ``model.json``; ``GaussianMixture.from_json`` reads it back.
#[pyclass(module = "attn._attn", name = "GaussianMixture", frozen)]
#[derive(Debug, Clone)]
pub struct PyGaussianMixture {
    pub inner: GaussianMixture,
}

#[pymethods]
impl PyGaussianMixture {
    /// Reads a model from JSON text (``model.json``).
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        let inner: GaussianMixture =
            serde_json::from_str(text).map_err(|e| FormatError::new_err(format!("not an attn model: {e}")))?;
        inner.validate().map_err(core_err)?;
        Ok(PyGaussianMixture { inner })
    }

    /// The model as JSON text.
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(&self.inner).map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// Pickles as its JSON (``GaussianMixture.from_json(model.to_json())``).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        Ok((py.get_type::<PyGaussianMixture>().getattr("from_json")?, (self.to_json()?,)))
    }

    /// Components.
    #[getter]
    fn k(&self) -> usize {
        self.inner.k()
    }

    /// (K, 3) means, metres.
    #[getter]
    fn means<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let flat: Vec<f64> = self.inner.components.iter().flat_map(|c| c.mean).collect();
        PyArray1::from_vec(py, flat).reshape([self.inner.k(), 3])
    }

    /// (K, 3, 3) covariances, m².
    #[getter]
    fn covariances<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let flat: Vec<f64> = self.inner.components.iter().flat_map(|c| c.covariance.into_iter().flatten()).collect();
        PyArray1::from_vec(py, flat).reshape([self.inner.k(), 3, 3])
    }

    /// (K,) mixing weights.
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.components.iter().map(|c| c.weight).collect::<Vec<_>>().into_pyarray(py)
    }

    /// The background component's weight (``None`` without one).
    #[getter]
    fn background_weight(&self) -> Option<f64> {
        self.inner.background.as_ref().map(|b| b.weight)
    }

    /// The components' names (``target_<j>``, or the named targets they cover).
    #[getter]
    fn names(&self) -> Vec<String> {
        self.inner.components.iter().map(|c| c.name.clone()).collect()
    }

    /// The weighted log-likelihood per unit weight at convergence.
    #[getter]
    fn log_likelihood(&self) -> f64 {
        self.inner.report.log_likelihood
    }

    /// The log-likelihood after each EM iteration.
    #[getter]
    fn log_likelihood_history(&self) -> Vec<f64> {
        self.inner.report.log_likelihood_history.clone()
    }

    /// BIC of the chosen K (lower is better).
    #[getter]
    fn bic(&self) -> f64 {
        self.inner.report.bic
    }

    /// ``(k, bic)`` for every K tried.
    #[getter]
    fn bic_by_k(&self) -> Vec<(usize, f64)> {
        self.inner.report.bic_by_k.iter().map(|b| (b.k, b.bic)).collect()
    }

    /// EM iterations of the chosen fit.
    #[getter]
    fn iterations(&self) -> usize {
        self.inner.report.iterations
    }

    /// Whether EM reached the tolerance.
    #[getter]
    fn converged(&self) -> bool {
        self.inner.report.converged
    }

    /// (N, K) responsibilities (plus a last column for the background, if any) of ``points``
    /// (N, 3).
    fn predict_proba<'py>(
        &self,
        py: Python<'py>,
        points: PyArrayLike2<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let a = points.as_array();
        if a.ncols() != 3 {
            return Err(PyValueError::new_err(format!("points must have shape (N, 3), got {:?}", a.shape())));
        }
        let m = self.inner.k() + usize::from(self.inner.background.is_some());
        let mut out = vec![0.0; a.nrows() * m];
        let prepared = self.inner.prepared().map_err(core_err)?;
        for (r, o) in a.rows().into_iter().zip(out.chunks_mut(m)) {
            prepared.predict_proba_into([r[0], r[1], r[2]], o).map_err(core_err)?;
        }
        PyArray1::from_vec(py, out).reshape([a.nrows(), m])
    }

    fn __repr__(&self) -> String {
        format!("GaussianMixture(k={}, names={:?})", self.inner.k(), self.names())
    }
}

/// Reads named targets from a targets.json file.
pub fn read_targets(path: Option<PathBuf>) -> PyResult<Vec<NamedTarget>> {
    match path {
        None => Ok(Vec::new()),
        Some(p) => Ok(attn_io::targets::read_targets(&p).map_err(io_err)?.targets),
    }
}

/// Fits a weighted Gaussian mixture to an attention map: the targets of attention.
///
/// ``weights`` (N,) are attention values in the cloud's point order (for example
/// ``AttentionMap.values()``). K is ``k`` if given, else chosen by BIC over ``k_range``.
/// ``weight_model="repeated"`` counts a point of weight w as w points; ``"grouped"`` is the
/// paper's eq. 10. ``background=True`` adds a uniform component over the cloud's bounding box.
/// ``targets`` (a targets.json path) names the components after the targets they cover.
#[pyfunction]
#[pyo3(signature = (cloud, weights, *, k = None, k_range = (2, 12), seed = 0, n_init = 1, weight_model = "repeated", background = false, targets = None, reg_covar = None, tolerance = None, max_iterations = None))]
#[allow(clippy::too_many_arguments)]
pub fn fit_gmm(
    py: Python<'_>,
    cloud: &PyPointCloud,
    weights: &Bound<'_, PyAny>,
    k: Option<usize>,
    k_range: (usize, usize),
    seed: u64,
    n_init: usize,
    weight_model: &str,
    background: bool,
    targets: Option<PathBuf>,
    reg_covar: Option<f64>,
    tolerance: Option<f64>,
    max_iterations: Option<usize>,
) -> PyResult<PyGaussianMixture> {
    let c = cloud.inner.clone();
    let weights: PyArrayLike1<'_, f32, AllowTypeChange> = weights.extract().map_err(|_| {
        let shape = crate::geometry::shape_of(weights);
        PyValueError::new_err(format!("weights must be an (N,) array of attention values, got {shape}"))
    })?;
    let w = weights.as_array();
    if let Some((i, v)) = w.iter().enumerate().find(|(_, v)| !(v.is_finite() && **v >= 0.0)) {
        return Err(PyValueError::new_err(format!(
            "weights must be finite and ≥ 0 (attention values); entry {i} is {v}"
        )));
    }
    if w.len() != c.input_len() {
        return Err(PyValueError::new_err(format!(
            "weights has {} entries but the cloud has {} points",
            w.len(),
            c.input_len()
        )));
    }
    let components = match k {
        Some(k) => Components::Fixed(k),
        None => Components::Bic { min: k_range.0, max: k_range.1 },
    };
    let mut params = GmmParams::new(components).seed(seed).n_init(n_init).weight_model(match weight_model {
        "repeated" => WeightModel::Repeated,
        "grouped" => WeightModel::Grouped,
        other => {
            return Err(PyValueError::new_err(format!("weight_model must be 'repeated' or 'grouped', got {other:?}")));
        }
    });
    if background {
        let (lo, hi) = c.bounds();
        params = params.background(lo.map(f64::from), hi.map(f64::from));
    }
    if let Some(r) = reg_covar {
        params = params.reg_covar(r);
    }
    if let Some(t) = tolerance {
        params = params.tolerance(t);
    }
    if let Some(n) = max_iterations {
        params = params.max_iterations(n);
    }
    params.check().map_err(core_err)?;
    let targets = read_targets(targets)?;
    let input: Vec<f32> = w.iter().copied().collect();
    let model = py
        .detach(|| {
            crate::threads::run(|| {
                let mut leaf_w = vec![0.0f32; c.len()];
                c.gather_from_input_order(&input, &mut leaf_w)?;
                let points: Vec<[f32; 3]> = c.points().map(|p| [p.x, p.y, p.z]).collect();
                let mut model = attn_core::fit_gmm(&points, &leaf_w, &params)?;
                name_components(&mut model, &c, &leaf_w, &targets)?;
                Ok::<_, attn_core::Error>(model)
            })
        })
        .map_err(core_err)?;
    Ok(PyGaussianMixture { inner: model })
}
