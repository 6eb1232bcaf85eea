//! Targets of attention: a weighted Gaussian mixture over the attention map (DESIGN §4,
//! Veronese et al. §3.2).
//!
//! [`fit_gmm`] takes points and their attention weights and returns a [`GaussianMixture`]
//! whose components are the targets. Initialisation is weighted k-means (k-means++ seeding
//! ∝ w·D², fixed seed); EM runs in log space with `f64` reductions; K is given or chosen by BIC.

mod algorithm;
pub(crate) mod chunks;
mod data;
mod em_step;
pub(crate) mod gaussian;
mod init;
mod model;
mod params;
mod refit;

pub use algorithm::fit_gmm;
pub use model::{Background, BicEntry, Component, FitReport, GaussianMixture, PreparedMixture};
pub use params::{Components, GmmInit, GmmParams, MAX_COMPONENTS, Seed, WeightModel};
pub use refit::{
    Coverage, MapChange, REFIT_MAP_CHANGE, REFIT_UNEXPLAINED, add_seeds, map_change, map_change_covered, refit_gmm,
};
