//! The protocol's per-frame outputs by name: the trackers' states (components, regions) summed
//! into the output names, the target and its confidence, and the STAM ledger over them.

use crate::attention::FrameStatus;
use crate::fov::HeadPose;
use crate::gmm::GaussianMixture;
use crate::targets::NamedTarget;
use crate::tracker::{AttentionLedger, LedgerSummary, TrackFrame, Tracker};

/// The tracked name of a frame from its posterior by name (`row`): the name with the largest
/// posterior (states of one name summed) and that posterior, the confidence, so that
/// track.csv agrees with itself; `None` on a frame without evidence (not `ok`) or whose every
/// posterior is 0. The batch run's shaping and the live tracker both decide by it.
pub(super) fn tracked(row: &[f64], status: FrameStatus) -> Option<(usize, f64)> {
    let best = row.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).map(|(k, &p)| (k, p));
    best.filter(|&(_, p)| p > 0.0 && status == FrameStatus::Ok)
}

/// Collects the frames of a run as the output names see them.
pub(super) struct Shaper {
    /// Named targets first (in the file's order), then discovered components; `none` is kept
    /// apart, last.
    names: Vec<String>,
    /// Per frame, the posterior by name so far, `none` last (rows grow as names are added).
    rows: Vec<Vec<f64>>,
    /// Per frame, the tracked name, or `None` for `none` and for frames without evidence.
    chosen: Vec<Option<usize>>,
    /// Per frame, which names were in view.
    in_view: Vec<Vec<bool>>,
    frames: Vec<TrackFrame>,
}

/// What [`Shaper::finish`] gives.
pub(super) struct Shaped {
    /// The output names, `none` last.
    pub names: Vec<String>,
    /// The frames, their confidence the posterior of the tracked name.
    pub frames: Vec<TrackFrame>,
    /// Per frame, the index into `names` of the tracked target (`none` when nothing won).
    pub target_names: Vec<usize>,
    /// `frames × names`, row-major.
    pub posteriors: Vec<f64>,
    /// The STAM bookkeeping over the names.
    pub ledger: LedgerSummary,
}

impl Shaper {
    pub(super) fn new(targets: &[NamedTarget], frames: usize) -> Self {
        Shaper {
            names: targets.iter().map(|t| t.name.clone()).collect(),
            rows: Vec::with_capacity(frames),
            chosen: Vec::with_capacity(frames),
            in_view: Vec::with_capacity(frames),
            frames: Vec::with_capacity(frames),
        }
    }

    /// Adds the names of a model's components that are new (not `none`).
    pub(super) fn register(&mut self, model: Option<&GaussianMixture>) {
        for c in model.iter().flat_map(|m| &m.components) {
            if c.name != "none" && !self.names.contains(&c.name) {
                self.names.push(c.name.clone());
            }
        }
    }

    /// Records the frame the tracker has just tracked.
    pub(super) fn record(&mut self, tracker: &Tracker, mut frame: TrackFrame) {
        let names = &self.names;
        let mut row = vec![0.0; names.len() + 1];
        let index = |name: &str| names.iter().position(|n| n == name).unwrap_or(names.len());
        for (p, name) in tracker.posterior().iter().zip(tracker.state_names()) {
            row[index(name)] += p;
        }
        let mut seen = vec![false; names.len()];
        for (flag, name) in tracker.in_view().iter().zip(tracker.region_names()) {
            let k = index(name);
            if *flag && k < names.len() {
                seen[k] = true;
            }
        }
        match tracked(&row, frame.status) {
            Some((k, p)) => {
                frame.confidence = p;
                self.chosen.push((k < names.len()).then_some(k));
            }
            None => self.chosen.push(None),
        }
        self.rows.push(row);
        self.in_view.push(seen);
        self.frames.push(frame);
    }

    /// The outputs, with the ledger over `poses`' frame period.
    pub(super) fn finish(self, poses: &[HeadPose]) -> Shaped {
        let Shaper { mut names, rows, chosen, in_view, frames } = self;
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
        for ((frame, target), seen) in frames.iter().zip(&chosen).zip(&in_view) {
            ledger.record(&TrackFrame { target: *target, ..*frame }, seen);
        }
        let target_names = chosen.iter().map(|c| c.unwrap_or(names.len())).collect();
        names.push("none".to_owned());
        Shaped { names, frames, target_names, posteriors, ledger: ledger.summary() }
    }
}
