//! Meeting mode (DESIGN §6, after Stiefelhagen, Yang and Waibel 2001): who looks at whom, from
//! several people's head poses, without a scene cloud.
//!
//! Every person is a target for the others, at their moving head position; static targets (a
//! robot, a screen) are points in the same world. Per person and frame, the head's *pan* (its
//! azimuth about the world's up) and *tilt* are compared with the directions of the targets as
//! seen from that person's eyes.
//!
//! People turn their heads only part of the way to what they look at (Stiefelhagen's
//! participants about half-way to two thirds), so the methods model the head's pan as
//! `c + g · a_T`: `a_T` the target's azimuth about the person's mean pan, `g` the head's share
//! of the gaze shift and `c` where the head rests. Three methods ([`MeetingMethod`]):
//! - [`MeetingMethod::Model`]: a mixture whose component means are tied to the targets'
//!   directions through (`c`, `g`), fitted per person by EM (the means move with the people),
//!   with a `none` component uniform over the person's range of pans (with tilt, in two parts
//!   when they stand apart from every target: looks down in front, Gaussian in pan and in
//!   tilt, and level looks away, uniform in pan);
//! - [`MeetingMethod::Gmm`]: the paper's: a free 1-D GMM over pan (2-D with tilt), one
//!   component per target, initialised by k-means; components are matched to targets in the
//!   order of their pans, which an undershoot `c + g · a` with `g > 0` keeps;
//! - [`MeetingMethod::Cone`]: a geometric baseline: the target whose predicted head pan under
//!   the fitted (`c`, `g`) is nearest the head's, within a cone.
//!
//! The posterior is eq. 5 of the paper, `P(T | x) = p(x | T) P(T) / Σ`, optionally smoothed by
//! the sticky HMM forward filter of the other modes.
//!
//! # Example
//! ```
//! use attn_core::meeting::{MeetingParams, Person, track_meeting};
//! use attn_core::{HeadPose, look_at};
//! use nalgebra::Vector3;
//! // two people 2 m apart, looking at each other for 2 s at 20 Hz
//! let (a, b) = (Vector3::new(0.0f32, 0.0, 1.2), Vector3::new(2.0f32, 0.0, 1.2));
//! let up = Vector3::z();
//! let poses = |from: Vector3<f32>, to: Vector3<f32>| -> Vec<HeadPose> {
//!     (0..40).map(|k| HeadPose::new(k * 50_000_000, look_at(from, to, up).unwrap())).collect()
//! };
//! let people = vec![Person::new("ann", poses(a, b)), Person::new("bob", poses(b, a))];
//! let result = track_meeting(&people, &[], &MeetingParams::default())?;
//! assert_eq!(result.names, ["ann", "bob"]);
//! let ann = &result.people[0];
//! assert!(ann.frames.iter().all(|f| f.target == Some(1))); // ann looks at bob
//! # Ok::<(), attn_core::meeting::MeetingError>(())
//! ```

mod align;
mod fit;
mod group;

use nalgebra::Vector3;

use crate::error::Error;
use crate::fov::HeadPose;
use crate::tracker::{AttentionLedger, HmmParams, LedgerSummary, TrackFrame};
use crate::{FrameStatus, NamedTarget};

pub use align::{MAX_FRAMES, TARGET_GAP_S, Timeline, align};
pub use fit::PersonFit;
pub use group::{GroupSummary, MutualGaze, group_summary};

/// One person's head poses, in time order, in attn's head frame H.
#[derive(Debug, Clone, PartialEq)]
pub struct Person {
    /// The person's name (a topic, a frame, a face id, a `person` column value).
    pub name: String,
    /// The frames; frames without a pose are kept as such.
    pub poses: Vec<HeadPose>,
}

impl Person {
    /// A person from a name and poses (sorted here by time).
    pub fn new(name: impl Into<String>, mut poses: Vec<HeadPose>) -> Self {
        poses.sort_by_key(|p| p.timestamp_ns);
        Person { name: name.into(), poses }
    }
}

