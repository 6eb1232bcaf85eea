//! Every writer, read back by its reader.

use attn_core::{HeadAxes, NamedTarget, TargetShape};
use attn_io::cloud::{read_cloud, write_ply, write_ply_with_attention};
use attn_io::poses::{PoseOptions, read_poses, write_pose_csv, write_pose_jsonl};
use attn_io::targets::{Targets, read_targets, write_targets};
use attn_io::write::{
    TrackRow, TrackTable, read_track, write_pose_in_frame, write_pose_stamped, write_tf_chain, write_track_csv,
    write_track_jsonl,
};
use proptest::prelude::*;

use crate::util::{same_poses, turning_head, write_sqlite_bag};

fn without_gaps(p: &[attn_core::HeadPose]) -> Vec<attn_core::HeadPose> {
    p.iter().filter(|p| p.has_pose()).copied().collect()
}

#[test]
fn mcap_pose_logs_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let poses = turning_head(60);
    let cases = [
        ("pose_stamped.mcap", PoseOptions::default()),
        ("tf.mcap", PoseOptions { frame: Some("head".into()), ..Default::default() }),
        ("fox_proto.mcap", PoseOptions::default()),
        ("fox_json.mcap", PoseOptions::default()),
    ];
    write_pose_stamped(&dir.path().join(cases[0].0), "/head", "world", &poses, 2_000_000).unwrap();
    write_tf_chain(&dir.path().join(cases[1].0), "world", "base", "head", &poses).unwrap();
    write_pose_in_frame(&dir.path().join(cases[2].0), "/head", "world", &poses, false).unwrap();
    write_pose_in_frame(&dir.path().join(cases[3].0), "/head", "world", &poses, true).unwrap();
    for (name, options) in cases {
        let log = read_poses(&dir.path().join(name), &options).unwrap().remove(0);
        assert_eq!(log.head_axes, HeadAxes::Rep103, "{name}");
        assert!(!log.report.lost_data(), "{name}: {}", log.report);
        // writers skip frames without a pose, as a failing tracker publishes nothing
        same_poses(&without_gaps(&poses), &log.poses, 1e-5).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

/// A rosbag2 bag folder as `ros2 bag record` leaves it (metadata.yaml and split MCAP files,
/// named `_0`, `_1`, … `_10`) reads as the poses of all its files, in time order.
#[test]
fn a_bag_folder_reads_as_its_split_files_together() {
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("rosbag2_2026_12_16");
    std::fs::create_dir(&bag).unwrap();
    std::fs::write(bag.join("metadata.yaml"), "rosbag2_bagfile_information:\n  storage_identifier: mcap\n").unwrap();
    let poses = without_gaps(&turning_head(66));
    for (k, part) in poses.chunks(6).enumerate() {
        write_pose_stamped(&bag.join(format!("rosbag2_2026_12_16_{k}.mcap")), "/head", "world", part, 0).unwrap();
    }
    let log = read_poses(&bag, &PoseOptions::default()).unwrap().remove(0);
    assert!(log.source.contains("11 split files"), "{}", log.source);
    same_poses(&poses, &log.poses, 1e-5).unwrap();
    // a folder that is not a bag, and a storage file that is no SQLite database, say what they are
    let err = read_poses(dir.path(), &PoseOptions::default()).unwrap_err().to_string();
    assert!(err.contains("no metadata.yaml"), "{err}");
    std::fs::write(bag.join("rosbag2_2026_12_16_0.db3"), b"SQLite format 3\0").unwrap();
    let err = read_poses(&bag, &PoseOptions::default()).unwrap_err().to_string();
    assert!(err.contains("not a readable rosbag2 SQLite bag"), "{err}");
}

/// A rosbag2 SQLite bag (rusqlite writing rosbag2's tables, with the CDR messages of a
/// PoseStamped MCAP) reads as the same poses, as a `.db3` file, under another name, and as its
/// bag folder.
#[test]
fn a_sqlite_bag_reads_as_the_mcap_it_was_made_from() {
    let dir = tempfile::tempdir().unwrap();
    let poses = without_gaps(&turning_head(40));
    let mcap_file = dir.path().join("head.mcap");
    write_pose_stamped(&mcap_file, "/head/pose", "world", &poses, 2_000_000).unwrap();
    let bag = dir.path().join("bag");
    std::fs::create_dir(&bag).unwrap();
    let db3 = bag.join("bag_0.db3");
    write_sqlite_bag(&mcap_file, &db3);
    std::fs::write(bag.join("metadata.yaml"), "rosbag2_bagfile_information:\n  storage_identifier: sqlite3\n").unwrap();
    let from_mcap = read_poses(&mcap_file, &PoseOptions::default()).unwrap().remove(0);
    let renamed = dir.path().join("recording");
    std::fs::copy(&db3, &renamed).unwrap();
    for path in [&db3, &renamed, &bag] {
        let log = read_poses(path, &PoseOptions::default()).unwrap().remove(0);
        assert_eq!(log.poses, from_mcap.poses, "{}", path.display());
        assert!(log.source.contains("/head/pose"), "{}", log.source);
        // log time, from the messages table
        let by_log = read_poses(path, &PoseOptions { time: attn_io::poses::TimeSource::Log, ..Default::default() })
            .unwrap()
            .remove(0);
        assert_eq!(by_log.poses[0].timestamp_ns, poses[0].timestamp_ns + 2_000_000);
    }
    same_poses(&poses, &from_mcap.poses, 1e-5).unwrap();
}

#[test]
fn pose_tables_round_trip_with_their_gaps() {
    let dir = tempfile::tempdir().unwrap();
    let poses = turning_head(40);
    for axes in [HeadAxes::Optical, HeadAxes::Rep103] {
        let csv = dir.path().join("p.csv");
        let jsonl = dir.path().join("p.jsonl");
        write_pose_csv(&csv, &poses, axes).unwrap();
        write_pose_jsonl(&jsonl, &poses, axes).unwrap();
        let options = PoseOptions { head_axes: Some(axes), ..Default::default() };
        for path in [csv, jsonl] {
            let log = read_poses(&path, &options).unwrap().remove(0);
            same_poses(&poses, &log.poses, 1e-6).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        }
    }
    // pandas writes a missing value as an empty cell: such a row is a frame without a pose
    let csv = dir.path().join("pandas.csv");
    std::fs::write(&csv, "timestamp_ns,x,y,z,qx,qy,qz,qw\n0,0,0,1,0,0,0,1\n33333333,,,,,,,\n66666667,0,0,1,0,0,0,1\n")
        .unwrap();
    let log = read_poses(&csv, &PoseOptions::default()).unwrap().remove(0);
    assert_eq!(log.poses.len(), 3);
    assert!(log.poses[0].has_pose() && !log.poses[1].has_pose() && log.poses[2].has_pose());
    assert!(!log.report.lost_data(), "{}", log.report);
}

#[test]
fn clouds_targets_and_tracks_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let points: Vec<[f32; 3]> = (0..500).map(|i| [i as f32 * 0.01, (i % 7) as f32, -(i as f32).sqrt()]).collect();
    let colors: Vec<[u8; 3]> = (0..500).map(|i| [i as u8, (i * 3) as u8, 200]).collect();
    let ply = dir.path().join("c.ply");
    write_ply(&ply, &points, Some(&colors)).unwrap();
    let back = read_cloud(&ply).unwrap();
    assert_eq!(back.points, points);
    assert_eq!(back.colors.as_deref(), Some(&colors[..]));
    assert_eq!(back.format, "ply binary_little_endian");

    let attention: Vec<f32> = (0..500).map(|i| (i as f32 * 0.1).sin().max(0.0)).collect();
    write_ply_with_attention(&ply, &points, &attention).unwrap();
    let back = read_cloud(&ply).unwrap();
    assert!(back.fields.iter().any(|f| f == "attention"));
    assert_eq!(back.points, points);
    assert_eq!(back.attention.as_deref(), Some(&attention[..]), "the attention values come back exactly");

    let targets = Targets {
        frame_id: "world".into(),
        targets: vec![
            NamedTarget {
                name: "screen".into(),
                shape: TargetShape::box_with_yaw([0.5, 1.0, 1.1], [0.6, 0.05, 0.35], 25.0),
                action: None,
            },
            NamedTarget {
                name: "ball".into(),
                shape: TargetShape::Sphere { center: [1.0, 0.0, 0.5], radius: 0.1 },
                action: Some("play".into()),
            },
        ],
    };
    let t = dir.path().join("targets.json");
    write_targets(&t, &targets).unwrap();
    let back = read_targets(&t).unwrap();
    assert_eq!(back.frame_id, "world");
    assert_eq!(back.targets.len(), 2);
    assert_eq!(back.targets[1], targets.targets[1]);
    if let (TargetShape::Box { rotation_xyzw: a, .. }, TargetShape::Box { rotation_xyzw: b, .. }) =
        (&back.targets[0].shape, &targets.targets[0].shape)
    {
        assert!(a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12));
    }

    let names: Vec<String> = vec!["screen".into(), "sheet, left".into(), "none".into()];
    let rows = (0..20)
        .map(|i| TrackRow {
            timestamp_ns: 1_000_000_000 + i * 33_333_333,
            target: names[i as usize % 3].clone(),
            confidence: 0.5 + 0.01 * i as f64,
            state: ["ok", "no_pose", "empty_view"][i as usize % 3].into(),
            posterior: vec![0.25, 0.5, 0.25],
        })
        .collect();
    let track = TrackTable { names, rows };
    for name in ["track.csv", "track.jsonl"] {
        let p = dir.path().join(name);
        if name.ends_with("csv") {
            write_track_csv(&p, &track).unwrap();
        } else {
            write_track_jsonl(&p, &track).unwrap();
        }
        assert_eq!(read_track(&p).unwrap(), track, "{name}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, rng_seed: proptest::test_runner::RngSeed::Fixed(7), ..ProptestConfig::default() })]

    #[test]
    fn ply_and_xyz_round_trip_any_finite_points(points in prop::collection::vec(prop::array::uniform3(-1e4f32..1e4), 1..200)) {
        let dir = tempfile::tempdir().unwrap();
        let ply = dir.path().join("p.ply");
        write_ply(&ply, &points, None).unwrap();
        prop_assert_eq!(read_cloud(&ply).unwrap().points, points.clone());
        let xyz = dir.path().join("p.xyz");
        let text: String = points.iter().map(|p| format!("{} {} {}\n", p[0], p[1], p[2])).collect();
        std::fs::write(&xyz, text).unwrap();
        prop_assert_eq!(read_cloud(&xyz).unwrap().points, points);
    }
}

/// viz.mcap for Foxglove: a frame transform per pose, a posterior schema that lists the names,
/// the field of view deleted on a frame without a pose; and a TF chain whose `/tf_static`
/// latches (durability transient local) in `ros2 bag play`.
#[test]
fn viz_follows_the_head_and_drops_the_field_of_view_without_a_pose() {
    use attn_io::write::{TrackRow, TrackTable, VizInput, write_tf_chain, write_viz};
    use foxglove::messages::{FrameTransform, SceneUpdate};
    use prost::Message;

    let dir = tempfile::tempdir().unwrap();
    let mut poses = turning_head(20);
    poses[7] = attn_core::HeadPose::no_pose(poses[7].timestamp_ns);
    let names = vec!["screen".to_owned(), "none".to_owned()];
    let rows = poses
        .iter()
        .map(|p| TrackRow {
            timestamp_ns: p.timestamp_ns,
            target: if p.has_pose() { "screen".into() } else { String::new() },
            confidence: 0.8,
            state: if p.has_pose() { "ok".into() } else { "no_pose".into() },
            posterior: vec![0.8, 0.2],
        })
        .collect();
    let track = TrackTable { names, rows };
    let points = [[1.0f32, 0.0, 1.0], [1.0, 0.5, 1.0]];
    let fov = attn_core::FovParams::default();
    let path = dir.path().join("viz.mcap");
    let snapshots = vec![(poses[5].timestamp_ns, vec![0.5, 0.0])];
    let input = VizInput {
        points: &points,
        attention: &[1.0, 0.0],
        model: None,
        poses: &poses,
        fov: &fov,
        track: &track,
        snapshots: &snapshots,
    };
    write_viz(&path, &input).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let (mut transforms, mut deletions, mut schema, mut maps) = (0, Vec::new(), None, Vec::new());
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        match m.channel.topic.as_str() {
            "/attn/transforms" => {
                let t = FrameTransform::decode(&m.data[..]).unwrap();
                assert_eq!((t.parent_frame_id.as_str(), t.child_frame_id.as_str()), ("world", "head"));
                transforms += 1;
            }
            "/attn/fov" => {
                let u = SceneUpdate::decode(&m.data[..]).unwrap();
                if !u.deletions.is_empty() {
                    deletions.push(m.log_time);
                }
            }
            "/attn/posterior" => schema = m.channel.schema.as_ref().map(|s| s.data.to_vec()),
            "/attn/attention_map" => {
                let cloud = foxglove::messages::PointCloud::decode(&m.data[..]).unwrap();
                // the first point's attention, after x, y, z
                maps.push((m.log_time, f32::from_le_bytes(cloud.data[12..16].try_into().unwrap())));
            }
            _ => {}
        }
    }
    assert_eq!(transforms, 19, "one per frame with a pose");
    let end = poses.last().unwrap().timestamp_ns;
    assert_eq!(maps, [(poses[5].timestamp_ns, 0.5), (end, 1.0)], "the map as it grows, then the whole log's");
    assert_eq!(deletions, [poses[7].timestamp_ns], "the field of view goes on the frame without a pose");
    let schema: serde_json::Value = serde_json::from_slice(&schema.unwrap()).unwrap();
    let listed = schema["properties"]["posterior"]["properties"].as_object().unwrap();
    assert!(listed.contains_key("screen") && listed.contains_key("none"), "{schema}");

    let tf = dir.path().join("tf.mcap");
    write_tf_chain(&tf, "world", "base", "head", &poses).unwrap();
    let bytes = std::fs::read(&tf).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    for c in summary.channels.values() {
        let qos = &c.metadata["offered_qos_profiles"];
        let latched = c.topic == "/tf_static";
        assert!(qos.contains(if latched { "durability: 1" } else { "durability: 2" }), "{}: {qos}", c.topic);
    }
}

