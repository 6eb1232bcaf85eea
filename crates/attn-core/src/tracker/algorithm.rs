//! The per-frame Bayesian tracker (Veronese et al. §3.3, eqs. 14–15).

use std::sync::Arc;

use crate::attention::{
    FOLD_CHUNK, FrameStatus, FrameWorkspace, LEAF_SIZE, PointCloud, fold_chunks, leaf_moments, score_leaf,
};
use crate::error::{Error, Result};
use crate::fov::{FieldOfView, HeadPose};
use crate::gmm::gaussian::logsumexp;
use nalgebra::{Matrix3, Vector3};

use crate::gmm::GaussianMixture;
use crate::math::Real;
use crate::targets::{NO_TARGET, NamedTarget, label_points, validate_targets};
use crate::tracker::hmm::HmmFilter;
use crate::tracker::params::{Evidence, TrackerParams};
use crate::tracker::sight::{COMPONENT_EXTENT, HeadEyeModel, Region};

/// Most named targets a [`Tracker::named`] tracker follows.
pub const MAX_TRACKED_TARGETS: usize = 64;
/// A point belongs to a component's region (for "in view" bookkeeping) within this squared
/// Mahalanobis distance: the 99 % quantile of χ² with 3 degrees of freedom.
const REGION_MAHALANOBIS2: f64 = 11.345;

/// One tracked frame.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrackFrame {
    /// The frame's time, ns.
    pub timestamp_ns: u64,
    /// `ok`, `no_pose` or `empty_view`.
    pub status: FrameStatus,
    /// The tracked state (a component or named target), or `None`: no evidence, or the
    /// background / "elsewhere" state won.
    pub target: Option<usize>,
    /// The winning state's posterior (0 without evidence).
    pub confidence: f64,
    /// Points in view ([`Evidence::Sight`], which scores no point: the points of the BVH
    /// leaves in view).
    pub points_in_view: u32,
    /// Σ v of the frame (0 with [`Evidence::Sight`]).
    pub attention_mass: f64,
}

/// Where the evidence comes from.
#[derive(Debug)]
enum Source {
    /// Each component's mean, precision Σ⁻¹ and log-normaliser `−½ ln |2πΣ|`.
    Gmm { components: Vec<Quadratic>, log_weight: Vec<f64>, k: usize, background: Option<(f64, f64)> },
    /// Attention mass per named target (the last slot is "none").
    Named { n: usize },
}

/// `log N(x | μ, Σ) = −½ (x − μ)ᵀ P (x − μ) + c`.
#[derive(Debug, Clone, Copy)]
struct Quadratic {
    mean: Vector3<f64>,
    precision: Matrix3<f64>,
    log_norm: f64,
}

/// Per-frame sums, combined over leaves: the attention's moments about the world origin
/// (`Σ v x`, `Σ v x xᵀ` as xx, xy, xz, yy, yz, zz) and the mass per region.
#[derive(Debug, Clone, Copy)]
struct Acc {
    first: [f64; 3],
    second: [f64; 6],
    region: [f64; MAX_TRACKED_TARGETS + 1],
    view: [f64; MAX_TRACKED_TARGETS + 1],
    mass: f64,
    in_view: u32,
}

impl Acc {
    const ZERO: Acc = Acc {
        first: [0.0; 3],
        second: [0.0; 6],
        region: [0.0; MAX_TRACKED_TARGETS + 1],
        view: [0.0; MAX_TRACKED_TARGETS + 1],
        mass: 0.0,
        in_view: 0,
    };

    fn add(mut self, o: Acc) -> Acc {
        for (a, b) in self.first.iter_mut().zip(&o.first) {
            *a += b;
        }
        for (a, b) in self.second.iter_mut().zip(&o.second) {
            *a += b;
        }
        for (a, b) in self.region.iter_mut().zip(&o.region) {
            *a += b;
        }
        for (a, b) in self.view.iter_mut().zip(&o.view) {
            *a += b;
        }
        self.mass += o.mass;
        self.in_view += o.in_view;
        self
    }
}

/// What a tracker's frames write: the cull's workspace, each chunk's sums of a frame scored in
/// parallel ([`fold_chunks`]), and for [`Tracker::update_many`] a workspace per frame of a
/// batch and the frames' sums (`None` without a pose).
#[derive(Debug)]
struct Scratch {
    ws: FrameWorkspace,
    partials: Vec<Acc>,
    #[cfg_attr(not(feature = "rayon"), allow(dead_code))]
    batch: Vec<FrameWorkspace>,
    #[cfg_attr(not(feature = "rayon"), allow(dead_code))]
    batch_acc: Vec<Option<Acc>>,
}

