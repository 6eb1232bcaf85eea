//! Named targets: objects of the scene given by the user (DESIGN §5).
//!
//! A scene file may name objects as boxes or spheres. They name GMM components, serve as ground
//! truth for evaluation, and allow tracking known targets without a GMM.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use crate::attention::PointCloud;
use crate::error::{Error, Result};
use crate::gmm::GaussianMixture;

/// A target's centre names a component it lies within this squared Mahalanobis distance of
/// (χ² with 3 degrees of freedom, 95 %).
const NAMING_MAHALANOBIS2: f64 = 7.815;

/// Label of a point that lies in no named target.
pub const NO_TARGET: u16 = u16::MAX;

/// The volume of a named target (world coordinates, metres).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TargetShape {
    /// An oriented box.
    Box {
        /// Centre.
        center: [f64; 3],
        /// Full edge lengths along the box's own axes.
        size: [f64; 3],
        /// Orientation `[x, y, z, w]` (world from box).
        rotation_xyzw: [f64; 4],
    },
    /// A sphere.
    Sphere {
        /// Centre.
        center: [f64; 3],
        /// Radius.
        radius: f64,
    },
}

impl TargetShape {
    /// A box turned by `yaw_deg` about the world z axis.
    pub fn box_with_yaw(center: [f64; 3], size: [f64; 3], yaw_deg: f64) -> Self {
        let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_deg.to_radians());
        TargetShape::Box { center, size, rotation_xyzw: [q.i, q.j, q.k, q.w] }
    }

    /// The centre.
    pub fn center(&self) -> [f64; 3] {
        match self {
            TargetShape::Box { center, .. } | TargetShape::Sphere { center, .. } => *center,
        }
    }

    /// The volume (m³).
    pub fn volume(&self) -> f64 {
        match self {
            TargetShape::Box { size, .. } => size[0] * size[1] * size[2],
            TargetShape::Sphere { radius, .. } => 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3),
        }
    }

    /// The mean and covariance of a point drawn uniformly from the volume: a box's
    /// `R diag(s²/12) Rᵀ`, a sphere's `r²/5 I`.
    pub fn gaussian(&self) -> ([f64; 3], [[f64; 3]; 3]) {
        match self {
            TargetShape::Box { center, size, rotation_xyzw: [x, y, z, w] } => {
                let q = UnitQuaternion::from_quaternion(Quaternion::new(*w, *x, *y, *z));
                let r = q.to_rotation_matrix();
                let d = nalgebra::Matrix3::from_diagonal(&Vector3::from(size.map(|s| s * s / 12.0)));
                let c = r.matrix() * d * r.matrix().transpose();
                (*center, std::array::from_fn(|a| std::array::from_fn(|b| c[(a, b)])))
            }
            TargetShape::Sphere { center, radius } => {
                let v = radius * radius / 5.0;
                (*center, [[v, 0.0, 0.0], [0.0, v, 0.0], [0.0, 0.0, v]])
            }
        }
    }

    /// The radius of the smallest sphere about the centre that holds the volume: half a box's
    /// diagonal, a sphere's radius.
    pub fn bounding_radius(&self) -> f64 {
        match self {
            TargetShape::Box { size, .. } => size.iter().map(|s| s * s).sum::<f64>().sqrt() / 2.0,
            TargetShape::Sphere { radius, .. } => *radius,
        }
    }

    /// Checks sizes and the quaternion.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a non-positive size or radius or a quaternion far from
    /// unit norm.
    pub fn validate(&self) -> Result<()> {
        let bad = |name, value: f64, expected| Err(Error::InvalidParameter { name, value, expected });
        match self {
            TargetShape::Box { center, size, rotation_xyzw } => {
                if let Some(&s) = size.iter().find(|s| !(s.is_finite() && **s > 0.0)) {
                    return bad("box.size", s, "finite and > 0");
                }
                let norm = rotation_xyzw.iter().map(|v| v * v).sum::<f64>().sqrt();
                if (norm - 1.0).abs().is_nan() || (norm - 1.0).abs() > crate::fov::QUATERNION_NORM_TOLERANCE {
                    return bad("box.rotation_xyzw", norm, "a unit quaternion");
                }
                if center.iter().any(|c| !c.is_finite()) {
                    return bad("box.center", f64::NAN, "finite");
                }
            }
            TargetShape::Sphere { center, radius } => {
                if !(radius.is_finite() && *radius > 0.0) {
                    return bad("sphere.radius", *radius, "finite and > 0");
                }
                if center.iter().any(|c| !c.is_finite()) {
                    return bad("sphere.center", f64::NAN, "finite");
                }
            }
        }
        Ok(())
    }

    /// Whether `p` lies inside (boundary included).
    pub fn contains(&self, p: [f64; 3]) -> bool {
        match self {
            TargetShape::Box { center, size, rotation_xyzw: [x, y, z, w] } => {
                let q = UnitQuaternion::from_quaternion(Quaternion::new(*w, *x, *y, *z));
                let local = q.inverse_transform_vector(&(Vector3::from(p) - Vector3::from(*center)));
                (0..3).all(|a| local[a].abs() <= size[a] / 2.0)
            }
            TargetShape::Sphere { center, radius } => {
                (Vector3::from(p) - Vector3::from(*center)).norm_squared() <= radius * radius
            }
        }
    }
}