/// How a person's focus is found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MeetingMethod {
    /// The undershoot mixture: components tied to the targets' moving directions (the default).
    #[default]
    Model,
    /// The paper's free GMM over pan (and tilt), matched by order.
    Gmm,
    /// The nearest predicted head direction within a cone.
    Cone,
}

impl MeetingMethod {
    /// The name on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            MeetingMethod::Model => "model",
            MeetingMethod::Gmm => "gmm",
            MeetingMethod::Cone => "cone",
        }
    }
}

/// Parameters of [`track_meeting`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MeetingParams {
    /// The method.
    pub method: MeetingMethod,
    /// Use the head's tilt beside its pan (a 2-D model).
    pub tilt: bool,
    /// The sticky HMM over each person's states, if any.
    pub hmm: Option<HmmParams>,
    /// [`MeetingMethod::Cone`]: the cone's half-angle about the predicted head pan, degrees.
    pub cone_deg: f64,
    /// The frame period of the common timeline, seconds (default: the median interval of the
    /// people's logs).
    pub period_s: Option<f64>,
    /// A frame taken while the head turns faster than this (degrees per second) is tracked
    /// from the pose where the turn ends, within 0.6 s: the eyes land before the head
    /// ([`settle_poses`](crate::settle_poses)); 0 turns it off.
    #[serde(default)]
    pub settle_speed_deg_s: f64,
    /// With the HMM, each frame's posterior given the whole recording (forward–backward)
    /// instead of the frames up to it (the forward filter alone).
    #[serde(default)]
    pub smooth: bool,
}

impl MeetingParams {
    /// The default method, chosen by evaluation (docs/evaluation.md, "Meetings"), with tilt
    /// and the smoothing HMM: the undershoot mixture; the cone with the same fit scores 0.03–0.04
    /// κ below it on the held-out draws, the paper's GMM 0.13–0.19 lower in mean κ.
    pub const DEFAULT_METHOD: MeetingMethod = MeetingMethod::Model;
    /// Whether tilt is used by default (chosen with the method).
    pub const DEFAULT_TILT: bool = true;
    /// The default cone half-angle, degrees.
    pub const DEFAULT_CONE_DEG: f64 = 15.0;
    /// The default head-turn speed above which a frame is tracked from the end of the turn,
    /// degrees per second (0: off; chosen with the method: with the smoothing HMM the rule no
    /// longer helps).
    pub const DEFAULT_SETTLE_SPEED_DEG_S: f64 = 0.0;
    /// How far ahead a turn's end is looked for, seconds.
    pub const SETTLE_MAX_S: f64 = 0.6;
    /// The default HMM dwell, seconds (chosen with the method).
    pub const DEFAULT_DWELL_S: f64 = 0.5;
    /// Whether the HMM smooths by default (forward–backward; chosen with the method).
    pub const DEFAULT_SMOOTH: bool = true;

    /// Checks the parameters.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the parameter.
    pub fn check(&self) -> Result<(), Error> {
        if !(self.cone_deg > 0.0 && self.cone_deg <= 180.0) {
            return Err(Error::InvalidParameter {
                name: "cone_deg",
                value: self.cone_deg,
                expected: "in (0, 180] degrees",
            });
        }
        if let Some(p) = self.period_s {
            crate::error::check_positive("period_s", p)?;
        }
        if !(self.settle_speed_deg_s.is_finite() && self.settle_speed_deg_s >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "settle_speed_deg_s",
                value: self.settle_speed_deg_s,
                expected: "finite and ≥ 0",
            });
        }
        if let Some(h) = &self.hmm {
            crate::error::check_positive("hmm.dwell", h.dwell)?;
            crate::error::check_positive("hmm.max_evidence", h.max_evidence)?;
        }
        Ok(())
    }
}