/// What a frame's pass over the points in view reads: the cloud, the envelope, the evidence's
/// source and the points' regions.
struct Scoring<'a> {
    cloud: &'a PointCloud,
    fov: &'a FieldOfView,
    source: &'a Source,
    labels: &'a [u16],
    regions: usize,
    view_labels: &'a Option<(Vec<u16>, usize)>,
}

impl Scoring<'_> {
    /// The frame's sums over the points in view from `world_from_head`: culled into `ws`, then
    /// each visible leaf scored, [`FOLD_CHUNK`] leaves at a time, summed in chunk order (the
    /// same bits serial or in parallel; `partials` as [`fold_chunks`] asks).
    fn frame(
        &self,
        ws: &mut FrameWorkspace,
        world_from_head: &crate::math::Iso3,
        parallel: bool,
        partials: &mut [Acc],
    ) -> Acc {
        let Scoring { cloud, fov, source, labels, regions, view_labels } = *self;
        let view = ws.prepare(cloud, fov, world_from_head, parallel);
        let ws = &*ws;
        fold_chunks(
            ws.visible_leaves(),
            parallel,
            partials,
            Acc::ZERO,
            |a: &mut Acc, &leaf| {
                let leaf = leaf as usize;
                let range = cloud.leaf_range(leaf);
                let mut buf = [0.0 as Real; LEAF_SIZE];
                let buf = &mut buf[..range.len()];
                let stats = score_leaf(cloud, fov, &view, ws, leaf, buf);
                a.mass += stats.mass;
                a.in_view += stats.in_view;
                if stats.in_view == 0 {
                    return;
                }
                let mut region = [0.0 as Real; MAX_TRACKED_TARGETS + 1];
                accumulate_regions(buf, &labels[range.clone()], regions.min(MAX_TRACKED_TARGETS), &mut region);
                for (a, r) in a.region[..=regions.min(MAX_TRACKED_TARGETS)].iter_mut().zip(region) {
                    *a += f64::from(r);
                }
                if let Some((view, n)) = view_labels {
                    let mut v = [0.0 as Real; MAX_TRACKED_TARGETS + 1];
                    accumulate_regions(buf, &view[range.clone()], *n, &mut v);
                    for (a, r) in a.view[..=*n].iter_mut().zip(v) {
                        *a += f64::from(r);
                    }
                }
                if let Source::Gmm { .. } = source {
                    // moments about the leaf's centre in f32 (small numbers), shifted in f64
                    let c = cloud.leaf_aabb(leaf).center();
                    let (xs, ys, zs) = cloud.leaf_coords(leaf);
                    let m = leaf_moments(buf, xs, ys, zs, [c.x, c.y, c.z]);
                    let (s0, s1) = (stats.mass, [f64::from(m[0]), f64::from(m[1]), f64::from(m[2])]);
                    let c = [f64::from(c.x), f64::from(c.y), f64::from(c.z)];
                    let pairs = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];
                    for (q, &(u, w)) in pairs.iter().enumerate() {
                        // Σ v x_u x_w = Σ v d_u d_w + c_u Σ v d_w + c_w Σ v d_u + c_u c_w Σ v
                        a.second[q] += f64::from(m[3 + q]) + c[u] * s1[w] + c[w] * s1[u] + c[u] * c[w] * s0;
                    }
                    for u in 0..3 {
                        a.first[u] += s1[u] + c[u] * s0;
                    }
                }
            },
            Acc::add,
        )
    }
}