/// Meshes as scenes: the same 2 × 1 m rectangle (z = 0.5) as OBJ, as a PLY with faces (written
/// by ply-rs-bw), as glTF with its .bin and as GLB, each sampled uniformly by area: about
/// area × density points, all on the rectangle, the same every time.
#[test]
fn meshes_are_sampled_by_area() {
    use ply_rs_bw::ply::{
        Addable, DefaultElement, ElementDef, Encoding, Ply, Property, PropertyDef, PropertyType, ScalarType,
    };
    let dir = tempfile::tempdir().unwrap();
    let corners = [[0.0f32, 0.0, 0.5], [2.0, 0.0, 0.5], [2.0, 1.0, 0.5], [0.0, 1.0, 0.5]];
    // OBJ: one quad (tobj triangulates it)
    let obj = dir.path().join("room.obj");
    let mut text: String = corners.iter().map(|c| format!("v {} {} {}\n", c[0], c[1], c[2])).collect();
    text.push_str("f 1 2 3 4\n");
    std::fs::write(&obj, text).unwrap();
    // PLY: four vertices and one quad face
    let ply_path = dir.path().join("room.ply");
    let mut ply = Ply::<DefaultElement>::new();
    ply.header.encoding = Encoding::Ascii;
    let mut vertex = ElementDef::new("vertex".to_owned());
    for n in ["x", "y", "z"] {
        vertex.properties.add(PropertyDef::new(n.to_owned(), PropertyType::Scalar(ScalarType::Float)));
    }
    vertex.count = 4;
    let mut face = ElementDef::new("face".to_owned());
    face.properties
        .add(PropertyDef::new("vertex_indices".to_owned(), PropertyType::List(ScalarType::UChar, ScalarType::Int)));
    face.count = 1;
    ply.header.elements.add(vertex);
    ply.header.elements.add(face);
    let vertices = corners
        .iter()
        .map(|c| {
            let mut e = DefaultElement::new();
            for (n, v) in ["x", "y", "z"].iter().zip(c) {
                e.insert((*n).to_owned(), Property::Float(*v));
            }
            e
        })
        .collect();
    let mut f = DefaultElement::new();
    f.insert("vertex_indices".to_owned(), Property::ListInt(vec![0, 1, 2, 3]));
    ply.payload.insert("vertex".to_owned(), vertices);
    ply.payload.insert("face".to_owned(), vec![f]);
    let mut out = std::fs::File::create(&ply_path).unwrap();
    ply_rs_bw::writer::Writer::new().write_ply(&mut out, &mut ply).unwrap();
    // glTF: positions (4 × vec3 f32) then indices (6 × u16) in one buffer
    let mut bin = Vec::new();
    for c in &corners {
        for v in c {
            bin.extend_from_slice(&v.to_le_bytes());
        }
    }
    for i in [0u16, 1, 2, 0, 2, 3] {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    let json = |uri: Option<&str>| {
        let buffer = match uri {
            Some(u) => format!(r#"{{"byteLength": {}, "uri": "{u}"}}"#, bin.len()),
            None => format!(r#"{{"byteLength": {}}}"#, bin.len()),
        };
        format!(
            r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}],
            "nodes": [{{"mesh": 0}}], "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}, "indices": 1}}]}}],
            "buffers": [{buffer}],
            "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 48}}, {{"buffer": 0, "byteOffset": 48, "byteLength": 12}}],
            "accessors": [
              {{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0.5], "max": [2, 1, 0.5]}},
              {{"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"}}]}}"#
        )
    };
    let gltf = dir.path().join("room.gltf");
    std::fs::write(dir.path().join("room.bin"), &bin).unwrap();
    std::fs::write(&gltf, json(Some("room.bin"))).unwrap();
    // GLB: header, the JSON chunk (padded with spaces), the BIN chunk
    let glb = dir.path().join("room.glb");
    let mut j = json(None).into_bytes();
    while j.len() % 4 != 0 {
        j.push(b' ');
    }
    let total = 12 + 8 + j.len() + 8 + bin.len();
    let mut g = Vec::new();
    g.extend_from_slice(b"glTF");
    g.extend_from_slice(&2u32.to_le_bytes());
    g.extend_from_slice(&(total as u32).to_le_bytes());
    g.extend_from_slice(&(j.len() as u32).to_le_bytes());
    g.extend_from_slice(b"JSON");
    g.extend_from_slice(&j);
    g.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    g.extend_from_slice(b"BIN\0");
    g.extend_from_slice(&bin);
    std::fs::write(&glb, g).unwrap();
    for path in [&obj, &ply_path, &gltf, &glb] {
        let a = attn_io::cloud::read_cloud_with(path, 5000.0).unwrap();
        let n = a.points.len() as f64;
        assert!((n - 10_000.0).abs() < 5.0 * 100.0, "{}: {n} points for 2 m² at 5,000 per m²", path.display());
        assert!(a.points.iter().all(|p| (0.0..=2.0).contains(&p[0]) && (0.0..=1.0).contains(&p[1]) && p[2] == 0.5));
        // uniform: the left half holds half
        let left = a.points.iter().filter(|p| p[0] < 1.0).count() as f64 / n;
        assert!((left - 0.5).abs() < 0.03, "{}: {left}", path.display());
        assert!(a.format.contains("mesh"), "{}", a.format);
        assert_eq!(a.points, attn_io::cloud::read_cloud_with(path, 5000.0).unwrap().points, "reproducible");
        assert!(read_cloud(path).unwrap().points.len() < a.points.len(), "the default density is 2,500 per m²");
    }
}

