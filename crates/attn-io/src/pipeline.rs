//! `attn run` as one library call: read the poses, the scene and the targets, run the protocol
//! with [`RunOptions`], and write what `attn run` writes.
//!
//! The command line and Python's `attn.run` are thin layers over [`run`]; a Rust program that
//! calls it gets the same track, byte for byte, as `attn run` with the same options.
//!
//! ```no_run
//! use attn_io::pipeline::{Outputs, RunRequest, run};
//! let request = RunRequest::new("session.mcap", "room.ply").targets("targets.json");
//! let runs = run(&request, Some(&Outputs::new("results")), &mut ())?;
//! for t in &runs[0].result.ledger.targets {
//!     println!("{}: {:.1} s over {} visits", t.name, t.dwell_s, t.visits);
//! }
//! # Ok::<(), attn_io::Error>(())
//! ```

use std::path::{Path, PathBuf};
use std::sync::Arc;

use attn_core::pipeline::{Pipeline, RunOptions};
use attn_core::{FovParams, FrameStatus, GaussianMixture, HeadPose, PointCloud, ProtocolParams, ProtocolResult, Start};

use crate::cloud::Cloud;
use crate::error::{Error, Place, Result};
use crate::poses::{PoseLog, PoseOptions, read_poses};
use crate::report::Report;
use crate::write::{
    DataLoss, FrameCounts, ModelSummary, PosesSummary, ProtocolConfig, RunConfig, RunSummary, SceneSummary, TrackRow,
    TrackTable, Transitions, VizInput, write_json, write_track_csv, write_track_jsonl, write_visits_csv, write_viz,
};

/// How tracking starts.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub enum StartFrom {
    /// Fit the mixture on the training window (the paper's protocol).
    #[default]
    Train,
    /// Start from a model.json written by an earlier run or by `attn fit`.
    Model(PathBuf),
    /// Track the named targets directly, without a mixture.
    NamedTargets,
}

/// Everything [`run`] reads, and how it runs.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRequest {
    /// The head-pose log (file or rosbag2 folder).
    pub poses: PathBuf,
    /// How to read it.
    pub pose_options: PoseOptions,
    /// The scene's point cloud (or mesh).
    pub scene: PathBuf,
    /// A mesh scene is sampled at this many points per square metre.
    pub points_per_m2: f64,
    /// Named targets (targets.json).
    pub targets: Option<PathBuf>,
    /// Fit, start from a model, or track the targets.
    pub start: StartFrom,
    /// The pipeline's options (attn's evaluated defaults unless changed).
    pub options: RunOptions,
}

impl RunRequest {
    /// A run of `poses` over `scene` with every default.
    pub fn new(poses: impl Into<PathBuf>, scene: impl Into<PathBuf>) -> Self {
        RunRequest {
            poses: poses.into(),
            pose_options: PoseOptions::default(),
            scene: scene.into(),
            points_per_m2: crate::cloud::mesh::DEFAULT_POINTS_PER_M2,
            targets: None,
            start: StartFrom::Train,
            options: RunOptions::default(),
        }
    }

    /// With named targets.
    pub fn targets(mut self, path: impl Into<PathBuf>) -> Self {
        self.targets = Some(path.into());
        self
    }

    /// With these options.
    pub fn options(mut self, options: RunOptions) -> Self {
        self.options = options;
        self
    }
}

/// The format of the per-frame track.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TrackFormat {
    /// track.csv.
    #[default]
    Csv,
    /// track.jsonl, one object per frame.
    Jsonl,
}

/// Where and what [`run`] writes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Outputs {
    /// The folder (one sub-folder `face_<id>` per face when an OpenFace log has several).
    pub dir: PathBuf,
    /// The track's format.
    pub format: TrackFormat,
    /// Also write viz.mcap (for Foxglove).
    pub viz: bool,
    /// Also draw the pictures ([`crate::render`]: map_top.png, map_view.png, timeline.png,
    /// dwell.png).
    pub pictures: bool,
}

