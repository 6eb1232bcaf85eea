//! Tracking while it happens: head poses pushed one at a time, each frame answered as soon as
//! its answer is known, with the answers of [`run_protocol`](super::run_protocol) for named
//! targets (`attn track --targets`), a fitted model (`attn run --model --refit-every 0`), or a
//! model learned from the stream ([`LiveTracker::learning`]: `attn run --refit-every 0`, and
//! refits in the background).
//!
//! Two things make a frame's answer wait:
//! - **the eyes lead the head** ([`settle_poses`]): a frame is tracked from the head pose up to
//!   [`LiveTracker::lag_ns`] after it (the eye lead, or the end of a head turn within
//!   `settle_max_s` plus the 0.1 s over which the turn's speed is measured), so it is answered
//!   once a pose that much later has arrived;
//! - **the head–eye calibration**: with [`TrackerParams::calibrate_head_eye`](crate::TrackerParams),
//!   the eyes' model is fitted once to the training window (as `attn track` does, and `attn run
//!   --refit-every 0`), so the window's frames are answered together when it closes; so is a
//!   model to learn, fitted to the window's map.
//!
//! Past both, each pose pushed answers the frames it completes, at once: the tracker's update
//! is allocation-free, the lag buffer holds a fraction of a second of poses. With a model
//! learned and refitted ([`LiveTracker::learning`]), every 32 frames' poses go to the refits'
//! thread in a batch it has handed back ([`batch_channel`](super::batch_channel), no
//! allocation); at most 32 batches (1,024 frames) wait for it, so that poses pushed faster
//! than it grows the map wait for it rather than queue without bound. Taking a refitted
//! model, between two frames, records the refit (`tests/no_alloc_learning.rs`).

use std::collections::VecDeque;
use std::sync::Arc;

use crate::attention::{FrameStatus, PointCloud};
use crate::error::{Error, Result};
use crate::fov::{FieldOfView, HeadPose, SPEED_WINDOW_NS, settle_poses, settle_poses_into};
use crate::gmm::GaussianMixture;
use crate::targets::{NamedTarget, label_points};
use crate::tracker::{HeadEyeModel, Tracker};

use super::learn::{FirstFit, Fitting, Learned, Recalibration, Refitter, Update};
use super::{ProtocolParams, Refit, RefitRecord};

/// One answered frame, borrowed from the [`LiveTracker`] until the next call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiveFrame<'a> {
    /// The frame's own time, ns.
    pub timestamp_ns: u64,
    /// `ok`, `no_pose` or `empty_view`.
    pub status: FrameStatus,
    /// The tracked name on an `ok` frame (index into [`LiveTracker::names`]; `none` is the
    /// last), `None` on a frame without evidence (`no_pose`, `empty_view`).
    pub target: Option<usize>,
    /// The posterior of the tracked name (0 without evidence).
    pub confidence: f64,
    /// The output names at this frame ([`LiveTracker::names`]: a learned model's refit may
    /// add one between two frames).
    pub names: &'a [String],
    /// The posterior per name, in the order of `names`.
    pub posterior: &'a [f64],
    /// Whether each name but `none` had points in the field of view (what the STAM ledger's
    /// first view records), in the order of [`LiveTracker::names`].
    pub in_view: &'a [bool],
    /// The pose the frame was tracked from: the head pose settled by the eye lead and the
    /// head-turn rule.
    pub pose: HeadPose,
    /// The pose the batch run's attention map grows by for this frame: `pose`, turned onto the
    /// eyes' line of sight once the head–eye model is calibrated and the map follows the eyes
    /// ([`MapSight::Eyes`](super::MapSight::Eyes)).
    pub map_pose: HeadPose,
}

/// Head poses in, settled poses out, a fixed lag later ([`settle_poses`] over a window of the
/// stream that holds every pose a frame's answer depends on).
#[derive(Debug)]
struct Settler {
    lead_s: f64,
    speed_deg_s: f64,
    max_s: f64,
    /// How far past a frame the window must reach before the frame is settled, ns.
    horizon_ns: u64,
    /// The poses kept: the newest, and enough before the next frame to settle.
    window: VecDeque<HeadPose>,
    /// The index in `window` of the next frame to settle.
    next: usize,
    /// Scratch of [`settle_poses_into`], kept so that a frame allocates nothing.
    settled: Vec<HeadPose>,
    speed: Vec<f64>,
}

