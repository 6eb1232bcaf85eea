//! STAM-style bookkeeping per target: discovery state, time to first view, dwell, visits and the
//! transitions between targets (Johnson & Parker).

use crate::attention::FrameStatus;
use crate::tracker::algorithm::TrackFrame;

/// Where a target stands (STAM's discovery states).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TargetState {
    /// Never in view so far.
    Undiscovered,
    /// In view in the latest frame.
    InView,
    /// Seen before, not in view now.
    Discovered,
}

/// What the ledger knows of one target.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TargetSummary {
    /// The target's name.
    pub name: String,
    /// Its state after the last frame.
    pub state: TargetState,
    /// Seconds from the first frame until it was first in view.
    pub first_view_s: Option<f64>,
    /// Seconds from the first frame until it was first the tracked target.
    pub first_attended_s: Option<f64>,
    /// Total time it was the tracked target, seconds.
    pub dwell_s: f64,
    /// Number of separate visits (runs of frames with it as the tracked target).
    pub visits: u32,
    /// `dwell_s` over the whole duration.
    pub share: f64,
}

/// One visit: a run of frames with one target tracked (as eye trackers' AOI visit exports).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Visit {
    /// The target's name.
    pub target: String,
    /// Seconds from the first frame to the visit's first frame.
    pub start_s: f64,
    /// Seconds from the first frame to the end of the visit's last frame (the next frame, at
    /// most 1.5 frame periods later).
    pub end_s: f64,
    /// Time credited to the target in the visit, seconds: `end_s − start_s` less any gap with no
    /// frame inside it. A target's visits add up to its `dwell_s`.
    pub duration_s: f64,
    /// Frames in the visit.
    pub frames: u64,
    /// The mean of the frames' confidence.
    pub mean_confidence: f64,
}

/// The ledger's totals.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LedgerSummary {
    /// One entry per target, in the tracker's order.
    pub targets: Vec<TargetSummary>,
    /// Time with attention on none of the targets (the `none` state), seconds.
    pub none_s: f64,
    /// Time without evidence (no pose, nothing in view, gaps between frames), seconds.
    pub unknown_s: f64,
    /// Time without a pose: frames without one, and gaps longer than the frame period plus a
    /// tolerance (half a period) with no frame at all, seconds.
    pub no_pose_s: f64,
    /// How many such gaps.
    pub gaps: u64,
    /// From the first frame to the end of the last, seconds.
    pub duration_s: f64,
    /// `transitions[a][b]`: how often the tracked target changed from `a` to `b`; indices are
    /// the targets, then `none` (frames without evidence are skipped over).
    pub transitions: Vec<Vec<u32>>,
    /// Row and column names of `transitions`.
    pub transition_names: Vec<String>,
    /// Frames recorded.
    pub frames: u64,
    /// Frames with a pose.
    pub frames_with_pose: u64,
    /// Frames without a pose.
    pub frames_no_pose: u64,
    /// Frames with a pose but nothing in view.
    pub frames_empty_view: u64,
    /// Every visit to a target, in time order.
    #[serde(default)]
    pub visits: Vec<Visit>,
}

/// Accumulates, frame by frame, what a person attended to.
///
/// # Example
/// ```
/// use attn_core::FrameStatus;
/// use attn_core::tracker::{AttentionLedger, TrackFrame};
/// let frame = |t: u64, target| TrackFrame { timestamp_ns: t * 100_000_000, status: FrameStatus::Ok, target, confidence: 1.0, points_in_view: 1, attention_mass: 1.0 };
/// let mut ledger = AttentionLedger::new(vec!["screen".into(), "sheet".into()]);
/// for (t, target) in [(0, Some(0)), (1, Some(0)), (2, Some(1)), (3, Some(0))] {
///     ledger.record(&frame(t, target), &[target == Some(0), target == Some(1)]);
/// }
/// let s = ledger.summary();
/// assert_eq!(s.targets[0].visits, 2);
/// assert!((s.targets[0].dwell_s - 0.3).abs() < 1e-9); // 0–0.2 s, and the last frame's 0.1 s
/// assert_eq!(s.transitions[0][1], 1);
/// # Ok::<(), attn_core::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct AttentionLedger {
    names: Vec<String>,
    first_ns: Option<u64>,
    last: Option<(u64, Slot)>,
    last_status: Option<FrameStatus>,
    last_known: Option<usize>,
    /// dwell per slot: targets, none, unknown
    dwell_ns: Vec<u64>,
    visits: Vec<u32>,
    first_view_ns: Vec<Option<u64>>,
    first_attended_ns: Vec<Option<u64>>,
    in_view_now: Vec<bool>,
    transitions: Vec<u32>,
    frames: u64,
    no_pose: u64,
    empty_view: u64,
    /// The frame period: given ([`AttentionLedger::with_period`]) or the median of the first
    /// intervals seen.
    period_ns: Option<u64>,
    early: [u64; EARLY_INTERVALS],
    early_n: usize,
    /// Time without a pose: the intervals of no-pose frames, and gaps.
    no_pose_ns: u64,
    /// The part of intervals longer than the frame period plus a tolerance: no frame at all.
    gap_ns: u64,
    gaps: u64,
    /// The visits so far; the last may be open.
    visit_log: Vec<OpenVisit>,
}