impl Outputs {
    /// Every output, the track as CSV, into `dir`.
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Outputs { dir: dir.into(), format: TrackFormat::Csv, viz: true, pictures: true }
    }
}

/// What a run tells as it goes: notes on what was read, and progress.
pub trait Observer {
    /// A line for a person to read (what was read, what was skipped).
    fn note(&mut self, _text: &str) {}
    /// `done` of `total` frames tracked.
    fn progress(&mut self, _done: usize, _total: usize) {}
}

/// Says nothing.
impl Observer for () {}

/// The result of [`run`] on one person's poses (serialisable, for the workers of a
/// distributed engine).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FaceRun {
    /// OpenFace's `face_id`, when the log tracks several faces.
    pub face_id: Option<u32>,
    /// The `person` column's value, for a pose table of several people.
    #[serde(default)]
    pub person: Option<String>,
    /// What the protocol produced.
    pub result: ProtocolResult,
    /// The files written (empty without [`Outputs`]).
    pub written: Vec<PathBuf>,
    /// What was skipped or repaired reading the poses and the scene.
    pub report: Report,
}

impl FaceRun {
    /// Whether some input was skipped (the CLI's exit code 3).
    pub fn lost_data(&self) -> bool {
        self.report.lost_data()
    }

    /// The per-frame track, as track.csv holds it.
    pub fn track(&self) -> TrackTable {
        track_table(&self.result)
    }
}

/// A run needs poses, and a training window with some: an error that says so, instead of the
/// map's "all attention weights are zero".
fn check_poses_to_train(path: &Path, log: &PoseLog, protocol: &attn_core::ProtocolParams) -> Result<()> {
    let who = log.face_id.map(|f| format!(" (face {f})")).or_else(|| log.person.as_ref().map(|p| format!(" ({p})")));
    let who = who.unwrap_or_default();
    let Some(first_pose) = log.poses.iter().find(|p| p.has_pose()) else {
        let lost = if log.report.lost_data() { format!(": {}", log.report) } else { String::new() };
        return Err(Error::Empty {
            path: path.to_path_buf(),
            what: format!("none of the {} frames{who} has a usable pose{lost}", log.poses.len()),
        });
    };
    if matches!(protocol.start, Start::Train) {
        let first = log.poses[0].timestamp_ns;
        let end = first.saturating_add((protocol.train_seconds * 1e9) as u64);
        if first_pose.timestamp_ns >= end {
            return Err(Error::Empty {
                path: path.to_path_buf(),
                what: format!(
                    "no frame{who} of the training window (the first {} s) has a pose; the first pose comes {:.3} s \
                     after the first frame: lengthen --train-seconds, or start from a model (--model) or the named \
                     targets",
                    protocol.train_seconds,
                    (first_pose.timestamp_ns - first) as f64 * 1e-9
                ),
            });
        }
    }
    Ok(())
}