impl Default for MeetingParams {
    fn default() -> Self {
        MeetingParams {
            method: MeetingParams::DEFAULT_METHOD,
            tilt: MeetingParams::DEFAULT_TILT,
            hmm: Some(HmmParams { dwell: MeetingParams::DEFAULT_DWELL_S, max_evidence: 1.0 }),
            cone_deg: MeetingParams::DEFAULT_CONE_DEG,
            period_s: None,
            settle_speed_deg_s: MeetingParams::DEFAULT_SETTLE_SPEED_DEG_S,
            smooth: MeetingParams::DEFAULT_SMOOTH,
        }
    }
}

/// One person's frame on the common timeline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeetingFrame {
    /// The frame's time, ns.
    pub timestamp_ns: u64,
    /// `ok`, or `no_pose` when the person has no pose at this time (absent, tracker failure).
    pub status: FrameStatus,
    /// The focus: an index into [`MeetingResult::names`], or `None` for nobody (or no pose).
    pub target: Option<usize>,
    /// The posterior of the focus (0 without a pose).
    pub confidence: f64,
}

/// One person's track.
#[derive(Debug, Clone, PartialEq)]
pub struct PersonTrack {
    /// The person's name.
    pub name: String,
    /// One frame per time of the timeline.
    pub frames: Vec<MeetingFrame>,
    /// `posterior[f * (names.len() + 1) + j]`: P(focus = `names[j]`) at frame f, the last column
    /// `none`; 0 for the person themself, for absent targets and for frames without a pose.
    pub posterior: Vec<f64>,
    /// The fitted head model.
    pub fit: PersonFit,
    /// Dwell, visits and transitions over the person's targets (the others and the static
    /// targets; the person's own name is left out).
    pub ledger: LedgerSummary,
}

/// The result of [`track_meeting`].
#[derive(Debug, Clone, PartialEq)]
pub struct MeetingResult {
    /// The targets: the people (in input order), then the static targets.
    pub names: Vec<String>,
    /// How many of `names` are people.
    pub people_count: usize,
    /// The common timeline.
    pub timeline: Timeline,
    /// Per person, in input order.
    pub people: Vec<PersonTrack>,
    /// The group's statistics.
    pub group: GroupSummary,
}

impl MeetingResult {
    /// Columns of [`PersonTrack::posterior`]: the names, then `none`.
    pub fn columns(&self) -> usize {
        self.names.len() + 1
    }
}

/// What a person sees of every target at one frame: azimuth and elevation (radians) of the
/// direction from the eyes to it, or `None` when the target is the person or absent.
pub(crate) type Seen = Vec<Option<(f64, f64)>>;

/// Why [`track_meeting`] cannot run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeetingError {
    /// Nobody to look at.
    #[error(
        "meeting mode needs two or more people, or static targets (--targets) beside one person; the input has \
         {people} {} and {targets} static {}",
        if *people == 1 { "person" } else { "people" },
        if *targets == 1 { "target" } else { "targets" }
    )]
    TooFew {
        /// People given.
        people: usize,
        /// Static targets given.
        targets: usize,
    },
    /// Two people or targets share a name, or one is called `none`.
    #[error("`{0}` names two people or targets (or is `none`, the name of nobody): every name must be unique")]
    DuplicateName(String),
    /// No person has a pose at any time.
    #[error("no person has a head pose at any time")]
    NoPose,
    /// The timeline would be too long.
    #[error(
        "the poses span {span_s:.0} s, more than the timeline holds at one frame per {period_s} s (are the stamps in \
         nanoseconds?)"
    )]
    TooLong {
        /// From the first pose to the last, seconds.
        span_s: f64,
        /// The timeline's period, seconds.
        period_s: f64,
    },
    /// A parameter is out of range.
    #[error(transparent)]
    Invalid(#[from] Error),
}

