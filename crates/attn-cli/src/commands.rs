//! The subcommands: each `run(&Ctx, Args) -> Result<Outcome>`.

mod demo;
pub mod eval;
mod fit;
mod inspect;
mod map;
pub mod run;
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
        Command::Inspect(a) => inspect::run(ctx, a),
        Command::Simulate(a) => simulate::run(ctx, a),
        Command::Eval(a) => eval::run(ctx, a),
    }
}

/// Shared loading steps.
pub mod load {
    use std::path::Path;
    use std::sync::Arc;

    use anyhow::{Context, Result, bail};
    use attn_core::PointCloud;
    use attn_io::Report;
    use attn_io::cloud::{Cloud, read_cloud};
    use attn_io::poses::{PoseLog, read_poses};

    use crate::context::Ctx;
    use crate::options::PoseArgs;

    /// Reads the pose log(s), keeping one face if asked.
    pub fn poses(ctx: &Ctx, args: &PoseArgs) -> Result<Vec<PoseLog>> {
        let options = args.options()?;
        let mut logs = read_poses(&args.poses, &options)
            .with_context(|| format!("reading poses from {}", args.poses.display()))?;
        if let Some(id) = args.face_id {
            logs.retain(|l| l.face_id == Some(id));
            if logs.is_empty() {
                bail!("no face {id} in {}", args.poses.display());
            }
        }
        for l in &logs {
            ctx.note(format!(
                "poses: {} frames ({} with a pose) from {} [{} axes]",
                l.poses.len(),
                l.with_pose(),
                l.source,
                l.head_axes
            ));
            if l.report.lost_data() || !l.report.notes.is_empty() {
                ctx.note(format!("poses: {}", l.report));
            }
        }
        Ok(logs)
    }

    /// Reads the scene and indexes it.
    pub fn scene(ctx: &Ctx, path: &Path) -> Result<(Cloud, Arc<PointCloud>)> {
        let cloud = read_cloud(path).with_context(|| format!("reading the scene {}", path.display()))?;
        let index = PointCloud::new(&cloud.points).with_context(|| format!("indexing the scene {}", path.display()))?;
        ctx.note(format!(
            "scene: {} points ({} finite) from {} [{}]",
            cloud.points.len(),
            index.len(),
            path.display(),
            cloud.format
        ));
        Ok((cloud, Arc::new(index)))
    }

    /// Merges the reports of what was read.
    pub fn merged(reports: &[&Report]) -> Report {
        let mut all = Report::default();
        for r in reports {
            all.merge((*r).clone());
        }
        all
    }
}