/// An object of the scene, by name.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NamedTarget {
    /// Its name (`none` is reserved).
    pub name: String,
    /// Its volume.
    pub shape: TargetShape,
    /// What the person does with it, if known (for example `reading`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub action: Option<String>,
}

/// Validates a list of targets: shapes, and unique names other than `none`.
///
/// # Errors
/// [`Error::InvalidParameter`].
pub fn validate_targets(targets: &[NamedTarget]) -> Result<()> {
    if targets.len() >= usize::from(NO_TARGET) {
        return Err(Error::InvalidParameter {
            name: "targets",
            value: targets.len() as f64,
            expected: "fewer than 65535",
        });
    }
    for (i, t) in targets.iter().enumerate() {
        t.shape.validate()?;
        if t.name.is_empty() || t.name == "none" || targets[..i].iter().any(|o| o.name == t.name) {
            return Err(Error::InvalidParameter {
                name: "target.name",
                value: i as f64,
                expected: "unique, not empty, not `none`",
            });
        }
    }
    Ok(())
}

/// For each point of the cloud (leaf order), the index of the named target containing it, or
/// [`NO_TARGET`]. Where targets overlap, the smallest one wins.
pub fn label_points(cloud: &PointCloud, targets: &[NamedTarget]) -> Vec<u16> {
    let mut order: Vec<usize> = (0..targets.len()).collect();
    order.sort_by(|&a, &b| targets[a].shape.volume().total_cmp(&targets[b].shape.volume()));
    cloud
        .points()
        .map(|p| {
            let p = [f64::from(p.x), f64::from(p.y), f64::from(p.z)];
            order.iter().find(|&&t| targets[t].shape.contains(p)).map_or(NO_TARGET, |&t| t as u16)
        })
        .collect()
}

/// A component for each named target that the attention `weights` (leaf order, as `labels` from
/// [`label_points`]) call attended: one that holds at least `min_share` of the whole map's
/// attention, or whose points' mean attention is at least `min_ratio` times the mean over every
/// attended point (a small object has too few points for a share of the map, a large one too
/// many unattended ones behind it for the mean). With the target's index, in the
/// targets' order: the mean and covariance of its volume ([`TargetShape::gaussian`]), where a
/// mixture's components may start ([`crate::gmm::GmmParams::seeds`]).
///
/// # Errors
/// [`Error::BufferLength`] when `weights` or `labels` does not match the other.
pub fn attended_seeds(
    targets: &[NamedTarget],
    labels: &[u16],
    weights: &[f32],
    min_share: f64,
    min_ratio: f64,
) -> Result<Vec<(usize, crate::gmm::Seed)>> {
    crate::attention::check_len(labels.len(), weights.len())?;
    // per target (and one slot for the rest): attention and points
    let mut sums = vec![(0.0f64, 0usize); targets.len()];
    let (mut total, mut attended) = (0.0f64, 0usize);
    for (&l, &w) in labels.iter().zip(weights) {
        let w = if w.is_finite() { f64::from(w).max(0.0) } else { 0.0 };
        if let Some(s) = sums.get_mut(usize::from(l)) {
            s.0 += w;
            s.1 += 1;
        }
        if w > 0.0 {
            total += w;
            attended += 1;
        }
    }
    let mean = total / attended.max(1) as f64;
    Ok(targets
        .iter()
        .zip(&sums)
        .enumerate()
        .filter(|(_, (_, (sum, n)))| {
            total > 0.0 && *n > 0 && (*sum >= min_share * total || *sum / *n as f64 >= min_ratio * mean)
        })
        .map(|(i, (t, _))| {
            let (mean, covariance) = t.shape.gaussian();
            (i, crate::gmm::Seed { mean, covariance })
        })
        .collect())
}

