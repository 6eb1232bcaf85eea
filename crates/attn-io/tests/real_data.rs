//! Files written by other tools (`../shared/data/`, see its MANIFEST.md). Each test prints a
//! skip message and passes when the folder is absent (a user's fresh clone).

use attn_core::HeadAxes;
use attn_io::Error;
use attn_io::cloud::read_cloud;
use attn_io::poses::{PoseOptions, read_poses};

use crate::util::shared;

fn nearest(log: &[attn_core::HeadPose], t: u64) -> &attn_core::HeadPose {
    let i = log.partition_point(|p| p.timestamp_ns < t);
    let candidates = [i.saturating_sub(1), i.min(log.len() - 1)];
    candidates.iter().map(|&k| &log[k]).min_by_key(|p| p.timestamp_ns.abs_diff(t)).unwrap()
}

#[test]
fn nav2_tf_chain_matches_odom_and_amcl() {
    let Some(bag) = shared("mcap/nav2_turtlebot.mcap") else { return };
    let tf = |world: &str| PoseOptions {
        frame: Some("base_link".into()),
        world_frame: Some(world.into()),
        head_axes: Some(HeadAxes::Optical),
        ..Default::default()
    };
    let map_base = read_poses(&bag, &tf("map")).unwrap().remove(0);
    assert_eq!(map_base.source, "TF map → base_link");
    assert!(map_base.with_pose() > 2000, "{} of {} frames resolved", map_base.with_pose(), map_base.poses.len());
    // header stamps are simulation time (~924–1020 s)
    let t0 = map_base.poses[0].timestamp_ns as f64 * 1e-9;
    assert!((900.0..1030.0).contains(&t0), "{t0}");

    // odom → base_link from TF equals /odom (the same odometry) at the same stamps
    let odom_base = read_poses(&bag, &tf("odom")).unwrap().remove(0);
    let odom = read_poses(
        &bag,
        &PoseOptions { topic: Some("/odom".into()), head_axes: Some(HeadAxes::Optical), ..Default::default() },
    )
    .unwrap()
    .remove(0);
    let mut compared = 0;
    let mut worst = 0.0f32;
    for p in odom.poses.iter().filter(|p| p.has_pose()) {
        let q = nearest(&odom_base.poses, p.timestamp_ns);
        if q.timestamp_ns.abs_diff(p.timestamp_ns) > 1_000_000 || !q.has_pose() {
            continue;
        }
        worst = worst.max((p.eye().unwrap() - q.eye().unwrap()).norm());
        compared += 1;
    }
    assert!(compared > 1000, "{compared} /odom stamps matched");
    assert!(worst < 1e-3, "TF odom→base_link vs /odom: {worst} m");

    // map → base_link through odom agrees with AMCL's pose estimate, to a few centimetres: AMCL
    // stamps its pose at the laser scan, but publishes the matching map → odom correction at
    // 10 Hz with its transform tolerance, so the TF chain lags each correction (the robot moves
    // at up to ~0.3 m/s); the exact part of the chain is checked against /odom above.
    let amcl = read_poses(
        &bag,
        &PoseOptions { topic: Some("/amcl_pose".into()), head_axes: Some(HeadAxes::Optical), ..Default::default() },
    )
    .unwrap()
    .remove(0);
    let mut errors: Vec<f32> = Vec::new();
    for p in amcl.poses.iter().filter(|p| p.has_pose()) {
        let q = nearest(&map_base.poses, p.timestamp_ns);
        if q.timestamp_ns.abs_diff(p.timestamp_ns) > 50_000_000 || !q.has_pose() {
            continue;
        }
        errors.push((p.eye().unwrap() - q.eye().unwrap()).norm());
    }
    errors.sort_by(f32::total_cmp);
    assert!(errors.len() > 100, "{} AMCL poses compared", errors.len());
    let median = errors[errors.len() / 2];
    let p95 = errors[errors.len() * 95 / 100];
    eprintln!("AMCL vs TF map→base_link: median {median:.4} m, 95 % {p95:.4} m over {} poses", errors.len());
    assert!(median < 0.05 && p95 < 0.15, "median {median} m, 95 % {p95} m");
}

