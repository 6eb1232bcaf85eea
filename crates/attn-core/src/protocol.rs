//! The paper's online protocol as one function: accumulate a cumulative attention map over the
//! first T seconds, fit the weighted GMM, name its components, then track every frame — with
//! optional periodic refitting so that targets first attended after the training window are
//! not lost.

use std::sync::Arc;

use crate::attention::{Accumulation, AttentionMap, MapParams, PointCloud, SLICE_LEVELS, Slice, gradient_slices};
use crate::error::{Error, Result};
use crate::fov::{FieldOfView, HeadPose};
use crate::gmm::{Component, Components, GaussianMixture, GmmInit, GmmParams, fit_gmm};
use crate::targets::{NamedTarget, name_components, validate_targets};
use crate::tracker::{AttentionLedger, LedgerSummary, TrackFrame, Tracker, TrackerParams};

/// When the model is (re)fitted.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "refit", rename_all = "snake_case")]
pub enum Refit {
    /// Fit once on the training window (the paper).
    Once,
    /// After the training window, refit every `seconds` on the cumulative map so far, warm-started
    /// from the current model (components keep their identity) and, when K is chosen by BIC,
    /// trying one more component seeded where attention is worst explained.
    Every {
        /// Seconds between refits.
        seconds: f64,
    },
}

/// How tracking starts.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(tag = "start", rename_all = "snake_case")]
pub enum Start {
    /// Fit the GMM on the first `train_seconds` of the log (the paper).
    #[default]
    Train,
    /// Start from a model fitted before (no training window); refits, if any, start from it.
    Model {
        /// The model.
        model: Box<GaussianMixture>,
    },
    /// Track the named targets directly, without a GMM (posterior ∝ attention mass on each).
    NamedTargets,
}

/// Parameters of [`run_protocol`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ProtocolParams {
    /// Length of the training window T, seconds (default 60).
    pub train_seconds: f64,
    /// The GMM fit.
    pub gmm: GmmParams,
    /// The tracker.
    pub tracker: TrackerParams,
    /// Fit once or refit periodically.
    pub refit: Refit,
    /// The training map (its accumulation is forced to cumulative; occlusion is honoured).
    pub map: MapParams,
    /// Fit on a training window, start from a model, or track named targets.
    pub start: Start,
    /// How far the eyes lead the head, seconds: each frame is tracked from the head pose this
    /// long after it ([`crate::lead_poses`]; default 0, the paper's: the head pose of the frame
    /// itself).
    #[serde(default)]
    pub eye_lead_s: f64,
    /// Frames taken while the head turns faster than this (degrees per second) are tracked from
    /// the pose where the turn ends ([`crate::settle_poses`]; 0: off, the default here).
    #[serde(default)]
    pub settle_speed_deg_s: f64,
    /// [`settle_poses`](crate::settle_poses) looks this far ahead for the end of a turn, seconds.
    #[serde(default = "default_settle_max")]
    pub settle_max_s: f64,
}

fn default_settle_max() -> f64 {
    0.6
}

impl ProtocolParams {
    /// Default training window, seconds.
    pub const DEFAULT_TRAIN_SECONDS: f64 = 60.0;

    /// The paper's protocol: 60 s of training, BIC over K = 2..=8, eq. 15, fit once.
    pub fn paper() -> Self {
        ProtocolParams {
            train_seconds: Self::DEFAULT_TRAIN_SECONDS,
            gmm: GmmParams::new(Components::Bic { min: 2, max: 8 }),
            tracker: TrackerParams::paper(),
            refit: Refit::Once,
            map: MapParams::new(Accumulation::Cumulative),
            start: Start::Train,
            eye_lead_s: 0.0,
            settle_speed_deg_s: 0.0,
            settle_max_s: default_settle_max(),
        }
    }
}

/// One refit.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RefitRecord {
    /// When it happened (the frame that triggered it), ns.
    pub timestamp_ns: u64,
    /// Components after it.
    pub k: usize,
}