/// A named target seeds a component ([`fit_named`]) when it holds at least this share of the
/// map's attention, or when its points' mean attention is at least [`SEED_MIN_RATIO`] times the
/// mean over the map's attended points ([`attended_seeds`]).
pub const SEED_MIN_SHARE: f64 = 0.01;

/// See [`SEED_MIN_SHARE`].
pub const SEED_MIN_RATIO: f64 = 5.0;

/// Fits the mixture to an attention map and names its components after the targets, as `attn
/// run` does with its training window: with `seed_at_targets`, the fit starts with a component
/// on each target the map has attended ([`attended_seeds`] with [`SEED_MIN_SHARE`] and
/// [`SEED_MIN_RATIO`]; unless `gmm` has seeds of its own), and a target that EM has left
/// without a component standing for it ([`stands_for`]) gets one again ([`add_seeds`]).
/// `weights` are the map's values in leaf order.
///
/// # Errors
/// [`Error::BufferLength`] when `weights` does not match the cloud; the errors of
/// [`fit_gmm`](crate::gmm::fit_gmm).
///
/// [`add_seeds`]: crate::gmm::add_seeds
pub fn fit_named(
    cloud: &PointCloud,
    weights: &[f32],
    targets: &[NamedTarget],
    gmm: &crate::gmm::GmmParams,
    seed_at_targets: bool,
) -> Result<crate::gmm::GaussianMixture> {
    crate::attention::check_len(cloud.len(), weights.len())?;
    let points: Vec<[f32; 3]> = cloud.points().map(|p| p.to_array()).collect();
    let labels = label_points(cloud, targets);
    Seating { cloud, points: &points, targets, labels: &labels, gmm, seed_at_targets }.fit(weights)
}

/// What fitting and naming against the targets needs, computed once per run ([`fit_named`]).
pub(crate) struct Seating<'a> {
    pub(crate) cloud: &'a PointCloud,
    /// The cloud's points, leaf order.
    pub(crate) points: &'a [[f32; 3]],
    pub(crate) targets: &'a [NamedTarget],
    /// [`label_points`] of the cloud.
    pub(crate) labels: &'a [u16],
    pub(crate) gmm: &'a crate::gmm::GmmParams,
    pub(crate) seed_at_targets: bool,
}

impl Seating<'_> {
    /// The targets attended in `values` that no component of `model` stands for (all the
    /// attended ones without a model; none without `seed_at_targets`).
    fn unseated(&self, model: Option<&crate::gmm::GaussianMixture>, values: &[f32]) -> Result<Vec<crate::gmm::Seed>> {
        if !self.seed_at_targets {
            return Ok(Vec::new());
        }
        Ok(attended_seeds(self.targets, self.labels, values, SEED_MIN_SHARE, SEED_MIN_RATIO)?
            .into_iter()
            .filter(|(t, _)| model.is_none_or(|m| !m.components.iter().any(|c| stands_for(c, &self.targets[*t]))))
            .map(|(_, s)| s)
            .collect())
    }

    /// The first fit: seeded at the attended targets, then [`Seating::seat`].
    pub(crate) fn fit(&self, values: &[f32]) -> Result<crate::gmm::GaussianMixture> {
        let mut gmm = self.gmm.clone();
        if gmm.seeds.is_empty() {
            gmm.seeds = self.unseated(None, values)?;
        }
        self.seat(crate::gmm::fit_gmm(self.points, values, &gmm)?, values)
    }

    /// Names the components; when EM has taken an attended target's component elsewhere (or a
    /// refit's move has replaced it), gives the target one again and names them anew.
    pub(crate) fn seat(
        &self,
        mut m: crate::gmm::GaussianMixture,
        values: &[f32],
    ) -> Result<crate::gmm::GaussianMixture> {
        name_components_labelled(&mut m, self.cloud, values, self.targets, self.labels)?;
        let lost = self.unseated(Some(&m), values)?;
        if !lost.is_empty()
            && let Some(mut grown) = crate::gmm::add_seeds(self.points, values, &m, &self.gmm.clone().seeds(lost))?
        {
            name_components_labelled(&mut grown, self.cloud, values, self.targets, self.labels)?;
            m = grown;
        }
        Ok(m)
    }
}