/// Tracks, frame by frame, which target a person attends to.
///
/// Two sources of targets:
/// - [`Tracker::new`]: the components of a [`GaussianMixture`] (eq. 15:
///   `log p(j | A_t) = log π_j + s_j − logsumexp_k(log π_k + s_k)`, `s_j = Σ_i v_i ℓ_ij`,
///   `ℓ_ij = log N(x_i | μ_j, Σ_j)`), optionally with the model's background as an extra state.
///   Because `ℓ_ij` is quadratic in `x_i`, `s_j` is computed exactly from the frame's attention
///   moments `Σ v`, `Σ v x`, `Σ v x xᵀ` (accumulated per leaf about the leaf's centre, then
///   shifted in f64): no per-point table of ℓ, and a frame costs the same for any K;
/// - [`Tracker::named`]: known targets without a GMM: the posterior of each target is its share
///   of the frame's attention mass, the last state being "none" (attention outside every target).
///
/// Each frame also reports which targets are *in view* (some attention falls in their region:
/// a named target's volume, or within the 99 % ellipsoid of a component).
///
/// # Performance
/// A frame is one pass over the points in view (parallel over leaves) and allocates nothing.
/// Memory: 2 bytes per point (the region labels), whatever K; none under [`Evidence::Sight`],
/// which scores no point.
#[derive(Debug)]
pub struct Tracker {
    cloud: Arc<PointCloud>,
    fov: FieldOfView,
    params: TrackerParams,
    source: Source,
    /// Each point's region (empty under [`Evidence::Sight`], which reads none).
    labels: Vec<u16>,
    regions: usize,
    /// Named-target labels for "in view" (see [`Tracker::set_regions`]).
    view_labels: Option<(Vec<u16>, usize)>,
    region_names: Vec<String>,
    names: Vec<String>,
    scratch: Scratch,
    posterior: Vec<f64>,
    log_evidence: Vec<f64>,
    in_view: Vec<bool>,
    hmm: Option<HmmFilter>,
    last_ns: Option<u64>,
    /// The component (or named target) names, one per region of `labels`.
    component_names: Vec<String>,
    /// The components' means and covariances (empty for a named tracker).
    component_gaussians: Vec<(Vector3<f64>, Matrix3<f64>)>,
    /// The named targets given to [`Tracker::named`] or [`Tracker::set_regions`].
    targets: Vec<NamedTarget>,
    /// [`Evidence::Sight`]'s regions and states.
    sight: Option<Sight>,
    /// [`Evidence::Sight`]: the eyes' line of sight from the head's.
    head_eye: HeadEyeModel,
}

/// [`Evidence::Sight`]: the score of a region the line of sight passes through behind a nearer one.
const HIDDEN_SCORE: f64 = 0.5;

/// [`Evidence::Sight`]: the regions (the named targets' volumes when there are targets, else the
/// components) and the states they score for.
#[derive(Debug, Clone)]
struct Sight {
    regions: Vec<Region>,
    /// The `none` state (the last).
    none: usize,
    /// Scratch: each state's score this frame, and each state's nearest depth on the line of
    /// sight among the regions it passes through.
    scores: Vec<f64>,
    depth: Vec<f64>,
}

impl Sight {
    /// States: the targets' names (in order) and `none` when there are targets; otherwise the
    /// components' names and `none`. With targets, their volumes are the regions: a
    /// component (where the head pointed, displaced from what the eyes looked at and often
    /// spread over several objects) would compete with them.
    fn new(components: &[(String, Vector3<f64>, Matrix3<f64>)], targets: &[NamedTarget]) -> (Sight, Vec<String>) {
        let mut names: Vec<String> = Vec::new();
        let own: Vec<&String> = if targets.is_empty() {
            components.iter().map(|c| &c.0).collect()
        } else {
            targets.iter().map(|t| &t.name).collect()
        };
        for n in own {
            if n != "none" && !names.contains(n) {
                names.push(n.clone());
            }
        }
        let none = names.len();
        names.push("none".to_owned());
        let state = |n: &String| names[..none].iter().position(|m| m == n);
        let mut regions: Vec<Region> = Vec::new();
        if targets.is_empty() {
            for (n, mean, covariance) in components {
                if let Some(state) = state(n) {
                    regions.push(Region { mean: *mean, covariance: *covariance, extent: COMPONENT_EXTENT, state });
                }
            }
        }
        for t in targets {
            if let Some(state) = state(&t.name) {
                regions.push(Region::of_target(t, state));
            }
        }
        let n = names.len();
        (Sight { regions, none, scores: vec![0.0; n], depth: vec![f64::INFINITY; n] }, names)
    }