/// Everything the protocol produced.
#[derive(Debug, Clone)]
pub struct ProtocolResult {
    /// The final model (names included); `None` when tracking named targets without a GMM.
    pub model: Option<GaussianMixture>,
    /// The model fitted on the training window (or given).
    pub initial_model: Option<GaussianMixture>,
    /// Output names: the targets found, in order of first appearance, then `none` last.
    pub names: Vec<String>,
    /// One entry per input frame.
    pub frames: Vec<TrackFrame>,
    /// Per frame, the index into `names` of the tracked target (`none` when nothing won).
    pub target_names: Vec<usize>,
    /// Per frame, the posterior summed by name (`frames × names`, row-major).
    pub posteriors: Vec<f64>,
    /// STAM bookkeeping over the named outputs (`none` excluded).
    pub ledger: LedgerSummary,
    /// The cumulative attention map of the training window, in the cloud's input order.
    pub training_map: Vec<f32>,
    /// The cumulative map over the whole log (input order).
    pub full_map: Vec<f32>,
    /// Gradient slices of the whole-log map.
    pub slices: Vec<Slice>,
    /// Refits after the first fit.
    pub refits: Vec<RefitRecord>,
    /// [`Evidence::Sight`](crate::Evidence::Sight) with calibration: the head–eye model of the
    /// last fit.
    pub head_eye: Option<crate::tracker::HeadEyeModel>,
}

/// Runs the protocol over time-ordered frames.
///
/// # Errors
/// [`Error::ZeroWeights`] when nothing was in view during the training window, and the errors of
/// the map, the fit and the tracker.
pub fn run_protocol(
    cloud: Arc<PointCloud>,
    fov: FieldOfView,
    poses: &[HeadPose],
    targets: &[NamedTarget],
    params: &ProtocolParams,
) -> Result<ProtocolResult> {
    run_protocol_with_progress(cloud, fov, poses, targets, params, &mut |_, _| {})
}

