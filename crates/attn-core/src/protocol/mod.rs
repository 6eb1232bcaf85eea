//! The paper's online protocol as one function: accumulate a cumulative attention map over the
//! first T seconds, fit the weighted GMM, name its components, then track every frame — with
//! optional periodic refitting so that targets first attended after the training window are
//! not lost.

use std::sync::Arc;

use crate::attention::{Accumulation, AttentionMap, MapParams, PointCloud, SLICE_LEVELS, Slice, gradient_slices};
use crate::error::{Error, Result};
use crate::fov::{FieldOfView, HeadPose};
use crate::gmm::{Components, GaussianMixture, GmmParams};
use crate::targets::{NamedTarget, validate_targets};
use crate::tracker::{LedgerSummary, TrackFrame, TrackerParams};

pub mod batches;
mod learn;
mod live;
mod shaping;
pub use batches::{Batch, BatchReceiver, BatchSender, Disconnected, batch_channel};
pub use live::{LiveFrame, LiveTracker};
use shaping::{Shaped, Shaper};

/// When the model is (re)fitted.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "refit", rename_all = "snake_case")]
pub enum Refit {
    /// Fit once on the training window (the paper).
    Once,
    /// After the training window, every `seconds`, refit on the cumulative map so far when it
    /// has changed since the last fit ([`crate::gmm::MapChange::calls_for_refit`]): warm-started
    /// from the current model (components keep their identity) and, when K is chosen by BIC,
    /// trying one more component seeded where attention is worst explained.
    Every {
        /// Seconds between refits.
        seconds: f64,
    },
}

/// Which line of sight the attention map grows along.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MapSight {
    /// The head's axis (the paper's field of view).
    #[default]
    Head,
    /// The eyes' line of sight from the calibrated head–eye model
    /// ([`HeadEyeModel::eyes_pose`](crate::tracker::HeadEyeModel::eyes_pose)), where there is
    /// one (sight evidence with the calibration and named targets); the head's axis otherwise.
    /// A head that turns only part of the way to what the eyes look at puts its attention
    /// beside and short of the objects; along the eyes' line it lands on them, and so do the
    /// mixture's components.
    Eyes,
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
    /// Keep the cumulative map at this many evenly spaced times of the log besides the end (for
    /// a picture of the map as it grows); none for a cloud of more than
    /// [`MAX_SNAPSHOT_POINTS`] points, to bound the memory.
    #[serde(default = "default_snapshots")]
    pub map_snapshots: usize,
    /// Which line of sight the map, and so the mixture, follows (the paper's: the head's).
    #[serde(default)]
    pub map_sight: MapSight,
    /// Start the mixture at the named targets (their volumes' means and covariances) that the
    /// map has attended ([`fit_named`](crate::targets::fit_named)), so that K by
    /// BIC is tried from their count up; the other components are drawn by k-means++ as before.
    /// Off in the paper's protocol.
    #[serde(default)]
    pub seed_at_targets: bool,
}

/// Above this many points, no map snapshots are kept ([`ProtocolParams::map_snapshots`]).
pub const MAX_SNAPSHOT_POINTS: usize = 2_000_000;

fn default_snapshots() -> usize {
    11
}

fn default_settle_max() -> f64 {
    0.6
}

impl ProtocolParams {
    /// Whether a run over `targets` fits the head–eye model: sight evidence with the
    /// calibration on, and named targets to calibrate on.
    pub fn calibrates(&self, targets: &[NamedTarget]) -> bool {
        self.tracker.evidence == crate::tracker::Evidence::Sight
            && self.tracker.calibrate_head_eye
            && !targets.is_empty()
    }

    /// The line of sight a run over `targets` grows its map along: the eyes' only where there is
    /// a head–eye model to follow.
    pub fn map_sight_for(&self, targets: &[NamedTarget]) -> MapSight {
        if self.map_sight == MapSight::Eyes && self.calibrates(targets) { MapSight::Eyes } else { MapSight::Head }
    }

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
            map_snapshots: default_snapshots(),
            map_sight: MapSight::Head,
            seed_at_targets: false,
        }
    }
}

/// Where a run's time went, seconds of wall time per phase.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct PhaseTimes {
    /// The eye lead and head-turn rule over the poses.
    pub lead_s: f64,
    /// Mapping the training window.
    pub training_map_s: f64,
    /// Fitting the mixture on it and naming the components.
    pub fit_s: f64,
    /// Fitting the head–eye model (every time).
    pub calibration_s: f64,
    /// Tracking every frame (mapping it too, after the training window).
    pub tracking_s: f64,
    /// The refits.
    pub refits_s: f64,
    /// Gradient slices and the output tables.
    pub finish_s: f64,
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
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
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
    /// The cumulative map at evenly spaced times before the end (`(time ns, map)`, input order).
    #[serde(default)]
    pub map_snapshots: Vec<(u64, Vec<f32>)>,
    /// Gradient slices of the whole-log map.
    pub slices: Vec<Slice>,
    /// Refits after the first fit.
    pub refits: Vec<RefitRecord>,
    /// [`Evidence::Sight`](crate::Evidence::Sight) with calibration: the head–eye model of the
    /// last fit.
    pub head_eye: Option<crate::tracker::HeadEyeModel>,
    /// The line of sight the map followed ([`MapSight::Eyes`] only where there was a
    /// head–eye model to follow).
    #[serde(default)]
    pub map_sight: MapSight,
    /// Where the time went.
    #[serde(default)]
    pub times: PhaseTimes,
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

