//! Bad input: one clear error naming the file and the place, or — when continuing is safe — the
//! good records kept and the skipped ones counted. Nothing panics.

use attn_io::Error;
use attn_io::cloud::read_cloud;
use attn_io::poses::{PoseOptions, read_poses};
use attn_io::targets::read_targets;
use attn_io::write::{McapOut, write_pose_stamped};

use crate::util::turning_head;

#[test]
fn truncated_and_corrupt_mcap_keep_what_was_read() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.mcap");
    // enough frames for several zstd chunks
    write_pose_stamped(&full, "/head", "world", &turning_head(30_000), 0).unwrap();
    let bytes = std::fs::read(&full).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 3 / 5]).unwrap();
    let log = read_poses(&cut, &PoseOptions { topic: Some("/head".into()), ..Default::default() }).unwrap().remove(0);
    assert!(log.report.lost_data(), "the truncation is reported");
    assert!(log.poses.len() > 5_000 && log.poses.len() < 29_999, "{} frames kept", log.poses.len());
    assert!(log.report.to_string().contains("cut.mcap"), "{}", log.report);

    // flip bytes in the middle: a chunk's CRC fails
    let mut corrupt = bytes.clone();
    let mid = corrupt.len() / 2;
    for b in &mut corrupt[mid..mid + 64] {
        *b ^= 0x5a;
    }
    let bad = dir.path().join("corrupt.mcap");
    std::fs::write(&bad, &corrupt).unwrap();
    match read_poses(&bad, &PoseOptions { topic: Some("/head".into()), ..Default::default() }) {
        Ok(logs) => assert!(logs[0].report.lost_data()),
        Err(e) => assert!(e.to_string().contains("corrupt.mcap"), "{e}"),
    }
}

#[test]
fn not_mcap_and_empty_files_are_errors_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    for (name, content) in [("empty.mcap", &b""[..]), ("text.mcap", b"hello, this is not an MCAP file at all\n")] {
        let p = dir.path().join(name);
        std::fs::write(&p, content).unwrap();
        let err = read_poses(&p, &PoseOptions::default()).unwrap_err();
        assert!(matches!(err, Error::Mcap { .. }), "{err}");
        assert!(err.to_string().contains(name), "{err}");
    }
    for name in ["empty.csv", "empty.ply", "empty.pcd", "empty.json"] {
        let p = dir.path().join(name);
        std::fs::write(&p, b"").unwrap();
        let err = match name {
            "empty.csv" => read_poses(&p, &PoseOptions::default()).unwrap_err(),
            "empty.json" => read_targets(&p).unwrap_err(),
            _ => read_cloud(&p).unwrap_err(),
        };
        assert!(err.to_string().contains(name), "{err}");
    }
}

/// A `/head` PoseStamped (CDR) channel in `out`.
fn pose_stamped_channel(out: &mut McapOut) -> u16 {
    out.channel(
        "/head",
        "geometry_msgs/msg/PoseStamped",
        "ros2msg",
        attn_io::mcap::ros2::schema_text::POSE_STAMPED.as_bytes(),
        "cdr",
    )
    .unwrap()
}

/// Every message of a bag: its log time and bytes.
fn messages_of(path: &std::path::Path) -> Vec<(u64, Vec<u8>)> {
    let mut report = attn_io::Report::default();
    let mut messages = Vec::new();
    attn_io::mcap::for_each_message(path, &mut report, |m| messages.push((m.log_time, m.data.to_vec()))).unwrap();
    messages
}

#[test]
fn messages_that_do_not_match_their_schema_are_skipped_and_counted() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("mixed.mcap");
    let good = dir.path().join("good.mcap");
    write_pose_stamped(&good, "/head", "world", &turning_head(12), 0).unwrap();
    // copy the good bag's messages and add three that are not PoseStamped CDR
    let mut out = McapOut::create(&p, "ros2").unwrap();
    let ch = pose_stamped_channel(&mut out);
    let messages = messages_of(&good);
    for (t, data) in &messages {
        out.write(ch, *t, data).unwrap();
    }
    for garbage in [
        &b"\x00\x01\x00\x00short"[..],
        b"\x00\x01",
        b"\x00\x0b\x00\x00xcdr2 is not supported........................................",
    ] {
        out.write(ch, 1, garbage).unwrap();
    }
    out.finish().unwrap();
    let log = read_poses(&p, &PoseOptions::default()).unwrap().remove(0);
    assert_eq!(log.poses.len(), 11);
    assert_eq!(log.report.skipped_count(), 3, "{}", log.report);
    assert!(log.report.to_string().contains("message 11 of /head"), "{}", log.report);
}

