//! `attn run`: the protocol end to end.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use attn_core::{ProtocolResult, Start, run_protocol_with_progress};

use crate::cli::RunArgs;
use crate::commands::{Outcome, load};
use crate::context::Ctx;
use crate::options::pipeline;
use crate::output::{Inputs, print_report, write_all};

/// The protocol's result on one person's poses.
#[derive(Debug)]
pub struct FaceRun {
    /// OpenFace's `face_id`, when the log tracks several faces.
    pub face_id: Option<u32>,
    /// What the protocol produced.
    pub result: ProtocolResult,
    /// The files written (empty when not writing).
    pub written: Vec<PathBuf>,
    /// Whether some input was skipped.
    pub lost: bool,
}

pub fn run(ctx: &Ctx, args: RunArgs) -> Result<Outcome> {
    let runs = execute(ctx, &args, true)?;
    let several = runs.len() > 1;
    let mut out = std::io::stdout().lock();
    for r in &runs {
        if several {
            writeln!(out, "face {}:", r.face_id.unwrap_or(0))?;
        }
        if let Some(m) = &r.result.model {
            writeln!(out, "model: K = {} ({}), {} refits", m.k(), m.names().join(", "), r.result.refits.len())?;
        }
        print_report(&r.result, &mut out)?;
        writeln!(out, "wrote {}", r.written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "))?;
    }
    Ok(Outcome::from_loss(runs.iter().any(|r| r.lost)))
}

/// Reads the inputs, runs the protocol on each person's poses and, if `write`, writes the
/// outputs into `args.out` (one sub-folder per face when there are several).
pub fn execute(ctx: &Ctx, args: &RunArgs, write: bool) -> Result<Vec<FaceRun>> {
    let logs = load::poses(ctx, &args.poses)?;
    let (cloud, index) = load::scene(ctx, &args.scene)?;
    let targets = match &args.targets {
        Some(p) => {
            attn_io::targets::read_targets(p).with_context(|| format!("reading targets {}", p.display()))?.targets
        }
        None => Vec::new(),
    };
    let bounds = index.bounds();
    let mut pipe = pipeline(&args.fov, &args.gmm, &args.track, &args.protocol, args.paper, bounds)?;
    if let Some(m) = &args.model {
        let text = std::fs::read_to_string(m).with_context(|| format!("reading the model {}", m.display()))?;
        let model: attn_core::GaussianMixture =
            serde_json::from_str(&text).with_context(|| format!("parsing the model {}", m.display()))?;
        pipe.protocol.start = Start::Model { model: Box::new(model) };
    } else if args.no_gmm {
        pipe.protocol.start = Start::NamedTargets;
    }
    let fov = pipe.fov.check()?;
    let config = serde_json::json!({"fov": pipe.fov, "protocol": {
        "train_seconds": pipe.protocol.train_seconds, "gmm": pipe.protocol.gmm, "tracker": pipe.protocol.tracker,
        "refit": pipe.protocol.refit, "eye_lead_s": pipe.protocol.eye_lead_s, "map": pipe.protocol.map, "start": match &pipe.protocol.start {
            Start::Train => "train", Start::Model { .. } => "model", Start::NamedTargets => "named_targets" },
        "paper": args.paper }});
    let several = logs.len() > 1;
    let mut runs = Vec::with_capacity(logs.len());
    for log in &logs {
        let dir = match (several, log.face_id) {
            (true, Some(f)) => args.out.join(format!("face_{f}")),
            _ => args.out.clone(),
        };
        let bar = ctx.bar(log.poses.len() as u64, "tracking");
        let result =
            run_protocol_with_progress(index.clone(), fov, &log.poses, &targets, &pipe.protocol, &mut |done, total| {
                bar.set_length(total as u64);
                bar.set_position(done as u64);
            })
            .with_context(|| format!("running the protocol on {}", args.poses.poses.display()))?;
        bar.finish_and_clear();
        let report = load::merged(&[&log.report, &cloud.report]);
        let written = if write {
            let inputs = Inputs {
                poses_file: &args.poses.poses,
                pose_source: &log.source,
                head_axes: log.head_axes.to_string(),
                scene_file: &args.scene,
                points: &cloud.points,
                finite_points: index.len(),
                fov: &pipe.fov,
                poses: &log.poses,
                config: config.clone(),
                report: &report,
            };
            write_all(&dir, &inputs, &result, args.format, !args.no_viz)?
        } else {
            Vec::new()
        };
        if report.lost_data() {
            ctx.note(format!("warning: input was skipped ({report}); summary.json lists it"));
        }
        runs.push(FaceRun { face_id: log.face_id, result, written, lost: report.lost_data() });
    }
    Ok(runs)
}
