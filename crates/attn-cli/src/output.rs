//! Writing a run's results: track, model, summary, attention map, viz.mcap; and the short
//! report printed on stdout.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use attn_core::{FovParams, FrameStatus, ProtocolResult};
use attn_io::Report;
use attn_io::write::{
    DataLoss, FrameCounts, ModelSummary, RunSummary, TrackRow, TrackTable, VizInput, write_json, write_track_csv,
    write_track_jsonl, write_viz,
};

use crate::cli::TrackFormat;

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

/// What a run read, for the summary.
#[derive(Debug)]
pub struct Inputs<'a> {
    pub poses_file: &'a Path,
    pub pose_source: &'a str,
    pub head_axes: String,
    pub scene_file: &'a Path,
    pub points: &'a [[f32; 3]],
    pub finite_points: usize,
    pub fov: &'a FovParams,
    pub poses: &'a [attn_core::HeadPose],
    pub config: serde_json::Value,
    pub report: &'a Report,
}

/// Writes every output into `dir`; returns the files written.
pub fn write_all(
    dir: &Path,
    inputs: &Inputs<'_>,
    r: &ProtocolResult,
    format: TrackFormat,
    viz: bool,
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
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
    if let Some(model) = &r.model {
        let p = dir.join("model.json");
        write_json(&p, model)?;
        written.push(p);
    }
    let p = dir.join("summary.json");
    write_json(&p, &summary(inputs, r))?;
    written.push(p);
    let p = dir.join("attention_map.ply");
    attn_io::cloud::write_ply_with_attention(&p, inputs.points, &r.full_map)?;
    written.push(p);
    if viz {
        let p = dir.join("viz.mcap");
        write_viz(
            &p,
            &VizInput {
                points: inputs.points,
                attention: &r.full_map,
                model: r.model.as_ref(),
                poses: inputs.poses,
                fov: inputs.fov,
                track: &track,
            },
        )?;
        written.push(p);
    }
    Ok(written)
}

/// The contents of `summary.json`.
pub fn summary(inputs: &Inputs<'_>, r: &ProtocolResult) -> RunSummary {
    let l = &r.ledger;
    let count = |s: FrameStatus| r.frames.iter().filter(|f| f.status == s).count() as u64;
    RunSummary {
        attn_version: env!("CARGO_PKG_VERSION").to_owned(),
        poses: serde_json::json!({"file": inputs.poses_file, "source": inputs.pose_source, "head_axes": inputs.head_axes}),
        frames: FrameCounts {
            total: r.frames.len() as u64,
            with_pose: r.frames.len() as u64 - count(FrameStatus::NoPose),
            no_pose: count(FrameStatus::NoPose),
            empty_view: count(FrameStatus::EmptyView),
        },
        scene: serde_json::json!({"file": inputs.scene_file, "points": inputs.points.len(), "finite_points": inputs.finite_points}),
        model: r.model.as_ref().map(|m| ModelSummary {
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
        transitions: serde_json::json!({"names": l.transition_names, "counts": l.transitions}),
        slices: serde_json::to_value(&r.slices).unwrap_or_default(),
        refits: serde_json::to_value(&r.refits).unwrap_or_default(),
        head_eye: r.head_eye,
        config: inputs.config.clone(),
        data_loss: DataLoss::from(inputs.report),
    }
}

/// The short report on stdout: per target, dwell, share, visits, first view.
pub fn print_report(r: &ProtocolResult, out: &mut impl std::io::Write) -> std::io::Result<()> {
    let l = &r.ledger;
    writeln!(
        out,
        "{:<14} {:>9} {:>7} {:>7} {:>12} {:>14}",
        "target", "dwell s", "share", "visits", "first seen s", "first tracked s"
    )?;
    for t in &l.targets {
        let opt = |v: Option<f64>| v.map_or_else(|| "—".to_owned(), |v| format!("{v:.1}"));
        writeln!(
            out,
            "{:<14} {:>9.1} {:>6.1}% {:>7} {:>12} {:>14}",
            t.name,
            t.dwell_s,
            100.0 * t.share,
            t.visits,
            opt(t.first_view_s),
            opt(t.first_attended_s)
        )?;
    }
    writeln!(
        out,
        "{:<14} {:>9.1} {:>6.1}%",
        "none",
        l.none_s,
        if l.duration_s > 0.0 { 100.0 * l.none_s / l.duration_s } else { 0.0 }
    )?;
    writeln!(
        out,
        "{} frames ({} without a pose, {} with nothing in view) over {:.1} s; {:.1} s without a pose ({} gaps with no frame)",
        l.frames, l.frames_no_pose, l.frames_empty_view, l.duration_s, l.no_pose_s, l.gaps
    )
}