/// A whole MCAP compressed with zstd or LZ4 (`log.mcap.zst`, `log.mcap.lz4`) reads as the MCAP.
#[test]
fn compressed_mcap_files_read_as_the_mcap() {
    use std::io::Write;
    let dir = tempfile::tempdir().unwrap();
    let poses = without_gaps(&turning_head(30));
    let plain = dir.path().join("head.mcap");
    write_pose_stamped(&plain, "/head", "world", &poses, 0).unwrap();
    let bytes = std::fs::read(&plain).unwrap();
    let zst = dir.path().join("head.mcap.zst");
    std::fs::write(&zst, zstd::encode_all(&bytes[..], 3).unwrap()).unwrap();
    let lz = dir.path().join("head.mcap.lz4");
    let mut enc = lz4::EncoderBuilder::new().build(std::fs::File::create(&lz).unwrap()).unwrap();
    enc.write_all(&bytes).unwrap();
    let (_, done) = enc.finish();
    done.unwrap();
    let expected = read_poses(&plain, &PoseOptions::default()).unwrap().remove(0);
    for path in [&zst, &lz] {
        let log = read_poses(path, &PoseOptions::default()).unwrap().remove(0);
        assert_eq!(log.poses, expected.poses, "{}", path.display());
        assert!(log.source.contains("compressed"), "{}", log.source);
    }
}