#[test]
fn a_negative_header_stamp_is_a_skipped_message_not_time_zero() {
    use attn_io::mcap::ros2::{PoseStamped, decode, encode};
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.mcap");
    write_pose_stamped(&good, "/head", "world", &turning_head(12), 0).unwrap();
    let p = dir.path().join("negative.mcap");
    let mut out = McapOut::create(&p, "ros2").unwrap();
    let ch = pose_stamped_channel(&mut out);
    let messages = messages_of(&good);
    for (i, (t, data)) in messages.iter().enumerate() {
        let mut m: PoseStamped = decode(data).unwrap();
        if i == 5 {
            m.header.stamp.sec = -5;
        }
        out.write(ch, *t, &encode(&m).unwrap()).unwrap();
    }
    out.finish().unwrap();
    let clean = read_poses(&good, &PoseOptions::default()).unwrap().remove(0);
    let log = read_poses(&p, &PoseOptions::default()).unwrap().remove(0);
    assert_eq!(log.poses.len(), clean.poses.len() - 1);
    assert!(log.poses.iter().all(|q| q.timestamp_ns > 0), "no frame at t = 0");
    assert_eq!(log.report.skipped_count(), 1, "{}", log.report);
    assert!(log.report.to_string().contains("sec = -5 is negative"), "{}", log.report);
}

#[test]
fn an_openface_faces_skipped_rows_are_reported_with_that_face_only() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("faces.csv");
    let mut text = String::from(
        "frame, face_id, timestamp, confidence, success, pose_Tx, pose_Ty, pose_Tz, pose_Rx, pose_Ry, pose_Rz\n",
    );
    for k in 0..10 {
        let t = f64::from(k) / 30.0;
        text.push_str(&format!("{k}, 0, {t:.4}, 0.9, 1, 0, 0, 600, 0, 0, 0\n"));
        // face 1's rows 3, 5 and 7 have a broken cell
        let tz = if k % 2 == 1 && (3..=7).contains(&k) { "x".to_owned() } else { "620".to_owned() };
        text.push_str(&format!("{k}, 1, {t:.4}, 0.9, 1, 100, 0, {tz}, 0, 0, 0\n"));
    }
    std::fs::write(&p, text).unwrap();
    let logs = read_poses(&p, &PoseOptions::default()).unwrap();
    assert_eq!(logs.len(), 2);
    let by = |f: u32| logs.iter().find(|l| l.face_id == Some(f)).unwrap();
    assert_eq!(by(0).report.skipped_count(), 0, "{}", by(0).report);
    assert_eq!(by(1).report.skipped_count(), 3, "{}", by(1).report);
    assert_eq!((by(0).poses.len(), by(1).poses.len()), (10, 7));
}

#[test]
fn unknown_encodings_are_not_taken_for_poses() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("ros1.mcap");
    let mut out = McapOut::create(&p, "").unwrap();
    let ch = out.channel("/head", "geometry_msgs/PoseStamped", "ros1msg", b"", "ros1").unwrap();
    out.write(ch, 1, b"....").unwrap();
    out.finish().unwrap();
    let err = read_poses(&p, &PoseOptions::default()).unwrap_err();
    assert!(matches!(err, Error::NoPoseTopic { .. }), "{err}");
    assert!(err.to_string().contains("/head (geometry_msgs/PoseStamped, ros1, 1 messages)"), "{err}");
    let err = read_poses(&p, &PoseOptions { topic: Some("/nope".into()), ..Default::default() }).unwrap_err();
    assert!(err.to_string().contains("`/nope` is not in the file"), "{err}");
}

#[test]
fn csv_with_missing_columns_or_bad_cells() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing.csv");
    std::fs::write(&missing, "timestamp_ns,x,y,z,qx,qy,qw\n0,0,0,0,0,0,1\n").unwrap();
    let err = read_poses(&missing, &PoseOptions::default()).unwrap_err();
    assert!(err.to_string().contains("missing column `qz`") && err.to_string().contains("the header"), "{err}");

    let cells = dir.path().join("cells.csv");
    std::fs::write(&cells, "timestamp_ns,x,y,z,qx,qy,qz,qw\n0,0,0,0,0,0,0,1\n1,abc,0,0,0,0,0,1\n2,0,0,0,0,0,0,1\n")
        .unwrap();
    let log = read_poses(&cells, &PoseOptions::default()).unwrap().remove(0);
    assert_eq!(log.poses.len(), 2);
    assert!(log.report.lost_data());
    assert!(
        log.report.to_string().contains("line 3, column `x`: `abc` is not a number")
            || log.report.to_string().contains("line 3: column `x`: `abc` is not a number"),
        "{}",
        log.report
    );

    let openface = dir.path().join("face.csv");
    std::fs::write(&openface, "frame, timestamp, confidence, success, pose_Tx, pose_Ty, pose_Tz, pose_Rx, pose_Ry\n1, 0.0, 0.98, 1, 1, 2, 600, 0, 0\n").unwrap();
    let err = read_poses(&openface, &PoseOptions::default()).unwrap_err();
    assert!(err.to_string().contains("missing OpenFace column `pose_Rz`"), "{err}");

    let other = dir.path().join("other.csv");
    std::fs::write(&other, "a,b,c\n1,2,3\n").unwrap();
    assert!(matches!(read_poses(&other, &PoseOptions::default()).unwrap_err(), Error::Unsupported { .. }));
}