#[test]
fn bags_without_poses_list_what_they_hold() {
    for name in ["mcap/talker.mcap", "mcap/cdr_test_0.mcap"] {
        let Some(bag) = shared(name) else { return };
        let err = read_poses(&bag, &PoseOptions::default()).unwrap_err();
        let Error::NoPoseTopic { listing, .. } = &err else { panic!("{err}") };
        let text = err.to_string();
        assert!(!listing.0.is_empty());
        for t in &listing.0 {
            assert!(text.contains(&t.topic) && text.contains(&t.schema), "{text}");
        }
        if name.contains("talker") {
            assert!(text.contains("/topic (std_msgs/msg/String, cdr, 10 messages)"), "{text}");
            assert!(text.contains("/rosout (rcl_interfaces/msg/Log, cdr, 10 messages)"), "{text}");
        }
        assert!(!text.contains('\n'), "one line: {text}");
        // asking for a topic that is not a pose says what it is
        let err = read_poses(&bag, &PoseOptions { topic: Some(listing.0[0].topic.clone()), ..Default::default() })
            .unwrap_err();
        assert!(err.to_string().contains("cannot read as poses"), "{err}");
    }
}

#[test]
fn pcl_clouds_load_with_their_finite_point_counts() {
    for (name, points, finite, lo, hi) in [
        ("pcd/table_scene_mug_stereo_textured.pcd", 307_200, 209_280, [-0.46, -0.51, 0.69], [0.72, 0.18, 2.59]),
        ("pcd/office1.pcd", 307_200, 254_456, [-2.65, -2.20, 1.83], [1.50, 1.58, 5.36]),
    ] {
        let Some(path) = shared(name) else { return };
        let cloud = read_cloud(&path).unwrap();
        assert_eq!(cloud.format, "pcd binary_compressed");
        assert_eq!(cloud.points.len(), points);
        assert_eq!(cloud.finite_count(), finite, "{name}");
        assert!(cloud.colors.is_some());
        let (mins, maxs) = cloud.bounds().unwrap();
        for a in 0..3 {
            assert!((mins[a] - lo[a]).abs() < 0.01 && (maxs[a] - hi[a]).abs() < 0.01, "{name}: {mins:?} {maxs:?}");
        }
        // the core drops the NaN points and counts them
        let core = attn_core::PointCloud::new(&cloud.points).unwrap();
        assert_eq!((core.len(), core.dropped_non_finite()), (finite, points - finite));
    }
}

#[test]
fn py_feat_openface_csv_loads_100_frames() {
    let Some(path) = shared("openface/OpenFace_Test.csv") else { return };
    let logs = read_poses(&path, &PoseOptions::default()).unwrap();
    assert_eq!(logs.len(), 1, "the older layout has no face_id");
    let log = &logs[0];
    assert_eq!(log.head_axes, HeadAxes::OpenFace);
    assert_eq!(log.poses.len(), 100);
    assert!(!log.report.lost_data(), "{}", log.report);
    // pose_Tz ≈ 593–607 mm: the head is 0.59–0.61 m in front of the camera
    for p in log.poses.iter().filter(|p| p.has_pose()) {
        let e = p.eye().unwrap();
        assert!((0.590..0.610).contains(&e.z), "{e:?}");
        // facing the camera: the line of sight points back towards it (−z), turned by pose_R
        assert!(p.line_of_sight().unwrap().z < -0.8);
    }
    assert!(log.with_pose() >= 95);
}

