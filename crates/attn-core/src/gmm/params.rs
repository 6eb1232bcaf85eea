//! Parameters of the weighted GMM fit, checked once before fitting (linfa's pattern).

use crate::error::{Error, Result, check_positive};

/// Largest number of Gaussian components a model may have.
pub const MAX_COMPONENTS: usize = 32;

/// How a point's attention weight enters the mixture (DESIGN §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WeightModel {
    /// A point of weight w counts as w points: independent responsibilities, weighted M-step
    /// (the paper's own explanation of its weights; a proper EM, so L never decreases).
    #[default]
    Repeated,
    /// Veronese eq. 10 literally: `log r_ij = log π_j + w_i log N(x_i | j) − logsumexp`. Heavily
    /// attended points get near-hard assignments. Not a proper EM: L may decrease.
    Grouped,
}

/// How the EM is started.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum GmmInit {
    /// Weighted k-means (k-means++ seeding ∝ w·D², Lloyd iterations with weights); each
    /// cluster's weighted covariance; π = 1/K.
    KMeans,
    /// As `KMeans`, but every covariance starts as the identity (the paper's choice).
    KMeansIdentity,
    /// Explicit starting parameters (world coordinates), for reproducing a reference fit.
    Given {
        /// Mixing weights π (normalised when used).
        weights: Vec<f64>,
        /// Means μ.
        means: Vec<[f64; 3]>,
        /// Covariances Σ.
        covariances: Vec<[[f64; 3]; 3]>,
    },
}

/// How many components to fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Components {
    /// Exactly K.
    Fixed(usize),
    /// The K in `min..=max` with the lowest BIC = −2L + p ln n, p = 10K − 1.
    Bic {
        /// Smallest K tried.
        min: usize,
        /// Largest K tried.
        max: usize,
    },
}

/// Parameters of a weighted GMM fit: start from [`GmmParams::new`] and adjust.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GmmParams {
    /// How many components.
    pub components: Components,
    /// How weights enter the likelihood.
    pub weight_model: WeightModel,
    /// How EM starts.
    pub init: GmmInit,
    /// Stop when the relative change of the log-likelihood is below this (default 1e-3).
    pub tolerance: f64,
    /// At most this many EM iterations (default 100).
    pub max_iterations: usize,
    /// At most this many Lloyd iterations of the k-means initialisation (default 50).
    pub kmeans_iterations: usize,
    /// ε added to every covariance's diagonal (default 1e-6 m², scikit-learn's `reg_covar`).
    pub reg_covar: f64,
    /// Seed of the k-means++ seeding.
    pub seed: u64,
    /// Initialisations per K (seeds `seed`, `seed + 1`, …); the fit with the highest L is kept
    /// (default 1, as scikit-learn). EM finds a local optimum: more starts guard against a poor one.
    pub n_init: usize,
    /// Add a component of uniform density over this box `(mins, maxs)` that absorbs attention
    /// belonging to no object.
    pub background: Option<([f64; 3], [f64; 3])>,
    /// Spread the E-step over rayon's threads.
    pub parallel: bool,
    /// Fit on a weighted subsample of at most this many distinct points when there are more
    /// (systematic resampling by weight, Σ w and BIC's n kept; `None`: every point, the
    /// default here). `attn run` uses [`GmmParams::DEFAULT_MAX_POINTS`].
    #[serde(default)]
    pub max_points: Option<usize>,
    /// Components EM starts from, before k-means++ draws the rest: for example the named
    /// targets that hold attention. The k-means holds them where they are while it places the
    /// other centres, and they keep their covariance. With [`Components::Bic`] every K from
    /// their count up is tried (so at least as many components as seeds); with
    /// [`Components::Fixed`] only the first K are used. Empty: k-means++ alone (the default).
    /// Ignored by [`GmmInit::Given`].
    #[serde(default)]
    pub seeds: Vec<Seed>,
}

/// A component EM starts from ([`GmmParams::seeds`]), world coordinates.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Seed {
    /// Its mean μ.
    pub mean: [f64; 3],
    /// Its covariance Σ (symmetric to 1e-9 of its largest variance, and symmetrised; positive
    /// definite after `reg_covar` is added).
    pub covariance: [[f64; 3]; 3],
}

impl GmmParams {
    /// DESIGN defaults for the given component choice.
    pub fn new(components: Components) -> Self {
        GmmParams {
            components,
            weight_model: WeightModel::Repeated,
            init: GmmInit::KMeans,
            tolerance: 1e-3,
            max_iterations: 100,
            kmeans_iterations: 50,
            reg_covar: 1e-6,
            seed: 0,
            n_init: 1,
            background: None,
            parallel: true,
            max_points: None,
            seeds: Vec::new(),
        }
    }

