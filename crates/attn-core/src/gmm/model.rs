//! The fitted mixture: what `model.json` holds.

use nalgebra::{Matrix3, Vector3};

use crate::error::{Error, Result};
use crate::gmm::gaussian::{Gauss3, logsumexp};
use crate::gmm::params::{MAX_COMPONENTS, WeightModel};

/// One Gaussian component: a target of attention.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Component {
    /// The target's name (`target_<j>`, a named target's name, or `none` for attention that
    /// lies mostly outside every named target).
    pub name: String,
    /// Mixing weight π_j.
    pub weight: f64,
    /// Mean μ_j, world coordinates (metres).
    pub mean: [f64; 3],
    /// Covariance Σ_j (m²).
    pub covariance: [[f64; 3]; 3],
}

impl Component {
    pub(crate) fn mean_vec(&self) -> Vector3<f64> {
        Vector3::from(self.mean)
    }

    pub(crate) fn cov_mat(&self) -> Matrix3<f64> {
        Matrix3::from_fn(|r, c| self.covariance[r][c])
    }
}

/// The uniform "elsewhere" component.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Background {
    /// Mixing weight.
    pub weight: f64,
    /// The box it covers (world coordinates).
    pub mins: [f64; 3],
    /// The box it covers (world coordinates).
    pub maxs: [f64; 3],
}

impl Background {
    /// `ln(1 / volume)`.
    pub fn log_density(&self) -> f64 {
        -(0..3).map(|a| (self.maxs[a] - self.mins[a]).ln()).sum::<f64>()
    }
}

/// BIC of one candidate K.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BicEntry {
    /// Components.
    pub k: usize,
    /// −2L + p ln n.
    pub bic: f64,
    /// Final weighted log-likelihood L.
    pub log_likelihood: f64,
    /// EM iterations.
    pub iterations: usize,
    /// Whether EM converged.
    pub converged: bool,
}

/// How the fit went.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct FitReport {
    /// Components of the chosen model.
    pub k: usize,
    /// EM iterations of the chosen model.
    pub iterations: usize,
    /// Whether the relative change of L fell below the tolerance.
    pub converged: bool,
    /// L = Σ w_i logsumexp_j(log π_j + log N(x_i | j)) of the final parameters, with the weights
    /// rescaled so that Σ w = number of weighted points (for `grouped`, eq. 10's objective).
    pub log_likelihood: f64,
    /// L at each EM iteration (before that iteration's M-step).
    pub log_likelihood_history: Vec<f64>,
    /// Points with weight > 0.
    pub n_points: usize,
    /// Σ of the weights as given (before rescaling).
    pub total_weight: f64,
    /// BIC of the chosen model.
    pub bic: f64,
    /// Every K tried (one entry when K was given).
    pub bic_by_k: Vec<BicEntry>,
    /// The weight model.
    pub weight_model: WeightModel,
    /// ε on the covariance diagonals.
    pub reg_covar: f64,
    /// What went less than well (regularised covariances, emptied components, no convergence).
    pub warnings: Vec<String>,
}

/// A Gaussian mixture over attention: the targets of attention (Veronese et al. §3.2).
///
/// Serialises to `model.json`. Build one with [`fit_gmm`](crate::gmm::fit_gmm), or from
/// components you know ([`GaussianMixture::new`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GaussianMixture {
    /// The components.
    pub components: Vec<Component>,
    /// The optional uniform background.
    pub background: Option<Background>,
    /// The fit report (empty for hand-made models).
    #[serde(default)]
    pub report: FitReport,
}

impl GaussianMixture {
    /// The Bayesian information criterion of the fit: `−2 log L + p ln n`, with `p = 10K − 1`
    /// free parameters (weights, means, full covariances; one more with a background
    /// component) and `n` the points with attention. Lower is better.
    pub fn bic(&self) -> f64 {
        let p = 10 * self.k() - 1 + usize::from(self.background.is_some());
        -2.0 * self.report.log_likelihood + p as f64 * (self.report.n_points as f64).ln()
    }

    /// A model from given components (weights are normalised, together with the background's).
    ///
    /// # Errors
    /// As [`validate`](Self::validate).
    pub fn new(mut components: Vec<Component>, mut background: Option<Background>) -> Result<Self> {
        let total: f64 =
            components.iter().map(|c| c.weight).sum::<f64>() + background.as_ref().map_or(0.0, |b| b.weight);
        if total > 0.0 && total.is_finite() {
            components.iter_mut().for_each(|c| c.weight /= total);
            if let Some(b) = &mut background {
                b.weight /= total;
            }
        }
        let model = GaussianMixture { components, background, report: FitReport::default() };
        model.validate()?;
        Ok(model)
    }

    /// Number of Gaussian components.
    pub fn k(&self) -> usize {
        self.components.len()
    }

