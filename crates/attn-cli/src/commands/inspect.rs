//! `attn inspect FILE [--json]`.

use std::io::Write;

use anyhow::{Context, Result};
use attn_io::inspect::{Inspection, inspect};

use crate::cli::InspectArgs;
use crate::commands::Outcome;
use crate::context::Ctx;

fn seconds(span: Option<(u64, u64)>) -> String {
    span.map_or_else(
        || "—".into(),
        |(a, b)| format!("{:.3} s → {:.3} s ({:.1} s)", a as f64 * 1e-9, b as f64 * 1e-9, (b - a) as f64 * 1e-9),
    )
}

pub fn run(_ctx: &Ctx, args: InspectArgs) -> Result<Outcome> {
    let (what, report) = inspect(&args.file).with_context(|| format!("inspecting {}", args.file.display()))?;
    let mut out = std::io::stdout().lock();
    if args.json {
        let v = serde_json::json!({"file": args.file, "contents": what, "report": report});
        writeln!(out, "{}", serde_json::to_string_pretty(&v)?)?;
        return Ok(Outcome::from_loss(report.lost_data()));
    }
    writeln!(out, "{}", args.file.display())?;
    match &what {
        Inspection::Mcap { topics, log_time_span_ns, has_summary, poses } => {
            writeln!(
                out,
                "MCAP, {} summary section, log time {}",
                if *has_summary { "with a" } else { "without a" },
                seconds(*log_time_span_ns)
            )?;
            writeln!(out, "{:<32} {:<44} {:<9} {:>9}  attn reads as", "topic", "schema", "encoding", "messages")?;
            for t in topics {
                writeln!(
                    out,
                    "{:<32} {:<44} {:<9} {:>9}  {}",
                    t.topic, t.schema, t.encoding, t.messages, t.attn_reads_as
                )?;
            }
            match poses {
                Some(p) => writeln!(
                    out,
                    "head poses: {} frames, {} with a pose, {} [{} axes]",
                    p.frames,
                    p.with_pose,
                    seconds(p.time_span_ns),
                    p.head_axes
                )?,
                None => writeln!(out, "head poses: choose a topic with --topic, or a TF head frame with --frame")?,
            }
        }
        Inspection::Poses { flavour, people } => {
            writeln!(out, "{flavour}")?;
            for p in people {
                let face = match (&p.person, p.face_id) {
                    (Some(name), _) => format!("{name}: "),
                    (None, Some(f)) => format!("face {f}: "),
                    (None, None) => String::new(),
                };
                writeln!(
                    out,
                    "{face}{} frames, {} with a pose, {} [{} axes]",
                    p.frames,
                    p.with_pose,
                    seconds(p.time_span_ns),
                    p.head_axes
                )?;
                if let Some((lo, hi)) = p.position_bounds {
                    writeln!(out, "  head positions from {lo:.3?} to {hi:.3?} m")?;
                }
            }
            if people.len() > 1 {
                writeln!(
                    out,
                    "{} people: `attn meeting` tracks who looks at whom; `attn run` tracks each in a folder of their own",
                    people.len()
                )?;
            }
        }
        Inspection::Cloud { format, points, finite_points, fields, colors, bounds } => {
            writeln!(
                out,
                "point cloud, {format}: {points} points, {finite_points} finite; fields {}{}",
                fields.join(" "),
                if *colors { " (colours)" } else { "" }
            )?;
            if let Some((lo, hi)) = bounds {
                writeln!(out, "bounding box {lo:.3?} → {hi:.3?} m")?;
            }
        }
        Inspection::Targets { frame_id, targets } => {
            writeln!(out, "{} targets in frame `{frame_id}`", targets.len())?;
            for t in targets {
                writeln!(out, "  {t}")?;
            }
        }
    }
    if report.lost_data() || !report.notes.is_empty() {
        writeln!(out, "note: {report}")?;
    }
    Ok(Outcome::from_loss(report.lost_data()))
}
