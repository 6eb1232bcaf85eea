//! `attn meeting`: who looks at whom, from several people's head poses.

use std::io::Write;

use anyhow::{Context, Result};
use attn_core::meeting::MeetingParams;
use attn_core::tracker::HmmParams;
use attn_io::meeting::{MeetingOutputs, MeetingRequest, run_meeting};
use attn_io::poses::{PoseOptions, TimeSource};

use crate::cli::MeetingArgs;
use crate::commands::Outcome;
use crate::context::{Ctx, Progress};
use crate::options::TimeArg;

/// The request an `attn meeting` command line makes.
pub fn request(args: &MeetingArgs) -> Result<MeetingRequest> {
    let camera_pose = match &args.camera_pose {
        Some(text) => Some(attn_io::targets::parse_camera_pose(text).context("reading --camera-pose")?),
        None => None,
    };
    let pose_options = PoseOptions {
        world_frame: args.world_frame.clone(),
        time: match args.time {
            TimeArg::Header => TimeSource::Header,
            TimeArg::Log => TimeSource::Log,
        },
        head_axes: args.head_axes.map(attn_core::HeadAxes::from),
        camera_pose,
        min_confidence: args.min_confidence,
        time_offset_ns: args.time_offset.unwrap_or(0),
        ..PoseOptions::default()
    };
    let mut topics: Vec<(Option<String>, String)> = args.topic.iter().map(|t| (None, t.clone())).collect();
    topics.extend(args.person.iter().map(|(n, t)| (Some(n.clone()), t.clone())));
    let frames = args
        .frame
        .iter()
        .map(|f| match f.split_once('=') {
            Some((name, frame)) => (Some(name.to_owned()), frame.to_owned()),
            None => (None, f.clone()),
        })
        .collect();
    Ok(MeetingRequest {
        poses: args.poses.clone(),
        targets: args.targets.clone(),
        pose_options,
        topics,
        frames,
        params: MeetingParams {
            method: args.method.into(),
            tilt: args.tilt,
            hmm: args.hmm.then_some(HmmParams { dwell: args.dwell, max_evidence: 1.0 }),
            cone_deg: args.cone_deg,
            period_s: args.period,
            settle_speed_deg_s: args.settle_speed_deg_s,
            smooth: args.smooth,
        },
    })
}

pub fn run(ctx: &Ctx, args: MeetingArgs) -> Result<Outcome> {
    let request = request(&args)?;
    let outputs = MeetingOutputs { dir: args.out.clone(), pictures: !args.no_pictures, viz: !args.no_viz };
    let mut observer = Progress::new(ctx, "meeting");
    let run = run_meeting(&request, Some(&outputs), &mut observer)?;
    observer.finish();
    let r = &run.result;
    let g = &r.group;
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "{} people, {} static {}, {} frames at {:.1} Hz ({} method{})",
        r.people_count,
        run.targets.len(),
        if run.targets.len() == 1 { "target" } else { "targets" },
        r.timeline.times.len(),
        1e9 / r.timeline.period_ns as f64,
        request.params.method.name(),
        match (&request.params.hmm, request.params.smooth) {
            (Some(_), true) => ", HMM smoothed",
            (Some(_), false) => ", HMM",
            (None, _) => "",
        }
    )?;
    // the looking-at matrix, in percent of each person's time with a pose
    let width = g.columns.iter().map(String::len).max().unwrap_or(4).max(6);
    writeln!(out, "\nlooking at (% of each person's time with a pose; rows look at columns):")?;
    write!(out, "{:<width$}", "")?;
    for c in &g.columns {
        write!(out, " {c:>width$}")?;
    }
    writeln!(out)?;
    for (a, row) in g.rows.iter().zip(&g.looking_at) {
        write!(out, "{a:<width$}")?;
        for (b, share) in g.columns.iter().zip(row) {
            if a == b {
                write!(out, " {:>width$}", "—")?;
            } else {
                write!(out, " {:>width$.1}", 100.0 * share)?;
            }
        }
        writeln!(out)?;
    }
    for p in &r.people {
        writeln!(
            out,
            "{}: head turns {:.0} % of the way (σ {:.1}°), {} visits, {:.1} s without a pose",
            p.name,
            100.0 * p.fit.gain,
            p.fit.sd_deg,
            p.ledger.visits.len(),
            p.ledger.no_pose_s
        )?;
    }
    let mutual: f64 = g.mutual_gaze.iter().map(|m| m.duration_s).sum();
    writeln!(out, "mutual gaze: {} episodes, {:.1} s in all", g.mutual_gaze.len(), mutual)?;
    if let Some(most) = &g.most_attention {
        let share = g.received.first().map_or(0.0, |x| x.share);
        writeln!(out, "most attention: {most} ({:.0} % of all looks at someone or something)", 100.0 * share)?;
    }
    writeln!(out, "wrote {}", run.written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "))?;
    if run.report.lost_data() {
        ctx.note(format!("warning: input was skipped ({}); summary.json lists it", run.report));
    }
    Ok(Outcome::from_loss(run.report.lost_data()))
}