/// A visit as the ledger keeps it (times in ns from the epoch).
#[derive(Debug, Clone, Copy)]
struct OpenVisit {
    target: usize,
    start_ns: u64,
    end_ns: u64,
    dwell_ns: u64,
    frames: u64,
    confidence_sum: f64,
}

/// Without a given period, the ledger takes the median of this many first intervals.
const EARLY_INTERVALS: usize = 15;

/// A frame's target holds for at most its period times this; the rest of a longer interval is a
/// gap (no pose).
const HOLD_FACTOR: f64 = 1.5;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Slot {
    Target(usize),
    None,
    Unknown,
}

impl AttentionLedger {
    /// A ledger for targets with these names.
    pub fn new(names: Vec<String>) -> Self {
        let n = names.len();
        AttentionLedger {
            names,
            first_ns: None,
            last: None,
            last_status: None,
            last_known: None,
            dwell_ns: vec![0; n + 2],
            visits: vec![0; n],
            first_view_ns: vec![None; n],
            first_attended_ns: vec![None; n],
            in_view_now: vec![false; n],
            transitions: vec![0; (n + 1) * (n + 1)],
            frames: 0,
            no_pose: 0,
            empty_view: 0,
            period_ns: None,
            early: [0; EARLY_INTERVALS],
            early_n: 0,
            no_pose_ns: 0,
            gap_ns: 0,
            gaps: 0,
            visit_log: Vec::new(),
        }
    }

    /// A ledger that knows the frame period: an interval longer than `period_ns` × 1.5 is
    /// credited to the previous frame's target only for that long, the rest counts as time
    /// without a pose. ([`AttentionLedger::new`] takes the median of the first 15 intervals;
    /// until then it credits whole intervals.)
    pub fn with_period(names: Vec<String>, period_ns: u64) -> Self {
        AttentionLedger { period_ns: (period_ns > 0).then_some(period_ns), ..AttentionLedger::new(names) }
    }

    /// Adds a target after those it has (a learned model's component named mid-stream): no
    /// dwell, no visits, never seen so far, as if it had been there from the start; `none`'s
    /// totals and transitions keep theirs.
    pub fn add_name(&mut self, name: String) {
        let n = self.names.len();
        self.names.push(name);
        // the slots: targets, none, unknown; a transition's: targets, none
        self.dwell_ns.insert(n, 0);
        self.visits.push(0);
        self.first_view_ns.push(None);
        self.first_attended_ns.push(None);
        self.in_view_now.push(false);
        let slot = |i: usize| if i < n { i } else { i + 1 };
        let mut transitions = vec![0; (n + 2) * (n + 2)];
        for a in 0..=n {
            for b in 0..=n {
                transitions[slot(a) * (n + 2) + slot(b)] = self.transitions[a * (n + 1) + b];
            }
        }
        self.transitions = transitions;
        self.last_known = self.last_known.map(slot);
    }

    /// The names it keeps, in order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The frame period in use, if known.
    pub fn period_ns(&self) -> Option<u64> {
        self.period_ns
    }

