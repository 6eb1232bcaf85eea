//! `attn render`: the pictures of a run, from the files it wrote.

use std::io::Write;

use anyhow::{Context, Result, bail};
use attn_io::render::{Pictures, render};
use attn_io::write::RunSummary;

use crate::cli::RenderArgs;
use crate::commands::Outcome;
use crate::context::Ctx;

pub fn run(_ctx: &Ctx, args: RenderArgs) -> Result<Outcome> {
    let dir = &args.run;
    if !dir.is_dir() {
        bail!("{} is not a folder: give the folder `attn run --out` wrote", dir.display());
    }
    // a folder whose manifest does not check out is drawn, with a warning (exit 3)
    let whole = match attn_io::manifest::verify(dir) {
        Ok(m) => Some(m),
        Err(e) => {
            log::warn!("{e}: drawing it anyway");
            None
        }
    };
    let map = attn_io::cloud::read_cloud(&dir.join("attention_map.ply"))?;
    let Some(attention) = &map.attention else {
        bail!("{} has no `attention` property: not an attn attention map", dir.join("attention_map.ply").display());
    };
    let track_file = ["track.csv", "track.jsonl"].map(|f| dir.join(f)).into_iter().find(|p| p.exists());
    let Some(track_file) = track_file else { bail!("no track.csv or track.jsonl in {}", dir.display()) };
    let track = attn_io::write::read_track(&track_file)?;
    let summary_file = dir.join("summary.json");
    let text = std::fs::read_to_string(&summary_file).with_context(|| format!("reading {}", summary_file.display()))?;
    let summary: RunSummary =
        serde_json::from_str(&text).with_context(|| format!("{} is not an attn summary", summary_file.display()))?;
    let model_file = dir.join("model.json");
    let model = if model_file.exists() { Some(attn_io::pipeline::read_model(&model_file)?) } else { None };
    let labels = match &args.labels {
        Some(p) => Some(attn_io::write::read_labels(p)?),
        None => None,
    };
    let pictures = Pictures {
        points: &map.points,
        attention,
        model: model.as_ref(),
        track: &track,
        targets: &summary.targets,
        none_s: summary.none_s,
        view: summary.view,
        labels: labels.as_deref(),
    };
    // the pictures go through a staging folder, renamed into place; into the run's own folder,
    // the manifest is rewritten to list them when the set was whole before
    let written = match args.out.as_deref().filter(|o| *o != dir.as_path()) {
        Some(out) => attn_io::pipeline::write_set(out, |staging| render(staging, &pictures))?,
        None => {
            let pictures = attn_io::pipeline::write_staged(dir, |staging| render(staging, &pictures))?;
            if let Some(m) = &whole {
                let mut files: Vec<std::path::PathBuf> = m.files.iter().map(|f| dir.join(&f.file)).collect();
                files.retain(|f| !pictures.contains(f));
                files.extend(pictures.iter().cloned());
                attn_io::manifest::write(dir, &files)?;
            }
            pictures
        }
    };
    let mut out = std::io::stdout().lock();
    writeln!(out, "wrote {}", written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "))?;
    Ok(if whole.is_some() { Outcome::Success } else { Outcome::Warnings })
}
