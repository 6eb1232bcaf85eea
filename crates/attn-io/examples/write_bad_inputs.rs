//! Writes the committed corpus of bad inputs, `tests/bad_inputs/` (issue 17): a small good
//! session (`good/`) and, beside it, one file per way a real file goes wrong. Each file's
//! expected outcome (its clear error, or its counted loss and exit code 3) is asserted by
//! `crates/attn-cli/tests/bad_inputs.rs`, which runs `attn` on it as a user would; the cases are
//! listed in `tests/bad_inputs/README.md`.
//!
//! ```sh
//! cargo run -p attn-io --example write_bad_inputs            # rewrites tests/bad_inputs/
//! ```
//!
//! The output is deterministic: running it again gives the same bytes.
#![allow(clippy::expect_used, clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use attn_core::HeadPose;
use attn_core::eval::Label;
use attn_core::fov::{HeadAxes, look_at};
use attn_core::math::Vec3;
use attn_io::cloud::write_ply;
use attn_io::mcap::ros2::{PoseStamped, decode, encode};
use attn_io::poses::write_pose_csv;
use attn_io::write::{write_labels, write_pose_stamped};

/// The session: 12 s at 30 Hz, the head at (0, 0, 1.2) looking at `left` and `right` in turn.
const FRAMES: usize = 360;
const PERIOD_NS: u64 = 33_333_333;
const START_NS: u64 = 1_700_000_000_000_000_000;
const LEFT: [f32; 3] = [2.0, 0.5, 1.2];
const RIGHT: [f32; 3] = [2.0, -0.5, 1.2];

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/bad_inputs");
    let good = root.join("good");
    std::fs::create_dir_all(&good).unwrap();

    // the good session
    let scene = scene();
    write_ply(&good.join("scene.ply"), &scene, None).unwrap();
    std::fs::write(good.join("targets.json"), targets_json(&[("left", LEFT), ("right", RIGHT)])).unwrap();
    let poses = poses();
    write_pose_csv(&good.join("poses.csv"), &poses, HeadAxes::Optical).unwrap();
    write_labels(&good.join("labels.csv"), &labels()).unwrap();
    let mcap = good.join("poses.mcap");
    write_small_chunks(&poses, &mcap, |_, m| m);

    // MCAP: a chunk whose bytes are flipped (its CRC fails), and a file cut after 45 bytes
    let bytes = std::fs::read(&mcap).unwrap();
    let (start, len) = second_chunk(&mcap);
    let mut corrupt = bytes.clone();
    for b in &mut corrupt[start + len / 2..start + len / 2 + 16] {
        *b ^= 0x5a;
    }
    std::fs::write(root.join("corrupt_chunk.mcap"), corrupt).unwrap();
    std::fs::write(root.join("truncated.mcap"), &bytes[..45]).unwrap();
    // a header stamp before 1970
    write_small_chunks(&poses, &root.join("negative_stamp.mcap"), |i, mut m| {
        if i == 100 {
            m.header.stamp.sec = -5;
        }
        m
    });

    // point clouds whose headers lie, and points that are not numbers
    let few = &scene[..500];
    let mut ply = ascii_ply_header(few.len());
    for p in &scene[..550] {
        ply += &format!("{} {} {}\n", p[0], p[1], p[2]);
    }
    std::fs::write(root.join("more_points_than_declared.ply"), ply).unwrap();
    let mut cut = binary_ply(few);
    cut.truncate(cut.len() - 12 * 200);
    std::fs::write(root.join("truncated_binary.ply"), cut).unwrap();
    let mut inf = scene.clone();
    inf[10] = [f32::INFINITY, 0.0, 1.0];
    inf[11] = [0.0, f32::NEG_INFINITY, 1.0];
    std::fs::write(root.join("infinite_points.ply"), binary_ply(&inf)).unwrap();
    let pcd = |declared: usize, width: usize, points: &[[f32; 3]]| {
        let mut s = format!(
            "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH {width}\nHEIGHT 1\n\
             VIEWPOINT 0 0 0 1 0 0 0\nPOINTS {declared}\nDATA ascii\n"
        );
        for p in points {
            s += &format!("{} {} {}\n", p[0], p[1], p[2]);
        }
        s
    };
    std::fs::write(root.join("more_points_than_declared.pcd"), pcd(500, 500, &scene[..550])).unwrap();
    std::fs::write(root.join("width_not_points.pcd"), pcd(500, 400, &scene[..500])).unwrap();
    let mut xyz: String = scene.iter().map(|p| format!("{} {} {}\n", p[0], p[1], p[2])).collect();
    xyz += "nan 0 1\ninf 0 1\n0 1e300 1\n";
    std::fs::write(root.join("non_finite_points.xyz"), xyz).unwrap();

    // poses: orientations off unit norm, none usable, and stamps that are not nanoseconds
    let table = std::fs::read_to_string(good.join("poses.csv")).unwrap();
    let rewrite = |f: &dyn Fn(usize, &[&str]) -> Vec<String>| -> String {
        let mut lines = table.lines();
        let mut out = format!("{}\n", lines.next().unwrap());
        for (i, line) in lines.enumerate() {
            let cells: Vec<&str> = line.split(',').collect();
            out += &(f(i, &cells).join(",") + "\n");
        }
        out
    };
    let scale_q = |i: usize, c: &[&str]| -> Vec<String> {
        let s = if i.is_multiple_of(3) { 1.5 } else { 1.0 };
        c.iter()
            .enumerate()
            .map(|(k, v)| if k >= 4 { format!("{}", v.parse::<f64>().unwrap() * s) } else { (*v).to_owned() })
            .collect()
    };
    std::fs::write(root.join("quaternion_off_unit.csv"), rewrite(&scale_q)).unwrap();
    let zero_q = |_: usize, c: &[&str]| -> Vec<String> {
        c.iter().enumerate().map(|(k, v)| if k >= 4 { "0".into() } else { (*v).to_owned() }).collect()
    };
    std::fs::write(root.join("quaternion_zero.csv"), rewrite(&zero_q)).unwrap();
    let seconds = |i: usize, c: &[&str]| -> Vec<String> {
        let mut v: Vec<String> = c.iter().map(|s| (*s).to_owned()).collect();
        v[0] = format!("{:.6}", i as f64 / 30.0);
        v
    };
    std::fs::write(root.join("stamps_in_seconds.csv"), rewrite(&seconds)).unwrap();
    let whole_ms = |i: usize, c: &[&str]| -> Vec<String> {
        let mut v: Vec<String> = c.iter().map(|s| (*s).to_owned()).collect();
        v[0] = format!("{}", i * 33);
        v
    };
    std::fs::write(root.join("stamps_in_milliseconds.csv"), rewrite(&whole_ms)).unwrap();

    // targets and models that cannot be used
    let many: Vec<(String, [f32; 3])> =
        (0..65).map(|i| (format!("t{i:02}"), [2.0, -1.0 + i as f32 * 0.03, 1.2])).collect();
    let many: Vec<(&str, [f32; 3])> = many.iter().map(|(n, c)| (n.as_str(), *c)).collect();
    std::fs::write(root.join("targets_65.json"), targets_json(&many)).unwrap();
    std::fs::write(root.join("targets_duplicate_name.json"), targets_json(&[("left", LEFT), ("left", RIGHT)])).unwrap();
    std::fs::write(root.join("model_not_a_model.json"), "{\"k\": 2, \"weights\": [0.5, 0.5]}\n").unwrap();

    // labels that cannot be scored
    std::fs::write(root.join("labels_header_only.csv"), "timestamp_ns,target,pose_valid\n").unwrap();
    let shifted: Vec<Label> = labels().into_iter().map(|l| Label { timestamp_ns: l.timestamp_ns / 2, ..l }).collect();
    write_labels(&root.join("labels_other_clock.csv"), &shifted).unwrap();
    println!("wrote {}", root.display());
}

