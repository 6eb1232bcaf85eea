//! Fitting: the EM loop, K by BIC, and the conversion to a [`GaussianMixture`].

use nalgebra::{Matrix3, Vector3};

use crate::error::{Error, Result};
use crate::gmm::chunks::map_chunks;
use crate::gmm::data::WeightedPoints;
use crate::gmm::em_step::{EmState, e_step, log_likelihood, m_step};
use crate::gmm::gaussian::Gauss3;
use crate::gmm::init::weighted_kmeans;
use crate::gmm::model::{Background, BicEntry, Component, FitReport, GaussianMixture};
use crate::gmm::params::{GmmInit, GmmParams};

/// Fits a weighted Gaussian mixture to points weighted by attention (Veronese et al. §3.2).
///
/// Points with weight ≤ 0 (or non-finite values) are left out; the others' weights are rescaled
/// so that they sum to their count. The EM runs in log space with `f64` sums, parallel over
/// points (deterministic: chunks are reduced in a fixed order). With
/// [`Components::Bic`](crate::gmm::Components::Bic) every K of the range is fitted and the one
/// with the lowest BIC = −2L + p ln n (p = 10K − 1, +1 for the background) is returned, with
/// the whole table in the report.
///
/// The update equations are scikit-learn 1.x `GaussianMixture(covariance_type="full")`'s, with
/// weights; with unit weights and the same start the two agree (`tests/reference/`).
///
/// # Errors
/// [`Error::ZeroWeights`] when no weight is positive, [`Error::TooFewPoints`] when fewer weighted
/// points than components, [`Error::InvalidParameter`] for bad parameters,
/// [`Error::NotPositiveDefinite`] when a covariance cannot be made positive definite even after
/// raising its regularisation 10⁶-fold.
///
/// # Example
/// ```
/// use attn_core::gmm::{Components, GmmParams, fit_gmm};
/// // two clumps of attention, one twice as strong
/// let mut points = Vec::new();
/// let mut weights = Vec::new();
/// for i in 0..200 {
///     let t = i as f32 * 0.1;
///     points.push([t.sin() * 0.05, t.cos() * 0.05, 0.0]);
///     weights.push(2.0);
///     points.push([1.0 + t.cos() * 0.05, t.sin() * 0.05, 0.0]);
///     weights.push(1.0);
/// }
/// let model = fit_gmm(&points, &weights, &GmmParams::new(Components::Fixed(2)))?;
/// let mut w: Vec<f64> = model.components.iter().map(|c| c.weight).collect();
/// w.sort_by(f64::total_cmp);
/// assert!((w[0] - 1.0 / 3.0).abs() < 1e-3 && (w[1] - 2.0 / 3.0).abs() < 1e-3);
/// # Ok::<(), attn_core::Error>(())
/// ```
pub fn fit_gmm(points: &[[f32; 3]], weights: &[f32], params: &GmmParams) -> Result<GaussianMixture> {
    params.check()?;
    let data = WeightedPoints::new(points, weights, params.max_points)?;
    let n = data.len();
    let k_min = *params.k_range().start();
    if n < k_min {
        return Err(Error::TooFewPoints { points: n, components: k_min });
    }
    let mut best: Option<(GaussianMixture, f64)> = None;
    let mut table = Vec::new();
    for k in params.k_range() {
        if k > n {
            break;
        }
        let mut model = fit_k(&data, k, params)?;
        if !matches!(params.init, GmmInit::Given { .. }) {
            for start in 1..params.n_init {
                let other =
                    fit_k(&data, k, &GmmParams { seed: params.seed.wrapping_add(start as u64), ..params.clone() })?;
                if other.report.log_likelihood > model.report.log_likelihood {
                    model = other;
                }
            }
        }
        let bic = model.bic();
        table.push(BicEntry {
            k,
            bic,
            log_likelihood: model.report.log_likelihood,
            iterations: model.report.iterations,
            converged: model.report.converged,
        });
        if best.as_ref().is_none_or(|(_, b)| bic < *b) {
            best = Some((model, bic));
        }
    }
    let (mut model, bic) = best.ok_or(Error::TooFewPoints { points: n, components: k_min })?;
    model.report.bic = bic;
    model.report.bic_by_k = table;
    Ok(model)
}

/// Builds the prepared densities, raising the regularisation of a covariance that is not
/// positive definite (×10 each time, up to 10⁶ × `reg_covar`).
fn prepare(state: &mut EmState, reg_covar: f64, warnings: &mut Vec<String>) -> Result<Vec<Gauss3>> {
    let mut out = Vec::with_capacity(state.k());
    for j in 0..state.k() {
        let mut extra = reg_covar;
        let g = loop {
            match Gauss3::new(&state.means[j], &state.covs[j], j) {
                Ok(g) => break g,
                Err(e) if extra > reg_covar * 1e6 => return Err(e),
                Err(_) => {
                    for a in 0..3 {
                        state.covs[j][(a, a)] += extra;
                    }
                    warnings
                        .push(format!("component {j}: covariance not positive definite, regularised by {extra:e} m²"));
                    extra *= 10.0;
                }
            }
        };
        out.push(g);
    }
    Ok(out)
}