/// Whether a component stands for a target: it is named after it and its mean lies within the
/// target's bounding sphere ([`TargetShape::bounding_radius`]).
pub fn stands_for(component: &crate::gmm::Component, target: &NamedTarget) -> bool {
    let c = target.shape.center();
    let d2: f64 = (0..3).map(|a| (component.mean[a] - c[a]).powi(2)).sum();
    component.name == target.name && d2.sqrt() <= target.shape.bounding_radius()
}

/// Names the GMM's components after the named targets (DESIGN §5): a component takes the name
/// of the target holding most of its weighted mass. When more of its mass lies outside every
/// named target than in any one of them, it takes the name of the target whose centre it covers
/// best within its 2σ ellipsoid (attention displaced by head–eye decoupling, for example onto
/// the desk behind a page being read), or `none` (attention on a wall, the floor). Without targets components keep their
/// `target_<j>` names.
///
/// `weights` are the attention values in leaf order (for example the training map). Returns, per
/// component, the share of its mass inside the target it was named after.
///
/// # Errors
/// [`Error::BufferLength`] when `weights` does not match the cloud.
pub fn name_components(
    model: &mut GaussianMixture,
    cloud: &PointCloud,
    weights: &[f32],
    targets: &[NamedTarget],
) -> Result<Vec<f64>> {
    name_components_labelled(model, cloud, weights, targets, &label_points(cloud, targets))
}