/// A wall 2 m ahead (x = 2.1) and the two targets' front faces (x = 1.85), 5 and 2.5 cm grids.
fn scene() -> Vec<[f32; 3]> {
    let mut points = Vec::new();
    for i in 0..=40 {
        for j in 0..=30 {
            points.push([2.1, -1.0 + i as f32 * 0.05, 0.45 + j as f32 * 0.05]);
        }
    }
    for c in [LEFT, RIGHT] {
        for i in 0..=12 {
            for j in 0..=12 {
                points.push([c[0] - 0.15, c[1] - 0.15 + i as f32 * 0.025, c[2] - 0.15 + j as f32 * 0.025]);
            }
        }
    }
    points
}

fn targets_json(targets: &[(&str, [f32; 3])]) -> String {
    let specs: Vec<serde_json::Value> = targets
        .iter()
        .map(|(name, c)| serde_json::json!({"name": name, "box": {"center": c, "size": [0.3, 0.3, 0.3]}}))
        .collect();
    serde_json::to_string_pretty(&serde_json::json!({"frame_id": "world", "targets": specs})).unwrap() + "\n"
}

/// Which target frame `k` looks at: 2 s each, left first.
fn looked_at(k: usize) -> (&'static str, [f32; 3]) {
    if (k / 60).is_multiple_of(2) { ("left", LEFT) } else { ("right", RIGHT) }
}