/// Tracks every person's focus of attention (see the [module](self)).
///
/// # Errors
/// [`MeetingError`]: too few people and targets, a name used twice, no pose at all, or a
/// parameter out of range.
pub fn track_meeting(
    people: &[Person],
    targets: &[NamedTarget],
    params: &MeetingParams,
) -> Result<MeetingResult, MeetingError> {
    params.check()?;
    if people.is_empty() || people.len() + targets.len() < 2 {
        return Err(MeetingError::TooFew { people: people.len(), targets: targets.len() });
    }
    let mut names: Vec<String> = people.iter().map(|p| p.name.clone()).collect();
    names.extend(targets.iter().map(|t| t.name.clone()));
    for (i, n) in names.iter().enumerate() {
        if names[..i].contains(n) || n == "none" {
            return Err(MeetingError::DuplicateName(n.clone()));
        }
    }
    let settled: Vec<Person>;
    let people = if params.settle_speed_deg_s > 0.0 {
        settled = people
            .iter()
            .map(|p| {
                let poses = crate::settle_poses(&p.poses, 0.0, params.settle_speed_deg_s, MeetingParams::SETTLE_MAX_S)?;
                Ok(Person { name: p.name.clone(), poses })
            })
            .collect::<Result<_, Error>>()?;
        &settled[..]
    } else {
        people
    };
    let timeline = align(people, params.period_s)?;
    let up = world_up(&timeline);
    let basis = Basis::new(up);
    let statics: Vec<Vector3<f64>> = targets.iter().map(|t| Vector3::from(t.shape.center())).collect();
    let frames = timeline.times.len();
    // each person's mean position: the group's centre, as a person sees it, is the centroid of
    // the others' (the static targets' without others)
    let means: Vec<Option<Vector3<f64>>> = timeline
        .positions
        .iter()
        .map(|track| {
            let (sum, n) =
                track.iter().flatten().fold((Vector3::zeros(), 0usize), |(s, n), x| (s + x.cast::<f64>(), n + 1));
            (n > 0).then(|| sum / n as f64)
        })
        .collect();
    let mut tracks = Vec::with_capacity(people.len());
    for (p, person) in people.iter().enumerate() {
        let others: Vec<Vector3<f64>> =
            means.iter().enumerate().filter(|(q, _)| *q != p).filter_map(|(_, m)| *m).collect();
        let around = if others.is_empty() { &statics } else { &others };
        let centre = (!around.is_empty()).then(|| around.iter().sum::<Vector3<f64>>() / around.len() as f64);
        let mut rest: Vec<Option<f64>> = Vec::with_capacity(frames);
        // per frame: the head's pan and tilt, and what the person sees of each target
        let mut head: Vec<Option<(f64, f64)>> = Vec::with_capacity(frames);
        let mut seen: Vec<Seen> = Vec::with_capacity(frames);
        for f in 0..frames {
            let Some(pose) = &timeline.poses[p][f] else {
                head.push(None);
                seen.push(Vec::new());
                rest.push(None);
                continue;
            };
            let eye = pose.translation.vector.cast::<f64>();
            rest.push(centre.and_then(|c| basis.direction_angles(&(c - eye))).map(|a| a.0));
            let sight = (pose.rotation * nalgebra::Vector3::z()).cast::<f64>();
            head.push(Some(basis.angles(&sight)));
            let mut row: Seen = Vec::with_capacity(names.len());
            for q in 0..people.len() {
                row.push(match (&timeline.positions[q][f], q == p) {
                    (Some(other), false) => basis.direction_angles(&(other.cast::<f64>() - eye)),
                    _ => None,
                });
            }
            row.extend(statics.iter().map(|s| basis.direction_angles(&(s - eye))));
            seen.push(row);
        }
        let fit = fit::fit_person(&head, &seen, &rest, names.len(), params);
        let columns = names.len() + 1;
        let mut posterior = vec![0.0; frames * columns];
        fit::posteriors(&fit, &head, &seen, &rest, params, &timeline.times, &mut posterior);
        let mut out = Vec::with_capacity(frames);
        // the ledger over the person's own targets (everyone but them)
        let local: Vec<usize> = (0..names.len()).filter(|&j| j != p).collect();
        let mut ledger =
            AttentionLedger::with_period(local.iter().map(|&j| names[j].clone()).collect(), timeline.period_ns);
        let mut in_view = vec![false; local.len()];
        for f in 0..frames {
            let row = &posterior[f * columns..(f + 1) * columns];
            let t = timeline.times[f];
            let frame = if head[f].is_some() {
                let (best, conf) = row
                    .iter()
                    .enumerate()
                    .fold((names.len(), f64::NEG_INFINITY), |acc, (j, &p)| if p > acc.1 { (j, p) } else { acc });
                MeetingFrame {
                    timestamp_ns: t,
                    status: FrameStatus::Ok,
                    target: (best < names.len()).then_some(best),
                    confidence: conf,
                }
            } else {
                MeetingFrame { timestamp_ns: t, status: FrameStatus::NoPose, target: None, confidence: 0.0 }
            };
            for (v, &j) in in_view.iter_mut().zip(&local) {
                *v = seen[f].get(j).is_some_and(Option::is_some);
            }
            ledger.record(
                &TrackFrame {
                    timestamp_ns: t,
                    status: frame.status,
                    target: frame.target.and_then(|j| local.iter().position(|&l| l == j)),
                    confidence: frame.confidence,
                    points_in_view: 0,
                    attention_mass: 0.0,
                },
                &in_view,
            );
            out.push(frame);
        }
        tracks.push(PersonTrack { name: person.name.clone(), frames: out, posterior, fit, ledger: ledger.summary() });
    }
    let group = group_summary(&names, people.len(), &timeline, &tracks);
    Ok(MeetingResult { names, people_count: people.len(), timeline, people: tracks, group })
}