/// [`name_components`] with the cloud's [`label_points`] already computed.
pub(crate) fn name_components_labelled(
    model: &mut GaussianMixture,
    cloud: &PointCloud,
    weights: &[f32],
    targets: &[NamedTarget],
    labels: &[u16],
) -> Result<Vec<f64>> {
    crate::attention::check_len(cloud.len(), weights.len())?;
    crate::attention::check_len(cloud.len(), labels.len())?;
    if targets.is_empty() {
        return Ok(vec![0.0; model.k()]);
    }
    let k = model.k();
    let m = k + usize::from(model.background.is_some());
    let slots = targets.len() + 1;
    let prepared = model.prepared()?;
    // each component's attention mass per target (and outside all), summed over fixed chunks of
    // points in parallel and reduced in chunk order (the same bits on any number of threads)
    let parts = crate::gmm::chunks::map_chunks(cloud.len(), true, |range| -> Result<Vec<f64>> {
        let mut mass = vec![0.0f64; k * slots];
        let mut r = vec![0.0; m];
        for i in range {
            let w = f64::from(weights[i]);
            if w <= 0.0 {
                continue;
            }
            let p = cloud.point(i);
            prepared.predict_proba_into([f64::from(p.x), f64::from(p.y), f64::from(p.z)], &mut r)?;
            let slot = if labels[i] == NO_TARGET { targets.len() } else { usize::from(labels[i]) };
            for j in 0..k {
                mass[j * slots + slot] += w * r[j];
            }
        }
        Ok(mass)
    });
    let mut mass = vec![vec![0.0f64; slots]; k];
    for part in parts {
        for (i, v) in part?.into_iter().enumerate() {
            mass[i / slots][i % slots] += v;
        }
    }
    let gaussians = model.gaussians()?;
    let mut shares = Vec::with_capacity(k);
    for (j, c) in model.components.iter_mut().enumerate() {
        let total: f64 = mass[j].iter().sum();
        let (best, best_mass) = mass[j][..targets.len()]
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map_or((0, 0.0), |(t, m)| (t, *m));
        let share = if total > 0.0 { best_mass / total } else { 0.0 };
        // plurality: the target holding most of the mass, unless more lies outside all of them
        let outside = mass[j][targets.len()];
        c.name = if best_mass > outside && best_mass > 0.0 {
            targets[best].name.clone()
        } else {
            // The head often points past what the eyes look at (above a page being read, so
            // that attention lands on the desk behind it): a component whose mass lies outside
            // every target still stands for the target whose centre it covers best, if that
            // centre lies within its 2σ ellipsoid (χ²₃ 95 %).
            let g = &gaussians[j];
            targets
                .iter()
                .map(|t| (t, 2.0 * (g.log_peak() - g.log_pdf(&t.shape.center()))))
                .filter(|(_, d2)| *d2 <= NAMING_MAHALANOBIS2)
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map_or_else(|| "none".to_owned(), |(t, _)| t.name.clone())
        };
        shares.push(share);
    }
    Ok(shares)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotated_box_contains_what_its_yaw_says() {
        // a 2 m × 0.2 m box turned 90°: it now extends along world y
        let b = TargetShape::box_with_yaw([0.0, 0.0, 0.0], [2.0, 0.2, 0.2], 90.0);
        assert!(b.contains([0.0, 0.9, 0.0]));
        assert!(!b.contains([0.9, 0.0, 0.0]));
        let s = TargetShape::Sphere { center: [1.0, 1.0, 1.0], radius: 0.5 };
        assert!(s.contains([1.0, 1.5, 1.0]) && !s.contains([1.0, 1.51, 1.0]));
    }

    #[test]
    fn names_must_be_unique_and_not_none() {
        let t = |name: &str| NamedTarget {
            name: name.into(),
            shape: TargetShape::Sphere { center: [0.0; 3], radius: 1.0 },
            action: None,
        };
        assert!(validate_targets(&[t("a"), t("b")]).is_ok());
        assert!(validate_targets(&[t("a"), t("a")]).is_err());
        assert!(validate_targets(&[t("none")]).is_err());
    }

    #[test]
    fn a_target_seeds_a_component_by_its_share_of_the_map_or_its_attention_per_point() {
        let sphere = |name: &str, x: f64, radius: f64| NamedTarget {
            name: name.into(),
            shape: TargetShape::Sphere { center: [x, 0.0, 0.0], radius },
            action: None,
        };
        let targets = [sphere("big", 0.0, 0.5), sphere("small", 2.0, 0.05), sphere("unseen", 4.0, 0.05)];
        // 100 points on `big`, each with 1; 2 on `small` with 30 each; 1 on `unseen` with 1;
        // 897 elsewhere, each with 1: 1,058 in all over 1,000 attended points (a mean of 1.058)
        let mut labels = vec![0u16; 100];
        labels.extend([1, 1, 2]);
        labels.extend(std::iter::repeat_n(NO_TARGET, 897));
        let mut weights = vec![1.0f32; 1000];
        weights[100] = 30.0;
        weights[101] = 30.0;
        let pick = |share, ratio| -> Vec<usize> {
            attended_seeds(&targets, &labels, &weights, share, ratio).unwrap().iter().map(|(t, _)| *t).collect()
        };
        // shares: big 100/1058 = 9.5 %, small 5.7 %, unseen 0.09 %; per point: big 0.95 × the
        // mean, small 28.4 ×, unseen 0.95 ×
        assert_eq!(pick(0.01, 5.0), [0, 1]);
        assert_eq!(pick(0.06, 5.0), [0, 1]); // small by its attention per point
        assert_eq!(pick(0.06, 30.0), [0]); // big by its share
        assert_eq!(pick(0.10, 30.0), Vec::<usize>::new());
        // the seed is the target's volume: a sphere's centre and r²/5
        let (_, seed) = attended_seeds(&targets, &labels, &weights, 0.01, 5.0).unwrap()[1];
        assert_eq!(seed.mean, [2.0, 0.0, 0.0]);
        assert!((seed.covariance[1][1] - 0.05f64.powi(2) / 5.0).abs() < 1e-15);
        assert!(attended_seeds(&targets, &labels, &weights[..10], 0.01, 5.0).is_err());
    }

    #[test]
    fn a_component_stands_for_a_target_it_is_named_after_and_lies_on() {
        let t = NamedTarget {
            name: "box".into(),
            shape: TargetShape::box_with_yaw([1.0, 0.0, 0.0], [0.2, 0.4, 0.4], 30.0),
            action: None,
        };
        // half the diagonal of 0.2 × 0.4 × 0.4: √0.36 / 2 = 0.3
        assert!((t.shape.bounding_radius() - 0.3).abs() < 1e-12);
        let c = |name: &str, x: f64| crate::gmm::Component {
            name: name.into(),
            weight: 1.0,
            mean: [x, 0.0, 0.0],
            covariance: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        };
        assert!(stands_for(&c("box", 1.29), &t));
        assert!(!stands_for(&c("box", 1.31), &t));
        assert!(!stands_for(&c("none", 1.0), &t));
    }
}
