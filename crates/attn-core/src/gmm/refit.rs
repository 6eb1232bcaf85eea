//! Refitting a mixture as attention grows: a warm start from the current model, and the moves
//! that give a target first looked at after the training window a component of its own.

use crate::error::{Error, Result};
use crate::gmm::{Component, Components, GaussianMixture, GmmInit, GmmParams, fit_gmm};

/// The component that spreads the most mass along its main axis (weight × largest eigenvalue).
fn broadest(components: &[Component]) -> Option<usize> {
    let spread = |c: &Component| {
        let m = nalgebra::Matrix3::from_fn(|a, b| c.covariance[a][b]);
        c.weight * m.symmetric_eigenvalues().max()
    };
    (0..components.len()).max_by(|&a, &b| spread(&components[a]).total_cmp(&spread(&components[b])))
}

/// The two halves of [`broadest`]'s component: half its weight each, means one standard
/// deviation either side along its main axis, the covariance shrunk by ¾ along that axis.
fn split_broadest(components: &[Component]) -> Option<[Component; 2]> {
    let c = &components[broadest(components)?];
    let m = nalgebra::Matrix3::from_fn(|a, b| c.covariance[a][b]);
    let eigen = m.symmetric_eigen();
    let (i, &lambda) = eigen.eigenvalues.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1))?;
    if lambda.is_nan() || lambda <= 0.0 {
        return None;
    }
    let v = eigen.eigenvectors.column(i).into_owned();
    let shrunk = m - v * v.transpose() * (0.75 * lambda);
    let half = |sign: f64, j: usize| Component {
        name: format!("target_{}", components.len() + j),
        weight: c.weight / 2.0,
        mean: std::array::from_fn(|a| c.mean[a] + sign * lambda.sqrt() * v[a]),
        covariance: std::array::from_fn(|a| std::array::from_fn(|b| shrunk[(a, b)])),
    };
    Some([half(1.0, 0), half(-1.0, 1)])
}

/// The attended point the model explains worst: the largest attention × −log density.
fn worst_explained(model: &GaussianMixture, points: &[[f32; 3]], values: &[f32]) -> Result<Option<[f64; 3]>> {
    let prepared = model.prepared()?;
    // the worst of each fixed chunk, in parallel; the first of equal scores wins, as in one pass
    let parts = crate::gmm::chunks::map_chunks(points.len(), true, |range| {
        let mut worst = (f64::NEG_INFINITY, None);
        let mut scratch = vec![0.0; model.k()];
        for i in range {
            if values[i] <= 0.0 {
                continue;
            }
            let x = points[i].map(f64::from);
            let score = f64::from(values[i]) * -prepared.log_components_density(x, &mut scratch);
            if score > worst.0 {
                worst = (score, Some(x));
            }
        }
        worst
    });
    Ok(parts.into_iter().fold((f64::NEG_INFINITY, None), |best, w| if w.0 > best.0 { w } else { best }).1)
}

/// A refit is due when the normalised map has moved by at least this much since the model was
/// fitted (total variation: the share of attention that would have to move).
pub const REFIT_MAP_CHANGE: f64 = 0.05;

/// Or when this much more of the new attention than of the fitted attention lies outside every
/// component's 99 % ellipsoid (a target first looked at after the fit).
pub const REFIT_UNEXPLAINED: f64 = 0.05;

/// χ²₃'s 99 % quantile: the squared Mahalanobis radius of a component's 99 % ellipsoid.
const CHI2_3_99: f64 = 11.344_866_730_144_373;

/// How the attention map has changed since `model` was fitted to `fitted` (both in leaf order,
/// one value per point of `points`; `now` is the cumulative map, so `now ≥ fitted`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapChange {
    /// Total variation between the two normalised maps, 0–1.
    pub moved: f64,
    /// Share of the attention added since the fit outside every component's 99 % ellipsoid,
    /// less the same share of the fitted attention.
    pub unexplained: f64,
}

impl MapChange {
    /// Whether the change calls for a refit ([`REFIT_MAP_CHANGE`], [`REFIT_UNEXPLAINED`]).
    pub fn calls_for_refit(&self) -> bool {
        self.moved >= REFIT_MAP_CHANGE || self.unexplained >= REFIT_UNEXPLAINED
    }
}

/// Which points lie inside some component's 99 % ellipsoid: what [`map_change`] asks of a
/// model, worked out once per model (one pass over the points, in parallel) so that each check
/// of a map against it is a pass over the map alone.
#[derive(Debug, Clone, PartialEq)]
pub struct Coverage {
    inside: Vec<bool>,
}

