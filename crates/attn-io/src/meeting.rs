//! Meeting mode's files: several people's head poses in, who looks at whom out (the library
//! behind `attn meeting`; the method is [`attn_core::meeting`]).
//!
//! **People** come from:
//! - a pose table (CSV or JSON lines) with a `person` column: `timestamp_ns,person,x,y,z,qx,qy,qz,qw`;
//! - an OpenFace CSV that tracks several faces: one person per `face_id` (`face_0`, `face_1`…);
//! - an MCAP or rosbag2 bag: one person per pose topic (every pose topic, or those of
//!   [`MeetingRequest::topics`], named after the topic or as given), or per TF frame
//!   ([`MeetingRequest::frames`]).
//!
//! **Outputs** ([`write_meeting`]):
//! - `track.csv`: `timestamp_ns,time_s,person,target,confidence,state,p_<name>…,p_none`, one row
//!   per person and frame of the common timeline (`state` is `ok` or `no_pose`; `target` is
//!   `none` for nobody and empty without a pose);
//! - `visits.csv`: `person,target,start_s,end_s,duration_s,frames,mean_confidence`;
//! - `summary.json` ([`MeetingSummary`]): per person the fitted head model, dwell and visits;
//!   for the group the looking-at matrix, mutual-gaze episodes and who received the most
//!   attention;
//! - `looking_at.png` and `timeline.png`; `viz.mcap` for Foxglove (each head, a line to its
//!   focus).

use std::path::{Path, PathBuf};

use attn_core::NamedTarget;
use attn_core::meeting::{GroupSummary, MeetingParams, MeetingResult, Person, PersonFit, track_meeting};
use attn_core::tracker::LedgerSummary;

use crate::error::{Error, Result};
use crate::pipeline::Observer;
use crate::poses::{PoseLog, PoseOptions, read_poses};
use crate::report::Report;

/// What to read and how to track.
#[derive(Debug, Clone, PartialEq)]
pub struct MeetingRequest {
    /// The pose file (or rosbag2 folder, or `-`).
    pub poses: PathBuf,
    /// A targets.json of static targets (a robot, a screen), if any.
    pub targets: Option<PathBuf>,
    /// How to read the poses (clock, axes, camera pose, confidence…); its `topic` and `frame`
    /// are set per person from `topics` and `frames`.
    pub pose_options: PoseOptions,
    /// MCAP pose topics, one person each: `(name, topic)`, the name `None` for the topic's.
    /// Empty: every pose topic of the file.
    pub topics: Vec<(Option<String>, String)>,
    /// TF head frames, one person each: `(name, frame)`.
    pub frames: Vec<(Option<String>, String)>,
    /// The method.
    pub params: MeetingParams,
}

impl MeetingRequest {
    /// A request with the defaults for a pose file.
    pub fn new(poses: impl Into<PathBuf>) -> Self {
        MeetingRequest {
            poses: poses.into(),
            targets: None,
            pose_options: PoseOptions::default(),
            topics: Vec::new(),
            frames: Vec::new(),
            params: MeetingParams::default(),
        }
    }
}

/// Where a person's poses came from.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PersonSource {
    /// The person's name.
    pub name: String,
    /// What was read (format, topic, frame chain).
    pub source: String,
    /// The frame the poses are expressed in, when the file says.
    pub frame_id: Option<String>,
    /// The axes convention the source was converted from.
    pub head_axes: String,
    /// Frames read.
    pub frames: usize,
    /// Frames with a pose.
    pub frames_with_pose: usize,
}

/// A person's part of summary.json.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PersonSummary {
    /// The person.
    pub name: String,
    /// The fitted head model.
    pub fit: PersonFit,
    /// Dwell per target, visits, transitions, time without a pose.
    pub attention: LedgerSummary,
}

/// `summary.json` of `attn meeting`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MeetingSummary {
    /// attn's version.
    pub attn_version: String,
    /// `meeting`.
    pub mode: String,
    /// The pose file.
    pub poses_file: String,
    /// Where each person came from.
    pub people: Vec<PersonSource>,
    /// The static targets' names.
    pub static_targets: Vec<String>,
    /// The parameters.
    pub config: MeetingParams,
    /// The common timeline: its first frame (ns), period (s) and frames.
    pub timeline_start_ns: u64,
    /// See `timeline_start_ns`.
    pub timeline_period_s: f64,
    /// See `timeline_start_ns`.
    pub timeline_frames: usize,
    /// Per person: the fit and the attention ledger.
    pub attention: Vec<PersonSummary>,
    /// The group: looking-at matrix, mutual gaze, attention received.
    pub group: GroupSummary,
    /// What was skipped or repaired reading the inputs.
    pub data_loss: Report,
}

