//! `attn map`: an attention map over a log.

use std::io::Write;

use anyhow::{Context, Result, bail};
use attn_core::{AttentionMap, MapParams};

use crate::cli::MapCmdArgs;
use crate::commands::{Outcome, load};
use crate::context::Ctx;

pub fn run(ctx: &Ctx, args: MapCmdArgs) -> Result<Outcome> {
    let logs = load::poses(ctx, &args.poses)?;
    if logs.len() > 1 {
        bail!("{} holds {} faces: choose one with --face-id", args.poses.poses.display(), logs.len());
    }
    let (cloud, index) = load::scene(ctx, &args.scene, args.points_per_m2)?;
    let fov = args.fov.params()?.check()?;
    let params = MapParams { accumulation: args.map.accumulation(), occlusion: args.fov.occlusion(), parallel: true };
    let mut map = AttentionMap::new(index.clone(), fov, params).context("building the attention map")?;
    let log = &logs[0];
    let first = log.poses.first().map_or(0, |p| p.timestamp_ns);
    let until = args.until.map(|s| first.saturating_add((s * 1e9) as u64));
    let bar = ctx.bar(log.poses.len() as u64, "mapping");
    let (mut in_view, mut frames) = (0u64, 0u64);
    for (i, pose) in log.poses.iter().enumerate() {
        if until.is_some_and(|u| pose.timestamp_ns > u) {
            break;
        }
        let s = map.update(pose).with_context(|| format!("frame {i} of {}", args.poses.poses.display()))?;
        in_view += u64::from(s.points_in_view);
        frames += 1;
        if i % 256 == 0 {
            bar.set_position(i as u64);
        }
    }
    bar.finish_and_clear();
    let values = map.values();
    attn_io::cloud::write_ply_with_attention(&args.out, &cloud.points, &values)?;
    let totals = map.totals();
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "{frames} frames ({} without a pose, {} with nothing in view), {:.0} points in view per frame on average; {} points attended",
        totals.no_pose,
        totals.empty_view,
        in_view as f64 / frames.max(1) as f64,
        values.iter().filter(|v| **v > 0.0).count()
    )?;
    writeln!(out, "wrote {}", args.out.display())?;
    Ok(Outcome::from_loss(log.report.lost_data() || cloud.report.lost_data()))
}
