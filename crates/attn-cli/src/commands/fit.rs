//! `attn fit`: the weighted GMM of an attention map.

use std::io::Write;

use anyhow::{Context, Result};
use attn_core::{PointCloud, fit_gmm};

use crate::cli::FitArgs;
use crate::commands::Outcome;
use crate::context::Ctx;

pub fn run(ctx: &Ctx, args: FitArgs) -> Result<Outcome> {
    let cloud =
        attn_io::cloud::read_cloud(&args.map).with_context(|| format!("reading the map {}", args.map.display()))?;
    let Some(attention) = &cloud.attention else {
        anyhow::bail!("{} has no `attention` property: make it with `attn map`", args.map.display());
    };
    let index = PointCloud::new(&cloud.points)?;
    let params = args.gmm.params(index.bounds())?;
    ctx.note(format!("fitting {} weighted points", attention.iter().filter(|v| **v > 0.0).count()));
    let model = if let Some(t) = &args.targets {
        // as `attn run` fits its training map: seeded at the attended targets, then named
        let targets = attn_io::targets::read_targets(t).with_context(|| format!("reading targets {}", t.display()))?;
        let mut leaf = vec![0.0f32; index.len()];
        index.gather_from_input_order(attention, &mut leaf)?;
        attn_core::targets::fit_named(&index, &leaf, &targets.targets, &params, args.gmm.seed_at_targets)
    } else {
        fit_gmm(&cloud.points, attention, &params)
    }
    .with_context(|| format!("fitting the GMM to {}", args.map.display()))?;
    attn_io::write::write_json(&args.out, &model)?;
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "K = {} (BIC over {:?}), {} EM iterations, converged: {}",
        model.k(),
        model.report.bic_by_k.iter().map(|b| b.k).collect::<Vec<_>>(),
        model.report.iterations,
        model.report.converged
    )?;
    for c in &model.components {
        writeln!(
            out,
            "  {:<12} weight {:.3}  mean [{:.3}, {:.3}, {:.3}] m",
            c.name, c.weight, c.mean[0], c.mean[1], c.mean[2]
        )?;
    }
    for w in &model.report.warnings {
        ctx.note(format!("warning: {w}"));
    }
    writeln!(out, "wrote {}", args.out.display())?;
    Ok(Outcome::from_loss(cloud.report.lost_data()))
}