    fn learn_period(&mut self, interval: u64) {
        if self.period_ns.is_some() || interval == 0 {
            return;
        }
        self.early[self.early_n] = interval;
        self.early_n += 1;
        if self.early_n == EARLY_INTERVALS {
            let mut v = self.early;
            v.sort_unstable();
            self.period_ns = Some(v[EARLY_INTERVALS / 2]);
        }
    }

    fn index(&self, slot: Slot) -> usize {
        let n = self.names.len();
        match slot {
            Slot::Target(t) => t,
            Slot::None => n,
            Slot::Unknown => n + 1,
        }
    }

    /// Records a tracked frame and which targets were in view (`in_view[t]`; missing entries
    /// count as not in view). Frames must come in time order.
    pub fn record(&mut self, frame: &TrackFrame, in_view: &[bool]) {
        let n = self.names.len();
        let t = frame.timestamp_ns;
        self.first_ns.get_or_insert(t);
        self.frames += 1;
        match frame.status {
            FrameStatus::NoPose => self.no_pose += 1,
            FrameStatus::EmptyView => self.empty_view += 1,
            FrameStatus::Ok => {}
        }
        let slot = match (frame.status, frame.target) {
            (FrameStatus::Ok, Some(j)) if j < n => Slot::Target(j),
            (FrameStatus::Ok, _) => Slot::None,
            _ => Slot::Unknown,
        };
        if let Some((prev_t, prev_slot)) = self.last {
            let i = self.index(prev_slot);
            let interval = t.saturating_sub(prev_t);
            let hold = self.period_ns.map_or(interval, |p| (p as f64 * HOLD_FACTOR) as u64);
            let credited = interval.min(hold);
            self.dwell_ns[i] += credited;
            if let (Slot::Target(_), Some(v)) = (prev_slot, self.visit_log.last_mut()) {
                v.dwell_ns += credited;
                v.end_ns = prev_t + credited;
            }
            if self.last_status == Some(FrameStatus::NoPose) {
                self.no_pose_ns += credited;
            }
            if interval > credited {
                self.gap_ns += interval - credited;
                self.gaps += 1;
            }
            self.learn_period(interval);
        }
        let prev_slot = self.last.map(|(_, s)| s);
        if let Slot::Target(j) = slot {
            if prev_slot != Some(slot) {
                self.visits[j] += 1;
                self.visit_log.push(OpenVisit {
                    target: j,
                    start_ns: t,
                    end_ns: t,
                    dwell_ns: 0,
                    frames: 0,
                    confidence_sum: 0.0,
                });
            }
            if let Some(v) = self.visit_log.last_mut() {
                v.frames += 1;
                v.confidence_sum += frame.confidence;
            }
            self.first_attended_ns[j].get_or_insert(t);
        }
        if slot != Slot::Unknown {
            let now = self.index(slot);
            if let Some(before) = self.last_known
                && before != now
            {
                self.transitions[before * (n + 1) + now] += 1;
            }
            self.last_known = Some(now);
        }
        for j in 0..n {
            let seen = in_view.get(j).copied().unwrap_or(false);
            self.in_view_now[j] = seen;
            if seen {
                self.first_view_ns[j].get_or_insert(t);
            }
        }
        self.last = Some((t, slot));
        self.last_status = Some(frame.status);
    }