/// Reads the inputs, runs the protocol on each person's poses and, with `outputs`, writes
/// track, model, summary, attention map and (unless turned off) viz.mcap.
///
/// # Errors
/// A file that cannot be read (the readers' errors), [`Error::Options`] for an option out of
/// range, [`Error::Core`] when the protocol cannot run on these inputs, or a write error.
pub fn run(request: &RunRequest, outputs: Option<&Outputs>, observer: &mut dyn Observer) -> Result<Vec<FaceRun>> {
    if let Some(o) = outputs {
        check_writable(&o.dir)?;
    }
    let clock = std::time::Instant::now();
    let (targets, targets_frame) = match &request.targets {
        Some(p) => {
            let t = crate::targets::read_targets(p)?;
            (t.targets, Some(t.frame_id).filter(|f| !f.is_empty()))
        }
        None => (Vec::new(), None),
    };
    let mut logs = read_pose_logs(&request.poses, &request.pose_options, observer)?;
    // a TF chain read to its root while the targets name another frame of the tree: the poses
    // are read again in the targets' frame (the TF tree links the two)
    if let (Some(scene), Some(head), None) =
        (&targets_frame, &request.pose_options.frame, &request.pose_options.world_frame)
        && logs.iter().any(|l| l.frame_id.as_ref().is_some_and(|f| f != scene))
    {
        let options = PoseOptions { world_frame: Some(scene.clone()), ..request.pose_options.clone() };
        if let Ok(again) = read_poses(&request.poses, &options) {
            observer.note(&format!("poses: the TF chain {scene} → {head}, the targets' frame"));
            logs = again;
        }
    }
    let (cloud, index) = read_scene(&request.scene, request.points_per_m2, observer)?;
    let read_s = clock.elapsed().as_secs_f64();
    let Pipeline { fov: fov_params, mut protocol } =
        request.options.build(index.bounds()).map_err(|source| Error::Options { source })?;
    protocol.start = match &request.start {
        StartFrom::Train => Start::Train,
        StartFrom::Model(path) => Start::Model { model: Box::new(read_model(path)?) },
        StartFrom::NamedTargets => Start::NamedTargets,
    };
    let fov = fov_params.check().map_err(|source| Error::Options { source })?;
    let config = RunConfig::new(&request.options, &fov_params, &protocol);
    for log in &logs {
        check_poses_to_train(&request.poses, log, &protocol)?;
    }
    let several = logs.len() > 1;
    let mut runs = Vec::with_capacity(logs.len());
    for log in &logs {
        let result = attn_core::run_protocol_with_progress(
            index.clone(),
            fov,
            &log.poses,
            &targets,
            &protocol,
            &mut |done, total| observer.progress(done, total),
        )
        .map_err(|source| Error::Core { path: request.poses.clone(), source })?;
        let mut report = log.report.clone();
        report.merge(cloud.report.clone());
        // the targets and the poses should be in one frame; a name that differs is often the
        // same frame under two names (`map`, `world`), so it is said loudly, not refused
        if let (Some(poses), Some(scene)) = (&log.frame_id, &targets_frame)
            && poses != scene
        {
            let text = format!(
                "the poses are in frame `{poses}` but the targets in `{scene}`: if these differ, give the poses in the \
                 targets' frame (a TF chain with --world-frame, or --camera-pose for OpenFace)"
            );
            observer.note(&format!("warning: {text}"));
            report.note(&text);
        }
        let written = match outputs {
            Some(o) => {
                let dir = match (several, log.face_id, &log.person) {
                    (true, Some(f), _) => o.dir.join(format!("face_{f}")),
                    (true, None, Some(p)) => o.dir.join(format!("person_{}", file_safe(p))),
                    _ => o.dir.clone(),
                };
                let inputs = Inputs {
                    read_s,
                    poses_file: &request.poses,
                    log,
                    scene_file: &request.scene,
                    points: &cloud.points,
                    finite_points: index.len(),
                    fov: &fov_params,
                    config: config.clone(),
                    report: &report,
                };
                let clock = std::time::Instant::now();
                let written = write_outputs(&dir, &inputs, &result, o)?;
                // `attn run -v` shows it (summary.json has all but the writing)
                log::info!(
                    "times: reading {read_s:.2} s, {}, writing {:.2} s",
                    phases(&result.times),
                    clock.elapsed().as_secs_f64()
                );
                written
            }
            None => Vec::new(),
        };
        if report.lost_data() {
            observer.note(&format!("warning: input was skipped ({report}); summary.json lists it"));
        }
        runs.push(FaceRun { face_id: log.face_id, person: log.person.clone(), result, written, report });
    }
    Ok(runs)
}

/// A name made safe as a file or folder name: letters, digits, `-`, `_` and `.` kept, the rest `_`.
pub fn file_safe(name: &str) -> String {
    name.chars().map(|c| if c.is_alphanumeric() || matches!(c, '-' | '_' | '.') { c } else { '_' }).collect()
}

