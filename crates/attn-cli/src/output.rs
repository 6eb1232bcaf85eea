//! The short report printed on stdout.

use attn_core::ProtocolResult;

/// The short report on stdout: per target, dwell, share, visits, first view.
pub fn print_report(r: &ProtocolResult, out: &mut impl std::io::Write) -> std::io::Result<()> {
    let l = &r.ledger;
    writeln!(
        out,
        "{:<14} {:>9} {:>7} {:>7} {:>12} {:>14}",
        "target", "dwell s", "share", "visits", "first seen s", "first tracked s"
    )?;
    for t in &l.targets {
        let opt = |v: Option<f64>| v.map_or_else(|| "—".to_owned(), |v| format!("{v:.1}"));
        writeln!(
            out,
            "{:<14} {:>9.1} {:>6.1}% {:>7} {:>12} {:>14}",
            t.name,
            t.dwell_s,
            100.0 * t.share,
            t.visits,
            opt(t.first_view_s),
            opt(t.first_attended_s)
        )?;
    }
    writeln!(
        out,
        "{:<14} {:>9.1} {:>6.1}%",
        "none",
        l.none_s,
        if l.duration_s > 0.0 { 100.0 * l.none_s / l.duration_s } else { 0.0 }
    )?;
    writeln!(
        out,
        "{} frames ({} without a pose, {} with nothing in view) over {:.1} s; {:.1} s without a pose ({} gaps with no frame)",
        l.frames, l.frames_no_pose, l.frames_empty_view, l.duration_s, l.no_pose_s, l.gaps
    )
}
