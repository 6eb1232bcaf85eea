//! After construction, a frame allocates nothing: counted process-wide (rayon's workers
//! included) by a counting global allocator. One test function, so that no other test
//! allocates at the same time.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::alloc::System;
use std::sync::Arc;

use attn_core::math::{Iso3, UnitQuat, Vec3};
use attn_core::{
    Accumulation, AttentionMap, Components, Evidence, FovParams, GmmParams, HeadPose, HmmParams, MapParams,
    NamedTarget, OcclusionParams, PointCloud, TargetShape, Tracker, TrackerParams, fit_gmm,
};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

const FRAMES: usize = 1000;

fn poses(n: usize, seed: u64) -> Vec<HeadPose> {
    let mut rng = Pcg64::seed_from_u64(seed);
    (0..n)
        .map(|k| {
            let eye = Vec3::new(rng.random_range(-1.0..1.0), -3.0, rng.random_range(0.5..1.5));
            let yaw = rng.random_range(-0.6..0.6);
            let pitch = rng.random_range(-0.3..0.3);
            // optical head axes: look along +y (into the box), yawed and pitched
            let base = UnitQuat::from_euler_angles(-std::f32::consts::FRAC_PI_2, 0.0, 0.0);
            let rot = UnitQuat::from_euler_angles(pitch, 0.0, yaw) * base;
            if k % 50 == 7 {
                HeadPose::no_pose(k as u64 * 33_333_333)
            } else {
                HeadPose::new(k as u64 * 33_333_333, Iso3::from_parts(eye.into(), rot))
            }
        })
        .collect()
}

fn cloud() -> Arc<PointCloud> {
    let mut rng = Pcg64::seed_from_u64(1);
    let pts: Vec<[f32; 3]> = (0..20_000)
        .map(|_| [rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0), rng.random_range(0.0..2.0)])
        .collect();
    Arc::new(PointCloud::new(&pts).unwrap())
}

fn maps(cloud: &Arc<PointCloud>, parallel: bool) -> Vec<AttentionMap> {
    let fov = FovParams::default().check().unwrap();
    let modes = [
        MapParams::new(Accumulation::Cumulative),
        MapParams::new(Accumulation::Immediate),
        MapParams::new(Accumulation::Decay { half_life: 2.0 }),
        MapParams::new(Accumulation::Window { width: 1.0 }),
        MapParams::new(Accumulation::Cumulative).occlusion(OcclusionParams::default()),
    ];
    modes.into_iter().map(|p| AttentionMap::new(cloud.clone(), fov, p.parallel(parallel)).unwrap()).collect()
}

fn trackers(cloud: &Arc<PointCloud>, parallel: bool) -> Vec<Tracker> {
    let fov = FovParams::default().check().unwrap();
    let points: Vec<[f32; 3]> = cloud.points().map(|p| p.to_array()).collect();
    let weights: Vec<f32> = points.iter().map(|p| (p[0] + 2.0) * (p[2] + 0.1)).collect();
    let model = fit_gmm(
        &points,
        &weights,
        &GmmParams::new(Components::Fixed(4)).background([-2.0, -2.0, 0.0], [2.0, 2.0, 2.0]),
    )
    .unwrap();
    let target = NamedTarget {
        name: "box".into(),
        shape: TargetShape::Sphere { center: [0.0, 0.0, 1.0], radius: 0.5 },
        action: None,
    };
    let hmm = TrackerParams::paper().evidence(Evidence::Normalized).background(true).hmm(Some(HmmParams::default()));
    vec![
        Tracker::new(cloud.clone(), fov, &model, TrackerParams::paper().parallel(parallel)).unwrap(),
        Tracker::new(cloud.clone(), fov, &model, hmm.parallel(parallel)).unwrap(),
        Tracker::named(cloud.clone(), fov, std::slice::from_ref(&target), TrackerParams::paper().parallel(parallel))
            .unwrap(),
        // attn run's default: sight evidence through the HMM, with a head–eye model
        {
            let sight = TrackerParams::paper().evidence(Evidence::Sight).hmm(Some(HmmParams::default()));
            let mut t = Tracker::named(cloud.clone(), fov, &[target], sight.parallel(parallel)).unwrap();
            t.set_head_eye(attn_core::HeadEyeModel { gain_yaw: 0.8, pitch_offset_deg: -10.0, ..Default::default() });
            t
        },
    ]
}

fn track(tracker: &mut Tracker, frames: &[HeadPose]) {
    for f in frames {
        tracker.update(f).unwrap();
    }
}