#[test]
fn clouds_whose_headers_lie() {
    let dir = tempfile::tempdir().unwrap();
    let ply = dir.path().join("lies.ply");
    let mut body = b"ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty float x\nproperty float y\nproperty float z\nend_header\n".to_vec();
    body.extend(std::iter::repeat_n(0u8, 10 * 12));
    std::fs::write(&ply, &body).unwrap();
    let err = read_cloud(&ply).unwrap_err();
    assert!(err.to_string().contains("lies.ply"), "{err}");

    let no_z = dir.path().join("no_z.ply");
    std::fs::write(
        &no_z,
        "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n",
    )
    .unwrap();
    assert!(read_cloud(&no_z).unwrap_err().to_string().contains("no `z` property"));

    let pcd = dir.path().join("lies.pcd");
    std::fs::write(
        &pcd,
        "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 5\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 5\nDATA ascii\n1 2 3\n4 5 6\n",
    )
    .unwrap();
    let err = read_cloud(&pcd).unwrap_err();
    assert!(err.to_string().contains("lies.pcd"), "{err}");

    let nan = dir.path().join("nan.xyz");
    std::fs::write(&nan, "nan nan nan\n").unwrap();
    assert!(matches!(read_cloud(&nan).unwrap_err(), Error::Empty { .. }));
}

#[test]
fn bad_targets_files() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            r#"{"targets": [{"name": "a", "box": {"center": [0,0,0], "size": [1,1,1]}, "sphere": {"center": [0,0,0], "radius": 1}}]}"#,
            "exactly one of",
        ),
        (
            r#"{"targets": [{"name": "a", "box": {"center": [0,0,0], "size": [1,1,1], "yaw_deg": 3, "rotation_xyzw": [0,0,0,1]}}]}"#,
            "not both",
        ),
        (r#"{"targets": [{"name": "a", "sphere": {"center": [0,0,0], "radius": -1}}]}"#, "sphere.radius"),
        (
            r#"{"targets": [{"name": "a", "sphere": {"center": [0,0,0], "radius": 1}}, {"name": "a", "sphere": {"center": [1,0,0], "radius": 1}}]}"#,
            "unique",
        ),
        ("{\"targets\": [\n  {\"name\": \"a\" \"sphere\": 1}]}", "line 2"),
    ];
    for (text, expected) in cases {
        let p = dir.path().join("t.json");
        std::fs::write(&p, text).unwrap();
        let err = read_targets(&p).unwrap_err().to_string();
        assert!(err.contains(expected) && err.contains("t.json"), "{err}");
    }
}

#[test]
fn a_line_that_is_not_utf8_is_a_skipped_line_not_an_unreadable_file() {
    // found by the mutation fuzzer (tests/fuzz.rs): one byte 0xff made the whole file
    // "cannot read"
    let dir = tempfile::tempdir().unwrap();
    let xyz = dir.path().join("one_bad_line.xyz");
    std::fs::write(&xyz, b"0 0 1\n1 0 1\n\xff\xfe 2 1\n0 1 1\n").unwrap();
    let cloud = read_cloud(&xyz).unwrap();
    assert_eq!(cloud.points.len(), 3);
    assert_eq!(cloud.report.skipped_count(), 1, "{}", cloud.report);
    assert!(cloud.report.to_string().contains("line 3: not UTF-8"), "{}", cloud.report);
    let jsonl = dir.path().join("one_bad_line.jsonl");
    let good = |t: u64| {
        format!("{{\"timestamp_ns\": {t}, \"x\": 0, \"y\": 0, \"z\": 1, \"qx\": 0, \"qy\": 0, \"qz\": 0, \"qw\": 1}}\n")
    };
    let mut body = (0..20).map(|k| good(1_000_000_000 + k * 33_333_333)).collect::<String>().into_bytes();
    body.extend(b"{\"timestamp_ns\": \xff}\n");
    std::fs::write(&jsonl, body).unwrap();
    let log = read_poses(&jsonl, &PoseOptions::default()).unwrap().remove(0);
    assert_eq!(log.poses.len(), 20);
    assert!(log.report.to_string().contains("line 21: not UTF-8"), "{}", log.report);
}