    /// Scores each state for a head at `eye` looking along `head` (unit; the eyes' line of
    /// sight follows from it by `head_eye`) into `log_evidence`.
    ///
    /// A region's score is `exp(−½ (gap / σ)²)`, `gap` the angle between the eyes' line of
    /// sight and the region's outline ([`Region::gap`]; 0 when the line passes through it), σ
    /// the spread of the eyes about the model's line along the way to the region's centre
    /// (`1/σ² = s_yaw/σ_yaw² + s_pitch/σ_pitch²`, `s` the axes' shares of that way;
    /// [`HeadEyeModel::gaze_sd_axes_deg`]). When the line passes through several
    /// regions, the nearest scores 1 and the ones behind it [`HIDDEN_SCORE`]. A state scores
    /// its best region, `none` `exp(−½ none_sd²)`.
    fn score(
        &mut self,
        eye: Vector3<f64>,
        head: &Vector3<f64>,
        head_eye: &HeadEyeModel,
        params: &TrackerParams,
        log_evidence: &mut [f64],
    ) {
        let (sigma_yaw, sigma_pitch) = head_eye.gaze_sd_axes_deg(params.gaze_sd_deg);
        let (sigma_yaw, sigma_pitch) = (sigma_yaw.to_radians(), sigma_pitch.to_radians());
        let sight = head_eye.gaze(head);
        self.scores.fill(0.0);
        self.depth.fill(f64::INFINITY);
        self.scores[self.none] = (-0.5 * params.none_sd * params.none_sd).exp();
        for r in &self.regions {
            match r.gap(&eye, &sight) {
                Ok(distance) => {
                    if distance < self.depth[r.state] {
                        self.depth[r.state] = distance;
                    }
                }
                Err(gap) => {
                    // the spread along the way from the line of sight to the region's centre
                    let sigma = if sigma_yaw == sigma_pitch {
                        sigma_yaw
                    } else {
                        let (fy, fp) = head_eye.axis_shares(&sight, &(r.mean - eye).normalize());
                        1.0 / (fy / (sigma_yaw * sigma_yaw) + fp / (sigma_pitch * sigma_pitch)).sqrt()
                    };
                    let score = (-0.5 * (gap / sigma).powi(2)).exp();
                    if score > self.scores[r.state] {
                        self.scores[r.state] = score;
                    }
                }
            }
        }
        // the regions the line of sight passes through: the nearest wins
        let nearest = self.depth.iter().copied().fold(f64::INFINITY, f64::min);
        for (score, &d) in self.scores.iter_mut().zip(&self.depth) {
            if d.is_finite() {
                *score = if d <= nearest { 1.0 } else { score.max(HIDDEN_SCORE) };
            }
        }
        for (e, &s) in log_evidence.iter_mut().zip(&self.scores) {
            *e = s.ln(); // 0 → −∞: a posterior of exactly 0
        }
    }
}

impl Tracker {
    /// A tracker over the components of `model`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for bad parameters or a model that does not validate.
    pub fn new(
        cloud: Arc<PointCloud>,
        fov: FieldOfView,
        model: &GaussianMixture,
        params: TrackerParams,
    ) -> Result<Self> {
        params.validate()?;
        model.validate()?;
        let k = model.k();
        let gauss = model.gaussians()?;
        let log_weight: Vec<f64> = model.components.iter().map(|c| c.weight.max(f64::MIN_POSITIVE).ln()).collect();
        let mut components = Vec::with_capacity(k);
        for (j, (c, g)) in model.components.iter().zip(&gauss).enumerate() {
            let precision = c.cov_mat().try_inverse().ok_or(Error::NotPositiveDefinite { component: j })?;
            components.push(Quadratic { mean: c.mean_vec(), precision, log_norm: g.log_peak() });
        }
        // Region labels for "in view": the most probable component within its 99 % ellipsoid.
        let label = |i: usize| {
            let p = cloud.point(i);
            let x = [f64::from(p.x), f64::from(p.y), f64::from(p.z)];
            let mut best = (f64::NEG_INFINITY, NO_TARGET);
            for (j, g) in gauss.iter().enumerate() {
                let l = g.log_pdf(&x);
                if 2.0 * (g.log_peak() - l) <= REGION_MAHALANOBIS2 && l + log_weight[j] > best.0 {
                    best = (l + log_weight[j], j as u16);
                }
            }
            best.1
        };
        // sight evidence scores no point: it needs no labels (a refit's tracker is built faster)
        let labelled = if params.evidence == Evidence::Sight { 0 } else { cloud.len() };
        #[cfg(feature = "rayon")]
        let labels: Vec<u16> = {
            use rayon::prelude::*;
            (0..labelled).into_par_iter().map(label).collect()
        };
        #[cfg(not(feature = "rayon"))]
        let labels: Vec<u16> = (0..labelled).map(label).collect();
        let background = match (&model.background, params.background) {
            (Some(b), true) => Some((b.weight.max(f64::MIN_POSITIVE).ln(), b.log_density())),
            _ => None,
        };
        // a last "none" state: the background, or the votes outside every component
        let has_none = background.is_some() || params.evidence == Evidence::Vote;
        let states = k + usize::from(has_none);
        let mut names: Vec<String> = model.components.iter().map(|c| c.name.clone()).collect();
        if has_none {
            names.push("none".to_owned());
        }
        let gaussians = model.components.iter().map(|c| (c.mean_vec(), c.cov_mat())).collect();
        let source = Source::Gmm { components, log_weight, k, background };
        let mut t = Self::build(cloud, fov, params, source, labels, k, names, states)?;
        t.component_gaussians = gaussians;
        t.lay_out_sight();
        Ok(t)
    }

