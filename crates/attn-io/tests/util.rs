//! Helpers: the shared data folder, temporary files, synthetic poses.

use std::path::PathBuf;

use attn_core::HeadPose;
use attn_core::math::{Iso3, UnitQuat, Vec3};

/// A file of `../shared/data/`, or `None` (with a message saying the test is skipped).
pub fn shared(name: &str) -> Option<PathBuf> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data").join(name);
    if path.exists() {
        Some(path)
    } else {
        eprintln!(
            "skipped: {} not found (the shared data folder ../shared/data is not beside this checkout)",
            path.display()
        );
        None
    }
}

/// A file of the repository's `tests/reference/`.
pub fn reference(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/reference").join(name)
}

/// Frames at 30 Hz of a head turning, with one frame without a pose.
pub fn turning_head(n: usize) -> Vec<HeadPose> {
    (0..n)
        .map(|k| {
            let t = k as u64 * 33_333_333 + 1_000_000_000;
            if k == 7 {
                return HeadPose::no_pose(t);
            }
            let a = k as f32 * 0.05;
            let rot = UnitQuat::from_euler_angles(0.1 * a.sin(), -1.2 + 0.3 * a.cos(), a);
            HeadPose::new(t, Iso3::from_parts(Vec3::new(a.cos(), a.sin(), 1.2 + 0.01 * a).into(), rot))
        })
        .collect()
}

/// Whether two frame lists agree: same times, same presence, poses within `eps`.
pub fn same_poses(a: &[HeadPose], b: &[HeadPose], eps: f32) -> Result<(), String> {
    if a.len() != b.len() {
        return Err(format!("{} frames vs {}", a.len(), b.len()));
    }
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        if x.timestamp_ns != y.timestamp_ns {
            return Err(format!("frame {i}: time {} vs {}", x.timestamp_ns, y.timestamp_ns));
        }
        match (x.world_from_head, y.world_from_head) {
            (None, None) => {}
            (Some(p), Some(q)) => {
                let dt = (p.translation.vector - q.translation.vector).norm();
                let dr = p.rotation.angle_to(&q.rotation);
                if dt > eps || dr > eps {
                    return Err(format!("frame {i}: Δt {dt} Δr {dr}"));
                }
            }
            _ => return Err(format!("frame {i}: pose presence differs")),
        }
    }
    Ok(())
}

/// Writes a rosbag2 SQLite file (rusqlite writing rosbag2's tables) holding the messages of a
/// one-topic MCAP as the topic `/head/pose` of type PoseStamped, beside a `/rosout` topic.
pub fn write_sqlite_bag(mcap_file: &std::path::Path, db3: &std::path::Path) {
    let db = rusqlite::Connection::open(db3).unwrap();
    db.execute_batch(
        "CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
         CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
                             serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);
         CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, timestamp INTEGER NOT NULL,
                               data BLOB NOT NULL);
         CREATE INDEX timestamp_idx ON messages (timestamp ASC);
         INSERT INTO schema VALUES (3, 'jazzy');
         INSERT INTO topics VALUES (1, '/head/pose', 'geometry_msgs/msg/PoseStamped', 'cdr', '');
         INSERT INTO topics VALUES (2, '/rosout', 'rcl_interfaces/msg/Log', 'cdr', '');",
    )
    .unwrap();
    let bytes = std::fs::read(mcap_file).unwrap();
    for (i, m) in mcap::MessageStream::new(&bytes).unwrap().enumerate() {
        let m = m.unwrap();
        db.execute(
            "INSERT INTO messages (id, topic_id, timestamp, data) VALUES (?1, 1, ?2, ?3)",
            rusqlite::params![i as i64 + 1, m.log_time as i64, &m.data[..]],
        )
        .unwrap();
    }
}
