//! `attn eval`: a track against ground truth.

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result};
use attn_core::eval::{Evaluation, mean_displacement};
use attn_io::write::score_track as score;

use crate::cli::EvalArgs;
use crate::commands::Outcome;
use crate::context::Ctx;

/// The time span of some stamps, seconds, for messages.
fn span_s(stamps: impl Iterator<Item = u64>) -> Option<(f64, f64)> {
    stamps.fold(None, |acc, t| {
        let t = t as f64 * 1e-9;
        Some(acc.map_or((t, t), |(a, b): (f64, f64)| (a.min(t), b.max(t))))
    })
}

/// A score is only as good as the frames it matched: no labelled frame, or no track row near
/// any label, is an error that shows both clocks; fewer than half matched is a warning (exit 3).
fn check_matched(
    track: &attn_io::write::TrackTable,
    labels: &[attn_core::eval::Label],
    e: &Evaluation,
    skip_seconds: f64,
) -> Result<Outcome> {
    let clocks = || {
        let show = |s: Option<(f64, f64)>| s.map_or("no rows".to_owned(), |(a, b)| format!("{a:.3}–{b:.3} s"));
        format!(
            "the track spans {}, the labels {} (their stamps in seconds)",
            show(span_s(track.rows.iter().map(|r| r.timestamp_ns))),
            show(span_s(labels.iter().map(|l| l.timestamp_ns)))
        )
    };
    if e.frames == 0 {
        anyhow::bail!("no labelled frame to score after skipping {skip_seconds} s: {}", clocks());
    }
    if e.matched == 0 {
        anyhow::bail!(
            "none of the {} labelled frames has a track row at its time: {}; are both on the same clock?",
            e.frames,
            clocks()
        );
    }
    // labels past the track's end (or before its start): a track cut short, scored as misses
    if let (Some(first), Some(last)) = (track.rows.first(), track.rows.last()) {
        let tolerance = attn_core::eval::matching_tolerance(labels);
        let from = attn_core::eval::scored_from(labels, skip_seconds);
        let scored = labels.iter().filter(|l| l.timestamp_ns >= from);
        let outside = scored
            .filter(|l| {
                l.timestamp_ns.saturating_add(tolerance) < first.timestamp_ns
                    || l.timestamp_ns > last.timestamp_ns.saturating_add(tolerance)
            })
            .count();
        if outside > 0 && 2 * e.matched >= e.frames {
            log::warn!(
                "{outside} of {} labelled frames lie outside the track's time span (was the track cut short?): they \
                 are scored as misses; {}",
                e.frames,
                clocks()
            );
            return Ok(Outcome::Warnings);
        }
    }
    if 2 * e.matched < e.frames {
        log::warn!(
            "only {} of {} labelled frames have a track row at their time ({:.0} %): the rest are scored as \
             misses; {}",
            e.matched,
            e.frames,
            100.0 * e.matched as f64 / e.frames as f64,
            clocks()
        );
        return Ok(Outcome::Warnings);
    }
    Ok(Outcome::Success)
}

/// A meeting: labels and track with a `person` column, scored per person and pooled.
fn run_meeting(
    args: &EvalArgs,
    track_path: &Path,
    labels: &[(String, Vec<attn_core::eval::Label>)],
) -> Result<Outcome> {
    let Some(track) = attn_io::meeting::read_meeting_track(track_path)
        .with_context(|| format!("reading the track {}", track_path.display()))?
    else {
        anyhow::bail!(
            "the labels {} name people (a `person` column) but the track {} does not: score a track from `attn meeting`",
            args.labels.display(),
            track_path.display()
        );
    };
    let in_track: Vec<&str> = track.iter().map(|(p, _)| p.as_str()).collect();
    let missing: Vec<&str> = labels.iter().map(|(p, _)| p.as_str()).filter(|p| !in_track.contains(p)).collect();
    if missing.len() == labels.len() {
        anyhow::bail!(
            "none of the labels' people ({}) is in the track, which has {}: name them alike (attn meeting --person \
             NAME=SOURCE)",
            missing.join(", "),
            in_track.join(", ")
        );
    }
    if !missing.is_empty() {
        log::warn!("the track has no rows for {}: their labels are scored as misses", missing.join(", "));
    }
    let e = attn_core::eval::score_meeting(labels, &track, args.skip_seconds);
    if e.frames == 0 {
        anyhow::bail!("no labelled frame to score after skipping {} s", args.skip_seconds);
    }
    if e.matched == 0 {
        anyhow::bail!(
            "none of the {} labelled frames has a track row of its person at its time: are both on the same clock?",
            e.frames
        );
    }
    let mut out = std::io::stdout().lock();
    if args.json {
        writeln!(out, "{}", serde_json::to_string_pretty(&e)?)?;
    } else {
        writeln!(
            out,
            "{} frames of {} people evaluated ({} with a track row), after skipping {:.0} s",
            e.frames,
            e.people.len(),
            e.matched,
            args.skip_seconds
        )?;
        writeln!(
            out,
            "accuracy {:.3}, Cohen's κ {:.3} (valid poses, every person pooled)",
            e.accuracy_valid, e.kappa_valid
        )?;
        writeln!(out, "{:<14} {:>8} {:>9} {:>8}", "person", "frames", "accuracy", "κ")?;
        for p in &e.people {
            writeln!(
                out,
                "{:<14} {:>8} {:>9.3} {:>8.3}",
                p.person, p.evaluation.frames, p.evaluation.accuracy_valid, p.evaluation.kappa_valid
            )?;
        }
        print_confusion(&mut out, "valid poses, pooled", &e.confusion_valid)?;
    }
    if 2 * e.matched < e.frames {
        log::warn!("only {} of {} labelled frames have a track row of their person at their time", e.matched, e.frames);
        return Ok(Outcome::Warnings);
    }
    Ok(Outcome::Success)
}

