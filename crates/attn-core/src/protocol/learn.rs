//! Learning the mixture: [`Fitting`], the first fit, the refits and the trackers of a model, as
//! [`run_protocol`](super::run_protocol) runs them; and for a
//! [`LiveTracker`](super::LiveTracker), the first fit on the training window's map when the
//! window closes, then refits on a thread of its own ([`Refitter`]) that grows the map from the
//! frames answered and hands back, now and then, a tracker of a new model for the frame path to
//! take between two frames.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::Receiver;
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use crate::attention::{Accumulation, AttentionMap, BATCH_FRAMES, MapParams, PointCloud};
use crate::error::{Error, Result};
use crate::fov::{FieldOfView, HeadPose};
use crate::gmm::{Coverage, GaussianMixture, GmmParams, map_change_covered, refit_gmm};
use crate::targets::{NamedTarget, Seating, label_points};
use crate::tracker::{HeadEyeModel, Tracker, TrackerParams};

use super::ProtocolParams;
use super::batches::{BatchSender, batch_channel};

/// What fitting, naming, refitting and tracking a model need, computed once per run: the batch
/// run ([`run_protocol`](super::run_protocol)) and the live tracker's refits both use it.
#[derive(Debug)]
pub(super) struct Fitting {
    cloud: Arc<PointCloud>,
    fov: FieldOfView,
    /// The cloud's points, leaf order.
    points: Vec<[f32; 3]>,
    /// [`label_points`] of the cloud.
    labels: Vec<u16>,
    targets: Vec<NamedTarget>,
    gmm: GmmParams,
    /// The refits' mixture: the first fit's seeds, if any, start the first fit only.
    refit_gmm: GmmParams,
    seed_at_targets: bool,
    tracker: TrackerParams,
    map: MapParams,
}

impl Fitting {
    pub(super) fn new(
        cloud: Arc<PointCloud>,
        fov: FieldOfView,
        targets: &[NamedTarget],
        params: &ProtocolParams,
    ) -> Self {
        Fitting {
            points: cloud.points().map(|p| p.to_array()).collect(),
            labels: label_points(&cloud, targets),
            cloud,
            fov,
            targets: targets.to_vec(),
            gmm: params.gmm.clone(),
            refit_gmm: GmmParams { seeds: Vec::new(), ..params.gmm.clone() },
            seed_at_targets: params.seed_at_targets,
            tracker: params.tracker,
            // the training map of the batch run: cumulative
            map: MapParams { accumulation: Accumulation::Cumulative, ..params.map },
        }
    }

    /// The cloud's points, leaf order.
    pub(super) fn points(&self) -> &[[f32; 3]] {
        &self.points
    }

