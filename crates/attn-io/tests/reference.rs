//! A bag written by the reference encoder (Python `mcap` 1.6.0 + `mcap-ros2-support` 0.6.0,
//! `tests/reference/ros2_reference_bag.py`), decoded and compared with the encoder's input.

use attn_core::HeadAxes;
use attn_io::poses::{PoseOptions, TimeSource, read_poses};
use nalgebra::{UnitQuaternion, Vector3};
use serde::Deserialize;

use crate::util::reference;

#[derive(Deserialize)]
struct Input {
    poses: Vec<PoseIn>,
    tf: Vec<TfIn>,
    #[serde(rename = "static")]
    fixed: Static,
}

#[derive(Deserialize)]
struct PoseIn {
    t_ns: u64,
    position: [f64; 3],
    xyzw: [f64; 4],
}

#[derive(Deserialize)]
struct TfIn {
    t_ns: u64,
    odom_base_link_xyz: [f64; 3],
    yaw: f64,
}

#[derive(Deserialize)]
struct Static {
    map_odom_xyz: [f64; 3],
    map_odom_yaw: f64,
    base_link_head_xyz: [f64; 3],
}

fn input() -> Input {
    serde_json::from_str(&std::fs::read_to_string(reference("ros2_reference.json")).unwrap()).unwrap()
}

#[test]
fn pose_stamped_from_the_reference_encoder() {
    let input = input();
    let path = reference("ros2_reference.mcap");
    let options =
        PoseOptions { topic: Some("/head/pose".into()), head_axes: Some(HeadAxes::Optical), ..Default::default() };
    let log = read_poses(&path, &options).unwrap().remove(0);
    assert!(!log.report.lost_data(), "{}", log.report);
    assert_eq!(log.frame_id.as_deref(), Some("world"));
    assert_eq!(log.poses.len(), input.poses.len());
    for (got, want) in log.poses.iter().zip(&input.poses) {
        assert_eq!(got.timestamp_ns, want.t_ns, "header stamps by default");
        let iso = got.world_from_head.unwrap();
        for a in 0..3 {
            assert!((f64::from(iso.translation.vector[a]) - want.position[a]).abs() < 1e-6);
        }
        // optical axes: the head rotation is the message's quaternion
        let q = iso.rotation;
        let w = want.xyzw;
        let dot = f64::from(q.i) * w[0] + f64::from(q.j) * w[1] + f64::from(q.k) * w[2] + f64::from(q.w) * w[3];
        assert!(dot.abs() > 1.0 - 1e-6, "{q:?} vs {w:?}");
    }
    // log time instead of header stamps: 3 ms later
    let by_log = read_poses(&path, &PoseOptions { time: TimeSource::Log, ..options }).unwrap().remove(0);
    assert_eq!(by_log.poses[0].timestamp_ns, input.poses[0].t_ns + 3_000_000);
}

#[test]
fn tf_chain_from_the_reference_encoder() {
    let input = input();
    let path = reference("ros2_reference.mcap");
    let options = PoseOptions { frame: Some("head".into()), ..Default::default() };
    let log = read_poses(&path, &options).unwrap().remove(0);
    assert_eq!(log.frame_id.as_deref(), Some("map"), "the world frame defaults to the root of the tree");
    assert_eq!(log.poses.len(), input.tf.len());
    let s = &input.fixed;
    let q_map_odom = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), s.map_odom_yaw);
    for (got, want) in log.poses.iter().zip(&input.tf) {
        assert_eq!(got.timestamp_ns, want.t_ns);
        // map ← odom ← base_link ← head, composed by hand
        let q_odom_base = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), want.yaw);
        let base = Vector3::from(s.map_odom_xyz) + q_map_odom * Vector3::from(want.odom_base_link_xyz);
        let head = base + q_map_odom * q_odom_base * Vector3::from(s.base_link_head_xyz);
        let iso = got.world_from_head.unwrap();
        let p = iso.translation.vector.map(f64::from);
        assert!((p - head).norm() < 1e-5, "{p:?} vs {head:?}");
        // REP 103 head axes: the line of sight is the chain's x axis
        let sight = got.line_of_sight().unwrap().map(f64::from);
        let x = q_map_odom * q_odom_base * Vector3::x();
        assert!((sight - x).norm() < 1e-5);
    }
}
