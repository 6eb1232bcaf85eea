//! The live tracker that learns its model ([`LiveTracker::learning`]) allocates nothing per
//! frame on the frame path's own thread: each 32 frames' poses go to the refits' thread in a
//! batch the thread has emptied and handed back (all of them allocated at the start). Counted
//! per thread (allocation-counter), since the refits' thread allocates as it likes; its own
//! test binary, since `no_alloc.rs` counts process-wide with another global allocator.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::Arc;

use attn_core::math::{Iso3, UnitQuat, Vec3};
use attn_core::{FovParams, HeadPose, LiveTracker, NamedTarget, PointCloud, RunOptions, TargetShape};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

/// Poses at 30 Hz from in front of a box of points, looking into it with some yaw and pitch.
fn poses(n: usize, seed: u64) -> Vec<HeadPose> {
    let mut rng = Pcg64::seed_from_u64(seed);
    (0..n)
        .map(|k| {
            let eye = Vec3::new(rng.random_range(-1.0..1.0), -3.0, rng.random_range(0.5..1.5));
            // optical head axes: look along +y (into the box), yawed and pitched
            let base = UnitQuat::from_euler_angles(-std::f32::consts::FRAC_PI_2, 0.0, 0.0);
            let rot = UnitQuat::from_euler_angles(rng.random_range(-0.3..0.3), 0.0, rng.random_range(-0.6..0.6)) * base;
            HeadPose::new(k as u64 * 33_333_333, Iso3::from_parts(eye.into(), rot))
        })
        .collect()
}

#[test]
fn a_learning_live_tracker_allocates_nothing_per_frame_between_refits() {
    let mut rng = Pcg64::seed_from_u64(1);
    let points: Vec<[f32; 3]> = (0..20_000)
        .map(|_| [rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0), rng.random_range(0.0..2.0)])
        .collect();
    let cloud = Arc::new(PointCloud::new(&points).unwrap());
    let targets = [NamedTarget {
        name: "box".into(),
        shape: TargetShape::Sphere { center: [0.0, 0.0, 1.0], radius: 0.5 },
        action: None,
    }];
    // refits every 1,000 s, longer than the stream: no refit lands (taking one records it,
    // which may allocate), while every frame's poses still go to the thread
    let mut protocol = RunOptions { train_seconds: 2.0, refit_every: 1000.0, ..Default::default() }
        .build(cloud.bounds())
        .unwrap()
        .protocol;
    protocol.tracker = protocol.tracker.parallel(false);
    let fov = FovParams::default().check().unwrap();
    let mut live = LiveTracker::learning(cloud, fov, &targets, &protocol).unwrap();

    // 200 frames close the 2 s window, 100 more warm the frame path up; then 3,000 frames, 93
    // batches: more than the queue's 32, so that the frame path also waits for the thread
    let stream = poses(300 + 3000, 7);
    let (warm_up, frames) = stream.split_at(300);
    let mut answered = 0usize;
    for p in warm_up {
        live.push(*p, &mut |_| answered += 1).unwrap();
    }
    assert!(live.model().is_some(), "the window has closed and the first model is fitted");
    let info = allocation_counter::measure(|| {
        for p in frames {
            live.push(*p, &mut |_| answered += 1).unwrap();
        }
    });
    assert!(answered > frames.len(), "{answered} frames answered");
    assert!(live.refits().is_empty());
    // The frame path is faster than the thread, so the queue fills and the frame path waits:
    // the first wait registers the thread with the channel (the standard library's channel
    // allocates its waiting context once per thread and its list of waiters once), nothing
    // after that. Whether the first wait falls before or after the warm-up depends on the
    // threads' speeds, so those two allocations are allowed here.
    assert!(info.count_total <= 2, "{info:?}");
}
