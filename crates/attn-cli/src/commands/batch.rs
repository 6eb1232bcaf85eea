//! `attn batch`: the sessions of a manifest, through [`crate::batch::run_batch`].

use std::io::Write;
use std::sync::atomic::{AtomicUsize, Ordering};

use anyhow::{Context, Result};
use attn_io::batch::{SessionRow, Status};

use crate::batch::{BatchConfig, run_batch};
use crate::cli::BatchArgs;
use crate::commands::Outcome;
use crate::context::Ctx;

pub fn run(ctx: &Ctx, args: BatchArgs) -> Result<Outcome> {
    let sessions = attn_io::batch::read_manifest(&args.manifest)
        .with_context(|| format!("reading the manifest {}", args.manifest.display()))?;
    let config = BatchConfig {
        out: args.out.clone(),
        run_options: args.run_options.clone(),
        skip_seconds: args.skip_seconds,
        force: args.force,
    };
    let jobs = args.jobs.map_or_else(rayon::current_num_threads, usize::from);
    let total = sessions.len();
    ctx.note(format!("{total} sessions, {jobs} threads, into {}", args.out.display()));
    let finished = AtomicUsize::new(0);
    let done = |k: usize, rows: &[SessionRow]| {
        let n = finished.fetch_add(1, Ordering::Relaxed) + 1;
        ctx.note(format!("[{n}/{total}] {}: {}", sessions[k].id, describe(rows)));
    };
    let rows = run_batch(&sessions, &config, jobs, &done)?;
    let count = |s: Status| rows.iter().filter(|r| r.status == s).count();
    let failed: Vec<&str> = rows.iter().filter(|r| r.status == Status::Failed).map(|r| r.id.as_str()).collect();
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "{total} sessions: {} run, {} up to date, {} failed; wrote {}",
        count(Status::Done),
        count(Status::UpToDate),
        failed.len(),
        args.out.join("sessions.csv").display()
    )?;
    if !failed.is_empty() {
        anyhow::bail!(
            "{} of {total} sessions failed ({}): sessions.csv has each error",
            failed.len(),
            failed.join(", ")
        );
    }
    Ok(Outcome::from_loss(rows.iter().any(|r| r.lost_data == Some(true))))
}

/// One line for a finished session.
fn describe(rows: &[SessionRow]) -> String {
    let one = |r: &SessionRow| {
        let face = if r.face.is_empty() { String::new() } else { format!("{} ", r.face) };
        match r.status {
            Status::Failed => format!("failed: {}", r.error),
            status => {
                let up_to_date = status == Status::UpToDate;
                let what = if up_to_date { "up to date" } else { "done" };
                let time = match r.run_s {
                    Some(s) if up_to_date => format!(" (ran in {s:.1} s)"),
                    Some(s) => format!(" in {s:.1} s"),
                    None => String::new(),
                };
                let frames = r.frames.map(|f| format!(", {f} frames")).unwrap_or_default();
                let most =
                    r.most_attended_s.map(|s| format!(", most on {} ({s:.1} s)", r.most_attended)).unwrap_or_default();
                let kappa = r.kappa_valid.map(|k| format!(", κ {k:.3}")).unwrap_or_default();
                format!("{face}{what}{time}{frames}{most}{kappa}")
            }
        }
    };
    rows.iter().map(one).collect::<Vec<_>>().join("; ")
}