impl Coverage {
    /// `model`'s coverage of `points`.
    ///
    /// # Errors
    /// The errors of [`GaussianMixture::prepared`].
    pub fn new(model: &GaussianMixture, points: &[[f32; 3]]) -> Result<Self> {
        let prepared = model.prepared()?;
        let parts = crate::gmm::chunks::map_chunks(points.len(), true, |range| {
            points[range].iter().map(|p| prepared.covers(p.map(f64::from), CHI2_3_99)).collect::<Vec<bool>>()
        });
        Ok(Coverage { inside: parts.concat() })
    }

    /// The number of points it covers or not.
    pub fn len(&self) -> usize {
        self.inside.len()
    }

    /// Whether it is of no points.
    pub fn is_empty(&self) -> bool {
        self.inside.is_empty()
    }
}

/// How the map `now` differs from the map `fitted` that `model` was fitted to (see
/// [`MapChange`]). With no fitted attention (a model given from elsewhere) everything has moved.
/// To check many maps against one model, work out its [`Coverage`] once and call
/// [`map_change_covered`].
///
/// # Errors
/// [`Error::LengthMismatch`] unless the three slices have the same length; the errors of
/// [`GaussianMixture::prepared`].
pub fn map_change(model: &GaussianMixture, points: &[[f32; 3]], fitted: &[f32], now: &[f32]) -> Result<MapChange> {
    map_change_covered(&Coverage::new(model, points)?, fitted, now)
}

/// [`map_change`] with the model's [`Coverage`] of the points worked out before: the same
/// result, to the bit.
///
/// # Errors
/// [`Error::LengthMismatch`] unless the maps have one value per point of the coverage.
pub fn map_change_covered(coverage: &Coverage, fitted: &[f32], now: &[f32]) -> Result<MapChange> {
    let n = coverage.len();
    if fitted.len() != n || now.len() != n {
        return Err(Error::LengthMismatch {
            what: "maps",
            expected: n,
            found: if fitted.len() == n { now.len() } else { fitted.len() },
        });
    }
    let sum = |v: &[f32]| v.iter().map(|&x| f64::from(x.max(0.0))).sum::<f64>();
    let (total_fitted, total_now) = (sum(fitted), sum(now));
    if total_fitted <= 0.0 || total_now <= 0.0 {
        return Ok(MapChange { moved: 1.0, unexplained: 1.0 });
    }
    // [moved, outside_fitted, outside_new, new] over fixed chunks of points in parallel, reduced
    // in chunk order (the same bits on any number of threads)
    let parts = crate::gmm::chunks::map_chunks(n, true, |range| {
        let mut acc = [0.0f64; 4];
        for i in range {
            let (f, n) = (f64::from(fitted[i].max(0.0)), f64::from(now[i].max(0.0)));
            if n == 0.0 && f == 0.0 {
                continue;
            }
            acc[0] += (n / total_now - f / total_fitted).abs();
            let added = (n - f).max(0.0);
            acc[3] += added;
            if !coverage.inside[i] {
                acc[1] += f;
                acc[2] += added;
            }
        }
        acc
    });
    let [moved, outside_fitted, outside_new, new] =
        parts.iter().fold([0.0; 4], |a, p| [a[0] + p[0], a[1] + p[1], a[2] + p[2], a[3] + p[3]]);
    let unexplained = if new > 0.0 { outside_new / new - outside_fitted / total_fitted } else { 0.0 };
    Ok(MapChange { moved: 0.5 * moved, unexplained })
}

/// A component proposed for a target the current model has none for.
enum Candidate {
    /// A new component at the attended point the model explains worst.
    Seed(Component),
    /// The two halves of the broadest component ([`split_broadest`]).
    Split([Component; 2]),
}

/// EM started from these components.
fn given(components: &[Component]) -> GmmInit {
    GmmInit::Given {
        weights: components.iter().map(|c| c.weight.max(1e-6)).collect(),
        means: components.iter().map(|c| c.mean).collect(),
        covariances: components.iter().map(|c| c.covariance).collect(),
    }
}