impl Settler {
    fn new(params: &ProtocolParams) -> Result<Settler> {
        // checks the parameters as the batch run does
        settle_poses(&[], params.eye_lead_s, params.settle_speed_deg_s, params.settle_max_s)?;
        let lead_ns = (params.eye_lead_s * 1e9).round() as u64;
        let horizon_ns = if params.settle_speed_deg_s > 0.0 {
            lead_ns.max((params.settle_max_s * 1e9) as u64 + SPEED_WINDOW_NS)
        } else {
            lead_ns
        };
        Ok(Settler {
            lead_s: params.eye_lead_s,
            speed_deg_s: params.settle_speed_deg_s,
            max_s: params.settle_max_s,
            horizon_ns,
            window: VecDeque::new(),
            next: 0,
            settled: Vec::new(),
            speed: Vec::new(),
        })
    }

    fn passes_through(&self) -> bool {
        self.lead_s == 0.0 && self.speed_deg_s == 0.0
    }

    /// Adds a pose (in time order) and appends to `out` the frames it completes.
    fn push(&mut self, pose: HeadPose, out: &mut Vec<HeadPose>) -> Result<()> {
        if self.passes_through() {
            out.push(pose);
            return Ok(());
        }
        self.window.push_back(pose);
        let newest = pose.timestamp_ns;
        let ready =
            self.window.iter().skip(self.next).take_while(|p| newest > p.timestamp_ns + self.horizon_ns).count();
        self.settle(ready, out)
    }

    /// Settles every frame left (the end of the stream: as at the end of a batch log).
    fn finish(&mut self, out: &mut Vec<HeadPose>) -> Result<()> {
        let left = self.window.len() - self.next;
        self.settle(left, out)
    }

    fn settle(&mut self, count: usize, out: &mut Vec<HeadPose>) -> Result<()> {
        if count == 0 {
            return Ok(());
        }
        let (settled, speed) = (&mut self.settled, &mut self.speed);
        settle_poses_into(self.window.make_contiguous(), self.lead_s, self.speed_deg_s, self.max_s, settled, speed)?;
        out.extend_from_slice(&settled[self.next..self.next + count]);
        self.next += count;
        // keep, before the next frame to settle, the poses within the speed window and one more
        // (settle_poses measures a frame's speed back to there, and always over a neighbour)
        if let Some(t) = self.window.get(self.next).map(|p| p.timestamp_ns) {
            let within = self.window.iter().position(|p| t - p.timestamp_ns <= SPEED_WINDOW_NS).unwrap_or(self.next);
            let drop = within.saturating_sub(1);
            self.window.drain(..drop);
            self.next -= drop;
        } else {
            let drop = self.window.len().saturating_sub(1);
            self.window.drain(..drop);
            self.next -= drop;
        }
        Ok(())
    }
}

/// Tracks named targets frame by frame as poses arrive (see the [module](self)).
#[derive(Debug)]
pub struct LiveTracker {
    settler: Settler,
    /// The tracker; `None` only while a model is still to be learned (the training window).
    tracker: Option<Tracker>,
    /// The model tracked: given, or learned and refitted as the stream goes.
    model: Option<GaussianMixture>,
    /// With a model to learn: what the fit needs, and how often to refit (ns of stream time).
    learn: Option<(Arc<Fitting>, Option<u64>)>,
    /// The refits' thread, once the first fit is made (with refits).
    refitter: Option<Refitter>,
    /// The refits taken, in order.
    refits: Vec<RefitRecord>,
    targets: Vec<NamedTarget>,
    /// The targets' names, then `none`.
    names: Vec<String>,
    /// The name index of each tracker state.
    state_name: Vec<usize>,
    /// The name index of each of the tracker's regions (`none`'s index for a region of no name).
    region_name: Vec<usize>,
    row: Vec<f64>,
    /// The frame's names in view (all but `none`).
    in_view: Vec<bool>,
    /// Settled poses not yet tracked (the training window, while the calibration waits).
    backlog: Vec<HeadPose>,
    settled: Vec<HeadPose>,
    calibrate: bool,
    /// Whether frames wait for the training window to close (to calibrate, or to learn).
    window_open: bool,
    /// The line of sight the map follows ([`LiveFrame::map_pose`]).
    map_sight: super::MapSight,
    train_ns: u64,
    /// The first frame's time, once a frame has arrived.
    first_ns: Option<u64>,
    last_ns: Option<u64>,
}

