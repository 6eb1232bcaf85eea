//! `summary.json`: what a run found, per target, and what it skipped.
//!
//! Keys: `attn_version`; `poses` (file, source, head_axes, `frames` counts); `scene` (file,
//! points, finite_points); `model` (k, converged, iterations, names, log_likelihood, bic,
//! warnings); `targets` (per target: name, state, first_view_s, first_attended_s, dwell_s,
//! visits, share); `none_s`, `unknown_s`, `no_pose_s`, `gaps`,
//! `duration_s`; `transitions` (names, counts[from][to]);
//! `slices` (STAM gradient slices of the whole-log map); `refits`; `head_eye` (the fitted
//! head–eye model, with sight evidence); `data_loss` (lost, skipped
//! records by kind with examples, notes).

use std::path::Path;

use attn_core::tracker::TargetSummary;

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
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunSummary {
    /// The attn version that wrote it.
    pub attn_version: String,
    /// The pose file and what was read from it.
    pub poses: serde_json::Value,
    /// Frame counts.
    pub frames: FrameCounts,
    /// The scene.
    pub scene: serde_json::Value,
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
    /// `{names, counts}`.
    pub transitions: serde_json::Value,
    /// Gradient slices.
    pub slices: serde_json::Value,
    /// Refits.
    pub refits: serde_json::Value,
    /// The head–eye model fitted for sight evidence (the head's share of gaze shifts, the
    /// eyes' elevation), if one was.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub head_eye: Option<attn_core::HeadEyeModel>,
    /// The configuration used.
    pub config: serde_json::Value,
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