    fn seating(&self) -> Seating<'_> {
        Seating {
            cloud: &self.cloud,
            points: &self.points,
            targets: &self.targets,
            labels: &self.labels,
            gmm: &self.gmm,
            seed_at_targets: self.seed_at_targets,
        }
    }

    /// The first fit on the training map `values` (leaf order): seeded at the attended targets,
    /// then named ([`Seating::fit`]).
    pub(super) fn fit(&self, values: &[f32]) -> Result<GaussianMixture> {
        self.seating().fit(values)
    }

    /// What `model`'s refits check a map against: `values`, the map it was fitted to (leaf
    /// order), and its coverage of the points.
    pub(super) fn baseline(&self, model: &GaussianMixture, values: Vec<f32>) -> Result<Baseline> {
        Ok(Baseline { coverage: Coverage::new(model, &self.points)?, values })
    }

    /// A refit of `model`, fitted to the map of `baseline`, on the map `values` (leaf order),
    /// when the map calls for one ([`map_change_covered`]): warm-started ([`refit_gmm`]), then
    /// seated, so that a target first looked at after the last fit gets a component. `None` when
    /// the map has not changed enough, or there is nothing to fit.
    pub(super) fn refit(
        &self,
        model: &GaussianMixture,
        baseline: &Baseline,
        values: &[f32],
    ) -> Result<Option<GaussianMixture>> {
        if !map_change_covered(&baseline.coverage, &baseline.values, values)?.calls_for_refit() {
            return Ok(None);
        }
        match refit_gmm(&self.points, values, model, &self.refit_gmm)? {
            Some(refitted) => self.seating().seat(refitted, values).map(Some),
            None => Ok(None),
        }
    }

    /// A tracker of `model`'s components, with the targets' regions, or of the named targets
    /// themselves without a model (as the batch run's).
    pub(super) fn tracker(&self, model: Option<&GaussianMixture>) -> Result<Tracker> {
        let Some(model) = model else {
            return Tracker::named(self.cloud.clone(), self.fov, &self.targets, self.tracker);
        };
        let mut t = Tracker::new(self.cloud.clone(), self.fov, model, self.tracker)?;
        if !self.targets.is_empty() {
            t.set_regions_labelled(&self.targets, Some(&self.labels))?;
        }
        Ok(t)
    }

    /// The training window's map (`window`: the poses it grows by, in time order, a batch of
    /// frames at a time as the batch run grows it) and the model fitted and named on it.
    pub(super) fn first_fit(&self, window: &[HeadPose]) -> Result<FirstFit> {
        let mut map = AttentionMap::new(self.cloud.clone(), self.fov, self.map)?;
        for batch in window.chunks(BATCH_FRAMES) {
            map.update_many(batch)?;
        }
        let values = map.values_leaf_order();
        let model = self.fit(&values)?;
        let tracker = self.tracker(Some(&model))?;
        Ok(FirstFit { map, values, model, tracker })
    }
}

/// The map a model was fitted to and the model's [`Coverage`] of the points, worked out once
/// per model: each refit check is then one pass over the map ([`Fitting::baseline`]).
pub(super) struct Baseline {
    values: Vec<f32>,
    coverage: Coverage,
}

/// What [`Fitting::first_fit`] gives.
pub(super) struct FirstFit {
    pub(super) map: AttentionMap,
    /// The map's values, leaf order (what the model was fitted to).
    pub(super) values: Vec<f32>,
    pub(super) model: GaussianMixture,
    pub(super) tracker: Tracker,
}

/// What the refits' thread hands back, in the order it happened.
pub(super) enum Update {
    /// A refitted model and a tracker of it.
    Model(Box<Learned>),
    /// The head–eye model calibrated anew on the frames so far.
    HeadEye(HeadEyeModel),
}

/// The head–eye calibration as the batch run's refits redo it: on the frames so far, each time
/// their time span has doubled since the last.
pub(super) struct Recalibration {
    /// The training window's frames.
    pub(super) window: Vec<HeadPose>,
    /// The stream's first frame, ns.
    pub(super) first_ns: u64,
    /// When the first recalibration is due, ns.
    pub(super) next_ns: u64,
}

/// An even subsample of a stream's valid poses, at most `2 × cap` of them: every pose until
/// then, then every other one kept and the stride doubled, so that memory stays flat over a
/// stream of any length. [`HeadEyeModel::calibrate`] takes at most
/// [`CALIBRATION_FRAMES`](crate::tracker::CALIBRATION_FRAMES) evenly spaced frames of what it is
/// given, so the subsample gives it what the whole stream would, up to the spacing.
#[derive(Debug, Default)]
struct Subsample {
    kept: Vec<HeadPose>,
    stride: usize,
    seen: usize,
}

impl Subsample {
    fn push(&mut self, pose: &HeadPose, cap: usize) {
        if pose.world_from_head.is_none() {
            return;
        }
        let stride = self.stride.max(1);
        if self.seen.is_multiple_of(stride) {
            self.kept.push(*pose);
        }
        self.seen += 1;
        if self.kept.len() >= 2 * cap {
            let mut k = 0;
            self.kept.retain(|_| {
                k += 1;
                k % 2 == 1
            });
            self.stride = stride * 2;
        }
    }
}