/// The result of [`run_meeting`].
#[derive(Debug, Clone, PartialEq)]
pub struct MeetingRun {
    /// Where each person came from.
    pub sources: Vec<PersonSource>,
    /// The static targets.
    pub targets: Vec<NamedTarget>,
    /// The tracks and the group's statistics.
    pub result: MeetingResult,
    /// What was skipped or repaired.
    pub report: Report,
    /// The files written.
    pub written: Vec<PathBuf>,
}

/// Reads every person's poses (see the [module](self)).
///
/// # Errors
/// The readers' errors.
pub fn read_people(
    request: &MeetingRequest,
    observer: &mut dyn Observer,
) -> Result<(Vec<Person>, Vec<PersonSource>, Report)> {
    // standard input is read once, into a file that each person's reading opens again
    if request.poses == Path::new("-") {
        let spool = crate::poses::spool_stdin()?;
        let spooled = MeetingRequest { poses: spool.clone(), ..request.clone() };
        let read = read_people(&spooled, observer);
        let _ = std::fs::remove_file(&spool);
        let (people, mut sources, report) = read?;
        for s in &mut sources {
            s.source = s.source.replace(&spool.display().to_string(), "standard input");
        }
        return Ok((people, sources, report));
    }
    let mut logs: Vec<(String, PoseLog)> = Vec::new();
    let mut add = |read: Vec<PoseLog>, name: Option<&str>, default: &str| {
        for log in read {
            let name = match (name, &log.person, log.face_id) {
                (Some(n), _, _) => n.to_owned(),
                (None, Some(p), _) => p.clone(),
                (None, None, Some(f)) => format!("face_{f}"),
                (None, None, None) => default.to_owned(),
            };
            observer.note(&format!("person {name}: {} frames from {}", log.poses.len(), log.source));
            logs.push((name, log));
        }
    };
    if !request.frames.is_empty() {
        for (name, frame) in &request.frames {
            let options = PoseOptions { frame: Some(frame.clone()), topic: None, ..request.pose_options.clone() };
            add(read_poses(&request.poses, &options)?, name.as_deref(), frame.trim_start_matches('/'));
        }
    } else if !request.topics.is_empty() && is_log(&request.poses) {
        for (name, topic) in &request.topics {
            let options = PoseOptions { topic: Some(topic.clone()), ..request.pose_options.clone() };
            add(read_poses(&request.poses, &options)?, name.as_deref(), &topic_person(topic));
        }
    } else {
        match read_poses(&request.poses, &request.pose_options) {
            // an MCAP with several pose topics: one person each
            Err(Error::AmbiguousPoseTopic { candidates, .. }) => {
                for topic in candidates.split(", ") {
                    let options = PoseOptions { topic: Some(topic.to_owned()), ..request.pose_options.clone() };
                    add(read_poses(&request.poses, &options)?, None, &topic_person(topic));
                }
            }
            Err(e) => return Err(e),
            Ok(read) => add(read, None, "person"),
        }
        // a table's or OpenFace's people renamed: `--person ana=face_0` (or `ana=0`, or the
        // `person` column's value)
        if !request.topics.is_empty() {
            let found: Vec<String> = logs.iter().map(|(n, _)| n.clone()).collect();
            for (name, source) in &request.topics {
                let Some(name) = name else {
                    return Err(Error::Unsupported {
                        path: request.poses.clone(),
                        reason: format!(
                            "--topic {source}: this file has no topics (it holds the people {}); name a person with \
                             --person NAME=PERSON",
                            found.join(", ")
                        ),
                    });
                };
                let face = format!("face_{source}");
                let Some(log) = logs.iter_mut().find(|(n, _)| n == source || *n == face) else {
                    return Err(Error::Unsupported {
                        path: request.poses.clone(),
                        reason: format!(
                            "--person {name}={source}: no such person; the file holds {}",
                            found.join(", ")
                        ),
                    });
                };
                log.0.clone_from(name);
            }
        }
    }
    let mut report = Report::default();
    let mut people = Vec::with_capacity(logs.len());
    let mut sources = Vec::with_capacity(logs.len());
    for (name, log) in logs {
        sources.push(PersonSource {
            name: name.clone(),
            source: log.source.clone(),
            frame_id: log.frame_id.clone(),
            head_axes: log.head_axes.name().to_owned(),
            frames: log.poses.len(),
            frames_with_pose: log.with_pose(),
        });
        report.merge(log.report);
        people.push(Person::new(name, log.poses));
    }
    Ok((people, sources, report))
}