fn initial_state(data: &WeightedPoints, k: usize, params: &GmmParams) -> EmState {
    let background = params.background.map(|(mins, maxs)| Background { weight: 0.0, mins, maxs });
    let background_log_density = background.as_ref().map_or(0.0, Background::log_density);
    let slots = k + usize::from(background.is_some());
    let reg = Matrix3::identity() * params.reg_covar;
    let (weights, means, covs) = match &params.init {
        GmmInit::Given { weights, means, covariances } => {
            let total: f64 = weights.iter().sum();
            (
                weights.iter().map(|w| w / total).collect(),
                means.iter().map(|m| Vector3::from(data.to_local(*m))).collect(),
                covariances.iter().map(|c| Matrix3::from_fn(|r, s| c[r][s])).collect(),
            )
        }
        init @ (GmmInit::KMeans | GmmInit::KMeansIdentity) => {
            let seeds = &params.seeds[..params.seeds.len().min(k)];
            let starts: Vec<[f64; 3]> = seeds.iter().map(|s| s.mean).collect();
            let km = weighted_kmeans(data, k, &starts, params.kmeans_iterations, params.seed, params.parallel);
            let mut covs = if matches!(init, GmmInit::KMeansIdentity) {
                vec![Matrix3::identity(); k]
            } else {
                cluster_covariances(data, &km.labels, &km.centers, params.parallel)
                    .into_iter()
                    .map(|c| c + reg)
                    .collect()
            };
            for (c, s) in covs.iter_mut().zip(seeds) {
                *c = Matrix3::from_fn(|r, t| (s.covariance[r][t] + s.covariance[t][r]) / 2.0) + reg;
            }
            (vec![1.0 / slots as f64; k], km.centers.iter().map(|c| Vector3::from(*c)).collect(), covs)
        }
    };
    let mut state = EmState { weights, means, covs, background_weight: None, background_log_density };
    if background.is_some() {
        // π = 1/(K+1) for every slot, background included.
        let share = 1.0 / slots as f64;
        state.weights.iter_mut().for_each(|w| *w *= 1.0 - share);
        state.background_weight = Some(share);
    }
    state
}

/// Each cluster's weighted covariance about its centre (identity-scaled overall variance for a
/// cluster with no weight).
fn cluster_covariances(
    data: &WeightedPoints,
    labels: &[u32],
    centers: &[[f64; 3]],
    parallel: bool,
) -> Vec<Matrix3<f64>> {
    let k = centers.len();
    let parts = map_chunks(data.len(), parallel, |r| {
        let mut acc = vec![(Matrix3::<f64>::zeros(), 0.0f64); k];
        for ((x, &w), &l) in data.x[r.clone()].iter().zip(&data.w[r.clone()]).zip(&labels[r]) {
            let d = Vector3::from(*x) - Vector3::from(centers[l as usize]);
            let a = &mut acc[l as usize];
            a.0 += d * d.transpose() * w;
            a.1 += w;
        }
        acc
    });
    let mut acc = vec![(Matrix3::<f64>::zeros(), 0.0f64); k];
    for part in parts {
        for (a, p) in acc.iter_mut().zip(part) {
            a.0 += p.0;
            a.1 += p.1;
        }
    }
    let overall = data.x.iter().zip(&data.w).map(|(x, w)| w * (x[0] * x[0] + x[1] * x[1] + x[2] * x[2])).sum::<f64>()
        / (3.0 * data.w.iter().sum::<f64>());
    acc.into_iter().map(|(c, w)| if w > 0.0 { c / w } else { Matrix3::identity() * overall.max(1e-6) }).collect()
}

fn fit_k(data: &WeightedPoints, k: usize, params: &GmmParams) -> Result<GaussianMixture> {
    let mut state = initial_state(data, k, params);
    let mut warnings = Vec::new();
    let mut history = Vec::new();
    let mut scratch = Vec::new();
    let mut converged = false;
    let mut emptied = std::collections::BTreeSet::new();
    for _ in 0..params.max_iterations {
        let gauss = prepare(&mut state, params.reg_covar, &mut warnings)?;
        let stats = e_step(data, &state, &gauss, params.weight_model, params.parallel, &mut scratch);
        let ll = log_likelihood(&stats);
        let notes = m_step(&stats, &mut state, params.reg_covar);
        emptied.extend(notes.emptied);
        let change = history.last().map(|prev: &f64| (ll - prev).abs() / ll.abs().max(f64::MIN_POSITIVE));
        history.push(ll);
        if change.is_some_and(|c| c <= params.tolerance) {
            converged = true;
            break;
        }
    }
    // L of the final parameters (one more E-step, without an M-step).
    let gauss = prepare(&mut state, params.reg_covar, &mut warnings)?;
    let final_ll = log_likelihood(&e_step(data, &state, &gauss, params.weight_model, params.parallel, &mut scratch));
    if !converged {
        warnings.push(format!(
            "EM did not converge in {} iterations (K = {k}); raise max_iterations or the tolerance",
            params.max_iterations
        ));
    }
    for j in emptied {
        warnings.push(format!("component {j} lost all its weight during EM (K = {k} may be too large)"));
    }
    let components = (0..k)
        .map(|j| {
            let c = state.covs[j];
            Component {
                name: format!("target_{j}"),
                weight: state.weights[j],
                mean: data.to_world([state.means[j].x, state.means[j].y, state.means[j].z]),
                covariance: [0, 1, 2].map(|r| [0, 1, 2].map(|s| c[(r, s)])),
            }
        })
        .collect();
    let background =
        params.background.map(|(mins, maxs)| Background { weight: state.background_weight.unwrap_or(0.0), mins, maxs });
    Ok(GaussianMixture {
        components,
        background,
        report: FitReport {
            k,
            iterations: history.len(),
            converged,
            log_likelihood: final_ll,
            log_likelihood_history: history,
            n_points: data.n,
            total_weight: data.total_weight,
            bic: f64::NAN,
            bic_by_k: Vec::new(),
            weight_model: params.weight_model,
            reg_covar: params.reg_covar,
            warnings,
        },
    })
}