    /// The subsample `attn run` fits on (docs/performance.md: the fit's time against the
    /// components' change).
    pub const DEFAULT_MAX_POINTS: usize = 20_000;

    /// Sets the weight model.
    pub fn weight_model(mut self, m: WeightModel) -> Self {
        self.weight_model = m;
        self
    }

    /// Sets the initialisation.
    pub fn init(mut self, init: GmmInit) -> Self {
        self.init = init;
        self
    }

    /// Sets the convergence tolerance.
    pub fn tolerance(mut self, tol: f64) -> Self {
        self.tolerance = tol;
        self
    }

    /// Sets the iteration limit.
    pub fn max_iterations(mut self, n: usize) -> Self {
        self.max_iterations = n;
        self
    }

    /// Sets the covariance regularisation.
    pub fn reg_covar(mut self, eps: f64) -> Self {
        self.reg_covar = eps;
        self
    }

    /// Sets the seed.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Sets the number of initialisations per K.
    pub fn n_init(mut self, n: usize) -> Self {
        self.n_init = n;
        self
    }

    /// Adds the background component over a box.
    pub fn background(mut self, mins: [f64; 3], maxs: [f64; 3]) -> Self {
        self.background = Some((mins, maxs));
        self
    }

    /// Sets the centres the k-means initialisation starts from ([`GmmParams::seeds`]).
    pub fn seeds(mut self, seeds: Vec<Seed>) -> Self {
        self.seeds = seeds;
        self
    }

    /// Serial or parallel E-step.
    pub fn parallel(mut self, parallel: bool) -> Self {
        self.parallel = parallel;
        self
    }

    /// The component counts to try (by BIC, none below the number of seeds).
    pub(crate) fn k_range(&self) -> std::ops::RangeInclusive<usize> {
        let s = if matches!(self.init, GmmInit::Given { .. }) { 0 } else { self.seeds.len() };
        match self.components {
            Components::Fixed(k) => k..=k,
            Components::Bic { min, max } => min.max(s)..=max.max(s),
        }
    }

    /// Checks every parameter.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first bad one.
    pub fn check(&self) -> Result<()> {
        let bad = |name, value: f64, expected| Err(Error::InvalidParameter { name, value, expected });
        let (lo, hi) = (*self.k_range().start(), *self.k_range().end());
        if lo == 0 {
            return bad("k", 0.0, "at least 1");
        }
        if hi > MAX_COMPONENTS {
            return bad("k", hi as f64, "at most 32");
        }
        if lo > hi {
            return bad("k_range", lo as f64, "min ≤ max");
        }
        if !(self.tolerance.is_finite() && self.tolerance >= 0.0) {
            return bad("tolerance", self.tolerance, "finite and ≥ 0");
        }
        if self.max_iterations == 0 {
            return bad("max_iterations", 0.0, "at least 1");
        }
        if self.n_init == 0 {
            return bad("n_init", 0.0, "at least 1");
        }
        check_positive("reg_covar", self.reg_covar)?;
        if let GmmInit::Given { weights, means, covariances } = &self.init {
            let k = means.len();
            if weights.len() != k || covariances.len() != k || !(lo..=hi).contains(&k) {
                return bad("init", k as f64, "as many weights, means and covariances as components");
            }
            if weights.iter().any(|w| !(w.is_finite() && *w >= 0.0)) || weights.iter().sum::<f64>() <= 0.0 {
                return bad("init.weights", weights.iter().sum(), "finite, ≥ 0, not all 0");
            }
        }
        if self.seeds.len() > MAX_COMPONENTS {
            return bad("seeds", self.seeds.len() as f64, "at most 32");
        }
        for s in &self.seeds {
            let c = &s.covariance;
            let scale = (0..3).map(|a| c[a][a].abs()).fold(0.0, f64::max);
            let symmetric = (0..3).all(|a| (0..3).all(|b| (c[a][b] - c[b][a]).abs() <= 1e-9 * scale));
            if s.mean.iter().chain(c.iter().flatten()).any(|v| !v.is_finite())
                || !symmetric
                || (0..3).any(|a| c[a][a] < 0.0)
            {
                return bad("seeds", f64::NAN, "finite means and symmetric covariances");
            }
        }
        if let Some((mins, maxs)) = &self.background {
            let volume: f64 = (0..3).map(|a| maxs[a] - mins[a]).product();
            if !(volume.is_finite() && volume > 0.0) || (0..3).any(|a| maxs[a] <= mins[a]) {
                return bad("background", volume, "a box with positive volume");
            }
        }
        Ok(())
    }
}
