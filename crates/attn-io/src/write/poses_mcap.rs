//! Pose logs written as MCAP, the way real sources write them: ROS 2 `PoseStamped` or a TF
//! chain (CDR, profile `ros2`), or Foxglove `PoseInFrame` (protobuf or JSON).

use std::path::Path;

use attn_core::{HeadAxes, HeadPose};

use crate::error::{Error, Result};
use crate::mcap::ros2;
use crate::write::mcap_out::McapOut;

/// A pose in a source's axes: position and `[x, y, z, w]`.
fn source_pose(p: &HeadPose, axes: HeadAxes) -> Option<([f64; 3], [f64; 4])> {
    let iso = p.world_from_head?;
    let q = iso.rotation * axes.source_from_head().inverse();
    let t = iso.translation.vector;
    Some(([t.x, t.y, t.z].map(f64::from), [q.i, q.j, q.k, q.w].map(f64::from)))
}

fn cdr<T: serde::Serialize>(path: &Path, m: &T) -> Result<Vec<u8>> {
    ros2::encode(m).map_err(|e| Error::write(path, std::io::Error::other(e.to_string())))
}

/// Writes `geometry_msgs/msg/PoseStamped` messages on `topic` (head axes REP 103, as ROS
/// publishes body poses). Frames without a pose are not written (a tracker that fails publishes
/// nothing). The header stamp is the frame's time; the log time lags it by `latency_ns`.
///
/// # Errors
/// [`Error::Write`].
pub fn write_pose_stamped(path: &Path, topic: &str, frame_id: &str, poses: &[HeadPose], latency_ns: u64) -> Result<()> {
    write_pose_stamped_topics(path, &[(topic.to_owned(), poses.to_vec())], frame_id, latency_ns)
}

/// Writes several people's poses as `geometry_msgs/msg/PoseStamped`, one topic each, in log-time
/// order (as [`write_pose_stamped`] writes one).
///
/// # Errors
/// [`Error::Write`].
pub fn write_pose_stamped_topics(
    path: &Path,
    topics: &[(String, Vec<HeadPose>)],
    frame_id: &str,
    latency_ns: u64,
) -> Result<()> {
    let mut out = McapOut::create(path, "ros2")?;
    let mut messages: Vec<(u64, u16, Vec<u8>)> = Vec::new();
    for (topic, poses) in topics {
        let ch = out.channel_with_metadata(
            topic,
            "geometry_msgs/msg/PoseStamped",
            "ros2msg",
            ros2::schema_text::POSE_STAMPED.as_bytes(),
            "cdr",
            &qos(false),
        )?;
        for p in poses {
            let Some((t, q)) = source_pose(p, HeadAxes::Rep103) else { continue };
            let msg = ros2::PoseStamped {
                header: ros2::Header { stamp: ros2::Time::from_nanos(p.timestamp_ns), frame_id: frame_id.to_owned() },
                pose: ros2::Pose {
                    position: ros2::Vector3 { x: t[0], y: t[1], z: t[2] },
                    orientation: ros2::Quaternion { x: q[0], y: q[1], z: q[2], w: q[3] },
                },
            };
            messages.push((p.timestamp_ns + latency_ns, ch, cdr(path, &msg)?));
        }
    }
    messages.sort_by_key(|m| (m.0, m.1));
    for (t, ch, data) in messages {
        out.write(ch, t, &data)?;
    }
    out.finish()
}

/// The channel metadata rosbag2 writes: `offered_qos_profiles`, the publisher's QoS as YAML.
/// `latched` (durability transient local, as tf2 publishes `/tf_static`) makes `ros2 bag play`
/// republish it to late subscribers; otherwise volatile. Reliable, keep last.
fn qos(latched: bool) -> std::collections::BTreeMap<String, String> {
    let (depth, durability) = if latched { (1, 1) } else { (10, 2) };
    let forever = "\n    sec: 2147483647\n    nsec: 4294967295";
    let profile = format!(
        "- history: 1\n  depth: {depth}\n  reliability: 1\n  durability: {durability}\n  deadline:{forever}\n  \
         lifespan:{forever}\n  liveliness: 1\n  liveliness_lease_duration:{forever}\n  \
         avoid_ros_namespace_conventions: false"
    );
    std::collections::BTreeMap::from([("offered_qos_profiles".to_owned(), profile)])
}