/// The batches of poses queued for the refits' thread, at most: 1,024 frames, 34 s at 30 Hz,
/// far more than a refit takes (about a second over 300,000 points), so that a live stream
/// does not wait; a stream piped faster than the thread grows the map waits for it instead of
/// queueing without bound.
const QUEUED_BATCHES: usize = 32;

/// A model refitted in the background, and a tracker of it.
pub(super) struct Learned {
    /// The last frame whose map the refit saw, ns.
    pub(super) timestamp_ns: u64,
    pub(super) model: GaussianMixture,
    pub(super) tracker: Tracker,
}

/// The thread that grows the map from the frames answered and refits the model every `every_ns`
/// of stream time when the map has changed ([`map_change_covered`]), as the batch run's loop
/// does.
pub(super) struct Refitter {
    /// Per frame, the pose it was tracked from and the pose the map grows by, to the thread
    /// in batches of [`BATCH_FRAMES`] that it hands back ([`batch_channel`]: no allocation).
    poses: Option<BatchSender<[HeadPose; 2]>>,
    /// In a mutex only so that the tracker is `Sync` (for Python's objects); the frame path is
    /// its one user.
    learned: Mutex<Receiver<Result<Update>>>,
    /// How many updates the thread has sent, and how many the frame path has taken: the frame
    /// path locks `learned` only when one is waiting.
    ready: Arc<AtomicUsize>,
    taken: usize,
    /// Set when the stream ends: the thread drops what is still queued.
    stopping: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl Refitter {
    /// Starts the thread from the first fit (its map, the values it was fitted to, its model);
    /// the first refit is due at `first_ns`; with `recalibration`, the head–eye model is
    /// calibrated anew as the batch run's refits do.
    pub(super) fn start(
        fitting: Arc<Fitting>,
        (mut map, fitted, mut model): (AttentionMap, Vec<f32>, GaussianMixture),
        every_ns: u64,
        first_ns: u64,
        recalibration: Option<Recalibration>,
    ) -> Result<Refitter> {
        let (poses, incoming) = batch_channel::<[HeadPose; 2]>(BATCH_FRAMES, QUEUED_BATCHES);
        let (send, learned) = std::sync::mpsc::channel();
        // at most twice the frames the calibration takes (Subsample)
        let cap = crate::tracker::CALIBRATION_FRAMES;
        let mut frames = Subsample::default();
        let mut calibration = recalibration.map(|r| {
            for p in &r.window {
                frames.push(p, cap);
            }
            (r.first_ns, r.next_ns)
        });
        let mut next_ns = first_ns;
        let mut baseline = fitting.baseline(&model, fitted)?;
        let ready = Arc::new(AtomicUsize::new(0));
        let sent = ready.clone();
        let send = move |update: Result<Update>| {
            let gone = send.send(update).is_err();
            sent.fetch_add(1, Ordering::Release);
            gone
        };
        let stopping = Arc::new(AtomicBool::new(false));
        let stop = stopping.clone();
        let work = move || {
            let mut map_poses = Vec::with_capacity(BATCH_FRAMES);
            while let Some(batch) = incoming.recv() {
                if stop.load(Ordering::Relaxed) {
                    return;
                }
                // the frames so far, and the head–eye model calibrated anew on those before the
                // first frame past each doubling of their span (as the batch run's refits)
                for [tracked, _] in batch.iter() {
                    if let Some((first, next)) = &mut calibration
                        && tracked.timestamp_ns >= *next
                    {
                        *next = tracked.timestamp_ns.saturating_add(tracked.timestamp_ns - *first);
                        let head_eye = HeadEyeModel::calibrate(&frames.kept, &fitting.targets);
                        if send(Ok(Update::HeadEye(head_eye))) {
                            return;
                        }
                    }
                    frames.push(tracked, cap);
                }
                map_poses.clear();
                map_poses.extend(batch.iter().map(|[_, m]| *m));
                drop(batch); // back to the frame path
                let mut step = || -> Result<Option<Learned>> {
                    map.update_many(&map_poses)?;
                    let Some(last) = map_poses.last().map(|p| p.timestamp_ns) else { return Ok(None) };
                    if last < next_ns {
                        return Ok(None);
                    }
                    next_ns = last.saturating_add(every_ns);
                    let values = map.values_leaf_order();
                    let Some(refitted) = fitting.refit(&model, &baseline, &values)? else { return Ok(None) };
                    let tracker = fitting.tracker(Some(&refitted))?;
                    baseline = fitting.baseline(&refitted, values)?;
                    model = refitted.clone();
                    Ok(Some(Learned { timestamp_ns: last, model: refitted, tracker }))
                };
                let gone = match step() {
                    Ok(None) => continue,
                    Ok(Some(learned)) => send(Ok(Update::Model(Box::new(learned)))),
                    Err(e) => send(Err(e)),
                };
                if gone {
                    return;
                }
            }
        };
        let thread = std::thread::Builder::new()
            .name("attn-refit".into())
            .spawn(work)
            .map_err(|_| Error::Thread { what: "the refits" })?;
        Ok(Refitter {
            poses: Some(poses),
            learned: Mutex::new(learned),
            ready,
            taken: 0,
            stopping,
            thread: Some(thread),
        })
    }

    /// A frame's pose (the one it was tracked from) and map pose, sent to the thread with the
    /// batch they complete (waiting while [`QUEUED_BATCHES`] wait).
    pub(super) fn push(&mut self, tracked: HeadPose, map_pose: HeadPose) {
        // a thread that has stopped has said why through `learned`
        if let Some(poses) = &mut self.poses {
            let _ = poses.push([tracked, map_pose]);
        }
    }

    /// The next update, if one is ready (or the error that stopped the thread): an atomic load
    /// on a frame with none.
    pub(super) fn take(&mut self) -> Option<Result<Update>> {
        if self.ready.load(Ordering::Acquire) == self.taken {
            return None;
        }
        let update = self.learned.lock().unwrap_or_else(std::sync::PoisonError::into_inner).try_recv().ok();
        self.taken += usize::from(update.is_some());
        update
    }

    /// Stops the thread (the frames still in its queue are dropped: the stream has ended).
    pub(super) fn stop(&mut self) {
        self.stopping.store(true, Ordering::Relaxed);
        self.poses = None;
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

impl Drop for Refitter {
    fn drop(&mut self) {
        self.stop();
    }
}

impl std::fmt::Debug for Refitter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Refitter")
            .field("pending", &self.poses.as_ref().map(BatchSender::pending))
            .finish_non_exhaustive()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Iso3;

    #[test]
    fn the_subsample_stays_small_and_evenly_spaced() {
        let mut s = Subsample::default();
        for k in 0..10_000u64 {
            // every tenth frame without a pose: not kept, not counted
            let pose = if k % 10 == 9 { HeadPose::no_pose(k) } else { HeadPose::new(k, Iso3::identity()) };
            s.push(&pose, 100);
            assert!(s.kept.len() < 200, "{} kept at frame {k}", s.kept.len());
        }
        // 9,000 valid poses, halved at 200 kept: strides 1, 2, 4, …, 64 (128 × 64 > 9,000 / 2)
        assert_eq!(s.stride, 64);
        let valid: Vec<u64> = (0..10_000u64).filter(|k| k % 10 != 9).collect();
        let expected: Vec<u64> = valid.iter().step_by(64).copied().collect();
        let kept: Vec<u64> = s.kept.iter().map(|p| p.timestamp_ns).collect();
        assert_eq!(kept, expected);
    }
}