pub fn run(_ctx: &Ctx, args: EvalArgs) -> Result<Outcome> {
    if let Some(gaze) = &args.gaze {
        return super::screen::evaluate(&args, gaze);
    }
    let Some(track_path) = args.track.as_deref() else {
        anyhow::bail!("give the track to score with --track (or a screen's gaze.csv with --gaze)")
    };
    if let Some(labels) = attn_io::write::read_person_labels(&args.labels)
        .with_context(|| format!("reading the labels {}", args.labels.display()))?
    {
        return run_meeting(&args, track_path, &labels);
    }
    if attn_io::meeting::read_meeting_track(track_path).ok().flatten().is_some() {
        anyhow::bail!(
            "the track {} is a meeting's (a `person` column) but the labels {} name no person: give labels with \
             `timestamp_ns,person,target`",
            track_path.display(),
            args.labels.display()
        );
    }
    let track = attn_io::write::read_track(track_path)
        .with_context(|| format!("reading the track {}", track_path.display()))?;
    let labels = attn_io::write::read_labels(&args.labels)
        .with_context(|| format!("reading the labels {}", args.labels.display()))?;
    let e = score(&track, &labels, args.skip_seconds);
    let matched = check_matched(&track, &labels, &e, args.skip_seconds)?;
    let displacement = match (&args.targets, &args.model, &args.scene) {
        (Some(t), Some(m), Some(s)) => {
            let targets = attn_io::targets::read_targets(t).with_context(|| format!("reading {}", t.display()))?;
            let model = attn_io::pipeline::read_model(m).with_context(|| format!("parsing {}", m.display()))?;
            let cloud = attn_io::cloud::read_cloud(s).with_context(|| format!("reading {}", s.display()))?;
            Some(mean_displacement(&model, &targets.targets, &cloud.points))
        }
        _ => None,
    };
    let mut out = std::io::stdout().lock();
    if args.json {
        let mut v = serde_json::to_value(&e)?;
        if let Some(d) = &displacement {
            v["gmm_mean_displacement"] = serde_json::to_value(d)?;
        }
        writeln!(out, "{}", serde_json::to_string_pretty(&v)?)?;
        return Ok(matched);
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
    print_confusion(&mut out, "valid poses", &e.confusion_valid)?;
    if let Some(d) = &displacement {
        for t in d {
            writeln!(out, "GMM: {} ({} component(s)): {t}", t.name, t.components)?;
        }
    }
    Ok(matched)
}

/// A confusion matrix as a table (rows truth, columns tracked).
fn print_confusion(out: &mut impl Write, what: &str, c: &attn_core::eval::Confusion) -> std::io::Result<()> {
    writeln!(out, "confusion ({what}; rows truth, columns tracked):")?;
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
    Ok(())
}

fn truncate(s: &str) -> String {
    s.chars().take(9).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use attn_core::gmm::Component;
    use attn_core::{GaussianMixture, NamedTarget, TargetShape};

    #[test]
    fn a_split_target_is_measured_by_its_nearest_and_its_weighted_mean() {
        // the target's points: the corners of a 20 cm square at z = 0, centroid (0, 0, 0)
        let points = [[-0.1, -0.1, 0.0], [0.1, -0.1, 0.0], [-0.1, 0.1, 0.0], [0.1, 0.1, 0.0], [5.0, 5.0, 5.0]];
        let target = NamedTarget {
            name: "screen".into(),
            shape: TargetShape::box_with_yaw([0.0; 3], [0.3, 0.3, 0.1], 0.0),
            action: None,
        };
        let c = |name: &str, weight: f64, mean: [f64; 3]| Component {
            name: name.into(),
            weight,
            mean,
            covariance: [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.01]],
        };
        // halves at x = −0.12 (weight 0.1) and x = +0.04 (weight 0.3): nearest 4 cm; weighted
        // mean x = (0.1·−0.12 + 0.3·0.04)/0.4 = 0
        let model = GaussianMixture::new(
            vec![c("screen", 0.1, [-0.12, 0.0, 0.0]), c("screen", 0.3, [0.04, 0.0, 0.0]), c("none", 0.6, [5.0; 3])],
            None,
        )
        .unwrap();
        let d = mean_displacement(&model, std::slice::from_ref(&target), &points);
        assert_eq!(d.len(), 1);
        assert_eq!(d[0].components, 2);
        assert!((d[0].nearest_m - 0.04).abs() < 1e-6 && d[0].combined_m.abs() < 1e-6, "{:?}", d[0]);
        assert_eq!(d[0].to_string(), "nearest mean 4.0 cm, weighted mean 0.0 cm from its centroid");
        // a target no component is named after is left out
        let other = NamedTarget { name: "sheet".into(), ..target };
        assert!(mean_displacement(&model, &[other], &points).is_empty());
    }
}