/// [`run_protocol`], calling `progress(done, total)` as it goes: the training window's frames
/// mapped, then every frame tracked; `total` is the same in every call.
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
    let mut times = PhaseTimes::default();
    let clock = std::time::Instant::now();
    let since = |t: &mut f64, start: std::time::Instant| *t += start.elapsed().as_secs_f64();
    let led;
    let poses = if params.eye_lead_s == 0.0 && params.settle_speed_deg_s == 0.0 {
        poses
    } else {
        led = crate::settle_poses(poses, params.eye_lead_s, params.settle_speed_deg_s, params.settle_max_s)?;
        &led[..]
    };
    since(&mut times.lead_s, clock);
    let first = poses.first().ok_or(Error::LengthMismatch { what: "poses", expected: 1, found: 0 })?.timestamp_ns;
    let train_end = first.saturating_add((params.train_seconds * 1e9) as u64);
    let map_params = MapParams { accumulation: Accumulation::Cumulative, ..params.map };
    let mut map = AttentionMap::new(cloud.clone(), fov, map_params)?;
    let mut trained = 0usize;
    let total = poses.len();
    // the work: the training window mapped once, then every frame tracked; a fixed total, so
    // that a progress bar's length does not grow
    let training = if matches!(params.start, Start::Train) {
        poses.iter().take_while(|p| p.timestamp_ns < train_end).count()
    } else {
        0
    };
    let work = training + total;
    // snapshots of the cumulative map at evenly spaced times, taken as the map reaches them
    let last = poses.last().map_or(first, |p| p.timestamp_ns);
    let snapshots = if cloud.len() <= MAX_SNAPSHOT_POINTS { params.map_snapshots } else { 0 };
    let snapshot_at = |k: usize| first + ((last - first) as f64 * k as f64 / (snapshots + 1) as f64) as u64;
    // whether the map at time t is the next snapshot, `taken` of them taken so far
    let snapshot_due = |taken: usize, t: u64| taken < snapshots && t >= snapshot_at(taken + 1);
    let mut map_snapshots: Vec<(u64, Vec<f32>)> = Vec::with_capacity(snapshots);
    // Sight evidence: the eyes' line of sight from the head's, fitted to the frames so far
    // (first on the training window, before its map: the map may grow along the eyes' line)
    let calibrate = params.calibrates(targets);
    let fit_head_eye = |frames: &[HeadPose]| crate::tracker::HeadEyeModel::calibrate(frames, targets);
    let train_frames = poses.iter().take_while(|p| p.timestamp_ns < train_end).count().max(1);
    let clock = std::time::Instant::now();
    let mut head_eye = if calibrate { fit_head_eye(&poses[..train_frames]) } else { Default::default() };
    since(&mut times.calibration_s, clock);
    // the poses the map grows by: the head's, or along the eyes' line of sight
    let map_sight = params.map_sight_for(targets);
    let eyes = map_sight == MapSight::Eyes;
    let mut sighted: Vec<HeadPose> = Vec::with_capacity(crate::attention::BATCH_FRAMES);
    let mut grow = |map: &mut AttentionMap, batch: &[HeadPose], head_eye: &crate::tracker::HeadEyeModel| {
        if !eyes {
            return map.update_many(batch);
        }
        sighted.clear();
        sighted.extend(batch.iter().map(|p| head_eye.eyes_pose(p)));
        map.update_many(&sighted)
    };
    let clock = std::time::Instant::now();
    if matches!(params.start, Start::Train) {
        // a batch of frames at a time (AttentionMap::update_many), each batch ending at the
        // first frame whose map is a snapshot
        while trained < training {
            let batch = &poses[trained..training.min(trained + crate::attention::BATCH_FRAMES)];
            let taken = map_snapshots.len();
            let batch =
                &batch[..batch.iter().position(|p| snapshot_due(taken, p.timestamp_ns)).map_or(batch.len(), |k| k + 1)];
            grow(&mut map, batch, &head_eye)?;
            let last = batch[batch.len() - 1].timestamp_ns;
            if snapshot_due(taken, last) {
                map_snapshots.push((last, map.values()));
            }
            trained += batch.len();
            progress(trained, work);
        }
    }
    since(&mut times.training_map_s, clock);
    let clock = std::time::Instant::now();
    let training_leaf = map.values_leaf_order();
    let training_map = map.values();
    let fitting = learn::Fitting::new(cloud.clone(), fov, targets, params);
    let mut model = match &params.start {
        Start::Train => Some(fitting.fit(&training_leaf)?),
        Start::Model { model } => {
            model.validate()?;
            Some((**model).clone())
        }
        Start::NamedTargets => None,
    };
    let initial_model = model.clone();
    // the map the current model was fitted to (none for a model given from elsewhere), and the
    // model's coverage of the points
    let mut baseline = match (&model, &params.refit) {
        (Some(m), Refit::Every { .. }) => {
            let fitted = match params.start {
                Start::Train => training_leaf.clone(),
                _ => vec![0.0; fitting.points().len()],
            };
            Some(fitting.baseline(m, fitted)?)
        }
        _ => None,
    };
    since(&mut times.fit_s, clock);
    let mut tracker = fitting.tracker(model.as_ref())?;
    tracker.set_head_eye(head_eye);

    let mut shaped = Shaper::new(targets, poses.len());
    shaped.register(model.as_ref());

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
    let (loop_clock, calibration_before) = (std::time::Instant::now(), times.calibration_s);
    // the map is updated a batch of frames ahead of the tracker (AttentionMap::update_many),
    // each batch ending at the first frame whose map is read: a refit or a snapshot
    let (mut mapped_to, mut tracked_to) = (0, 0);
    for (i, pose) in poses.iter().enumerate() {
        if i >= trained || !matches!(params.start, Start::Train) {
            if i >= mapped_to {
                let taken = map_snapshots.len();
                let reads_map = |p: &HeadPose| p.timestamp_ns >= next_refit || snapshot_due(taken, p.timestamp_ns);
                let end = poses[i..]
                    .iter()
                    .take(crate::attention::BATCH_FRAMES)
                    .position(reads_map)
                    .map_or((i + crate::attention::BATCH_FRAMES).min(poses.len()), |k| i + k + 1);
                grow(&mut map, &poses[i..end], &head_eye)?;
                mapped_to = end;
            }
            if snapshot_due(map_snapshots.len(), pose.timestamp_ns) {
                map_snapshots.push((pose.timestamp_ns, map.values()));
            }
        }
        if pose.timestamp_ns >= next_calibration {
            next_calibration = pose.timestamp_ns.saturating_add(pose.timestamp_ns - first);
            let clock = std::time::Instant::now();
            head_eye = fit_head_eye(&poses[..i]);
            since(&mut times.calibration_s, clock);
            tracker.set_head_eye(head_eye);
        }
        if pose.timestamp_ns >= next_refit
            && let Refit::Every { seconds } = params.refit
        {
            let clock = std::time::Instant::now();
            next_refit = pose.timestamp_ns.saturating_add((seconds * 1e9) as u64);
            let values = map.values_leaf_order();
            // refit only when the map has moved, or attention has gone where the model has no
            // component, since the last fit (gmm::map_change)
            if let (Some(current), Some(fitted)) = (&model, &baseline)
                && let Some(refitted) = fitting.refit(current, fitted, &values)?
            {
                shaped.register(Some(&refitted));
                let mut rebuilt = fitting.tracker(Some(&refitted))?;
                rebuilt.carry_over(&tracker);
                tracker = rebuilt;
                tracker.set_head_eye(head_eye);
                refits.push(RefitRecord { timestamp_ns: pose.timestamp_ns, k: refitted.k() });
                baseline = Some(fitting.baseline(&refitted, values)?);
                model = Some(refitted);
            }
            since(&mut times.refits_s, clock);
        }
        if i >= tracked_to {
            // the frames up to the next refit or recalibration, tracked as one batch
            // (Tracker::update_many: the evidence of a batch's frames in parallel)
            let due = next_refit.min(next_calibration);
            let end = poses[i + 1..]
                .iter()
                .take(crate::attention::BATCH_FRAMES - 1)
                .position(|p| p.timestamp_ns >= due)
                .map_or((i + crate::attention::BATCH_FRAMES).min(poses.len()), |k| i + 1 + k);
            tracker.update_many(&poses[i..end], |t, frame| shaped.record(t, frame))?;
            tracked_to = end;
        }
        if i.is_multiple_of(256) {
            progress(trained + i, work);
        }
    }
    times.tracking_s =
        (loop_clock.elapsed().as_secs_f64() - times.refits_s - (times.calibration_s - calibration_before)).max(0.0);
    let clock = std::time::Instant::now();
    let Shaped { names, frames, target_names, posteriors, ledger } = shaped.finish(poses);
    let full_leaf = map.values_leaf_order();
    let slices = gradient_slices(&cloud, &full_leaf, &SLICE_LEVELS)?;
    let full_map = map.values();
    progress(work, work);
    Ok(ProtocolResult {
        model,
        initial_model,
        names,
        frames,
        target_names,
        posteriors,
        ledger,
        training_map,
        full_map,
        map_snapshots,
        slices,
        refits,
        head_eye: calibrate.then_some(head_eye),
        map_sight,
        times: PhaseTimes { finish_s: clock.elapsed().as_secs_f64(), ..times },
    })
}