/// Whether the poses are a log with topics (an MCAP, a rosbag2 bag or folder).
fn is_log(path: &Path) -> bool {
    path.is_dir()
        || crate::sniff::format_of(path).is_ok_and(|f| matches!(f.as_str(), "mcap" | "mcap.zst" | "mcap.lz4" | "db3"))
}

/// A person's name from a topic: its first segment that is not a generic pose word
/// (`/alice/head/pose` → `alice`), or the topic without slashes.
fn topic_person(topic: &str) -> String {
    const GENERIC: [&str; 6] = ["head", "pose", "head_pose", "poses", "tf", "odom"];
    topic
        .split('/')
        .find(|s| !s.is_empty() && !GENERIC.contains(s))
        .map_or_else(|| topic.trim_matches('/').replace('/', "_"), str::to_owned)
}

/// Files [`run_meeting`] writes.
#[derive(Debug, Clone, PartialEq)]
pub struct MeetingOutputs {
    /// The folder.
    pub dir: PathBuf,
    /// Draw the PNGs.
    pub pictures: bool,
    /// Write viz.mcap.
    pub viz: bool,
}

/// Reads the people and the static targets, tracks the meeting and, with `outputs`, writes its
/// files (see the [module](self)).
///
/// # Errors
/// The readers' errors; [`Error::Meeting`] when the meeting cannot be tracked (one person and
/// no static target, a name used twice); a write error.
pub fn run_meeting(
    request: &MeetingRequest,
    outputs: Option<&MeetingOutputs>,
    observer: &mut dyn Observer,
) -> Result<MeetingRun> {
    if let Some(o) = outputs {
        crate::pipeline::check_writable(&o.dir)?;
    }
    let targets = match &request.targets {
        Some(p) => crate::targets::read_targets(p)?.targets,
        None => Vec::new(),
    };
    let (people, sources, report) = read_people(request, observer)?;
    let result = track_meeting(&people, &targets, &request.params)
        .map_err(|error| Error::Meeting { path: request.poses.clone(), error })?;
    let mut run = MeetingRun { sources, targets, result, report, written: Vec::new() };
    if let Some(o) = outputs {
        run.written = write_meeting(&o.dir, request, &run, o)?;
    }
    Ok(run)
}

/// summary.json's contents.
pub fn meeting_summary(request: &MeetingRequest, run: &MeetingRun) -> MeetingSummary {
    let r = &run.result;
    MeetingSummary {
        attn_version: env!("CARGO_PKG_VERSION").to_owned(),
        mode: "meeting".into(),
        poses_file: request.poses.display().to_string(),
        people: run.sources.clone(),
        static_targets: run.targets.iter().map(|t| t.name.clone()).collect(),
        config: request.params,
        timeline_start_ns: r.timeline.times.first().copied().unwrap_or(0),
        timeline_period_s: r.timeline.period_ns as f64 * 1e-9,
        timeline_frames: r.timeline.times.len(),
        attention: r
            .people
            .iter()
            .map(|p| PersonSummary { name: p.name.clone(), fit: p.fit.clone(), attention: p.ledger.clone() })
            .collect(),
        group: r.group.clone(),
        data_loss: run.report.clone(),
    }
}

/// The header of a meeting track.csv.
pub fn track_header(names: &[String]) -> String {
    let mut h = "timestamp_ns,time_s,person,target,confidence,state".to_owned();
    for n in names.iter().map(String::as_str).chain(["none"]) {
        h.push_str(",p_");
        h.push_str(n);
    }
    h
}

/// One row of a meeting's track.csv: a person at a frame of the timeline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeetingRow<'a> {
    /// The frame's time, ns.
    pub timestamp_ns: u64,
    /// Seconds from the timeline's first frame.
    pub time_s: f64,
    /// The person.
    pub person: &'a str,
    /// The focus: a name, `none` for nobody, empty without a pose.
    pub target: &'a str,
    /// The focus's posterior.
    pub confidence: f64,
    /// `ok` or `no_pose`.
    pub state: &'static str,
    /// The posterior per name, then `none`.
    pub posterior: &'a [f64],
}

/// The rows of a meeting's track, frame by frame and, within a frame, person by person.
pub fn track_rows(r: &MeetingResult) -> impl Iterator<Item = MeetingRow<'_>> {
    let first = r.timeline.times.first().copied().unwrap_or(0);
    let columns = r.columns();
    (0..r.timeline.times.len()).flat_map(move |f| {
        r.people.iter().map(move |person| {
            let frame = &person.frames[f];
            let target = match (frame.status == attn_core::FrameStatus::Ok, frame.target) {
                (false, _) => "",
                (true, Some(j)) => r.names[j].as_str(),
                (true, None) => "none",
            };
            MeetingRow {
                timestamp_ns: frame.timestamp_ns,
                time_s: (frame.timestamp_ns - first) as f64 * 1e-9,
                person: person.name.as_str(),
                target,
                confidence: frame.confidence,
                state: frame.status.name(),
                posterior: &person.posterior[f * columns..(f + 1) * columns],
            }
        })
    })
}