    /// A tracker over named targets, without a GMM: each target's posterior is its share of the
    /// frame's attention, the last state is "none".
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for bad parameters, invalid targets, none at all, or more than
    /// [`MAX_TRACKED_TARGETS`].
    pub fn named(
        cloud: Arc<PointCloud>,
        fov: FieldOfView,
        targets: &[NamedTarget],
        params: TrackerParams,
    ) -> Result<Self> {
        params.validate()?;
        validate_targets(targets)?;
        if targets.is_empty() || targets.len() > MAX_TRACKED_TARGETS {
            return Err(Error::InvalidParameter {
                name: "targets",
                value: targets.len() as f64,
                expected: "1 to 64 named targets",
            });
        }
        let labels = label_points(&cloud, targets);
        let n = targets.len();
        let mut names: Vec<String> = targets.iter().map(|t| t.name.clone()).collect();
        names.push("none".to_owned());
        let mut t = Self::build(cloud, fov, params, Source::Named { n }, labels, n, names, n + 1)?;
        t.targets = targets.to_vec();
        t.lay_out_sight();
        Ok(t)
    }

    #[allow(clippy::too_many_arguments)]
    fn build(
        cloud: Arc<PointCloud>,
        fov: FieldOfView,
        params: TrackerParams,
        source: Source,
        labels: Vec<u16>,
        regions: usize,
        names: Vec<String>,
        states: usize,
    ) -> Result<Self> {
        let ws = FrameWorkspace::new(&cloud, None)?;
        let partials = vec![Acc::ZERO; cloud.leaf_count().div_ceil(FOLD_CHUNK)];
        let component_names = names[..regions].to_vec();
        let tracker = Tracker {
            cloud,
            fov,
            params,
            source,
            labels,
            regions,
            view_labels: None,
            region_names: component_names.clone(),
            names,
            scratch: Scratch { ws, partials, batch: Vec::new(), batch_acc: Vec::new() },
            posterior: vec![0.0; states],
            log_evidence: vec![0.0; states],
            in_view: vec![false; regions.min(MAX_TRACKED_TARGETS)],
            hmm: params.hmm.map(|h| HmmFilter::new(h, states)),
            last_ns: None,
            component_names,
            component_gaussians: Vec::new(),
            targets: Vec::new(),
            sight: None,
            head_eye: HeadEyeModel::identity(),
        };
        Ok(tracker)
    }

    /// With [`Evidence::Sight`], (re)builds the regions and states.
    fn lay_out_sight(&mut self) {
        if self.params.evidence != Evidence::Sight {
            return;
        }
        let components: Vec<_> =
            self.component_names.iter().zip(&self.component_gaussians).map(|(n, (m, c))| (n.clone(), *m, *c)).collect();
        let (sight, names) = Sight::new(&components, &self.targets);
        let states = names.len();
        self.names = names;
        self.sight = Some(sight);
        self.posterior = vec![0.0; states];
        self.log_evidence = vec![0.0; states];
        self.hmm = self.params.hmm.map(|h| HmmFilter::new(h, states));
    }

    /// Reports "in view" for these named targets (their volumes) instead of the components'
    /// ellipsoids: a target is in view when some of the frame's attention falls inside it, even
    /// when no component stands for it yet.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for invalid targets or more than [`MAX_TRACKED_TARGETS`].
    pub fn set_regions(&mut self, targets: &[NamedTarget]) -> Result<()> {
        self.set_regions_labelled(targets, None)
    }