impl LiveTracker {
    /// A tracker of `targets` in `cloud` with a run's `params` (its tracker, eye lead, head-turn
    /// rule, training window and map sight; the GMM and the other map parameters are not used).
    ///
    /// # Errors
    /// The tracker's and the head-turn rule's parameter errors; no targets, or more than 64.
    pub fn named(
        cloud: Arc<PointCloud>,
        fov: FieldOfView,
        targets: &[NamedTarget],
        params: &ProtocolParams,
    ) -> Result<LiveTracker> {
        let tracker = Tracker::named(cloud, fov, targets, params.tracker)?;
        Self::with_tracker(Some(tracker), None, None, targets, params)
    }

    /// A tracker that learns its model as `attn run` does: the GMM fitted to the training
    /// window's map when the window closes (the window's frames are answered then), then, with
    /// [`Refit::Every`], refitted on a thread of its own from the map of the frames answered;
    /// a refitted model is taken between two frames, the HMM carried over where the states are
    /// the same. `targets` (may be empty) name the components and seed them, as in the batch
    /// run.
    ///
    /// With refits the thread also calibrates the head–eye model anew, as the batch run does,
    /// each time the frames' span has doubled (on an even subsample of the frames so far of at
    /// most twice the frames the calibration uses, so that memory stays flat).
    ///
    /// The answers agree with [`run_protocol`](super::run_protocol)'s with [`Refit::Once`].
    /// With refits they may differ on a few frames: the batch run refits (and recalibrates) at
    /// the frame the interval ends on, the live tracker a few frames later, when the thread's
    /// work is ready.
    ///
    /// # Errors
    /// As [`LiveTracker::named`] (no targets is allowed), and a refit interval that is not
    /// positive.
    pub fn learning(
        cloud: Arc<PointCloud>,
        fov: FieldOfView,
        targets: &[NamedTarget],
        params: &ProtocolParams,
    ) -> Result<LiveTracker> {
        crate::targets::validate_targets(targets)?;
        let every_ns = match params.refit {
            Refit::Once => None,
            Refit::Every { seconds } => {
                crate::error::check_positive("refit.seconds", seconds)?;
                Some(((seconds * 1e9) as u64).max(1))
            }
        };
        let fitting = Arc::new(Fitting::new(cloud, fov, targets, params));
        Self::with_tracker(None, None, Some((fitting, every_ns)), targets, params)
    }

    /// A tracker of the components of `model` (a fitted GMM, as `attn run --model` with
    /// `--refit-every 0`), with `targets` (may be empty) for the sight evidence's regions, the
    /// head–eye calibration and the output names, as the batch run uses them.
    ///
    /// # Errors
    /// As [`LiveTracker::named`], and a model that does not validate.
    pub fn with_model(
        cloud: Arc<PointCloud>,
        fov: FieldOfView,
        model: &GaussianMixture,
        targets: &[NamedTarget],
        params: &ProtocolParams,
    ) -> Result<LiveTracker> {
        model.validate()?;
        let labels = (!targets.is_empty()).then(|| label_points(&cloud, targets));
        let mut tracker = Tracker::new(cloud, fov, model, params.tracker)?;
        if let Some(labels) = &labels {
            tracker.set_regions_labelled(targets, Some(labels))?;
        }
        Self::with_tracker(Some(tracker), Some(model.clone()), None, targets, params)
    }

    /// The output names as the batch run's: the targets', then the model's other component
    /// names, then `none`.
    fn with_tracker(
        tracker: Option<Tracker>,
        model: Option<GaussianMixture>,
        learn: Option<(Arc<Fitting>, Option<u64>)>,
        targets: &[NamedTarget],
        params: &ProtocolParams,
    ) -> Result<LiveTracker> {
        crate::error::check_positive("train_seconds", params.train_seconds)?;
        let calibrate = params.calibrates(targets);
        let mut live = LiveTracker {
            settler: Settler::new(params)?,
            window_open: calibrate || learn.is_some(),
            tracker,
            model,
            learn,
            refitter: None,
            refits: Vec::new(),
            targets: targets.to_vec(),
            names: targets.iter().map(|t| t.name.clone()).collect(),
            row: Vec::new(),
            in_view: Vec::new(),
            state_name: Vec::new(),
            region_name: Vec::new(),
            backlog: Vec::new(),
            settled: Vec::new(),
            calibrate,
            map_sight: params.map_sight_for(targets),
            train_ns: (params.train_seconds * 1e9) as u64,
            first_ns: None,
            last_ns: None,
        };
        live.names.push("none".to_owned());
        live.rename();
        Ok(live)
    }

