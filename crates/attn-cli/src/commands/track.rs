//! `attn track`: frame by frame, with a model or named targets: `attn run` without a training
//! window, without refits and without viz.mcap.

use std::io::Write;

use anyhow::Result;
use attn_core::pipeline::RunOptions;
use attn_io::pipeline::{FaceRun, Outputs, RunRequest, StartFrom};

use crate::cli::TrackCmdArgs;
use crate::commands::Outcome;
use crate::context::{Ctx, Progress};
use crate::output::print_report;

pub fn run(ctx: &Ctx, args: TrackCmdArgs) -> Result<Outcome> {
    let mut options = RunOptions { refit_every: 0.0, ..RunOptions::default() };
    args.fov.apply(&mut options);
    args.track.apply(&mut options);
    let request = RunRequest {
        poses: args.poses.poses.clone(),
        pose_options: args.poses.options()?,
        scene: args.scene.clone(),
        points_per_m2: args.points_per_m2,
        targets: args.targets.clone(),
        start: args.model.clone().map_or(StartFrom::NamedTargets, StartFrom::Model),
        options,
    };
    let outputs = Outputs { dir: args.out.clone(), format: args.format.into(), viz: false, pictures: false };
    let mut observer = Progress::new(ctx, "tracking");
    let runs = attn_io::pipeline::run(&request, Some(&outputs), &mut observer)?;
    observer.finish();
    let mut out = std::io::stdout().lock();
    for r in &runs {
        print_report(&r.result, &mut out)?;
        writeln!(out, "wrote {}", r.written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "))?;
    }
    Ok(Outcome::from_loss(runs.iter().any(FaceRun::lost_data)))
}