/// Writes the meeting's track.csv (floats in their shortest round-trip form).
///
/// # Errors
/// [`Error::Write`].
pub fn write_meeting_track(path: &Path, r: &MeetingResult) -> Result<()> {
    use std::fmt::Write as _;
    let mut text = track_header(&r.names);
    text.push('\n');
    for row in track_rows(r) {
        let _ = write!(
            text,
            "{},{},{},{},{},{}",
            row.timestamp_ns, row.time_s, row.person, row.target, row.confidence, row.state
        );
        for p in row.posterior {
            let _ = write!(text, ",{p}");
        }
        text.push('\n');
    }
    std::fs::write(path, text).map_err(|e| Error::write(path, e))
}

fn write_visits(path: &Path, r: &MeetingResult) -> Result<()> {
    use std::fmt::Write as _;
    let mut text = "person,target,start_s,end_s,duration_s,frames,mean_confidence\n".to_owned();
    for p in &r.people {
        for v in &p.ledger.visits {
            let _ = writeln!(
                text,
                "{},{},{},{},{},{},{}",
                p.name, v.target, v.start_s, v.end_s, v.duration_s, v.frames, v.mean_confidence
            );
        }
    }
    std::fs::write(path, text).map_err(|e| Error::write(path, e))
}

/// Writes every output of a meeting into `dir`, each whole: into a staging folder first, then
/// renamed into place (as [`crate::pipeline::write_outputs`]).
///
/// # Errors
/// [`Error::Write`].
pub fn write_meeting(
    dir: &Path,
    request: &MeetingRequest,
    run: &MeetingRun,
    o: &MeetingOutputs,
) -> Result<Vec<PathBuf>> {
    crate::pipeline::write_set(dir, |staging| {
        let r = &run.result;
        let mut names = vec!["track.csv", "visits.csv", "summary.json"];
        write_meeting_track(&staging.join("track.csv"), r)?;
        write_visits(&staging.join("visits.csv"), r)?;
        crate::write::write_json(&staging.join("summary.json"), &meeting_summary(request, run))?;
        if o.pictures {
            names.extend(crate::render::render_meeting(staging, r)?);
        }
        if o.viz {
            crate::write::write_meeting_viz(&staging.join("viz.mcap"), r, &run.targets)?;
            names.push("viz.mcap");
        }
        Ok(names.into_iter().map(|n| staging.join(n)).collect())
    })
}

/// A meeting track's rows per person: `(person, rows)`.
pub type PersonRows = Vec<(String, Vec<attn_core::eval::Predicted>)>;

/// Reads a meeting's track.csv as predictions per person (in order of first appearance); a row
/// without a target (no pose) predicts `none`. `None` when the file has no `person` column.
///
/// # Errors
/// [`Error::Read`], or [`Error::Parse`] naming the line.
pub fn read_meeting_track(path: &Path) -> Result<Option<PersonRows>> {
    use crate::error::Place;
    let (mut r, headers) = crate::table::open_csv(path, false)?;
    let col = |n: &str| headers.iter().position(|h| h == n);
    let Some(person) = col("person") else { return Ok(None) };
    let (Some(t), Some(target)) = (col("timestamp_ns"), col("target")) else {
        return Err(Error::parse(path, Place::Header, "a meeting track needs timestamp_ns, person and target columns"));
    };
    let mut out: Vec<(String, Vec<attn_core::eval::Predicted>)> = Vec::new();
    for (i, rec) in r.records().enumerate() {
        let line = i as u64 + 2;
        let rec = rec.map_err(|e| Error::parse(path, Place::Line(line), e.to_string()))?;
        let text = rec.get(t).unwrap_or("");
        let timestamp_ns = text.parse().map_err(|_| {
            Error::parse(path, Place::Cell { line, column: "timestamp_ns".into() }, format!("`{text}` is not a time"))
        })?;
        let who = rec.get(person).unwrap_or("").to_owned();
        let target = match rec.get(target).unwrap_or("") {
            "" => "none".to_owned(),
            name => name.to_owned(),
        };
        let row = attn_core::eval::Predicted { timestamp_ns, target };
        match out.iter_mut().find(|(p, _)| *p == who) {
            Some((_, v)) => v.push(row),
            None => out.push((who, vec![row])),
        }
    }
    Ok(Some(out))
}