/// The world's up from every person's poses on the timeline (see
/// [`HeadEyeModel`](crate::HeadEyeModel)).
fn world_up(timeline: &Timeline) -> Vector3<f64> {
    let frames: Vec<(Vector3<f64>, Vector3<f64>, Vector3<f64>)> = timeline
        .poses
        .iter()
        .flatten()
        .flatten()
        .map(|iso| {
            let r = iso.rotation.to_rotation_matrix().matrix().cast::<f64>();
            (iso.translation.vector.cast::<f64>(), r * Vector3::z(), -(r * Vector3::y()))
        })
        .collect();
    crate::tracker::estimate_up(&frames)
}

/// A right-handed basis (`e1`, `e2`, `up`): pan is measured from `e1` towards `e2`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Basis {
    e1: Vector3<f64>,
    e2: Vector3<f64>,
    up: Vector3<f64>,
}

impl Basis {
    fn new(up: Vector3<f64>) -> Self {
        let up = up.try_normalize(1e-9).unwrap_or_else(Vector3::z);
        let axis = [Vector3::x(), Vector3::y(), Vector3::z()]
            .into_iter()
            .min_by(|a, b| a.dot(&up).abs().total_cmp(&b.dot(&up).abs()))
            .unwrap_or_else(Vector3::x);
        let e1 = (axis - up * axis.dot(&up)).normalize();
        Basis { e1, e2: up.cross(&e1), up }
    }

    /// Pan and tilt of a unit direction.
    fn angles(&self, d: &Vector3<f64>) -> (f64, f64) {
        (d.dot(&self.e2).atan2(d.dot(&self.e1)), d.dot(&self.up).clamp(-1.0, 1.0).asin())
    }

    /// Pan and tilt of any non-zero vector (`None` for a zero one).
    fn direction_angles(&self, v: &Vector3<f64>) -> Option<(f64, f64)> {
        v.try_normalize(1e-9).map(|d| self.angles(&d))
    }
}

#[cfg(test)]
mod tests;