    /// Checks a model (for example one read from a file): 1 to 32 components, finite
    /// non-negative weights summing to 1, positive-definite covariances.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] or [`Error::NotPositiveDefinite`].
    pub fn validate(&self) -> Result<()> {
        let k = self.k();
        if k == 0 || k > MAX_COMPONENTS {
            return Err(Error::InvalidParameter {
                name: "components",
                value: k as f64,
                expected: "1 to 32 components",
            });
        }
        let total: f64 =
            self.components.iter().map(|c| c.weight).sum::<f64>() + self.background.as_ref().map_or(0.0, |b| b.weight);
        let weights_ok = self.components.iter().all(|c| c.weight.is_finite() && c.weight >= 0.0);
        if !weights_ok || (total - 1.0).abs() > 1e-6 {
            return Err(Error::InvalidParameter {
                name: "weights",
                value: total,
                expected: "non-negative, summing to 1",
            });
        }
        for (j, c) in self.components.iter().enumerate() {
            if c.mean.iter().any(|v| !v.is_finite()) {
                return Err(Error::InvalidParameter { name: "mean", value: f64::NAN, expected: "finite" });
            }
            Gauss3::new(&c.mean_vec(), &c.cov_mat(), j)?;
        }
        if let Some(b) = &self.background
            && !(b.log_density().is_finite() && (0..3).all(|a| b.maxs[a] > b.mins[a]))
        {
            return Err(Error::InvalidParameter {
                name: "background",
                value: b.log_density(),
                expected: "a box with positive volume",
            });
        }
        Ok(())
    }

    /// Prepared densities of the components.
    pub(crate) fn gaussians(&self) -> Result<Vec<Gauss3>> {
        self.components.iter().enumerate().map(|(j, c)| Gauss3::new(&c.mean_vec(), &c.cov_mat(), j)).collect()
    }

    /// `log N(x | μ_j, Σ_j)` for every component.
    ///
    /// Each call factors every covariance; over many points, [`prepared`](Self::prepared) once.
    ///
    /// # Errors
    /// [`Error::NotPositiveDefinite`] for a broken covariance; [`Error::BufferLength`] unless
    /// `out.len() == k()`.
    pub fn log_densities_into(&self, x: [f64; 3], out: &mut [f64]) -> Result<()> {
        self.prepared()?.log_densities_into(x, out)
    }

    /// The responsibilities `p(j | x)` of the components (and, last, of the background), which
    /// sum to 1.
    ///
    /// # Errors
    /// As [`log_densities_into`](Self::log_densities_into); `out.len()` must be `k()` (+1 with
    /// a background).
    pub fn predict_proba_into(&self, x: [f64; 3], out: &mut [f64]) -> Result<()> {
        self.prepared()?.predict_proba_into(x, out)
    }

    /// The mixture with its covariances factored once, for evaluation at many points.
    ///
    /// # Errors
    /// [`Error::NotPositiveDefinite`] for a broken covariance.
    pub fn prepared(&self) -> Result<PreparedMixture> {
        Ok(PreparedMixture {
            gaussians: self.gaussians()?,
            log_weights: self.components.iter().map(|c| c.weight.ln()).collect(),
            log_background: self.background.as_ref().map(|b| b.weight.ln() + b.log_density()),
        })
    }

    /// Component names, in order.
    pub fn names(&self) -> Vec<&str> {
        self.components.iter().map(|c| c.name.as_str()).collect()
    }
}

/// A [`GaussianMixture`] ready to evaluate: each component's Cholesky factor computed once
/// ([`GaussianMixture::prepared`]).
#[derive(Debug, Clone)]
pub struct PreparedMixture {
    gaussians: Vec<Gauss3>,
    log_weights: Vec<f64>,
    log_background: Option<f64>,
}

impl PreparedMixture {
    /// `log N(x | μ_j, Σ_j)` for every component.
    ///
    /// # Errors
    /// [`Error::BufferLength`] unless `out` holds one value per component.
    pub fn log_densities_into(&self, x: [f64; 3], out: &mut [f64]) -> Result<()> {
        crate::attention::check_len(self.gaussians.len(), out.len())?;
        for (o, g) in out.iter_mut().zip(&self.gaussians) {
            *o = g.log_pdf(&x);
        }
        Ok(())
    }

    /// The responsibilities `p(j | x)` of the components (and, last, of the background).
    ///
    /// # Errors
    /// [`Error::BufferLength`] unless `out` holds one value per component (+1 with a
    /// background).
    pub fn predict_proba_into(&self, x: [f64; 3], out: &mut [f64]) -> Result<()> {
        let k = self.gaussians.len();
        crate::attention::check_len(k + usize::from(self.log_background.is_some()), out.len())?;
        for (j, (g, lw)) in self.gaussians.iter().zip(&self.log_weights).enumerate() {
            out[j] = lw + g.log_pdf(&x);
        }
        if let Some(b) = self.log_background {
            out[k] = b;
        }
        let lse = logsumexp(out);
        out.iter_mut().for_each(|v| *v = (*v - lse).exp());
        Ok(())
    }

    /// Whether `x` lies within squared Mahalanobis distance `d2` of some component's mean.
    pub(crate) fn covers(&self, x: [f64; 3], d2: f64) -> bool {
        self.gaussians.iter().any(|g| 2.0 * (g.log_peak() - g.log_pdf(&x)) <= d2)
    }

    /// `log p(x)` of the components alone (the background left out):
    /// `log Σ_j π_j N(x | μ_j, Σ_j)`; `scratch` holds one value per component.
    pub(crate) fn log_components_density(&self, x: [f64; 3], scratch: &mut [f64]) -> f64 {
        for ((t, g), lw) in scratch.iter_mut().zip(&self.gaussians).zip(&self.log_weights) {
            *t = g.log_pdf(&x) + lw.max(-690.0);
        }
        logsumexp(scratch)
    }
}