/// A Pupil Labs gaze export turns each frame's line of sight onto the gaze (in the head-worn
/// camera's frame) from the head's position: `gaze_point_3d` where it is given, the eyes'
/// normals where not; a frame without a confident sample within 50 ms has no pose.
#[test]
fn pupil_gaze_is_the_line_of_sight_from_the_head() {
    let dir = tempfile::tempdir().unwrap();
    // the head at 1.2 m, upright, facing +x in the world; optical axes (z forward, x right, y
    // down): the columns of R are right = −y, down = −z, forward = +x
    #[rustfmt::skip]
    let r = nalgebra::Matrix3::new(
        0.0, 0.0, 1.0,
        -1.0, 0.0, 0.0,
        0.0, -1.0, 0.0,
    );
    let q = nalgebra::UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(r));
    let (qx, qy, qz, qw) = (q.i, q.j, q.k, q.w);
    let poses = dir.path().join("head.csv");
    let mut text = String::from("timestamp_ns,x,y,z,qx,qy,qz,qw\n");
    for k in 0..4u64 {
        text.push_str(&format!("{},0,0,1.2,{qx},{qy},{qz},{qw}\n", 1_000_000_000 + k * 100_000_000));
    }
    std::fs::write(&poses, text).unwrap();
    let gaze = dir.path().join("gaze_positions.csv");
    std::fs::write(
        &gaze,
        "gaze_timestamp,world_index,confidence,norm_pos_x,norm_pos_y,gaze_point_3d_x,gaze_point_3d_y,gaze_point_3d_z,\
         gaze_normal0_x,gaze_normal0_y,gaze_normal0_z,gaze_normal1_x,gaze_normal1_y,gaze_normal1_z\n\
         1.001,0,0.95,0.5,0.5,300,0,1000,,,,,,\n\
         1.1,1,0.9,0.5,0.5,,,,0,0.2,1,0,0.2,1\n\
         1.2,2,0.3,0.5,0.5,0,0,1000,,,,,,\n\
         1.31,3,0.9,0.5,0.5,0,0,1000,,,,,,\n",
    )
    .unwrap();
    let options = PoseOptions { gaze_file: Some(gaze.clone()), ..Default::default() };
    let log = read_poses(&poses, &options).unwrap().remove(0);
    let sight = |k: usize| log.poses[k].line_of_sight().map(|v| v.cast::<f64>());
    // frame 0: 300 mm right of a point 1 m ahead: right of +x is −y in the world
    let expected = nalgebra::Vector3::new(1.0, -0.3, 0.0).normalize();
    assert!((sight(0).unwrap() - expected).norm() < 1e-5, "{:?}", sight(0));
    // frame 1: the normals, 0.2 down (camera y down): down in the world
    let expected = nalgebra::Vector3::new(1.0, 0.0, -0.2).normalize();
    assert!((sight(1).unwrap() - expected).norm() < 1e-5, "{:?}", sight(1));
    // frame 2: the only near sample has confidence 0.3; frame 3: its sample is 10 ms away
    assert!(sight(2).is_none() && sight(3).is_some());
    assert_eq!(log.poses[0].eye(), read_poses(&poses, &PoseOptions::default()).unwrap()[0].poses[0].eye());
    // a gaze export on another clock says so
    let late = PoseOptions { time_offset_ns: 3_600_000_000_000, ..options };
    let err = read_poses(&poses, &late).unwrap_err().to_string();
    assert!(err.contains("no frame has a gaze sample"), "{err}");
}
