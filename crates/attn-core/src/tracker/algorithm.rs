//! The per-frame Bayesian tracker (Veronese et al. §3.3, eqs. 14–15).

use std::sync::Arc;
use std::time::Instant;

use crate::attention::{FrameStatus, FrameWorkspace, LEAF_SIZE, PointCloud, map_reduce_maybe_parallel, score_leaf};
use crate::error::{Error, Result};
use crate::fov::{FieldOfView, HeadPose};
use crate::gmm::gaussian::logsumexp;
use crate::gmm::{GaussianMixture, MAX_COMPONENTS};
use crate::math::Real;
use crate::targets::{NO_TARGET, NamedTarget, label_points, validate_targets};
use crate::tracker::hmm::HmmFilter;
use crate::tracker::params::{Evidence, TrackerParams};

/// Most named targets a [`Tracker::named`] tracker follows.
pub const MAX_TRACKED_TARGETS: usize = 64;
/// A point belongs to a component's region (for "in view" bookkeeping) within this squared
/// Mahalanobis distance: the 99 % quantile of χ² with 3 degrees of freedom.
const REGION_MAHALANOBIS2: f64 = 11.345;

/// One tracked frame.
#[derive(Debug, Clone, Copy, PartialEq)]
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
    /// Points in view.
    pub points_in_view: u32,
    /// Σ v of the frame.
    pub attention_mass: f64,
}

/// Where the evidence comes from.
#[derive(Debug)]
enum Source {
    /// ℓ_ij = log N(x_i | μ_j, Σ_j), f32, contiguous per point (k values), leaf order.
    Gmm { log_lik: Vec<Real>, log_weight: Vec<f64>, k: usize, background: Option<(f64, f64)> },
    /// Attention mass per named target (the last slot is "none").
    Named { n: usize },
}

/// Per-frame sums, combined over leaves.
#[derive(Clone, Copy)]
struct Acc {
    s: [f64; MAX_COMPONENTS],
    region: [f64; MAX_TRACKED_TARGETS + 1],
    mass: f64,
    in_view: u32,
}

impl Acc {
    const ZERO: Acc = Acc { s: [0.0; MAX_COMPONENTS], region: [0.0; MAX_TRACKED_TARGETS + 1], mass: 0.0, in_view: 0 };

    fn add(mut self, o: Acc) -> Acc {
        for (a, b) in self.s.iter_mut().zip(&o.s) {
            *a += b;
        }
        for (a, b) in self.region.iter_mut().zip(&o.region) {
            *a += b;
        }
        self.mass += o.mass;
        self.in_view += o.in_view;
        self
    }
}