/// Reads the pose log(s), as [`read_poses`], and notes what was read.
///
/// # Errors
/// The readers' errors.
pub fn read_pose_logs(path: &Path, options: &PoseOptions, observer: &mut dyn Observer) -> Result<Vec<PoseLog>> {
    let logs = read_poses(path, options)?;
    for l in &logs {
        observer.note(&format!(
            "poses: {} frames ({} with a pose) from {} [{} axes]",
            l.poses.len(),
            l.with_pose(),
            l.source,
            l.head_axes
        ));
        if l.report.lost_data() || !l.report.notes.is_empty() {
            observer.note(&format!("poses: {}", l.report));
        }
    }
    Ok(logs)
}

/// Reads the scene (a mesh sampled at `points_per_m2`) and indexes it.
///
/// # Errors
/// The cloud readers' errors; [`Error::Core`] for a cloud with no finite point.
pub fn read_scene(path: &Path, points_per_m2: f64, observer: &mut dyn Observer) -> Result<(Cloud, Arc<PointCloud>)> {
    let cloud = crate::cloud::read_cloud_with(path, points_per_m2)?;
    let index = PointCloud::new(&cloud.points).map_err(|source| Error::Core { path: path.to_path_buf(), source })?;
    observer.note(&format!(
        "scene: {} points ({} finite) from {} [{}]",
        cloud.points.len(),
        index.len(),
        path.display(),
        cloud.format
    ));
    Ok((cloud, Arc::new(index)))
}

/// Reads a model.json (written by `attn run`, `attn fit` or [`write_json`]).
///
/// # Errors
/// [`Error::Read`], or [`Error::Parse`] naming the line for a file that is not an attn model.
pub fn read_model(path: &Path) -> Result<GaussianMixture> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::read(path, e))?;
    serde_json::from_str(&text).map_err(|e| {
        Error::parse(
            path,
            Place::Line(e.line() as u64),
            format!("not an attn model (model.json): {}", crate::error::serde_message(&e)),
        )
    })
}

/// The per-frame track of a protocol run.
pub fn track_table(r: &ProtocolResult) -> TrackTable {
    let width = r.names.len();
    let rows = r
        .frames
        .iter()
        .enumerate()
        .map(|(i, f)| TrackRow {
            timestamp_ns: f.timestamp_ns,
            // no evidence (no pose, nothing in view): no target, which differs from `none`
            target: if f.status == FrameStatus::Ok { r.names[r.target_names[i]].clone() } else { String::new() },
            confidence: f.confidence,
            state: f.status.name().to_owned(),
            posterior: r.posteriors[i * width..(i + 1) * width].to_vec(),
        })
        .collect();
    TrackTable { names: r.names.clone(), rows }
}

/// The protocol's phases in words, for a note.
fn phases(t: &attn_core::protocol::PhaseTimes) -> String {
    format!(
        "eye lead {:.2} s, training map {:.2} s, fit {:.2} s, head–eye calibration {:.2} s, tracking {:.2} s, refits \
         {:.2} s, tables {:.2} s",
        t.lead_s, t.training_map_s, t.fit_s, t.calibration_s, t.tracking_s, t.refits_s, t.finish_s
    )
}

/// What a run read, for the summary and the viz.
#[derive(Debug)]
pub struct Inputs<'a> {
    /// Seconds spent reading the inputs.
    pub read_s: f64,
    /// The pose file as given.
    pub poses_file: &'a Path,
    /// The log read from it.
    pub log: &'a PoseLog,
    /// The scene file as given.
    pub scene_file: &'a Path,
    /// The scene's points, in file order.
    pub points: &'a [[f32; 3]],
    /// How many of them are finite.
    pub finite_points: usize,
    /// The field of view.
    pub fov: &'a FovParams,
    /// The configuration, for the summary.
    pub config: RunConfig,
    /// What was skipped reading.
    pub report: &'a Report,
}

/// Writes every output into `dir`; returns the files written. Each file is written whole
/// into a staging folder inside `dir` first and then renamed into place, so that a run stopped
/// mid-write leaves the previous outputs or the new ones, never a half-written file.
///
/// # Errors
/// [`Error::Write`].
pub fn write_outputs(dir: &Path, inputs: &Inputs<'_>, r: &ProtocolResult, outputs: &Outputs) -> Result<Vec<PathBuf>> {
    write_set(dir, |staging| write_outputs_into(staging, inputs, r, outputs))
}