/// With the gaze as the line of sight, each frame looks along the mean of OpenFace's two eye
/// gaze vectors (camera frame), from the head's position, and keeps the head's roll.
#[test]
fn openface_gaze_is_the_mean_of_the_two_eyes() {
    let Some(path) = shared("openface/OpenFace_Test.csv") else { return };
    let head = read_poses(&path, &PoseOptions::default()).unwrap().remove(0);
    let gaze = read_poses(&path, &PoseOptions { axis: attn_io::poses::SightAxis::Gaze, ..Default::default() })
        .unwrap()
        .remove(0);
    assert!(gaze.source.contains("gaze"), "{}", gaze.source);
    // the file's gaze columns, row by row
    let mut reader = csv::ReaderBuilder::new().trim(csv::Trim::All).from_path(&path).unwrap();
    let headers = reader.headers().unwrap().clone();
    let col = |n: &str| headers.iter().position(|h| h == n).unwrap();
    let g: Vec<[f64; 6]> = reader
        .records()
        .map(|r| {
            let r = r.unwrap();
            ["gaze_0_x", "gaze_0_y", "gaze_0_z", "gaze_1_x", "gaze_1_y", "gaze_1_z"].map(|n| r[col(n)].parse().unwrap())
        })
        .collect();
    let mut checked = 0;
    for ((h, e), g) in head.poses.iter().zip(&gaze.poses).zip(&g) {
        let (Some(h), Some(e)) = (h.world_from_head, e.world_from_head) else { continue };
        let mean = nalgebra::Vector3::new(g[0] + g[3], g[1] + g[4], g[2] + g[5]).normalize();
        let sight = (e.rotation * attn_core::math::Vec3::z()).cast::<f64>();
        assert!((sight - mean).norm() < 1e-5, "{sight} vs {mean}");
        assert_eq!(h.translation, e.translation, "the eye is the head's");
        // the smallest turn keeps the roll: the head's x axis stays across the line of sight
        let x_head = (h.rotation * attn_core::math::Vec3::x()).cast::<f64>();
        let x_eye = (e.rotation * attn_core::math::Vec3::x()).cast::<f64>();
        assert!(x_head.dot(&x_eye) > 0.9, "roll kept: {x_head} vs {x_eye}");
        checked += 1;
    }
    assert!(checked >= 90, "{checked} frames compared");
    // a log without gaze says so
    let Some(mcap) = shared("mcap/nav2_turtlebot.mcap") else { return };
    let err = read_poses(&mcap, &PoseOptions { axis: attn_io::poses::SightAxis::Gaze, ..Default::default() })
        .unwrap_err()
        .to_string();
    assert!(err.contains("needs an OpenFace CSV with gaze"), "{err}");
}

/// The readers go by content: the nav2 MCAP under another name reads as the same poses, and a
/// rosbag2 SQLite bag (as a file, or its folder) is read as one: here it has no pose topic,
/// and the error lists what it has.
#[test]
fn files_are_recognised_by_content_not_name() {
    let (Some(bag), Some(db3)) = (shared("mcap/nav2_turtlebot.mcap"), shared("rosbag2/sqlite3_talker/talker.db3"))
    else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let renamed = dir.path().join("recording.bin");
    std::fs::copy(&bag, &renamed).unwrap();
    let options = PoseOptions { topic: Some("/odom".into()), head_axes: Some(HeadAxes::Optical), ..Default::default() };
    let a = read_poses(&bag, &options).unwrap().remove(0);
    let b = read_poses(&renamed, &options).unwrap().remove(0);
    assert_eq!(a.poses, b.poses);
    for path in [db3.clone(), db3.parent().unwrap().to_path_buf()] {
        match read_poses(&path, &PoseOptions::default()) {
            Err(Error::NoPoseTopic { listing, .. }) => {
                let text = listing.to_string();
                assert!(text.contains("/rosout") && text.contains("std_msgs/msg/String"), "{text}");
            }
            other => panic!("{}: {other:?}", path.display()),
        }
    }
    let (inspection, _) = attn_io::inspect::inspect(&db3).unwrap();
    let json = serde_json::to_value(&inspection).unwrap();
    let topic = json["topics"].as_array().unwrap().iter().find(|t| t["topic"] == "/topic").unwrap().clone();
    assert_eq!(topic["messages"], 10, "{json}");
}

/// rosbag2's own test bags, as folders: the same messages in SQLite and in MCAP storage read as
/// the same topics (none of them poses, which the error says with the listing).
#[test]
fn rosbag2_test_bags_read_in_both_storages() {
    let (Some(sqlite), Some(mcap)) = (shared("rosbag2/sqlite3_cdr_test"), shared("rosbag2/mcap_cdr_test")) else {
        return;
    };
    let listing = |dir: &std::path::Path| match read_poses(dir, &PoseOptions::default()) {
        Err(Error::NoPoseTopic { listing, .. }) => listing.to_string(),
        other => panic!("{}: {other:?}", dir.display()),
    };
    let (a, b) = (listing(&sqlite), listing(&mcap));
    for topic in ["/test_topic", "/array_topic", "test_msgs/msg/BasicTypes", "test_msgs/msg/Arrays"] {
        assert!(a.contains(topic) && b.contains(topic), "{topic}: {a} | {b}");
    }
    let counts = |dir: &std::path::Path| {
        let (inspection, _) = attn_io::inspect::inspect(dir).unwrap();
        let json = serde_json::to_value(&inspection).unwrap();
        json["topics"]
            .as_array()
            .unwrap()
            .iter()
            .map(|t| (t["topic"].to_string(), t["messages"].clone()))
            .collect::<Vec<_>>()
    };
    assert_eq!(counts(&sqlite), counts(&mcap));
}