/// EM on attention `values`, warm-started from `model`'s components and `gmm`'s seeds
/// ([`GmmParams::seeds`], up to [`MAX_COMPONENTS`](crate::gmm::MAX_COMPONENTS) in all) as
/// components of weight 1/(K + 1) each: every component and seed stays one component (K is
/// fixed). `None` when there is nothing to fit (no attention).
///
/// # Errors
/// The errors of [`fit_gmm`] other than "nothing to fit".
pub fn add_seeds(
    points: &[[f32; 3]],
    values: &[f32],
    model: &GaussianMixture,
    gmm: &GmmParams,
) -> Result<Option<GaussianMixture>> {
    let mut start = model.components.clone();
    let room = crate::gmm::MAX_COMPONENTS.saturating_sub(start.len());
    start.extend(gmm.seeds.iter().take(room).enumerate().map(|(j, s)| Component {
        name: format!("target_{}", model.k() + j),
        weight: 1.0 / (model.k() + 1) as f64,
        mean: s.mean,
        covariance: s.covariance,
    }));
    let warm =
        GmmParams { components: Components::Fixed(start.len()), init: given(&start), seeds: Vec::new(), ..gmm.clone() };
    match fit_gmm(points, values, &warm) {
        Ok(m) => Ok(Some(m)),
        Err(Error::ZeroWeights | Error::TooFewPoints { .. }) => Ok(None),
        Err(e) => Err(e),
    }
}

/// Warm-started refit of `model` to new attention `values`, with `gmm`'s seeds
/// ([`GmmParams::seeds`]) as components added to the model's; also tries a component seeded
/// where the model explains the attention worst and a split of its broadest component (as one
/// more component with BIC, or in place of the lightest). `None` when no fit is possible (for
/// example no new attention).
///
/// # Errors
/// The errors of [`fit_gmm`] other than "nothing to fit".
pub fn refit_gmm(
    points: &[[f32; 3]],
    values: &[f32],
    model: &GaussianMixture,
    gmm: &GmmParams,
) -> Result<Option<GaussianMixture>> {
    let Some(mut best) = add_seeds(points, values, model, gmm)? else { return Ok(None) };
    let k = best.k();
    let bic = GaussianMixture::bic;
    // A new target (one first looked at after the training window) needs a component of its
    // own, and EM from a warm start rarely moves one there: the nearest component stretches
    // over both instead. Two candidates for it: a component seeded at the attended point the
    // model explains worst, and the two halves of the component that spreads the most mass
    // along its main axis (SMEM's split move, Ueda et al. 2000). With room under the BIC range's
    // maximum each is tried as an extra component (kept if BIC improves); otherwise, or if
    // that is refused, in place of the lightest component (kept if the likelihood improves:
    // the same K, so the same penalty).
    let mut candidates = Vec::new();
    if let Some(seed) = worst_explained(&best, points, values)? {
        let spread = best.components.iter().map(|c| c.covariance).fold([[0.0; 3]; 3], |mut acc, c| {
            for a in 0..3 {
                for b in 0..3 {
                    acc[a][b] += c[a][b] / k as f64;
                }
            }
            acc
        });
        let weight = 1.0 / (k + 1) as f64;
        candidates.push(Candidate::Seed(Component {
            name: format!("target_{k}"),
            weight,
            mean: seed,
            covariance: spread,
        }));
    }
    if let Some(halves) = split_broadest(&best.components) {
        candidates.push(Candidate::Split(halves));
    }
    let fit_with = |components: &[Component]| {
        let params =
            GmmParams { components: Components::Fixed(components.len()), init: given(components), ..gmm.clone() };
        fit_gmm(points, values, &params).ok()
    };
    let mut grown = false;
    if let Components::Bic { max, .. } = gmm.components
        && k < max
    {
        for candidate in &candidates {
            let mut components = best.components.clone();
            match candidate {
                Candidate::Seed(seed) => components.push(seed.clone()),
                Candidate::Split(halves) => {
                    // the two halves replace the component they split
                    components.remove(broadest(&components).unwrap_or(0));
                    components.extend(halves.iter().cloned());
                }
            }
            if let Some(fitted) = fit_with(&components)
                && bic(&fitted) < bic(&best)
            {
                best = fitted;
                grown = true;
                break;
            }
        }
    }
    let lightest = (0..k).min_by(|&a, &b| best.components[a].weight.total_cmp(&best.components[b].weight));
    if !grown
        && k >= 2
        && let Some(lightest) = lightest
    {
        // each candidate is tried against the best model so far, in the lightest's slot
        for candidate in &candidates {
            let mut components = best.components.clone();
            match candidate {
                Candidate::Seed(seed) => components[lightest] = seed.clone(),
                Candidate::Split([first, second]) => {
                    // the split's component and the lightest give way to the two halves
                    let Some(split) = broadest(&components).filter(|&j| j != lightest) else { continue };
                    components[split] = first.clone();
                    components[lightest] = second.clone();
                }
            }
            if let Some(fitted) = fit_with(&components)
                && fitted.report.log_likelihood > best.report.log_likelihood
            {
                best = fitted;
            }
        }
    }
    best.report.bic = bic(&best);
    Ok(Some(best))
}