fn run(map: &mut AttentionMap, frames: &[HeadPose]) {
    for f in frames {
        map.update(f).unwrap();
    }
}

#[test]
fn frames_allocate_nothing() {
    let cloud = cloud();
    let frames = poses(FRAMES + 1, 3);
    let (warm_up, frames) = frames.split_at(1);

    for mut map in maps(&cloud, false) {
        run(&mut map, warm_up);
        let region = Region::new(GLOBAL);
        run(&mut map, frames);
        let change = region.change();
        assert_eq!(change.allocations + change.reallocations, 0, "serial {:?}", map.params());
    }
    // Both pools live to the end: a dropped pool's exiting workers run thread-local destructors
    // (crossbeam-epoch pushes its garbage bag), which would be counted against the frames.
    // Workers start asynchronously (and allocate as they start): run a job on every one first.
    let pools: Vec<_> = [1, 2].map(|n| (n, rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap())).into();
    for (_, pool) in &pools {
        pool.broadcast(|_| ());
    }
    rayon::broadcast(|_| ());
    for (threads, pool) in &pools {
        for mut map in maps(&cloud, true) {
            // The frame loop runs inside the pool: every job goes to a worker's own deque.
            pool.install(|| run(&mut map, warm_up));
            let region = Region::new(GLOBAL);
            pool.install(|| run(&mut map, frames));
            let change = region.change();
            assert_eq!(change.allocations + change.reallocations, 0, "{threads} threads {:?}", map.params());
        }
    }

    for mut tracker in trackers(&cloud, false) {
        track(&mut tracker, warm_up);
        let region = Region::new(GLOBAL);
        track(&mut tracker, frames);
        let change = region.change();
        assert_eq!(change.allocations + change.reallocations, 0, "serial tracker {:?}", tracker.params());
    }
    for (threads, pool) in &pools {
        for mut tracker in trackers(&cloud, true) {
            pool.install(|| track(&mut tracker, warm_up));
            let region = Region::new(GLOBAL);
            pool.install(|| track(&mut tracker, frames));
            let change = region.change();
            assert_eq!(
                change.allocations + change.reallocations,
                0,
                "{threads} threads tracker {:?}",
                tracker.params()
            );
        }
    }

    // The live tracker with attn run's defaults (the eye lead and the head-turn rule through its
    // lag buffer, the head–eye calibration on a 2 s window), once the window has closed
    let targets = [NamedTarget {
        name: "box".into(),
        shape: TargetShape::Sphere { center: [0.0, 0.0, 1.0], radius: 0.5 },
        action: None,
    }];
    let mut protocol =
        attn_core::RunOptions { train_seconds: 2.0, ..Default::default() }.build(cloud.bounds()).unwrap().protocol;
    protocol.tracker = protocol.tracker.parallel(false);
    assert!(protocol.eye_lead_s > 0.0 && protocol.settle_speed_deg_s > 0.0);
    let fov = FovParams::default().check().unwrap();
    let mut live = attn_core::LiveTracker::named(cloud.clone(), fov, &targets, &protocol).unwrap();
    let stream = poses(FRAMES + 200, 5);
    let (warm_up, frames) = stream.split_at(200);
    let (mut answered, mut confidence) = (0usize, 0.0);
    for p in warm_up {
        live.push(*p, &mut |f| {
            answered += 1;
            confidence += f.confidence;
        })
        .unwrap();
    }
    assert!(live.head_eye().is_some() && answered > 100, "the window has closed: {answered} answered");
    let region = Region::new(GLOBAL);
    for p in frames {
        live.push(*p, &mut |f| {
            answered += 1;
            confidence += f.confidence;
        })
        .unwrap();
    }
    let change = region.change();
    assert!(answered > FRAMES && confidence > 0.0);
    assert_eq!(change.allocations + change.reallocations, 0, "live tracker");

    // Called from a thread outside the pool, each parallel pass injects one job into rayon's
    // global queue (crossbeam's `Injector`), which allocates one block of 63 slots every 63
    // jobs (and frees the old one). This is the documented exception (docs/performance.md).
    let mut outside = maps(&cloud, true).remove(0);
    run(&mut outside, warm_up);
    let region = Region::new(GLOBAL);
    run(&mut outside, frames);
    let change = region.change();
    println!("called from outside the pool: {} allocations over {FRAMES} frames", change.allocations);
    assert!(change.allocations <= FRAMES.div_ceil(63) + 1, "{change:?}");
}