    /// [`set_regions`](Self::set_regions) with the cloud's [`label_points`] already computed
    /// (a refit rebuilds the tracker over the same cloud and targets).
    pub(crate) fn set_regions_labelled(&mut self, targets: &[NamedTarget], labels: Option<&[u16]>) -> Result<()> {
        validate_targets(targets)?;
        if targets.len() > MAX_TRACKED_TARGETS {
            return Err(Error::InvalidParameter {
                name: "targets",
                value: targets.len() as f64,
                expected: "at most 64",
            });
        }
        if let Source::Named { .. } = self.source {
            return Ok(());
        }
        if let Some(l) = labels {
            crate::attention::check_len(self.cloud.len(), l.len())?;
        }
        // sight evidence reads no point's label
        let labels = match labels {
            _ if self.params.evidence == Evidence::Sight => Vec::new(),
            Some(l) => l.to_vec(),
            None => label_points(&self.cloud, targets),
        };
        self.view_labels = Some((labels, targets.len()));
        self.region_names = targets.iter().map(|t| t.name.clone()).collect();
        self.in_view = vec![false; targets.len()];
        self.targets = targets.to_vec();
        self.lay_out_sight();
        Ok(())
    }

    /// Sets how the eyes' line of sight follows from the head's, for [`Evidence::Sight`]
    /// (default: the identity; see [`HeadEyeModel::calibrate`]).
    pub fn set_head_eye(&mut self, model: HeadEyeModel) {
        self.head_eye = model;
    }

    /// The head–eye model in use.
    pub fn head_eye(&self) -> &HeadEyeModel {
        &self.head_eye
    }

    /// The names of the regions [`in_view`](Self::in_view) reports on.
    pub fn region_names(&self) -> &[String] {
        &self.region_names
    }

    /// The state names: components (or targets), then `none` when there is such a state.
    pub fn state_names(&self) -> &[String] {
        &self.names
    }

    /// The posterior over the states after the last frame (all 0 when it had no evidence).
    pub fn posterior(&self) -> &[f64] {
        &self.posterior
    }

    /// The last frame's log-numerators of the posterior, per state: `log π_j + s_j` for the GMM
    /// (s scaled by `1/Σv` with normalised evidence), `log(share)` for named targets.
    pub fn log_evidence(&self) -> &[f64] {
        &self.log_evidence
    }

    /// For each component or named target: whether some of the last frame's attention fell in
    /// its region.
    pub fn in_view(&self) -> &[bool] {
        &self.in_view
    }

    /// The parameters.
    pub fn params(&self) -> &TrackerParams {
        &self.params
    }

    /// The cloud.
    pub fn cloud(&self) -> &Arc<PointCloud> {
        &self.cloud
    }

    /// Continues where `previous` left off, when both track the same states (for example a
    /// tracker rebuilt after a refit under sight evidence, whose states are the named targets):
    /// the HMM's probabilities and the time of the last frame carry over. Otherwise nothing
    /// changes.
    pub fn carry_over(&mut self, previous: &Tracker) {
        if self.names != previous.names {
            return;
        }
        self.last_ns = previous.last_ns;
        if let (Some(h), Some(p)) = (&mut self.hmm, &previous.hmm) {
            h.clone_from(p);
        }
    }

    /// Forgets the frames seen (the HMM restarts uniform).
    pub fn reset(&mut self) {
        if let Some(h) = &mut self.hmm {
            h.reset();
        }
        self.last_ns = None;
        self.scratch.ws.clear();
    }

    /// Tracks one frame.
    ///
    /// # Errors
    /// [`Error::TimeWentBackwards`] for a frame older than the previous one.
    ///
    /// # Performance
    /// Allocation-free.
    pub fn update(&mut self, pose: &HeadPose) -> Result<TrackFrame> {
        let t = pose.timestamp_ns;
        self.begin(t)?;
        let Some(world_from_head) = &pose.world_from_head else {
            return Ok(self.no_evidence(t, FrameStatus::NoPose, 0, 0.0));
        };
        if self.sight.is_some() {
            return Ok(self.sight_frame(t, world_from_head));
        }
        let parallel = self.params.parallel;
        let (scoring, scratch) = self.scoring();
        let acc = scoring.frame(&mut scratch.ws, world_from_head, parallel, &mut scratch.partials);
        Ok(self.finish(t, &acc))
    }

