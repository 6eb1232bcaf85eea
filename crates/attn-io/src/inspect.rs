//! What a file holds, for `attn inspect`.

use std::path::Path;

use serde::Serialize;

use crate::error::{Error, Result};
use crate::mcap::{Kind, contents, readable_topics};
use crate::poses::{PoseOptions, read_poses};
use crate::report::Report;

/// A topic of an MCAP file and how attn can read it.
#[derive(Debug, Clone, Serialize)]
pub struct TopicReport {
    /// Topic.
    pub topic: String,
    /// Schema name.
    pub schema: String,
    /// Message encoding.
    pub encoding: String,
    /// Messages.
    pub messages: u64,
    /// `pose`, `tf`, `cloud` or `—`.
    pub attn_reads_as: String,
}

/// One person's frames in a pose file.
#[derive(Debug, Clone, Serialize)]
pub struct PoseReport {
    /// What was read.
    pub source: String,
    /// OpenFace face id.
    pub face_id: Option<u32>,
    /// A pose table's `person`.
    pub person: Option<String>,
    /// Frames.
    pub frames: usize,
    /// Frames with a pose.
    pub with_pose: usize,
    /// First and last time (ns).
    pub time_span_ns: Option<(u64, u64)>,
    /// Head axes the source was converted from.
    pub head_axes: String,
    /// Eye positions' bounding box (world).
    pub position_bounds: Option<([f32; 3], [f32; 3])>,
}

/// What a file holds.
#[derive(Debug, Clone, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Inspection {
    /// An MCAP log.
    Mcap {
        /// Topics.
        topics: Vec<TopicReport>,
        /// Log time span (ns).
        log_time_span_ns: Option<(u64, u64)>,
        /// Whether it has a summary section.
        has_summary: bool,
        /// The poses attn would read without options, when there is exactly one pose topic.
        poses: Option<PoseReport>,
    },
    /// A pose CSV/JSONL or OpenFace CSV.
    Poses {
        /// The flavour.
        flavour: String,
        /// One per person.
        people: Vec<PoseReport>,
    },
    /// A point cloud.
    Cloud {
        /// Format.
        format: String,
        /// Points in the file.
        points: usize,
        /// Finite points.
        finite_points: usize,
        /// Fields.
        fields: Vec<String>,
        /// Whether colours were found.
        colors: bool,
        /// Bounding box of the finite points.
        bounds: Option<([f32; 3], [f32; 3])>,
    },
    /// A targets file.
    Targets {
        /// Frame.
        frame_id: String,
        /// Target names and shapes.
        targets: Vec<String>,
    },
}

fn pose_report(log: &crate::poses::PoseLog) -> PoseReport {
    let eyes: Vec<[f32; 3]> = log.poses.iter().filter_map(|p| p.eye()).map(|e| [e.x, e.y, e.z]).collect();
    let bounds = eyes.first().map(|f| {
        eyes.iter()
            .fold((*f, *f), |(lo, hi), p| ([0, 1, 2].map(|a| lo[a].min(p[a])), [0, 1, 2].map(|a| hi[a].max(p[a]))))
    });
    PoseReport {
        source: log.source.clone(),
        face_id: log.face_id,
        person: log.person.clone(),
        frames: log.poses.len(),
        with_pose: log.with_pose(),
        time_span_ns: log.poses.first().zip(log.poses.last()).map(|(a, b)| (a.timestamp_ns, b.timestamp_ns)),
        head_axes: log.head_axes.to_string(),
        position_bounds: bounds,
    }
}

/// Describes a file, by extension: `.mcap`, `.csv`/`.jsonl` poses, `.ply`/`.pcd`/`.xyz` clouds,
/// `.json` targets.
///
/// # Errors
/// The readers' errors.
pub fn inspect(path: &Path) -> Result<(Inspection, Report)> {
    if path.is_dir() {
        // a rosbag2 bag folder: its first storage file (the others hold the same topics)
        let files = crate::sniff::bag_files(path)?;
        let (inspection, mut report) = inspect(&files[0])?;
        if files.len() > 1 {
            report.note(&format!("a bag of {} split files; this describes the first", files.len()));
        }
        return Ok((inspection, report));
    }
    let ext = crate::sniff::format_of(path)?;
    let mut report = Report::default();
    let inspection = match ext.as_str() {
        "mcap" | "db3" => {
            let c = if ext == "db3" { crate::mcap::db3::contents(path)? } else { contents(path, &mut report)? };
            let readable = readable_topics(&c.topics);
            let topics = c
                .topics
                .0
                .iter()
                .map(|t| {
                    let as_ = match readable.iter().find(|(n, _)| *n == t.topic) {
                        Some((_, k)) if k.is_tf() => "tf",
                        Some(_) => "pose",
                        None if matches!(t.schema.as_str(), "sensor_msgs/msg/PointCloud2" | "foxglove.PointCloud") => {
                            "cloud"
                        }
                        None => "—",
                    };
                    TopicReport {
                        topic: t.topic.clone(),
                        schema: t.schema.clone(),
                        encoding: t.encoding.clone(),
                        messages: t.messages,
                        attn_reads_as: as_.to_owned(),
                    }
                })
                .collect();
            let single_pose = readable.iter().filter(|(_, k): &&(String, Kind)| !k.is_tf()).count() == 1;
            let poses = if single_pose {
                read_poses(path, &PoseOptions::default()).ok().and_then(|l| l.first().map(pose_report))
            } else {
                None
            };
            Inspection::Mcap { topics, log_time_span_ns: c.log_time_span, has_summary: c.has_summary, poses }
        }
        "csv" | "jsonl" | "ndjson" => {
            let logs = read_poses(path, &PoseOptions::default())?;
            for l in &logs {
                report.merge(l.report.clone());
            }
            let flavour =
                logs.first().map_or_else(String::new, |l| l.source.split(' ').take(2).collect::<Vec<_>>().join(" "));
            Inspection::Poses { flavour, people: logs.iter().map(pose_report).collect() }
        }
        "ply" | "pcd" | "xyz" | "txt" | "pts" => {
            let c = crate::cloud::read_cloud(path)?;
            report.merge(c.report.clone());
            Inspection::Cloud {
                format: c.format.clone(),
                points: c.points.len(),
                finite_points: c.finite_count(),
                fields: c.fields.clone(),
                colors: c.colors.is_some(),
                bounds: c.bounds(),
            }
        }
        "json" => {
            let t = crate::targets::read_targets(path)?;
            let targets = t
                .targets
                .iter()
                .map(|t| {
                    let shape = match &t.shape {
                        attn_core::TargetShape::Box { center, size, .. } => format!("box {size:?} m at {center:?}"),
                        attn_core::TargetShape::Sphere { center, radius } => {
                            format!("sphere r = {radius} m at {center:?}")
                        }
                    };
                    format!("{}: {shape}{}", t.name, t.action.as_ref().map_or(String::new(), |a| format!(" ({a})")))
                })
                .collect();
            Inspection::Targets { frame_id: t.frame_id, targets }
        }
        _ => {
            return Err(Error::Unsupported {
                path: path.to_path_buf(),
                reason: format!("attn cannot inspect `.{ext}` files (mcap, csv, jsonl, ply, pcd, xyz, json)"),
            });
        }
    };
    Ok((inspection, report))
}
