//! `attn demo`: simulate an office session, run the pipeline, show what it found.

use std::io::Write;

use anyhow::Result;
use attn_sim::{Preset, SimParams, simulate};

use attn_io::pipeline::{FaceRun, Outputs, RunRequest};

use crate::cli::DemoArgs;
use crate::commands::Outcome;
use crate::commands::simulate::write_scenario;
use crate::context::Ctx;
use attn_core::eval::mean_displacement;
use attn_io::write::score_track as score;

pub fn run(ctx: &Ctx, args: DemoArgs) -> Result<Outcome> {
    let params = SimParams { minutes: args.minutes, ..SimParams::new(Preset::Office, args.seed) };
    let s = simulate(&params).map_err(|e| anyhow::anyhow!("{e}"))?;
    let input = args.out.join("input");
    let pose_file = write_scenario(&input, &s, false, false)?;
    ctx.note(format!(
        "simulated a {:.0}-minute office session (seed {}) into {}",
        args.minutes,
        args.seed,
        input.display()
    ));
    // from the files, as a user would, through the pipeline `attn run` uses
    let scene = input.join("scene.ply");
    let request = RunRequest::new(&pose_file, &scene).targets(input.join("targets.json"));
    let start = std::time::Instant::now();
    let mut runs = attn_io::pipeline::run(&request, Some(&Outputs::new(&args.out)), &mut ())?;
    let took = start.elapsed();
    let FaceRun { result, written, .. } = runs.remove(0);
    let targets = &s.targets;
    let frames = result.frames.len();
    let points = &s.points;
    let track = attn_io::pipeline::track_table(&result);
    let e = score(&track, &s.labels(), request.options.train_seconds);
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "attn demo: {} frames of head poses, {} scene points, tracked in {:.2} s",
        frames,
        points.len(),
        took.as_secs_f64()
    )?;
    if let Some(m) = &result.model {
        writeln!(out, "\ntargets found (GMM, K = {} by BIC) against the scene's objects:", m.k())?;
        let d = mean_displacement(m, targets, points);
        for t in targets {
            let found = m.components.iter().filter(|c| c.name == t.name).count();
            let dist = d.iter().find(|x| x.name == t.name).map_or_else(|| "not found".to_owned(), ToString::to_string);
            writeln!(out, "  {:<10} {} component(s), {dist}", t.name, found)?;
        }
        let none = m.components.iter().filter(|c| c.name == "none").count();
        writeln!(out, "  {:<10} {none} component(s) on walls, desk and floor", "none")?;
    }
    writeln!(out, "\ndwell per target:")?;
    crate::output::print_report(&result, &mut out)?;
    writeln!(out, "\nagreement with the truth after the {:.0} s training window:", request.options.train_seconds)?;
    writeln!(
        out,
        "  accuracy {:.3}, Cohen's κ {:.3} on frames with a trustworthy pose (κ {:.3} on all)",
        e.accuracy_valid, e.kappa_valid, e.kappa
    )?;
    writeln!(
        out,
        "  head-tracker failure {:.1} %, tracker failure {:.1} %, framework failure {:.1} %",
        e.head_tracker_failure_pct, e.tracker_failure_pct, e.framework_failure_pct
    )?;
    for t in &e.targets {
        writeln!(out, "  {:<10} κ {:.3}  recall {:.3}", t.name, t.kappa_valid, t.recall)?;
    }
    writeln!(out, "\nwrote {}", written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "))?;
    writeln!(
        out,
        "open {} in Foxglove to see the attention map, the targets and the head",
        args.out.join("viz.mcap").display()
    )?;
    Ok(Outcome::Success)
}
