//! The subcommands: each `run(&Ctx, Args) -> Result<Outcome>`.

mod batch;
mod demo;
pub mod eval;
mod fit;
mod inspect;
pub mod live;
mod map;
mod meeting;
mod render;
pub mod run;
mod screen;
pub mod simulate;
mod track;

use anyhow::Result;

use crate::cli::Command;
use crate::context::Ctx;

/// How a command finished.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Everything read and written.
    Success,
    /// Finished, but some input was skipped (exit code 3).
    Warnings,
}

impl Outcome {
    pub fn from_loss(lost: bool) -> Self {
        if lost { Outcome::Warnings } else { Outcome::Success }
    }
}

pub fn dispatch(ctx: &Ctx, command: Command) -> Result<Outcome> {
    match command {
        Command::Demo(a) => demo::run(ctx, a),
        Command::Run(a) => run::run(ctx, a),
        Command::Map(a) => map::run(ctx, a),
        Command::Fit(a) => fit::run(ctx, a),
        Command::Track(a) => track::run(ctx, a),
        Command::Live(a) => live::run(ctx, a),
        Command::Inspect(a) => inspect::run(ctx, a),
        Command::Render(a) => render::run(ctx, a),
        Command::Simulate(a) => simulate::run(ctx, a),
        Command::Meeting(a) => meeting::run(ctx, a),
        Command::Screen(a) => screen::run(ctx, a),
        Command::Eval(a) => eval::run(ctx, a),
        Command::Batch(a) => batch::run(ctx, a),
    }
}

/// Shared loading steps.
pub mod load {
    use std::path::Path;
    use std::sync::Arc;

    use anyhow::Result;
    use attn_core::PointCloud;
    use attn_io::cloud::Cloud;
    use attn_io::poses::PoseLog;

    use crate::context::Ctx;
    use crate::options::PoseArgs;

    /// Reads the pose log(s), keeping one face if asked.
    pub fn poses(ctx: &Ctx, args: &PoseArgs) -> Result<Vec<PoseLog>> {
        let options = args.options()?;
        Ok(attn_io::pipeline::read_pose_logs(&args.poses, &options, &mut crate::context::Progress::new(ctx, ""))?)
    }

    /// Reads the scene (a mesh sampled at `points_per_m2`) and indexes it.
    pub fn scene(ctx: &Ctx, path: &Path, points_per_m2: f64) -> Result<(Cloud, Arc<PointCloud>)> {
        Ok(attn_io::pipeline::read_scene(path, points_per_m2, &mut crate::context::Progress::new(ctx, ""))?)
    }
}
