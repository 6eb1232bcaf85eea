//! Head poses from an MCAP file: one pose topic, or a TF chain from a world frame to a head frame.

use std::path::Path;

use attn_core::HeadAxes;

use crate::error::{Error, Listing, Result};
use crate::mcap::McapContents;
use crate::mcap::messages::{Kind, decode_pose, decode_transforms};
use crate::mcap::source::{Msg, Source};
use crate::mcap::tf::{TfBuffer, TfInsertError};
use crate::poses::{PoseLog, PoseOptions, RawFrame, TimeSource, to_head_poses};
use crate::report::Report;

/// The topics attn can read poses from (pose-like and TF), with their kinds.
pub fn readable_topics(listing: &Listing) -> Vec<(String, Kind)> {
    listing.0.iter().filter_map(|t| Kind::of(&t.schema, &t.encoding).map(|k| (t.topic.clone(), k))).collect()
}

fn is_static_topic(topic: &str) -> bool {
    topic.ends_with("tf_static")
}

/// Reads head poses from an MCAP file (see [`PoseOptions`]).
///
/// # Errors
/// [`Error::NoPoseTopic`], [`Error::AmbiguousPoseTopic`], [`Error::Topic`] or [`Error::Frame`]
/// with the file's listing, and the container's errors.
pub fn read_mcap_poses(path: &Path, options: &PoseOptions) -> Result<PoseLog> {
    read_log_poses(Source::Mcap(path), options)
}

/// Reads head poses from a rosbag2 SQLite bag (`.db3`), as [`read_mcap_poses`] does from an
/// MCAP file: its ROS 2 messages are the same CDR bytes.
///
/// # Errors
/// As [`read_mcap_poses`]; [`Error::Parse`] for a file that is not a rosbag2 SQLite bag.
pub fn read_db3_poses(path: &Path, options: &PoseOptions) -> Result<PoseLog> {
    read_log_poses(Source::Db3(path), options)
}

fn read_log_poses(source: Source<'_>, options: &PoseOptions) -> Result<PoseLog> {
    let path = source.path();
    let mut report = Report::default();
    let info: McapContents = source.contents(&mut report)?;
    if info.topics.0.is_empty() && report.lost_data() {
        // not "no topics": the file breaks off before its first channel
        let len = std::fs::metadata(path).map_or(0, |m| m.len());
        return Err(Error::parse(
            path,
            crate::error::Place::Offset(len),
            "the file breaks off before its first message: it is truncated or corrupt",
        ));
    }
    let readable = readable_topics(&info.topics);
    let listing = info.topics.clone();
    if let Some(frame) = &options.frame {
        let tf_topics: Vec<(String, Kind)> = match &options.topic {
            Some(t) => {
                let kind = topic_kind(path, t, &readable, &listing)?;
                if !kind.is_tf() && kind != Kind::TransformStamped {
                    return Err(Error::Topic {
                        path: path.to_path_buf(),
                        topic: t.clone(),
                        problem: "carries single poses, not a TF tree: drop the frame option (--frame; Python frame=)"
                            .into(),
                        listing,
                    });
                }
                vec![(t.clone(), kind)]
            }
            None => readable.into_iter().filter(|(_, k)| k.is_tf()).collect(),
        };
        if tf_topics.is_empty() {
            return Err(Error::NoPoseTopic { path: path.to_path_buf(), listing });
        }
        return read_tf_chain(source, options, frame, &tf_topics, report);
    }
    let (topic, kind) = match &options.topic {
        Some(t) => {
            let kind = topic_kind(path, t, &readable, &listing)?;
            if kind.is_tf() {
                return Err(Error::Topic {
                    path: path.to_path_buf(),
                    topic: t.clone(),
                    problem: "is a TF tree: give the head frame with the frame option (--frame, --world-frame; Python frame=, world_frame=)".into(),
                    listing,
                });
            }
            (t.clone(), kind)
        }
        None => {
            let poses: Vec<&(String, Kind)> = readable.iter().filter(|(_, k)| !k.is_tf()).collect();
            match poses.as_slice() {
                [one] => (*one).clone(),
                [] => return Err(Error::NoPoseTopic { path: path.to_path_buf(), listing }),
                many => {
                    let candidates = many.iter().map(|(t, _)| t.as_str()).collect::<Vec<_>>().join(", ");
                    return Err(Error::AmbiguousPoseTopic { path: path.to_path_buf(), candidates, listing });
                }
            }
        }
    };
    let mut raw = Vec::new();
    let mut log_times = Vec::new();
    let mut frame_id = None;
    let mut index = 0u64;
    let mut decode_errors = Vec::new();
    source.for_each(&mut report, &mut |m: &Msg<'_>| {
        if m.topic != topic {
            return;
        }
        let i = index;
        index += 1;
        match decode_pose(kind, m.data) {
            Ok((p, fid)) => {
                if frame_id.is_none() {
                    frame_id = fid.filter(|f| !f.is_empty());
                }
                let t = match options.time {
                    TimeSource::Header => p.stamp_ns,
                    TimeSource::Log => m.log_time,
                };
                log_times.push(m.log_time);
                raw.push(RawFrame { t_ns: t, pose: Some((p.position, p.xyzw)) });
            }
            Err(e) => decode_errors.push(format!("message {i} of {topic} at log time {}: {e}", m.log_time)),
        }
    })?;
    for e in decode_errors {
        report.skip("messages that do not decode as their schema", || e);
    }
    // header stamps that are all zero or all the same (a publisher that never sets them) say
    // nothing about time: the log time does
    if matches!(options.time, TimeSource::Header) && raw.len() > 1 && raw.iter().all(|f| f.t_ns == raw[0].t_ns) {
        let what = if raw[0].t_ns == 0 { "all zero" } else { "all the same" };
        let note = format!("header stamps {what} on {topic}: frames stamped with the log time instead");
        log::warn!("{note}");
        report.note(&note);
        for (f, &t) in raw.iter_mut().zip(&log_times) {
            f.t_ns = t;
        }
    }
    let axes = options.head_axes.unwrap_or(kind.default_axes());
    let schema = listing.0.iter().find(|t| t.topic == topic).map_or_else(String::new, |t| t.schema.clone());
    let poses = to_head_poses(raw, axes, &mut report);
    Ok(PoseLog {
        poses,
        head_axes: axes,
        source: format!("topic {topic} ({schema})"),
        frame_id,
        face_id: None,
        person: None,
        report,
    })
}

