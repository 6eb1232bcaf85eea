//! Temporal accumulation: cumulative sums, immediate resets, decay halves, window forgets.

use std::sync::Arc;

use approx::assert_relative_eq;
use attn_core::{Accumulation, AttentionMap, Error, FovParams, HeadPose, Kernel, MapParams, PointCloud};

use crate::util::{at, looking};

/// Two points: A straight ahead of the first pose, B straight ahead of the second.
fn two_points() -> (Arc<PointCloud>, [f32; 3], [f32; 3]) {
    let cloud = PointCloud::new(&[[2.0, 0.0, 1.0], [0.0, 2.0, 1.0]]).unwrap();
    (Arc::new(cloud), [2.0, 0.0, 1.0], [0.0, 2.0, 1.0])
}

fn map(mode: Accumulation) -> AttentionMap {
    let (cloud, _, _) = two_points();
    let fov = FovParams::default().kernel(Kernel::Uniform).check().unwrap();
    AttentionMap::new(cloud, fov, MapParams::new(mode)).unwrap()
}

const EYE: [f32; 3] = [0.0, 0.0, 1.0];

#[test]
fn cumulative_sums_every_frame() {
    let (_, a, b) = two_points();
    let mut m = map(Accumulation::Cumulative);
    m.update(&at(0.0, looking(EYE, a))).unwrap();
    m.update(&at(0.1, looking(EYE, a))).unwrap();
    m.update(&at(0.2, looking(EYE, b))).unwrap();
    m.update(&HeadPose::no_pose(300_000_000)).unwrap();
    assert_eq!(m.values(), vec![2.0, 1.0]);
    assert_eq!(m.totals().no_pose, 1);
}

#[test]
fn immediate_keeps_only_the_current_frame() {
    let (_, a, b) = two_points();
    let mut m = map(Accumulation::Immediate);
    m.update(&at(0.0, looking(EYE, a))).unwrap();
    m.update(&at(0.1, looking(EYE, a))).unwrap();
    assert_eq!(m.values(), vec![1.0, 0.0]);
    m.update(&at(0.2, looking(EYE, b))).unwrap();
    assert_eq!(m.values(), vec![0.0, 1.0]);
    m.update(&HeadPose::no_pose(300_000_000)).unwrap();
    assert_eq!(m.values(), vec![0.0, 0.0]);
}

#[test]
fn decay_halves_after_one_half_life() {
    let (_, a, b) = two_points();
    let mut m = map(Accumulation::Decay { half_life: 2.0 });
    m.update(&at(0.0, looking(EYE, a))).unwrap();
    // 2 s later, looking elsewhere: A's value has halved
    m.update(&at(2.0, looking(EYE, b))).unwrap();
    let v = m.values();
    assert_relative_eq!(v[0], 0.5, max_relative = 1e-6);
    assert_relative_eq!(v[1], 1.0);
    // 4 s after the first frame, looking at A again: 1·2^(−2) + 1
    m.update(&at(4.0, looking(EYE, a))).unwrap();
    let v = m.values();
    assert_relative_eq!(v[0], 1.25, max_relative = 1e-6);
    assert_relative_eq!(v[1], 0.5, max_relative = 1e-6);
    // frames every 0.5 s on A: the lazy update equals the eager recurrence V ← V·2^(−Δt/h) + 1
    let mut eager = 1.25f64;
    for k in 1..=6 {
        m.update(&at(4.0 + 0.5 * k as f64, looking(EYE, a))).unwrap();
        eager = eager * (-0.25f64).exp2() + 1.0;
    }
    assert_relative_eq!(f64::from(m.values()[0]), eager, max_relative = 1e-5);
}

#[test]
fn window_forgets_frames_older_than_its_width() {
    let (_, a, b) = two_points();
    let mut m = map(Accumulation::Window { width: 1.0 });
    m.update(&at(0.0, looking(EYE, a))).unwrap();
    m.update(&at(0.5, looking(EYE, a))).unwrap();
    m.update(&at(0.9, looking(EYE, b))).unwrap();
    assert_eq!(m.values(), vec![2.0, 1.0]);
    // at t = 1.0 the frame at 0.0 is no longer in (t − 1, t]
    m.update(&HeadPose::no_pose(1_000_000_000)).unwrap();
    assert_eq!(m.values(), vec![1.0, 1.0]);
    m.update(&at(1.6, looking(EYE, b))).unwrap();
    assert_eq!(m.values(), vec![0.0, 2.0]);
    // long after: everything forgotten, exactly
    m.update(&HeadPose::no_pose(10_000_000_000)).unwrap();
    assert_eq!(m.values(), vec![0.0, 0.0]);
}

#[test]
fn frames_must_not_go_back_in_time() {
    let (_, a, _) = two_points();
    let mut m = map(Accumulation::Cumulative);
    m.update(&at(1.0, looking(EYE, a))).unwrap();
    let err = m.update(&at(0.5, looking(EYE, a))).unwrap_err();
    assert!(matches!(err, Error::TimeWentBackwards { .. }));
    assert_eq!(m.values(), vec![1.0, 0.0]);
}

#[test]
fn invalid_mode_parameters_are_rejected() {
    let (cloud, _, _) = two_points();
    let fov = FovParams::default().check().unwrap();
    for mode in [Accumulation::Decay { half_life: 0.0 }, Accumulation::Window { width: -1.0 }] {
        let err = AttentionMap::new(cloud.clone(), fov, MapParams::new(mode)).unwrap_err();
        assert!(matches!(err, Error::InvalidParameter { .. }));
    }
}