/// The staging folders being written, so that an interrupted process can remove them
/// ([`remove_staging`]).
static STAGING: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

/// A staging folder registered in [`STAGING`] while it lives.
struct Staging(PathBuf);

impl Staging {
    fn register(path: &Path) -> Staging {
        if let Ok(mut s) = STAGING.lock() {
            s.push(path.to_path_buf());
        }
        Staging(path.to_path_buf())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if let Ok(mut s) = STAGING.lock() {
            s.retain(|p| p != &self.0);
        }
    }
}

/// Removes the staging folders of writes in progress: what a process that is stopped (Ctrl-C)
/// calls before it exits, so that it leaves no half-written files. Outputs already renamed into
/// place stay; their folder has no manifest.json ([`write_set`] removes it first), so it reads
/// as not whole. Returns the folders removed.
pub fn remove_staging() -> Vec<PathBuf> {
    let folders = STAGING.lock().map(|mut s| std::mem::take(&mut *s)).unwrap_or_default();
    for f in &folders {
        let _ = std::fs::remove_dir_all(f);
    }
    folders
}

/// Checks, before any work, that the outputs can be written into `dir`: a file is created there
/// and removed (and the folder, when this made it, so that a run that fails later leaves
/// nothing behind).
///
/// # Errors
/// [`Error::Write`] naming the folder.
pub fn check_writable(dir: &Path) -> Result<()> {
    let existed = dir.is_dir();
    std::fs::create_dir_all(dir).map_err(|e| Error::write(dir, e))?;
    let probe = dir.join(format!(".attn-probe-{}", std::process::id()));
    let written = std::fs::write(&probe, b"").map_err(|e| Error::write(dir, e));
    let _ = std::fs::remove_file(&probe);
    if !existed {
        let _ = std::fs::remove_dir(dir);
    }
    written
}

/// [`write_staged`], then `manifest.json` listing the files with their sizes and hashes
/// ([`crate::manifest`]), written last: a folder whose manifest checks out holds a whole set.
/// Returns the files, the manifest last.
///
/// # Errors
/// As [`write_staged`].
pub fn write_set(dir: &Path, write: impl FnOnce(&Path) -> Result<Vec<PathBuf>>) -> Result<Vec<PathBuf>> {
    // the previous set's manifest goes first: while the files are replaced, the folder is not whole
    let _ = std::fs::remove_file(dir.join(crate::manifest::MANIFEST));
    let mut files = write_staged(dir, write)?;
    files.push(crate::manifest::write(dir, &files)?);
    Ok(files)
}

/// Runs `write` on a staging folder inside `dir`, then renames each file it returns into
/// `dir`: a run stopped mid-write leaves the previous outputs or the new ones, never a
/// half-written file, and no staging folder on an error.
///
/// # Errors
/// `write`'s errors, or [`Error::Write`].
pub fn write_staged(dir: &Path, write: impl FnOnce(&Path) -> Result<Vec<PathBuf>>) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| Error::write(dir, e))?;
    let staging = dir.join(format!(".attn-writing-{}", std::process::id()));
    std::fs::create_dir_all(&staging).map_err(|e| Error::write(&staging, e))?;
    let _registered = Staging::register(&staging);
    let staged = write(&staging);
    let result = staged.and_then(|files| {
        files
            .iter()
            .map(|f| {
                let target = dir.join(f.file_name().unwrap_or_default());
                // a folder of outputs (heat maps) replaces the previous run's whole
                if f.is_dir() && target.is_dir() {
                    std::fs::remove_dir_all(&target).map_err(|e| Error::write(&target, e))?;
                }
                std::fs::rename(f, &target).map_err(|e| Error::write(&target, e))?;
                Ok(target)
            })
            .collect::<Result<Vec<PathBuf>>>()
    });
    let _ = std::fs::remove_dir_all(&staging);
    result
}

