//! `summary.json`: what a run found, per target, and what it skipped.
//!
//! Keys: `attn_version`; `poses` (file, source, head_axes); `frames` (counts); `scene` (file,
//! points, finite_points); `model` (k, converged, iterations, names, log_likelihood, bic,
//! warnings); `targets` (per target: name, state, first_view_s, first_attended_s, dwell_s,
//! visits, share); `none_s`, `unknown_s`, `no_pose_s`, `gaps`,
//! `duration_s`; `transitions` (names, counts[from][to]);
//! `slices` (STAM gradient slices of the whole-log map); `refits`; `head_eye` (the fitted
//! head–eye model, with sight evidence); `map_sight` (the line of sight the map followed); `config` (the command, the options as given, and the
//! parameters they became); `data_loss` (lost, skipped records by kind with examples, notes).
//! `crates/attn-cli/tests/summary_schema.txt` lists every key path and its type; the CLI test
//! keeps the two in step.

use std::path::Path;

use std::path::PathBuf;

use attn_core::attention::Slice;
use attn_core::pipeline::RunOptions;
use attn_core::protocol::RefitRecord;
use attn_core::tracker::TargetSummary;
use attn_core::{FovParams, GmmParams, MapParams, Refit, TrackerParams};

use crate::error::{Error, Result};
use crate::report::Report;

/// Frame counts.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FrameCounts {
    /// All frames.
    pub total: u64,
    /// Frames with a pose.
    pub with_pose: u64,
    /// Frames without a pose (tracker failure, NaN).
    pub no_pose: u64,
    /// Frames with a pose but nothing in view.
    pub empty_view: u64,
}

/// The pose file and what was read from it.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PosesSummary {
    /// The file as given.
    pub file: PathBuf,
    /// What was read (format, topic and type, or frame chain).
    pub source: String,
    /// The axes convention of the source's head frame.
    pub head_axes: String,
    /// The frame the poses are in, when the log says (a message's `frame_id`, a TF chain's
    /// world frame, `camera` for OpenFace without `--camera-pose`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame_id: Option<String>,
}

/// The scene.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SceneSummary {
    /// The file as given.
    pub file: PathBuf,
    /// Points in the file.
    pub points: usize,
    /// Finite points (the others are dropped).
    pub finite_points: usize,
}

/// How often the tracked target changed from one to another.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Transitions {
    /// Row and column names: the targets, then `none`.
    pub names: Vec<String>,
    /// `counts[from][to]`.
    pub counts: Vec<Vec<u32>>,
}

/// The protocol's parameters, as used.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ProtocolConfig {
    /// The training window, seconds.
    pub train_seconds: f64,
    /// The mixture.
    pub gmm: GmmParams,
    /// The tracker.
    pub tracker: TrackerParams,
    /// Fit once or refit.
    pub refit: Refit,
    /// How far the eyes lead the head, seconds.
    pub eye_lead_s: f64,
    /// Head turns faster than this (°/s) are tracked from where they end (0: off).
    pub settle_speed_deg_s: f64,
    /// The training map.
    pub map: MapParams,
    /// `train`, `model` or `named_targets`.
    pub start: String,
}

/// Where a run's time went, seconds of wall time.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Times {
    /// Reading the poses, the scene (and indexing it) and the targets.
    pub read_s: f64,
    /// The protocol, by phase.
    pub protocol: attn_core::protocol::PhaseTimes,
}

/// The configuration of a run.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunConfig {
    /// The options as given (`attn run`'s flags, Python's keyword arguments).
    pub options: RunOptions,
    /// The field of view.
    pub fov: FovParams,
    /// The protocol.
    pub protocol: ProtocolConfig,
    /// Veronese et al.'s configuration.
    pub paper: bool,
}

/// The model, briefly.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ModelSummary {
    /// Components.
    pub k: usize,
    /// Whether EM converged.
    pub converged: bool,
    /// EM iterations.
    pub iterations: usize,
    /// Component names.
    pub names: Vec<String>,
    /// Final weighted log-likelihood.
    pub log_likelihood: f64,
    /// BIC of the chosen K.
    pub bic: f64,
    /// Fit warnings.
    pub warnings: Vec<String>,
}

/// What was lost while reading.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DataLoss {
    /// Whether anything was skipped.
    pub lost: bool,
    /// Skipped records by kind: `{kind: {count, examples}}`.
    pub skipped: serde_json::Value,
    /// Repairs that are not loss.
    pub notes: serde_json::Value,
}

impl From<&Report> for DataLoss {
    fn from(r: &Report) -> Self {
        DataLoss {
            lost: r.lost_data(),
            skipped: serde_json::to_value(&r.skipped).unwrap_or_default(),
            notes: serde_json::to_value(&r.notes).unwrap_or_default(),
        }
    }
}

/// The contents of `summary.json`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunSummary {
    /// The attn version that wrote it.
    pub attn_version: String,
    /// The pose file and what was read from it.
    pub poses: PosesSummary,
    /// Frame counts.
    pub frames: FrameCounts,
    /// The scene.
    pub scene: SceneSummary,
    /// The model (absent when tracking named targets without a GMM).
    pub model: Option<ModelSummary>,
    /// Per target.
    pub targets: Vec<TargetSummary>,
    /// Seconds attending none of the targets.
    pub none_s: f64,
    /// Seconds without evidence (no pose, nothing in view, gaps).
    pub unknown_s: f64,
    /// Seconds without a pose: frames without one and gaps between frames longer than 1.5
    /// frame periods.
    #[serde(default)]
    pub no_pose_s: f64,
    /// Gaps between frames longer than 1.5 frame periods.
    #[serde(default)]
    pub gaps: u64,
    /// Duration.
    pub duration_s: f64,
    /// Target changes.
    pub transitions: Transitions,
    /// Gradient slices of the whole-log map.
    pub slices: Vec<Slice>,
    /// Refits after the first fit.
    pub refits: Vec<RefitRecord>,
    /// The head–eye model fitted for sight evidence (the head's share of gaze shifts, the
    /// eyes' elevation), if one was.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub head_eye: Option<attn_core::HeadEyeModel>,
    /// The line of sight the attention map and the GMM followed: `eyes` (along the head–eye
    /// model's line of sight) or `head`.
    #[serde(default)]
    pub map_sight: attn_core::MapSight,
    /// The mean head pose (position and line of sight), from which map_view.png looks.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub view: Option<crate::render::Viewpoint>,
    /// Where the time went: reading the inputs, then the protocol's phases (seconds).
    #[serde(default)]
    pub times: Times,
    /// The configuration used.
    pub config: RunConfig,
    /// What was skipped.
    pub data_loss: DataLoss,
}

/// Writes any serialisable value as pretty JSON.
///
/// # Errors
/// [`Error::Write`].
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(|e| Error::write(path, std::io::Error::other(e)))?;
    std::fs::write(path, text + "\n").map_err(|e| Error::write(path, e))
}