fn poses() -> Vec<HeadPose> {
    (0..FRAMES)
        .map(|k| {
            let t = START_NS + k as u64 * PERIOD_NS;
            let (_, c) = looked_at(k);
            let eye = Vec3::new(0.0, 0.0, 1.2);
            let pose = look_at(eye, Vec3::new(c[0], c[1], c[2]), Vec3::z()).unwrap();
            HeadPose::new(t, pose)
        })
        .collect()
}

fn labels() -> Vec<Label> {
    (0..FRAMES)
        .map(|k| Label {
            timestamp_ns: START_NS + k as u64 * PERIOD_NS,
            target: looked_at(k).0.to_owned(),
            pose_valid: true,
        })
        .collect()
}

/// The poses as a ROS 2 bag of `PoseStamped` in chunks of about 2 KB (several chunks in a small
/// file), each message passed through `edit` first.
fn write_small_chunks(poses: &[HeadPose], path: &Path, edit: impl Fn(usize, PoseStamped) -> PoseStamped) {
    let dir = tempfile::tempdir().unwrap();
    let plain = dir.path().join("plain.mcap");
    write_pose_stamped(&plain, "/head", "world", poses, 0).unwrap();
    let mut report = attn_io::Report::default();
    let mut messages = Vec::new();
    attn_io::mcap::for_each_message(&plain, &mut report, |m| messages.push((m.log_time, m.data.to_vec()))).unwrap();
    let options =
        mcap::WriteOptions::new().compression(Some(mcap::Compression::Zstd)).profile("ros2").chunk_size(Some(2048));
    let mut w =
        mcap::Writer::with_options(std::io::BufWriter::new(std::fs::File::create(path).unwrap()), options).unwrap();
    let schema = w
        .add_schema(
            "geometry_msgs/msg/PoseStamped",
            "ros2msg",
            attn_io::mcap::ros2::schema_text::POSE_STAMPED.as_bytes(),
        )
        .unwrap();
    let channel = w.add_channel(schema, "/head", "cdr", &Default::default()).unwrap();
    for (i, (t, data)) in messages.iter().enumerate() {
        let m = encode(&edit(i, decode(data).unwrap())).unwrap();
        let header =
            mcap::records::MessageHeader { channel_id: channel, sequence: i as u32, log_time: *t, publish_time: *t };
        w.write_to_known_channel(&header, &m).unwrap();
    }
    w.finish().unwrap();
}

/// The byte range of the file's second chunk record, from its summary.
fn second_chunk(path: &Path) -> (usize, usize) {
    let summary = attn_io::mcap::read_summary(path).unwrap().unwrap();
    let c = &summary.chunk_indexes[1];
    (c.chunk_start_offset as usize, c.chunk_length as usize)
}

fn ascii_ply_header(n: usize) -> String {
    format!(
        "ply\nformat ascii 1.0\nelement vertex {n}\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
    )
}

fn binary_ply(points: &[[f32; 3]]) -> Vec<u8> {
    let mut out = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nend_header\n",
        points.len()
    )
    .into_bytes();
    for p in points {
        for c in p {
            out.extend(c.to_le_bytes());
        }
    }
    out
}