fn write_outputs_into(dir: &Path, inputs: &Inputs<'_>, r: &ProtocolResult, outputs: &Outputs) -> Result<Vec<PathBuf>> {
    let (format, viz) = (outputs.format, outputs.viz);
    std::fs::create_dir_all(dir).map_err(|e| Error::write(dir, e))?;
    let mut written = Vec::new();
    let track = track_table(r);
    let track_path = dir.join(match format {
        TrackFormat::Csv => "track.csv",
        TrackFormat::Jsonl => "track.jsonl",
    });
    match format {
        TrackFormat::Csv => write_track_csv(&track_path, &track)?,
        TrackFormat::Jsonl => write_track_jsonl(&track_path, &track)?,
    }
    written.push(track_path);
    let p = dir.join("visits.csv");
    write_visits_csv(&p, &r.ledger.visits)?;
    written.push(p);
    if let Some(model) = &r.model {
        let p = dir.join("model.json");
        write_json(&p, model)?;
        written.push(p);
    }
    let p = dir.join("summary.json");
    write_json(&p, &summary(inputs, r))?;
    written.push(p);
    let p = dir.join("attention_map.ply");
    crate::cloud::write_ply_with_attention(&p, inputs.points, &r.full_map)?;
    written.push(p);
    if viz {
        let p = dir.join("viz.mcap");
        let poses: &[HeadPose] = &inputs.log.poses;
        write_viz(
            &p,
            &VizInput {
                points: inputs.points,
                attention: &r.full_map,
                model: r.model.as_ref(),
                poses,
                fov: inputs.fov,
                track: &track,
                snapshots: &r.map_snapshots,
            },
        )?;
        written.push(p);
    }
    if outputs.pictures {
        let pictures = crate::render::Pictures {
            points: inputs.points,
            attention: &r.full_map,
            model: r.model.as_ref(),
            track: &track,
            targets: &r.ledger.targets,
            none_s: r.ledger.none_s,
            view: mean_view(&inputs.log.poses),
            labels: None,
        };
        written.extend(crate::render::render(dir, &pictures)?);
    }
    Ok(written)
}

/// The mean head pose as a viewpoint: the mean position and the mean line of sight of the
/// frames with a pose.
pub fn mean_view(poses: &[HeadPose]) -> Option<crate::render::Viewpoint> {
    let mut mean = MeanView::default();
    poses.iter().for_each(|p| mean.add(p));
    mean.view()
}

/// [`mean_view`] of a stream, a pose at a time.
#[derive(Debug, Clone, Default)]
pub struct MeanView {
    position: [f64; 3],
    forward: [f64; 3],
    n: usize,
}

impl MeanView {
    /// Adds a pose (a frame without one adds nothing).
    pub fn add(&mut self, pose: &HeadPose) {
        let Some(iso) = pose.world_from_head.as_ref() else { return };
        let sight = iso.rotation * attn_core::math::Vec3::z();
        for a in 0..3 {
            self.position[a] += f64::from(iso.translation.vector[a]);
            self.forward[a] += f64::from(sight[a]);
        }
        self.n += 1;
    }

    /// The mean so far; `None` before a frame with a pose.
    pub fn view(&self) -> Option<crate::render::Viewpoint> {
        let n = self.n as f64;
        (self.n > 0).then(|| crate::render::Viewpoint { position: self.position.map(|v| v / n), forward: self.forward })
    }
}

/// The contents of `summary.json`.
pub fn summary(inputs: &Inputs<'_>, r: &ProtocolResult) -> RunSummary {
    let count = |s: FrameStatus| r.frames.iter().filter(|f| f.status == s).count() as u64;
    let no_pose = count(FrameStatus::NoPose);
    summary_of(
        inputs,
        &RunFacts {
            frames: FrameCounts {
                total: r.frames.len() as u64,
                with_pose: r.frames.len() as u64 - no_pose,
                no_pose,
                empty_view: count(FrameStatus::EmptyView),
            },
            model: r.model.as_ref(),
            ledger: &r.ledger,
            slices: r.slices.clone(),
            refits: r.refits.clone(),
            head_eye: r.head_eye,
            map_sight: r.map_sight,
            view: mean_view(&inputs.log.poses),
            times: r.times,
        },
    )
}