    /// Tracks the frames `poses` in order, handing each to `each` with the tracker as it stands
    /// after that frame, as [`update`](Self::update) frame by frame would, to the bit. Evidence
    /// that scores the points in view (not [`Evidence::Sight`], which only culls) is worked out
    /// [`BATCH_FRAMES`](crate::attention::BATCH_FRAMES) frames at a time, a frame per task in
    /// parallel, instead of splitting each frame across the threads: the frames are independent
    /// given the model, and only the posterior's filter runs in order.
    ///
    /// # Errors
    /// As [`update`](Self::update); the frames before the failing one have been handed on.
    ///
    /// # Performance
    /// Allocates a workspace per frame of a batch on its first call, nothing after.
    pub fn update_many(&mut self, poses: &[HeadPose], mut each: impl FnMut(&Tracker, TrackFrame)) -> Result<()> {
        #[cfg(feature = "rayon")]
        if self.sight.is_none() && self.params.parallel && poses.len() > 1 {
            use crate::attention::BATCH_FRAMES;
            use rayon::prelude::*;
            if self.scratch.batch.is_empty() {
                for _ in 0..BATCH_FRAMES {
                    self.scratch.batch.push(FrameWorkspace::new(&self.cloud, None)?);
                }
            }
            for frames in poses.chunks(BATCH_FRAMES) {
                let (scoring, scratch) = self.scoring();
                frames
                    .par_iter()
                    .zip(scratch.batch[..frames.len()].par_iter_mut())
                    .map(|(pose, ws)| pose.world_from_head.as_ref().map(|w| scoring.frame(ws, w, false, &mut [])))
                    .collect_into_vec(&mut scratch.batch_acc);
                for (j, pose) in frames.iter().enumerate() {
                    let t = pose.timestamp_ns;
                    self.begin(t)?;
                    let frame = match self.scratch.batch_acc[j] {
                        Some(acc) => self.finish(t, &acc),
                        None => self.no_evidence(t, FrameStatus::NoPose, 0, 0.0),
                    };
                    each(self, frame);
                }
            }
            return Ok(());
        }
        for pose in poses {
            let frame = self.update(pose)?;
            each(self, frame);
        }
        Ok(())
    }

    /// What a frame's pass over the points reads, borrowed beside the scratch it writes.
    fn scoring(&mut self) -> (Scoring<'_>, &mut Scratch) {
        let scoring = Scoring {
            cloud: &self.cloud,
            fov: &self.fov,
            source: &self.source,
            labels: &self.labels,
            regions: self.regions,
            view_labels: &self.view_labels,
        };
        (scoring, &mut self.scratch)
    }

    /// A frame's start: its time checked against the last one's, the filter's prediction.
    fn begin(&mut self, t: u64) -> Result<()> {
        if let Some(prev) = self.last_ns
            && t < prev
        {
            return Err(Error::TimeWentBackwards { timestamp_ns: t, previous_ns: prev });
        }
        self.last_ns = Some(t);
        if let Some(h) = &mut self.hmm {
            h.predict(t);
        }
        self.in_view.fill(false);
        Ok(())
    }

    /// A frame under [`Evidence::Sight`]: the BVH cull says whether anything is in view, and a
    /// region is in view when its centre is; the evidence is the line of sight's.
    fn sight_frame(&mut self, t: u64, world_from_head: &crate::math::Iso3) -> TrackFrame {
        let (cloud, fov) = (&*self.cloud, &self.fov);
        let ws = &mut self.scratch.ws;
        ws.prepare(cloud, fov, world_from_head, self.params.parallel);
        let Some(sight) = &mut self.sight else { return self.no_evidence(t, FrameStatus::EmptyView, 0, 0.0) };
        let leaves = self.scratch.ws.visible_leaves();
        if leaves.is_empty() {
            return self.no_evidence(t, FrameStatus::EmptyView, 0, 0.0);
        }
        let points: usize = leaves.iter().map(|&l| cloud.leaf_range(l as usize).len()).sum();
        let centres = self
            .targets
            .iter()
            .map(|t| t.shape.center())
            .chain(self.component_gaussians.iter().map(|(m, _)| [m.x, m.y, m.z]));
        // `in_view` reports on the targets when there are, else on the components
        for (flag, c) in self.in_view.iter_mut().zip(centres) {
            let p = world_from_head.inverse_transform_point(&crate::math::Point3::new(
                c[0] as Real,
                c[1] as Real,
                c[2] as Real,
            ));
            *flag = fov.contains(crate::math::GVec3::new(p.x, p.y, p.z));
        }
        let eye = world_from_head.translation.vector.cast::<f64>();
        let head = (world_from_head.rotation * crate::math::Vec3::z()).cast::<f64>();
        sight.score(eye, &head, &self.head_eye, &self.params, &mut self.log_evidence);
        self.decide(t, points as u32, 0.0)
    }

