//! `attn track`: frame by frame, with a model or named targets.

use std::io::Write;

use anyhow::{Context, Result};
use attn_core::{MapParams, ProtocolParams, Refit, Start, run_protocol_with_progress};

use crate::cli::TrackCmdArgs;
use crate::commands::{Outcome, load};
use crate::context::Ctx;
use crate::output::{Inputs, print_report, write_all};

pub fn run(ctx: &Ctx, args: TrackCmdArgs) -> Result<Outcome> {
    let logs = load::poses(ctx, &args.poses)?;
    let (cloud, index) = load::scene(ctx, &args.scene)?;
    let targets = match &args.targets {
        Some(p) => {
            attn_io::targets::read_targets(p).with_context(|| format!("reading targets {}", p.display()))?.targets
        }
        None => Vec::new(),
    };
    let fov_params = args.fov.params()?;
    let fov = fov_params.check()?;
    let mut protocol = ProtocolParams::paper();
    protocol.tracker = args.track.params();
    protocol.refit = Refit::Once;
    protocol.eye_lead_s = args.track.eye_lead()?;
    protocol.map = MapParams { occlusion: args.fov.occlusion(), ..MapParams::default() };
    protocol.start = match &args.model {
        Some(m) => {
            let text = std::fs::read_to_string(m).with_context(|| format!("reading the model {}", m.display()))?;
            Start::Model {
                model: serde_json::from_str(&text).with_context(|| format!("parsing the model {}", m.display()))?,
            }
        }
        None => Start::NamedTargets,
    };
    let mut lost = cloud.report.lost_data();
    let several = logs.len() > 1;
    for log in &logs {
        let dir = match (several, log.face_id) {
            (true, Some(f)) => args.out.join(format!("face_{f}")),
            _ => args.out.clone(),
        };
        let bar = ctx.bar(log.poses.len() as u64, "tracking");
        let result = run_protocol_with_progress(index.clone(), fov, &log.poses, &targets, &protocol, &mut |d, t| {
            bar.set_length(t as u64);
            bar.set_position(d as u64);
        })?;
        bar.finish_and_clear();
        let report = load::merged(&[&log.report, &cloud.report]);
        lost |= report.lost_data();
        let inputs = Inputs {
            poses_file: &args.poses.poses,
            pose_source: &log.source,
            head_axes: log.head_axes.to_string(),
            scene_file: &args.scene,
            points: &cloud.points,
            finite_points: index.len(),
            fov: &fov_params,
            poses: &log.poses,
            config: serde_json::json!({"fov": fov_params, "tracker": protocol.tracker, "eye_lead_s": protocol.eye_lead_s}),
            report: &report,
        };
        let written = write_all(&dir, &inputs, &result, args.format, false)?;
        let mut out = std::io::stdout().lock();
        print_report(&result, &mut out)?;
        writeln!(out, "wrote {}", written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "))?;
    }
    Ok(Outcome::from_loss(lost))
}