/// Tracks, frame by frame, which target a person attends to.
///
/// Two sources of targets:
/// - [`Tracker::new`]: the components of a [`GaussianMixture`] (eq. 15:
///   `log p(j | A_t) = log π_j + s_j − logsumexp_k(log π_k + s_k)`, `s_j = Σ_i v_i ℓ_ij`, with
///   ℓ_ij precomputed once), optionally with the model's background as an extra state;
/// - [`Tracker::named`]: known targets without a GMM: the posterior of each target is its share
///   of the frame's attention mass, the last state being "none" (attention outside every target).
///
/// Each frame also reports which targets are *in view* (some attention falls in their region:
/// a named target's volume, or within the 99 % ellipsoid of a component).
///
/// # Performance
/// A frame is one pass over the points in view (parallel over leaves) and allocates nothing.
/// Memory: `4·K` bytes per point for ℓ and 2 for the region labels.
#[derive(Debug)]
pub struct Tracker {
    cloud: Arc<PointCloud>,
    fov: FieldOfView,
    params: TrackerParams,
    source: Source,
    labels: Vec<u16>,
    regions: usize,
    region_names: Vec<String>,
    names: Vec<String>,
    ws: FrameWorkspace,
    posterior: Vec<f64>,
    log_evidence: Vec<f64>,
    in_view: Vec<bool>,
    hmm: Option<HmmFilter>,
    last_ns: Option<u64>,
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
        let mut log_lik = vec![0.0 as Real; cloud.len() * k];
        let mut labels = vec![NO_TARGET; cloud.len()];
        let log_weight: Vec<f64> = model.components.iter().map(|c| c.weight.max(f64::MIN_POSITIVE).ln()).collect();
        let fill = |(i, (row, label)): (usize, (&mut [Real], &mut u16))| {
            let p = cloud.point(i);
            let x = [f64::from(p.x), f64::from(p.y), f64::from(p.z)];
            let mut best = (f64::NEG_INFINITY, NO_TARGET);
            for (j, g) in gauss.iter().enumerate() {
                let l = g.log_pdf(&x);
                // f32 storage: −∞ far away would poison sums with 0·∞; clamp at a very low value
                row[j] = l.max(-1e30) as Real;
                let within = 2.0 * (g.log_peak() - l) <= REGION_MAHALANOBIS2;
                if within && l + log_weight[j] > best.0 {
                    best = (l + log_weight[j], j as u16);
                }
            }
            *label = best.1;
        };
        #[cfg(feature = "rayon")]
        {
            use rayon::prelude::*;
            log_lik.par_chunks_mut(k).zip(labels.par_iter_mut()).enumerate().for_each(fill);
        }
        #[cfg(not(feature = "rayon"))]
        log_lik.chunks_mut(k).zip(labels.iter_mut()).enumerate().for_each(fill);
        let background = match (&model.background, params.background) {
            (Some(b), true) => Some((b.weight.max(f64::MIN_POSITIVE).ln(), b.log_density())),
            _ => None,
        };
        let states = k + usize::from(background.is_some());
        let mut names: Vec<String> = model.components.iter().map(|c| c.name.clone()).collect();
        if background.is_some() {
            names.push("none".to_owned());
        }
        Self::build(cloud, fov, params, Source::Gmm { log_lik, log_weight, k, background }, labels, k, names, states)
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
        Self::build(cloud, fov, params, Source::Named { n }, labels, n, names, n + 1)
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
        Ok(Tracker {
            cloud,
            fov,
            params,
            source,
            labels,
            regions,
            region_names: names[..regions].to_vec(),
            names,
            ws,
            posterior: vec![0.0; states],
            log_evidence: vec![0.0; states],
            in_view: vec![false; regions.min(MAX_TRACKED_TARGETS)],
            hmm: params.hmm.map(|h| HmmFilter::new(h, states)),
            last_ns: None,
        })
    }

    /// Reports "in view" for these named targets (their volumes) instead of the components'
    /// ellipsoids: a target is in view when some of the frame's attention falls inside it, even
    /// when no component stands for it yet.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for invalid targets or more than [`MAX_TRACKED_TARGETS`].
    pub fn set_regions(&mut self, targets: &[NamedTarget]) -> Result<()> {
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
        self.labels = label_points(&self.cloud, targets);
        self.regions = targets.len();
        self.region_names = targets.iter().map(|t| t.name.clone()).collect();
        self.in_view = vec![false; targets.len()];
        Ok(())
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

    /// Forgets the frames seen (the HMM restarts uniform).
    pub fn reset(&mut self) {
        if let Some(h) = &mut self.hmm {
            h.reset();
        }
        self.last_ns = None;
        self.ws.clear();
    }

    /// Tracks one frame.
    ///
    /// # Errors
    /// [`Error::TimeWentBackwards`] for a frame older than the previous one.
    ///
    /// # Performance
    /// Allocation-free.
    pub fn update(&mut self, pose: &HeadPose) -> Result<TrackFrame> {
        let _start = Instant::now();
        let t = pose.timestamp_ns;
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
        let Some(world_from_head) = &pose.world_from_head else {
            return Ok(self.no_evidence(t, FrameStatus::NoPose, 0, 0.0));
        };
        let (cloud, fov) = (&*self.cloud, &self.fov);
        let view = self.ws.prepare(cloud, fov, world_from_head, self.params.parallel);
        let ws = &self.ws;
        let (source, labels, regions) = (&self.source, &self.labels, self.regions);
        let acc = map_reduce_maybe_parallel(
            ws.visible_leaves(),
            self.params.parallel,
            Acc::ZERO,
            |&leaf| {
                let leaf = leaf as usize;
                let range = cloud.leaf_range(leaf);
                let mut buf = [0.0 as Real; LEAF_SIZE];
                let buf = &mut buf[..range.len()];
                let stats = score_leaf(cloud, fov, &view, ws, leaf, buf);
                let mut a = Acc::ZERO;
                a.mass = stats.mass;
                a.in_view = stats.in_view;
                if stats.in_view == 0 {
                    return a;
                }
                let mut region = [0.0 as Real; MAX_TRACKED_TARGETS + 1];
                for (&v, &l) in buf.iter().zip(&labels[range.clone()]) {
                    region[usize::from(l).min(regions.min(MAX_TRACKED_TARGETS))] += v;
                }
                for (a, r) in a.region.iter_mut().zip(region) {
                    *a = f64::from(r);
                }
                if let Source::Gmm { log_lik, k, .. } = source {
                    let k = *k;
                    let mut s = [0.0 as Real; MAX_COMPONENTS];
                    let rows = &log_lik[range.start * k..range.end * k];
                    for (&v, row) in buf.iter().zip(rows.chunks_exact(k)) {
                        if v > 0.0 {
                            for (sj, &l) in s[..k].iter_mut().zip(row) {
                                *sj += v * l;
                            }
                        }
                    }
                    for (a, s) in a.s.iter_mut().zip(s) {
                        *a = f64::from(s);
                    }
                }
                a
            },
            Acc::add,
        );
        if acc.in_view == 0 || acc.mass <= 0.0 {
            return Ok(self.no_evidence(t, FrameStatus::EmptyView, acc.in_view, acc.mass));
        }
        for (flag, &m) in self.in_view.iter_mut().zip(&acc.region) {
            *flag = m > 0.0;
        }
        // log-numerator of each state's posterior
        match &self.source {
            Source::Gmm { log_weight, k, background, .. } => {
                let scale = match self.params.evidence {
                    Evidence::Raw => 1.0,
                    Evidence::Normalized => 1.0 / acc.mass,
                };
                for j in 0..*k {
                    self.log_evidence[j] = log_weight[j] + scale * acc.s[j];
                }
                if let Some((log_w, log_d)) = background {
                    // Σ v · log(1/V) for the uniform background
                    self.log_evidence[*k] = log_w + scale * acc.mass * log_d;
                }
            }
            Source::Named { n } => {
                for t in 0..=*n {
                    self.log_evidence[t] = (acc.region[t] / acc.mass).max(1e-300).ln();
                }
            }
        }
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
        let is_none = match &self.source {
            Source::Gmm { k, .. } => best >= *k,
            Source::Named { n } => best >= *n,
        };
        Ok(TrackFrame {
            timestamp_ns: t,
            status: FrameStatus::Ok,
            target: if is_none { None } else { Some(best) },
            confidence,
            points_in_view: acc.in_view,
            attention_mass: acc.mass,
        })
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
