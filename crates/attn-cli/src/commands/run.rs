//! `attn run`: the protocol end to end, through [`attn_io::pipeline::run`].

use std::io::Write;

use anyhow::Result;
use attn_io::pipeline::{FaceRun, Outputs, RunRequest, StartFrom};

use crate::cli::RunArgs;
use crate::commands::Outcome;
use crate::context::{Ctx, Progress};
use crate::options::run_options;
use crate::output::print_report;

pub fn run(ctx: &Ctx, args: RunArgs) -> Result<Outcome> {
    let runs = execute(ctx, &args)?;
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
    Ok(Outcome::from_loss(runs.iter().any(FaceRun::lost_data)))
}

/// The library's request for these arguments.
pub fn request(args: &RunArgs) -> Result<RunRequest> {
    Ok(RunRequest {
        poses: args.poses.poses.clone(),
        pose_options: args.poses.options()?,
        scene: args.scene.clone(),
        points_per_m2: args.points_per_m2,
        targets: args.targets.clone(),
        start: match (&args.model, args.no_gmm) {
            (Some(m), _) => StartFrom::Model(m.clone()),
            (None, true) => StartFrom::NamedTargets,
            (None, false) => StartFrom::Train,
        },
        options: run_options(&args.fov, &args.gmm, &args.track, &args.protocol, args.paper),
    })
}

/// Runs the pipeline and writes the outputs into `args.out`.
pub fn execute(ctx: &Ctx, args: &RunArgs) -> Result<Vec<FaceRun>> {
    let request = request(args)?;
    let outputs =
        Outputs { dir: args.out.clone(), format: args.format.into(), viz: !args.no_viz, pictures: !args.no_pictures };
    let mut observer = Progress::new(ctx, "tracking");
    let runs = attn_io::pipeline::run(&request, Some(&outputs), &mut observer)?;
    observer.finish();
    Ok(runs)
}