    /// Adds the tracker's new state names before `none` (a name once given stays, as in the
    /// batch run's outputs) and maps its states and regions to the names.
    fn rename(&mut self) {
        let none = self.names.pop().unwrap_or_else(|| "none".to_owned());
        if let Some(tracker) = &self.tracker {
            for name in tracker.state_names() {
                if *name != none && !self.names.contains(name) {
                    self.names.push(name.clone());
                }
            }
        }
        self.names.push(none);
        let names = &self.names;
        let index = |name: &str| names.iter().position(|n| n == name).unwrap_or(names.len() - 1);
        self.state_name.clear();
        self.region_name.clear();
        if let Some(tracker) = &self.tracker {
            self.state_name.extend(tracker.state_names().iter().map(|s| index(s)));
            self.region_name.extend(tracker.region_names().iter().map(|s| index(s)));
        }
        self.row.resize(self.names.len(), 0.0);
        self.in_view.resize(self.names.len() - 1, false);
    }

    /// The model tracked: the one given, or the one learned so far (`None` before the training
    /// window closes, and when tracking named targets).
    pub fn model(&self) -> Option<&GaussianMixture> {
        self.model.as_ref()
    }

    /// Whether the model is learned from the stream ([`LiveTracker::learning`]).
    pub fn learns(&self) -> bool {
        self.learn.is_some()
    }

    /// The refits taken so far: when (the last frame the refit's map saw) and how many
    /// components.
    pub fn refits(&self) -> &[RefitRecord] {
        &self.refits
    }

    /// The output names: the targets in their file's order, a model's other component names,
    /// then `none`. A learned model's names come when the training window closes, and a refit
    /// may add one (names are only ever added, before `none`).
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// How long after a frame a pose must have arrived for the frame to be answered (the eye
    /// lead and the head-turn rule), ns.
    pub fn lag_ns(&self) -> u64 {
        if self.settler.passes_through() { 0 } else { self.settler.horizon_ns }
    }

    /// Whether the head–eye model is calibrated on the training window (sight evidence with
    /// the calibration, and targets to calibrate on): the window's frames are then answered
    /// together when it closes.
    pub fn calibrates(&self) -> bool {
        self.calibrate
    }

    /// The head–eye model in use: `None` while the training window is still open (and always
    /// without the calibration).
    pub fn head_eye(&self) -> Option<&HeadEyeModel> {
        self.tracker.as_ref().filter(|_| self.calibrate && !self.window_open).map(Tracker::head_eye)
    }

    /// The line of sight the attention map follows ([`LiveFrame::map_pose`]).
    pub fn map_sight(&self) -> super::MapSight {
        self.map_sight
    }