/// [`run_protocol`], calling `progress(frames_done, frames_total)` as it goes (twice over the
/// training window, then once per tracked frame).
///
/// # Errors
/// As [`run_protocol`].
pub fn run_protocol_with_progress(
    cloud: Arc<PointCloud>,
    fov: FieldOfView,
    poses: &[HeadPose],
    targets: &[NamedTarget],
    params: &ProtocolParams,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<ProtocolResult> {
    validate_targets(targets)?;
    crate::error::check_positive("train_seconds", params.train_seconds)?;
    if let Refit::Every { seconds } = params.refit {
        crate::error::check_positive("refit.seconds", seconds)?;
    }
    let led;
    let poses = if params.eye_lead_s == 0.0 && params.settle_speed_deg_s == 0.0 {
        poses
    } else {
        led = crate::settle_poses(poses, params.eye_lead_s, params.settle_speed_deg_s, params.settle_max_s)?;
        &led[..]
    };
    let first = poses.first().ok_or(Error::LengthMismatch { what: "poses", expected: 1, found: 0 })?.timestamp_ns;
    let train_end = first.saturating_add((params.train_seconds * 1e9) as u64);
    let map_params = MapParams { accumulation: Accumulation::Cumulative, ..params.map };
    let mut map = AttentionMap::new(cloud.clone(), fov, map_params)?;
    let mut trained = 0usize;
    let total = poses.len();
    if matches!(params.start, Start::Train) {
        for pose in poses.iter().take_while(|p| p.timestamp_ns < train_end) {
            map.update(pose)?;
            trained += 1;
            if trained.is_multiple_of(256) {
                progress(trained, total + trained);
            }
        }
    }
    let training_leaf = map.values_leaf_order();
    let training_map = map.values();
    let points: Vec<[f32; 3]> = cloud.points().map(|p| p.to_array()).collect();
    let mut model = match &params.start {
        Start::Train => {
            let mut m = fit_gmm(&points, &training_leaf, &params.gmm)?;
            name_components(&mut m, &cloud, &training_leaf, targets)?;
            Some(m)
        }
        Start::Model { model } => {
            model.validate()?;
            Some((**model).clone())
        }
        Start::NamedTargets => None,
    };
    let initial_model = model.clone();
    let new_tracker = |model: Option<&GaussianMixture>| -> Result<Tracker> {
        let Some(model) = model else {
            return Tracker::named(cloud.clone(), fov, targets, params.tracker);
        };
        let mut t = Tracker::new(cloud.clone(), fov, model, params.tracker)?;
        if !targets.is_empty() {
            t.set_regions(targets)?;
        }
        Ok(t)
    };
    // Sight evidence: the eyes' line of sight from the head's, fitted to the frames so far
    let calibrate = params.tracker.evidence == crate::tracker::Evidence::Sight
        && params.tracker.calibrate_head_eye
        && !targets.is_empty();
    let fit_head_eye = |frames: &[HeadPose]| crate::tracker::HeadEyeModel::calibrate(frames, targets);
    let train_frames = poses.iter().take_while(|p| p.timestamp_ns < train_end).count().max(1);
    let mut head_eye = if calibrate { fit_head_eye(&poses[..train_frames]) } else { Default::default() };
    let mut tracker = new_tracker(model.as_ref())?;
    tracker.set_head_eye(head_eye);

    // Output names: named targets first (in the file's order), then discovered components.
    let mut names: Vec<String> = targets.iter().map(|t| t.name.clone()).collect();
    let register = |names: &mut Vec<String>, model: Option<&GaussianMixture>| {
        for c in model.iter().flat_map(|m| &m.components) {
            if c.name != "none" && !names.contains(&c.name) {
                names.push(c.name.clone());
            }
        }
    };
    register(&mut names, model.as_ref());

    let mut rows: Vec<Vec<f64>> = Vec::with_capacity(poses.len());
    let mut frames = Vec::with_capacity(poses.len());
    let mut chosen: Vec<Option<usize>> = Vec::with_capacity(poses.len());
    let mut in_view_rows: Vec<Vec<bool>> = Vec::with_capacity(poses.len());
    let mut refits = Vec::new();
    let refit_start = if matches!(params.start, Start::Train) { train_end } else { first };
    // with refits, the head–eye model is refitted on all the frames so far each time their
    // time span has doubled since the last fit (with or without a GMM)
    let mut next_calibration = match (&params.refit, calibrate) {
        (Refit::Every { .. }, true) => train_end.saturating_add(train_end - first),
        _ => u64::MAX,
    };
    let mut next_refit = match (&params.refit, &model) {
        (Refit::Every { seconds }, Some(_)) => refit_start.saturating_add((seconds * 1e9) as u64),
        _ => u64::MAX,
    };
    for (i, pose) in poses.iter().enumerate() {
        if i >= trained || !matches!(params.start, Start::Train) {
            map.update(pose)?;
        }
        if pose.timestamp_ns >= next_calibration {
            next_calibration = pose.timestamp_ns.saturating_add(pose.timestamp_ns - first);
            head_eye = fit_head_eye(&poses[..i]);
            tracker.set_head_eye(head_eye);
        }
        if pose.timestamp_ns >= next_refit
            && let Refit::Every { seconds } = params.refit
        {
            next_refit = pose.timestamp_ns.saturating_add((seconds * 1e9) as u64);
            let values = map.values_leaf_order();
            if let Some(current) = &model
                && let Some(mut refitted) = refit(&points, &values, current, &params.gmm)?
            {
                name_components(&mut refitted, &cloud, &values, targets)?;
                register(&mut names, Some(&refitted));
                let mut rebuilt = new_tracker(Some(&refitted))?;
                rebuilt.carry_over(&tracker);
                tracker = rebuilt;
                tracker.set_head_eye(head_eye);
                refits.push(RefitRecord { timestamp_ns: pose.timestamp_ns, k: refitted.k() });
                model = Some(refitted);
            }
        }
        let frame = tracker.update(pose)?;
        if i.is_multiple_of(256) {
            progress(trained + i, total + trained);
        }
        let state_names = tracker.state_names();
        let mut row = vec![0.0; names.len() + 1];
        let index = |name: &str| names.iter().position(|n| n == name).unwrap_or(names.len());
        for (p, name) in tracker.posterior().iter().zip(state_names) {
            row[index(name)] += p;
        }
        let mut seen = vec![false; names.len()];
        for (flag, name) in tracker.in_view().iter().zip(tracker.region_names()) {
            let k = index(name);
            if *flag && k < names.len() {
                seen[k] = true;
            }
        }
        // the target is the name with the largest posterior (states of one name summed), and
        // the confidence its posterior, so that track.csv agrees with itself
        let mut frame = frame;
        let best = row.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).map(|(k, &p)| (k, p));
        match best {
            Some((k, p)) if p > 0.0 && frame.status == crate::attention::FrameStatus::Ok => {
                frame.confidence = p;
                chosen.push((k < names.len()).then_some(k));
            }
            _ => chosen.push(None),
        }
        rows.push(row);
        in_view_rows.push(seen);
        frames.push(frame);
    }
    // `none` goes last; rows made before later names appeared are padded.
    let width = names.len() + 1;
    let mut posteriors = Vec::with_capacity(rows.len() * width);
    for row in &rows {
        let (body, none) = row.split_at(row.len() - 1);
        posteriors.extend_from_slice(body);
        posteriors.extend(std::iter::repeat_n(0.0, width - 1 - body.len()));
        posteriors.push(none[0]);
    }
    // the frame period: the median interval between frames
    let mut intervals: Vec<u64> =
        poses.windows(2).map(|w| w[1].timestamp_ns.saturating_sub(w[0].timestamp_ns)).collect();
    intervals.sort_unstable();
    let period = intervals.get(intervals.len() / 2).copied().unwrap_or(0);
    let mut ledger = AttentionLedger::with_period(names.clone(), period);
    for ((frame, target), seen) in frames.iter().zip(&chosen).zip(&in_view_rows) {
        ledger.record(&TrackFrame { target: *target, ..*frame }, seen);
    }
    let target_names = chosen.iter().map(|c| c.unwrap_or(names.len())).collect();
    let full_leaf = map.values_leaf_order();
    let slices = gradient_slices(&cloud, &full_leaf, &SLICE_LEVELS)?;
    let full_map = map.values();
    names.push("none".to_owned());
    progress(total + trained, total + trained);
    Ok(ProtocolResult {
        model,
        initial_model,
        names,
        frames,
        target_names,
        posteriors,
        ledger: ledger.summary(),
        training_map,
        full_map,
        slices,
        refits,
        head_eye: calibrate.then_some(head_eye),
    })
}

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
    let mut worst = (f64::NEG_INFINITY, None);
    let mut r = vec![0.0; model.k()];
    let mut terms = vec![0.0; model.k()];
    for (p, &w) in points.iter().zip(values) {
        if w <= 0.0 {
            continue;
        }
        let x = p.map(f64::from);
        model.log_densities_into(x, &mut r)?;
        for ((t, l), c) in terms.iter_mut().zip(&r).zip(&model.components) {
            *t = l + c.weight.max(1e-300).ln();
        }
        let score = f64::from(w) * -crate::gmm::gaussian::logsumexp(&terms);
        if score > worst.0 {
            worst = (score, Some(x));
        }
    }
    Ok(worst.1)
}