    /// The totals so far. The last frame is credited with the mean frame interval.
    pub fn summary(&self) -> LedgerSummary {
        let n = self.names.len();
        let first = self.first_ns.unwrap_or(0);
        let mut dwell = self.dwell_ns.clone();
        let mut end = first;
        let mut no_pose_ns = self.no_pose_ns + self.gap_ns;
        let mut log = self.visit_log.clone();
        if let Some((t, slot)) = self.last {
            // the last frame lasts one period
            let mean = if self.frames > 1 { (t - first) / (self.frames - 1) } else { 0 };
            let last = self.period_ns.unwrap_or(mean);
            dwell[self.index(slot)] += last;
            if let (Slot::Target(_), Some(v)) = (slot, log.last_mut()) {
                v.dwell_ns += last;
                v.end_ns = t + last;
            }
            if self.last_status == Some(FrameStatus::NoPose) {
                no_pose_ns += last;
            }
            end = t + last;
        }
        let duration_s = (end - first) as f64 * 1e-9;
        let secs = |ns: u64| ns as f64 * 1e-9;
        let targets = (0..n)
            .map(|j| TargetSummary {
                name: self.names[j].clone(),
                state: if self.in_view_now[j] {
                    TargetState::InView
                } else if self.first_view_ns[j].is_some() {
                    TargetState::Discovered
                } else {
                    TargetState::Undiscovered
                },
                first_view_s: self.first_view_ns[j].map(|t| secs(t - first)),
                first_attended_s: self.first_attended_ns[j].map(|t| secs(t - first)),
                dwell_s: secs(dwell[j]),
                visits: self.visits[j],
                share: if duration_s > 0.0 { secs(dwell[j]) / duration_s } else { 0.0 },
            })
            .collect();
        let mut transition_names = self.names.clone();
        transition_names.push("none".to_owned());
        LedgerSummary {
            targets,
            none_s: secs(dwell[n]),
            unknown_s: secs(dwell[n + 1] + self.gap_ns),
            no_pose_s: secs(no_pose_ns),
            gaps: self.gaps,
            duration_s,
            transitions: self.transitions.chunks(n + 1).map(<[u32]>::to_vec).collect(),
            transition_names,
            frames: self.frames,
            frames_with_pose: self.frames - self.no_pose,
            frames_no_pose: self.no_pose,
            frames_empty_view: self.empty_view,
            visits: log
                .iter()
                .map(|v| Visit {
                    target: self.names[v.target].clone(),
                    start_s: secs(v.start_ns - first),
                    end_s: secs(v.end_ns - first),
                    duration_s: secs(v.dwell_ns),
                    frames: v.frames,
                    mean_confidence: if v.frames > 0 { v.confidence_sum / v.frames as f64 } else { 0.0 },
                })
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(ms: u64, status: FrameStatus, target: Option<usize>) -> TrackFrame {
        TrackFrame {
            timestamp_ns: ms * 1_000_000,
            status,
            target,
            confidence: 1.0,
            points_in_view: 1,
            attention_mass: 1.0,
        }
    }

    #[test]
    fn a_name_added_mid_stream_counts_as_if_it_had_been_there_from_the_start() {
        // 10 Hz: A, none, B, then C (named from frame 4 on), none, C, A
        let frames = [
            (0, Some(0)),
            (100, None),
            (200, Some(1)),
            (300, Some(1)),
            (400, Some(2)),
            (500, None),
            (600, Some(2)),
            (700, Some(0)),
        ];
        let mut from_start = AttentionLedger::with_period(vec!["A".into(), "B".into(), "C".into()], 100_000_000);
        let mut grown = AttentionLedger::with_period(vec!["A".into(), "B".into()], 100_000_000);
        for (k, &(ms, target)) in frames.iter().enumerate() {
            if k == 4 {
                grown.add_name("C".into());
            }
            let seen = [true, k % 2 == 0, k >= 4];
            from_start.record(&frame(ms, FrameStatus::Ok, target), &seen);
            grown.record(&frame(ms, FrameStatus::Ok, target), &seen[..grown.names().len()]);
        }
        let (a, b) = (from_start.summary(), grown.summary());
        assert_eq!(a.transitions, b.transitions);
        assert_eq!(a.transition_names, b.transition_names);
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
        assert_eq!(a.transitions[3][2], 1, "none → C");
    }

    #[test]
    fn a_gap_between_frames_is_time_without_a_pose_not_dwell() {
        // 10 Hz: A at 0, 100, 200 ms; no message for a second; B at 1200, 1300 ms
        let mut l = AttentionLedger::with_period(vec!["A".into(), "B".into()], 100_000_000);
        for (ms, t) in [(0, 0), (100, 0), (200, 0), (1200, 1), (1300, 1)] {
            l.record(&frame(ms, FrameStatus::Ok, Some(t)), &[true, true]);
        }
        let s = l.summary();
        // A holds 100 + 100 + 150 ms (one and a half periods into the gap); the other 850 ms
        // are no pose; B 100 ms + the last frame's period
        assert!((s.targets[0].dwell_s - 0.35).abs() < 1e-9, "{s:?}");
        assert!((s.targets[1].dwell_s - 0.2).abs() < 1e-9, "{s:?}");
        assert!((s.no_pose_s - 0.85).abs() < 1e-9 && (s.unknown_s - 0.85).abs() < 1e-9, "{s:?}");
        assert_eq!(s.gaps, 1);
        assert!((s.duration_s - 1.4).abs() < 1e-9);
        let total: f64 = s.targets.iter().map(|t| t.dwell_s).sum::<f64>() + s.none_s + s.unknown_s;
        assert!((total - s.duration_s).abs() < 1e-9, "time adds up: {total} vs {}", s.duration_s);
        // one visit each; A's ends 150 ms after its last frame, into the gap
        assert_eq!(s.visits.len(), 2);
        let (a, b) = (&s.visits[0], &s.visits[1]);
        assert_eq!((a.target.as_str(), a.frames, b.target.as_str(), b.frames), ("A", 3, "B", 2));
        assert!(a.start_s == 0.0 && (a.end_s - 0.35).abs() < 1e-9 && (a.duration_s - 0.35).abs() < 1e-9, "{a:?}");
        assert!((b.start_s - 1.2).abs() < 1e-9 && (b.end_s - 1.4).abs() < 1e-9 && (b.duration_s - 0.2).abs() < 1e-9);
    }

    #[test]
    fn visits_add_up_to_the_dwell_and_count_as_the_summary_does() {
        // 10 Hz: A A none A B B (no pose) B A, with a 1 s gap inside B's second visit
        let mut l = AttentionLedger::with_period(vec!["A".into(), "B".into()], 100_000_000);
        let frames = [
            (0, FrameStatus::Ok, Some(0)),
            (100, FrameStatus::Ok, Some(0)),
            (200, FrameStatus::Ok, None),
            (300, FrameStatus::Ok, Some(0)),
            (400, FrameStatus::Ok, Some(1)),
            (500, FrameStatus::Ok, Some(1)),
            (600, FrameStatus::NoPose, None),
            (700, FrameStatus::Ok, Some(1)),
            (1700, FrameStatus::Ok, Some(1)),
            (1800, FrameStatus::Ok, Some(0)),
        ];
        for (ms, status, target) in frames {
            let mut f = frame(ms, status, target);
            f.confidence = 0.5 + ms as f64 / 10_000.0;
            l.record(&f, &[true, true]);
        }
        let s = l.summary();
        let of = |name: &str| s.visits.iter().filter(|v| v.target == name).collect::<Vec<_>>();
        for t in &s.targets {
            let visits = of(&t.name);
            assert_eq!(visits.len() as u32, t.visits, "{}", t.name);
            let sum: f64 = visits.iter().map(|v| v.duration_s).sum();
            assert!((sum - t.dwell_s).abs() < 1e-9, "{}: {sum} vs {}", t.name, t.dwell_s);
        }
        // B's second visit: 700 ms to 1700 + 100 ms, 1.5 periods credited across the gap
        let b2 = of("B")[1];
        assert!((b2.start_s - 0.7).abs() < 1e-9 && (b2.end_s - 1.8).abs() < 1e-9, "{b2:?}");
        assert!((b2.duration_s - 0.25).abs() < 1e-9 && b2.frames == 2, "{b2:?}");
        assert!((b2.mean_confidence - (0.57 + 0.67) / 2.0).abs() < 1e-12, "{b2:?}");
    }

    #[test]
    fn no_pose_frames_count_as_time_without_a_pose_and_the_period_is_learned() {
        // no period given: the median of the first 15 intervals (100 ms) is learned
        let mut l = AttentionLedger::new(vec!["A".into()]);
        for k in 0..20u64 {
            let status = if (10..14).contains(&k) { FrameStatus::NoPose } else { FrameStatus::Ok };
            l.record(&frame(k * 100, status, (status == FrameStatus::Ok).then_some(0)), &[true]);
        }
        let s = l.summary();
        assert_eq!(l.period_ns(), Some(100_000_000));
        assert!((s.no_pose_s - 0.4).abs() < 1e-9, "{s:?}");
        assert!((s.targets[0].dwell_s - 1.6).abs() < 1e-9, "{s:?}");
        assert_eq!(s.gaps, 0);
    }
}