/// What `summary.json` reports of a run beside its inputs: gathered from a batch run's result
/// ([`summary`]), or frame by frame by a live one (`attn live --out`).
#[derive(Debug)]
pub struct RunFacts<'a> {
    /// The frames, by status.
    pub frames: FrameCounts,
    /// The model tracked, if any.
    pub model: Option<&'a GaussianMixture>,
    /// The STAM ledger over the frames.
    pub ledger: &'a attn_core::tracker::LedgerSummary,
    /// The gradient slices of the whole map.
    pub slices: Vec<attn_core::attention::Slice>,
    /// The refits after the first fit.
    pub refits: Vec<attn_core::protocol::RefitRecord>,
    /// The head–eye model, if one was fitted.
    pub head_eye: Option<attn_core::HeadEyeModel>,
    /// The line of sight the map followed.
    pub map_sight: attn_core::MapSight,
    /// The mean head pose ([`mean_view`]).
    pub view: Option<crate::render::Viewpoint>,
    /// The protocol's phases.
    pub times: attn_core::protocol::PhaseTimes,
}

/// `summary.json` from a run's inputs and facts.
pub fn summary_of(inputs: &Inputs<'_>, facts: &RunFacts<'_>) -> RunSummary {
    let l = facts.ledger;
    RunSummary {
        attn_version: env!("CARGO_PKG_VERSION").to_owned(),
        poses: PosesSummary {
            file: inputs.poses_file.to_path_buf(),
            source: inputs.log.source.clone(),
            head_axes: inputs.log.head_axes.to_string(),
            frame_id: inputs.log.frame_id.clone(),
        },
        frames: facts.frames.clone(),
        scene: SceneSummary {
            file: inputs.scene_file.to_path_buf(),
            points: inputs.points.len(),
            finite_points: inputs.finite_points,
        },
        model: facts.model.map(|m| ModelSummary {
            k: m.k(),
            converged: m.report.converged,
            iterations: m.report.iterations,
            names: m.names().iter().map(|s| (*s).to_owned()).collect(),
            log_likelihood: m.report.log_likelihood,
            bic: m.report.bic,
            warnings: m.report.warnings.clone(),
        }),
        targets: l.targets.clone(),
        none_s: l.none_s,
        unknown_s: l.unknown_s,
        no_pose_s: l.no_pose_s,
        gaps: l.gaps,
        duration_s: l.duration_s,
        transitions: Transitions { names: l.transition_names.clone(), counts: l.transitions.clone() },
        slices: facts.slices.clone(),
        refits: facts.refits.clone(),
        head_eye: facts.head_eye,
        map_sight: facts.map_sight,
        view: facts.view,
        times: crate::write::Times { read_s: inputs.read_s, protocol: facts.times },
        config: inputs.config.clone(),
        data_loss: DataLoss::from(inputs.report),
    }
}

impl RunConfig {
    /// The configuration of a run, as summary.json records it.
    pub fn new(options: &RunOptions, fov: &FovParams, protocol: &ProtocolParams) -> Self {
        RunConfig {
            options: options.clone(),
            fov: *fov,
            protocol: ProtocolConfig {
                train_seconds: protocol.train_seconds,
                gmm: protocol.gmm.clone(),
                tracker: protocol.tracker,
                refit: protocol.refit,
                eye_lead_s: protocol.eye_lead_s,
                settle_speed_deg_s: protocol.settle_speed_deg_s,
                map: protocol.map,
                start: match &protocol.start {
                    Start::Train => "train",
                    Start::Model { .. } => "model",
                    Start::NamedTargets => "named_targets",
                }
                .to_owned(),
            },
            paper: options.paper,
        }
    }
}