fn topic_kind(path: &Path, topic: &str, readable: &[(String, Kind)], listing: &Listing) -> Result<Kind> {
    if let Some((_, k)) = readable.iter().find(|(t, _)| t == topic) {
        return Ok(*k);
    }
    let problem = match listing.0.iter().find(|t| t.topic == topic) {
        Some(t) => format!("has schema `{}` ({}), which attn cannot read as poses", t.schema, t.encoding),
        None => "is not in the file".to_owned(),
    };
    Err(Error::Topic { path: path.to_path_buf(), topic: topic.to_owned(), problem, listing: listing.clone() })
}

fn read_tf_chain(
    source: Source<'_>,
    options: &PoseOptions,
    head: &str,
    topics: &[(String, Kind)],
    mut report: Report,
) -> Result<PoseLog> {
    let path = source.path();
    let mut tf = TfBuffer::new();
    let mut problems = Vec::new();
    let mut counters = std::collections::HashMap::<String, u64>::new();
    source.for_each(&mut report, &mut |m: &Msg<'_>| {
        let Some((_, kind)) = topics.iter().find(|(t, _)| *t == m.topic) else { return };
        let i = counters.entry(m.topic.to_owned()).or_default();
        let index = *i;
        *i += 1;
        match decode_transforms(*kind, m.data) {
            Ok(list) => {
                for t in list {
                    let time = match options.time {
                        TimeSource::Header => t.stamp_ns,
                        TimeSource::Log => m.log_time,
                    };
                    match tf.insert(&t.parent, &t.child, time, t.translation, t.xyzw, is_static_topic(m.topic)) {
                        Ok(()) => {}
                        Err(TfInsertError::SecondParent { child, parent }) => problems.push((
                            "transforms giving a frame a second parent",
                            format!(
                                "`{child}` under `{}` (already under `{parent}`) in message {index} of {}",
                                t.parent, m.topic
                            ),
                        )),
                        Err(TfInsertError::Invalid) => problems.push((
                            "transforms with invalid numbers",
                            format!("`{}` → `{}` in message {index} of {}", t.parent, t.child, m.topic),
                        )),
                    }
                }
            }
            Err(e) => problems
                .push(("messages that do not decode as their schema", format!("message {index} of {}: {e}", m.topic))),
        }
    })?;
    for (kind, example) in problems {
        report.skip(kind, || example);
    }
    let frames = tf.frames();
    let world = match &options.world_frame {
        Some(w) => w.clone(),
        None => {
            // the root of the head frame's tree
            let mut current = head.to_owned();
            for _ in 0..frames.len() {
                match tf.parent_of(&current) {
                    Some(parent) => current = parent,
                    None => break,
                }
            }
            current
        }
    };
    tf.check_chain(&world, head).map_err(|problem| Error::Frame {
        path: path.to_path_buf(),
        frame: head.to_owned(),
        world: world.clone(),
        problem,
        frames: frames.join(", "),
    })?;
    let tolerance = (options.tf_tolerance_s * 1e9) as u64;
    let times = tf.sample_times(&world, head);
    let raw: Vec<RawFrame> = times
        .iter()
        .map(|&t| RawFrame {
            t_ns: t,
            pose: tf.lookup(&world, head, t, tolerance).map(|iso| {
                let q = iso.rotation;
                (iso.translation.vector.into(), [q.i, q.j, q.k, q.w])
            }),
        })
        .collect();
    let unresolved = raw.iter().filter(|f| f.pose.is_none()).count();
    for _ in 0..unresolved {
        report.note("TF frames where an edge had no transform near enough (kept as no pose)");
    }
    let axes = options.head_axes.unwrap_or(HeadAxes::Rep103);
    let poses = to_head_poses(raw, axes, &mut report);
    Ok(PoseLog {
        poses,
        head_axes: axes,
        source: format!("TF {world} → {head}"),
        frame_id: Some(world),
        face_id: None,
        person: None,
        report,
    })
}
