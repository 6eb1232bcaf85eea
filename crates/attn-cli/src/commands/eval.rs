//! `attn eval`: a track against ground truth.

use std::io::Write;

use anyhow::{Context, Result};
use attn_core::eval::{Evaluation, Predicted, evaluate};

use crate::cli::EvalArgs;
use crate::commands::Outcome;
use crate::context::Ctx;

/// Scores `track` against `labels`, skipping the first `skip_seconds`.
pub fn score(track: &attn_io::write::TrackTable, labels: &[attn_core::eval::Label], skip_seconds: f64) -> Evaluation {
    let predicted: Vec<Predicted> =
        track.rows.iter().map(|r| Predicted { timestamp_ns: r.timestamp_ns, target: r.target.clone() }).collect();
    let first = labels.iter().map(|l| l.timestamp_ns).min().unwrap_or(0);
    // half the median frame interval
    let mut dt: Vec<u64> = labels.windows(2).map(|w| w[1].timestamp_ns.saturating_sub(w[0].timestamp_ns)).collect();
    dt.sort_unstable();
    let tolerance = dt.get(dt.len() / 2).copied().unwrap_or(0) / 2;
    evaluate(labels, &predicted, first.saturating_add((skip_seconds * 1e9) as u64), tolerance)
}

/// The distance of each target's GMM mean from its centroid (the centroid of the scene points
/// inside the target), for the targets a component is named after. When several components
/// carry a target's name (a 55 cm screen is often split in two), the target's mean is the mean
/// of its part of the mixture: their means averaged by weight.
pub fn mean_displacement(
    model: &attn_core::GaussianMixture,
    targets: &[attn_core::NamedTarget],
    points: &[[f32; 3]],
) -> Vec<(String, f64)> {
    let mut out = Vec::new();
    for t in targets {
        let inside: Vec<[f64; 3]> = points.iter().map(|p| p.map(f64::from)).filter(|p| t.shape.contains(*p)).collect();
        if inside.is_empty() {
            continue;
        }
        let c = [0, 1, 2].map(|a| inside.iter().map(|p| p[a]).sum::<f64>() / inside.len() as f64);
        let named: Vec<&attn_core::gmm::Component> = model.components.iter().filter(|m| m.name == t.name).collect();
        let weight: f64 = named.iter().map(|m| m.weight).sum();
        if named.is_empty() || weight <= 0.0 {
            continue;
        }
        let mean = [0, 1, 2].map(|a| named.iter().map(|m| m.weight * m.mean[a]).sum::<f64>() / weight);
        out.push((t.name.clone(), ((0..3).map(|a| (mean[a] - c[a]).powi(2)).sum::<f64>()).sqrt()));
    }
    out
}

pub fn run(_ctx: &Ctx, args: EvalArgs) -> Result<Outcome> {
    let track = attn_io::write::read_track(&args.track)
        .with_context(|| format!("reading the track {}", args.track.display()))?;
    let labels = attn_io::write::read_labels(&args.labels)
        .with_context(|| format!("reading the labels {}", args.labels.display()))?;
    let e = score(&track, &labels, args.skip_seconds);
    let displacement = match (&args.targets, &args.model, &args.scene) {
        (Some(t), Some(m), Some(s)) => {
            let targets = attn_io::targets::read_targets(t).with_context(|| format!("reading {}", t.display()))?;
            let model: attn_core::GaussianMixture =
                serde_json::from_str(&std::fs::read_to_string(m).with_context(|| format!("reading {}", m.display()))?)
                    .with_context(|| format!("parsing {}", m.display()))?;
            let cloud = attn_io::cloud::read_cloud(s).with_context(|| format!("reading {}", s.display()))?;
            Some(mean_displacement(&model, &targets.targets, &cloud.points))
        }
        _ => None,
    };
    let mut out = std::io::stdout().lock();
    if args.json {
        let mut v = serde_json::to_value(&e)?;
        if let Some(d) = &displacement {
            v["gmm_mean_displacement_m"] = serde_json::json!(
                d.iter().map(|(n, d)| (n.clone(), serde_json::json!(d))).collect::<serde_json::Map<_, _>>()
            );
        }
        writeln!(out, "{}", serde_json::to_string_pretty(&v)?)?;
        return Ok(Outcome::Success);
    }
    writeln!(
        out,
        "{} frames evaluated ({} with a track row), after skipping {:.0} s",
        e.frames, e.matched, args.skip_seconds
    )?;
    writeln!(
        out,
        "accuracy {:.3} (valid poses {:.3}), Cohen's κ {:.3} (valid poses {:.3})",
        e.accuracy, e.accuracy_valid, e.kappa, e.kappa_valid
    )?;
    writeln!(
        out,
        "head-tracker failure {:.2} %, tracker failure {:.2} %, framework failure {:.2} %",
        e.head_tracker_failure_pct, e.tracker_failure_pct, e.framework_failure_pct
    )?;
    writeln!(out, "{:<14} {:>8} {:>8} {:>8} {:>9} {:>8}", "target", "frames", "κ", "κ valid", "precision", "recall")?;
    for t in &e.targets {
        writeln!(
            out,
            "{:<14} {:>8} {:>8.3} {:>8.3} {:>9.3} {:>8.3}",
            t.name, t.support, t.kappa, t.kappa_valid, t.precision, t.recall
        )?;
    }
    let c = &e.confusion_valid;
    writeln!(out, "confusion (valid poses; rows truth, columns tracked):")?;
    write!(out, "{:<14}", "")?;
    for n in &c.names {
        write!(out, " {:>9}", truncate(n))?;
    }
    writeln!(out)?;
    for (n, row) in c.names.iter().zip(&c.counts) {
        write!(out, "{:<14}", truncate(n))?;
        for v in row {
            write!(out, " {v:>9}")?;
        }
        writeln!(out)?;
    }
    if let Some(d) = &displacement {
        for (name, dist) in d {
            writeln!(out, "GMM mean of {name}: {:.1} cm from the target's centroid", dist * 100.0)?;
        }
    }
    Ok(Outcome::Success)
}

fn truncate(s: &str) -> String {
    s.chars().take(9).collect()
}