    /// A frame's decision from its sums over the points in view.
    fn finish(&mut self, t: u64, acc: &Acc) -> TrackFrame {
        if acc.in_view == 0 || acc.mass <= 0.0 {
            return self.no_evidence(t, FrameStatus::EmptyView, acc.in_view, acc.mass);
        }
        let seen = if self.view_labels.is_some() { &acc.view } else { &acc.region };
        for (flag, &m) in self.in_view.iter_mut().zip(seen) {
            *flag = m > 0.0;
        }
        // log-numerator of each state's posterior
        match &self.source {
            Source::Gmm { k, .. } if self.params.evidence == Evidence::Vote => {
                for j in 0..=*k {
                    self.log_evidence[j] = (acc.region[j] / acc.mass).max(0.0).ln();
                }
            }
            Source::Gmm { components, log_weight, k, background } => {
                let scale = match self.params.evidence {
                    Evidence::Normalized => 1.0 / acc.mass,
                    _ => 1.0,
                };
                let s1 = Vector3::from(acc.first);
                let q = &acc.second;
                let s2 = Matrix3::new(q[0], q[1], q[2], q[1], q[3], q[4], q[2], q[4], q[5]);
                for (j, c) in components.iter().enumerate() {
                    // Σ v log N(x | μ, Σ) = −½ tr(P Σ v (x−μ)(x−μ)ᵀ) + c Σ v
                    let mu = c.mean;
                    let centred = s2 - s1 * mu.transpose() - mu * s1.transpose() + mu * mu.transpose() * acc.mass;
                    let s_j = -0.5 * (c.precision.component_mul(&centred)).sum() + c.log_norm * acc.mass;
                    self.log_evidence[j] = log_weight[j] + scale * s_j;
                }
                if let Some((log_w, log_d)) = background {
                    // Σ v · log(1/V) for the uniform background
                    self.log_evidence[*k] = log_w + scale * acc.mass * log_d;
                }
            }
            Source::Named { n } => {
                for t in 0..=*n {
                    self.log_evidence[t] = (acc.region[t] / acc.mass).max(0.0).ln();
                }
            }
        }
        self.decide(t, acc.in_view, acc.mass)
    }

    /// The posterior from `log_evidence` (through the HMM, if any) and the frame's decision.
    fn decide(&mut self, t: u64, points_in_view: u32, attention_mass: f64) -> TrackFrame {
        match &mut self.hmm {
            Some(h) => self.posterior.copy_from_slice(h.update(&self.log_evidence)),
            None => {
                let lse = logsumexp(&self.log_evidence);
                for (p, &e) in self.posterior.iter_mut().zip(&self.log_evidence) {
                    *p = (e - lse).exp();
                }
            }
        }
        let (best, &confidence) =
            self.posterior.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).unwrap_or((0, &0.0));
        // the last state is "none" when there is a background (GMM) or always (named)
        let is_none = match (&self.sight, &self.source) {
            (Some(sight), _) => best == sight.none,
            (None, Source::Gmm { k, .. }) => best >= *k,
            (None, Source::Named { n }) => best >= *n,
        };
        TrackFrame {
            timestamp_ns: t,
            status: FrameStatus::Ok,
            target: if is_none { None } else { Some(best) },
            confidence,
            points_in_view,
            attention_mass,
        }
    }

    fn no_evidence(&mut self, t: u64, status: FrameStatus, in_view: u32, mass: f64) -> TrackFrame {
        self.posterior.fill(0.0);
        TrackFrame {
            timestamp_ns: t,
            status,
            target: None,
            confidence: 0.0,
            points_in_view: in_view,
            attention_mass: mass,
        }
    }

    /// The HMM's forward probabilities (the posterior's smoothed state), if filtering.
    pub fn hmm_state(&self) -> Option<&[f64]> {
        self.hmm.as_ref().map(HmmFilter::alpha)
    }
}

/// Adds each point's attention to its region's slot (labels above `cap` go to slot `cap`).
/// Labels come in long runs (points are in Morton order), so the sum is kept per run rather
/// than written per point.
#[inline]
fn accumulate_regions(v: &[Real], labels: &[u16], cap: usize, region: &mut [Real; MAX_TRACKED_TARGETS + 1]) {
    let Some(&first) = labels.first() else { return };
    let (mut current, mut sum) = (first, 0.0 as Real);
    for (&v, &l) in v.iter().zip(labels) {
        if l != current {
            region[usize::from(current).min(cap)] += sum;
            (current, sum) = (l, 0.0);
        }
        sum += v;
    }
    region[usize::from(current).min(cap)] += sum;
}