    /// Adds the next pose and calls `answer` for each frame it completes, in time order.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a pose older than the one before (nothing is changed:
    /// skip it and go on); the tracker's errors.
    pub fn push(&mut self, pose: HeadPose, answer: &mut dyn FnMut(&LiveFrame<'_>)) -> Result<()> {
        if let Some(last) = self.last_ns
            && pose.timestamp_ns < last
        {
            return Err(Error::InvalidParameter {
                name: "timestamp_ns",
                value: pose.timestamp_ns as f64,
                expected: "no earlier than the frame before",
            });
        }
        self.last_ns = Some(pose.timestamp_ns);
        self.first_ns.get_or_insert(pose.timestamp_ns);
        let mut settled = std::mem::take(&mut self.settled);
        settled.clear();
        let done = self.settler.push(pose, &mut settled).and_then(|()| self.track(&settled, false, answer));
        self.settled = settled;
        done
    }

    /// The end of the stream: answers every frame still waiting (the lag's, the training
    /// window's when the stream ended inside it).
    ///
    /// # Errors
    /// The tracker's errors.
    pub fn finish(&mut self, answer: &mut dyn FnMut(&LiveFrame<'_>)) -> Result<()> {
        let mut settled = std::mem::take(&mut self.settled);
        settled.clear();
        let done = self.settler.finish(&mut settled).and_then(|()| self.track(&settled, true, answer));
        self.settled = settled;
        done
    }

    fn track(&mut self, settled: &[HeadPose], end: bool, answer: &mut dyn FnMut(&LiveFrame<'_>)) -> Result<()> {
        for pose in settled {
            if !self.window_open {
                self.answer(pose, answer)?;
                continue;
            }
            let train_end = self.first_ns.unwrap_or(pose.timestamp_ns).saturating_add(self.train_ns);
            if pose.timestamp_ns < train_end {
                self.backlog.push(*pose);
            } else {
                self.close_training(answer)?;
                self.answer(pose, answer)?;
            }
        }
        if end && self.window_open {
            self.close_training(answer)?;
        }
        if end && let Some(refitter) = &mut self.refitter {
            refitter.stop();
        }
        Ok(())
    }

    /// Fits the head–eye model to the training window's frames, learns the model on them (as
    /// the batch run: its map along the line of sight the calibration gives), and answers them.
    fn close_training(&mut self, answer: &mut dyn FnMut(&LiveFrame<'_>)) -> Result<()> {
        let window = std::mem::take(&mut self.backlog);
        let head_eye =
            if self.calibrate { HeadEyeModel::calibrate(&window, &self.targets) } else { Default::default() };
        // the refits' thread, started here, is handed the frames after the window only: it is
        // kept aside until the window's frames are answered
        let mut refitter = None;
        if let Some((fitting, every_ns)) = &self.learn {
            let eyes: Vec<HeadPose>;
            let sight = match self.map_sight {
                super::MapSight::Eyes => {
                    eyes = window.iter().map(|p| head_eye.eyes_pose(p)).collect();
                    &eyes
                }
                super::MapSight::Head => &window,
            };
            let FirstFit { map, values, model, tracker } = fitting.first_fit(sight)?;
            if let Some(every_ns) = *every_ns {
                let first_ns = self.first_ns.unwrap_or(0);
                let train_end = first_ns.saturating_add(self.train_ns);
                // with refits the head–eye model is calibrated anew each time the frames' span
                // has doubled, as in the batch run
                let recalibration = self.calibrate.then(|| Recalibration {
                    window: window.clone(),
                    first_ns,
                    next_ns: train_end.saturating_add(train_end - first_ns),
                });
                let first = (map, values, model.clone());
                let due_ns = train_end.saturating_add(every_ns);
                refitter = Some(Refitter::start(fitting.clone(), first, every_ns, due_ns, recalibration)?);
            }
            self.tracker = Some(tracker);
            self.model = Some(model);
            self.rename();
        }
        if self.calibrate
            && let Some(tracker) = &mut self.tracker
        {
            tracker.set_head_eye(head_eye);
        }
        self.window_open = false;
        for pose in &window {
            self.answer(pose, answer)?;
        }
        // the refits' map continues the training map with the frames after the window
        self.refitter = refitter;
        Ok(())
    }

    /// Takes what the refits' thread has ready, between two frames: a refitted model (the HMM
    /// carried over), a head–eye model calibrated anew.
    fn take_refits(&mut self) -> Result<()> {
        while let Some(update) = self.refitter.as_mut().and_then(Refitter::take) {
            match update? {
                Update::HeadEye(head_eye) => {
                    if let Some(tracker) = &mut self.tracker {
                        tracker.set_head_eye(head_eye);
                    }
                }
                Update::Model(learned) => {
                    let Learned { timestamp_ns, model, mut tracker } = *learned;
                    if let Some(previous) = &self.tracker {
                        tracker.carry_over(previous);
                        tracker.set_head_eye(*previous.head_eye());
                    }
                    self.refits.push(RefitRecord { timestamp_ns, k: model.k() });
                    self.tracker = Some(tracker);
                    self.model = Some(model);
                    self.rename();
                }
            }
        }
        Ok(())
    }

    fn answer(&mut self, pose: &HeadPose, answer: &mut dyn FnMut(&LiveFrame<'_>)) -> Result<()> {
        self.take_refits()?;
        let Some(tracker) = &mut self.tracker else {
            return Err(Error::InvalidParameter {
                name: "model",
                value: f64::NAN,
                expected: "learned before a frame is answered",
            });
        };
        let mut frame = tracker.update(pose)?;
        self.row.fill(0.0);
        // the posterior by name, states of one name summed in state order (as the batch run's
        // shaping does, so that the numbers agree to the bit)
        for (p, &k) in tracker.posterior().iter().zip(&self.state_name) {
            self.row[k] += p;
        }
        // the names in view, as the batch run's shaping records them for the ledger
        self.in_view.fill(false);
        for (&seen, &k) in tracker.in_view().iter().zip(&self.region_name) {
            if seen && k < self.in_view.len() {
                self.in_view[k] = true;
            }
        }
        // as the batch run: on an `ok` frame the name with the largest posterior (`none` when
        // every posterior is 0), its posterior the confidence
        let map_pose = match self.map_sight {
            super::MapSight::Eyes => tracker.head_eye().eyes_pose(pose),
            super::MapSight::Head => *pose,
        };
        let target = match super::shaping::tracked(&self.row, frame.status) {
            Some((k, p)) => {
                frame.confidence = p;
                Some(k)
            }
            None => (frame.status == FrameStatus::Ok).then_some(self.names.len() - 1),
        };
        answer(&LiveFrame {
            timestamp_ns: frame.timestamp_ns,
            status: frame.status,
            target,
            confidence: frame.confidence,
            names: &self.names,
            posterior: &self.row,
            in_view: &self.in_view,
            pose: *pose,
            map_pose,
        });
        if let Some(refitter) = &mut self.refitter {
            refitter.push(*pose, map_pose);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Iso3, UnitQuat, Vec3};

    /// A head turning between two directions with pauses, at an irregular 20–40 Hz, with
    /// dropouts (no pose) and a gap of 0.7 s.
    fn turning_head() -> Vec<HeadPose> {
        let mut t = 0u64;
        let mut out = Vec::new();
        for k in 0..600u64 {
            t += 25_000_000 + (k * 7919 % 25) * 1_000_000 + if k == 300 { 700_000_000 } else { 0 };
            let phase = (k % 60) as f32;
            // a turn of 6° a frame (150–240°/s) between rests, and a jitter of up to 2° that
            // makes every pose distinct
            let ramp = if phase < 20.0 {
                0.0
            } else if phase < 30.0 {
                (phase - 20.0) * 6.0
            } else {
                60.0
            };
            let yaw = ramp + (k * 37 % 11) as f32 * 0.2;
            let pose = if k % 37 == 5 {
                HeadPose::no_pose(t)
            } else {
                let r = UnitQuat::from_axis_angle(&Vec3::y_axis(), yaw.to_radians());
                HeadPose::new(t, Iso3::from_parts(Vec3::new(0.0, 0.0, 0.0).into(), r))
            };
            out.push(pose);
        }
        out
    }

    #[test]
    fn settling_as_poses_arrive_gives_the_batch_settling() {
        let poses = turning_head();
        for (lead, speed) in [(0.1, 60.0), (0.0, 60.0), (0.25, 0.0), (0.8, 30.0), (0.0, 0.0)] {
            let params = ProtocolParams { eye_lead_s: lead, settle_speed_deg_s: speed, ..ProtocolParams::paper() };
            let batch = settle_poses(&poses, lead, speed, params.settle_max_s).unwrap();
            let mut settler = Settler::new(&params).unwrap();
            let mut live = Vec::new();
            for (i, p) in poses.iter().enumerate() {
                let before = live.len();
                settler.push(*p, &mut live).unwrap();
                // every frame answered is one whose horizon has passed
                for q in &live[before..] {
                    assert!(q.timestamp_ns + settler.horizon_ns < p.timestamp_ns || settler.passes_through());
                }
                // the window stays short: the horizon and the speed window, not the stream
                assert!(settler.window.len() <= 60, "frame {i}: {} poses kept", settler.window.len());
            }
            settler.finish(&mut live).unwrap();
            assert_eq!(live.len(), batch.len());
            for (a, b) in live.iter().zip(&batch) {
                assert_eq!(a.timestamp_ns, b.timestamp_ns);
                assert_eq!(a.world_from_head, b.world_from_head, "lead {lead}, speed {speed} at {} ns", a.timestamp_ns);
            }
        }
    }
}