/// A component proposed for a target the current model has none for.
enum Candidate {
    /// A new component at the attended point the model explains worst.
    Seed(Component),
    /// The two halves of the broadest component ([`split_broadest`]).
    Split([Component; 2]),
}

/// Warm-started refit; also tries a component seeded where the model explains the attention
/// worst and a split of its broadest component (as one more component with BIC, or in place of
/// the lightest). `None` when no fit is possible (for example no new attention).
fn refit(
    points: &[[f32; 3]],
    values: &[f32],
    model: &GaussianMixture,
    gmm: &GmmParams,
) -> Result<Option<GaussianMixture>> {
    let given = |components: &[Component]| GmmInit::Given {
        weights: components.iter().map(|c| c.weight.max(1e-6)).collect(),
        means: components.iter().map(|c| c.mean).collect(),
        covariances: components.iter().map(|c| c.covariance).collect(),
    };
    let k = model.k();
    let warm = GmmParams { components: Components::Fixed(k), init: given(&model.components), ..gmm.clone() };
    let mut best = match fit_gmm(points, values, &warm) {
        Ok(m) => m,
        Err(Error::ZeroWeights | Error::TooFewPoints { .. }) => return Ok(None),
        Err(e) => return Err(e),
    };
    let bic = |m: &GaussianMixture| {
        let p = 10 * m.k() - 1 + usize::from(m.background.is_some());
        -2.0 * m.report.log_likelihood + p as f64 * (m.report.n_points as f64).ln()
    };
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