/// Writes several heads on `/tf`, each an edge `world → <frame>` (REP 103 axes), in time order:
/// a TF tree with a head frame per person.
///
/// # Errors
/// [`Error::Write`].
pub fn write_tf_heads(path: &Path, world: &str, heads: &[(String, Vec<HeadPose>)]) -> Result<()> {
    let mut out = McapOut::create(path, "ros2")?;
    let schema = ros2::schema_text::TF_MESSAGE.as_bytes();
    let tf = out.channel_with_metadata("/tf", "tf2_msgs/msg/TFMessage", "ros2msg", schema, "cdr", &qos(false))?;
    let mut messages: Vec<(u64, Vec<u8>)> = Vec::new();
    for (frame, poses) in heads {
        for p in poses {
            let Some((t, q)) = source_pose(p, HeadAxes::Rep103) else { continue };
            let edge = ros2::TransformStamped {
                header: ros2::Header { stamp: ros2::Time::from_nanos(p.timestamp_ns), frame_id: world.to_owned() },
                child_frame_id: frame.clone(),
                transform: ros2::Transform {
                    translation: ros2::Vector3 { x: t[0], y: t[1], z: t[2] },
                    rotation: ros2::Quaternion { x: q[0], y: q[1], z: q[2], w: q[3] },
                },
            };
            messages.push((p.timestamp_ns, cdr(path, &ros2::TfMessage { transforms: vec![edge] })?));
        }
    }
    messages.sort_by_key(|m| m.0);
    for (t, data) in messages {
        out.write(tf, t, &data)?;
    }
    out.finish()
}

/// Writes the head poses as a TF chain `world → base → head`: `/tf_static` holds `base` fixed
/// at the origin of `world`, and `/tf` the moving edge `base → head` (REP 103 axes).
///
/// # Errors
/// [`Error::Write`].
pub fn write_tf_chain(path: &Path, world: &str, base: &str, head: &str, poses: &[HeadPose]) -> Result<()> {
    let mut out = McapOut::create(path, "ros2")?;
    let schema = ros2::schema_text::TF_MESSAGE.as_bytes();
    let tf_static =
        out.channel_with_metadata("/tf_static", "tf2_msgs/msg/TFMessage", "ros2msg", schema, "cdr", &qos(true))?;
    let tf = out.channel_with_metadata("/tf", "tf2_msgs/msg/TFMessage", "ros2msg", schema, "cdr", &qos(false))?;
    let edge = |parent: &str, child: &str, t: u64, p: [f64; 3], q: [f64; 4]| ros2::TransformStamped {
        header: ros2::Header { stamp: ros2::Time::from_nanos(t), frame_id: parent.to_owned() },
        child_frame_id: child.to_owned(),
        transform: ros2::Transform {
            translation: ros2::Vector3 { x: p[0], y: p[1], z: p[2] },
            rotation: ros2::Quaternion { x: q[0], y: q[1], z: q[2], w: q[3] },
        },
    };
    let first = poses.first().map_or(0, |p| p.timestamp_ns);
    let fixed = ros2::TfMessage { transforms: vec![edge(world, base, first, [0.0; 3], [0.0, 0.0, 0.0, 1.0])] };
    out.write(tf_static, first, &cdr(path, &fixed)?)?;
    for p in poses {
        let Some((t, q)) = source_pose(p, HeadAxes::Rep103) else { continue };
        let msg = ros2::TfMessage { transforms: vec![edge(base, head, p.timestamp_ns, t, q)] };
        out.write(tf, p.timestamp_ns, &cdr(path, &msg)?)?;
    }
    out.finish()
}

/// Writes `foxglove.PoseInFrame` messages (protobuf, or JSON when `json`), REP 103 axes.
///
/// # Errors
/// [`Error::Write`].
pub fn write_pose_in_frame(path: &Path, topic: &str, frame_id: &str, poses: &[HeadPose], json: bool) -> Result<()> {
    use foxglove::messages::{Pose, PoseInFrame, Quaternion, Timestamp, Vector3};
    let mut out = McapOut::create(path, "")?;
    let ch = if json {
        let schema = br#"{"type":"object","title":"foxglove.PoseInFrame"}"#;
        out.channel(topic, "foxglove.PoseInFrame", "jsonschema", schema, "json")?
    } else {
        out.foxglove_channel::<PoseInFrame>(topic)?
    };
    for p in poses {
        let Some((t, q)) = source_pose(p, HeadAxes::Rep103) else { continue };
        let ts = p.timestamp_ns;
        if json {
            let v = serde_json::json!({
                "timestamp": {"sec": ts / 1_000_000_000, "nsec": ts % 1_000_000_000},
                "frame_id": frame_id,
                "pose": {"position": {"x": t[0], "y": t[1], "z": t[2]}, "orientation": {"x": q[0], "y": q[1], "z": q[2], "w": q[3]}},
            });
            out.write(ch, ts, v.to_string().as_bytes())?;
        } else {
            let msg = PoseInFrame {
                timestamp: Some(Timestamp::new((ts / 1_000_000_000) as u32, (ts % 1_000_000_000) as u32)),
                frame_id: frame_id.to_owned(),
                pose: Some(Pose {
                    position: Some(Vector3 { x: t[0], y: t[1], z: t[2] }),
                    orientation: Some(Quaternion { x: q[0], y: q[1], z: q[2], w: q[3] }),
                }),
            };
            out.write_foxglove(ch, ts, &msg)?;
        }
    }
    out.finish()
}
