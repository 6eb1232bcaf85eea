//! Frame cost on a session's own scene and poses, to set beside the tracking time `attn run -v`
//! reports for the same files (issue 15: tracking within 1.5× of the kernel's time).
//!
//! Run: `cargo bench -p attn-cli --bench session`. By default the scene is the office draw
//! `attn simulate --preset office --seed 2` makes, its points repeated to 300,000 with
//! N(0, 4 mm) jitter (as docs/performance.md's hour-long run), and its first two minutes of
//! poses. `ATTN_BENCH_SESSION=DIR` reads `DIR/poses.mcap`, `DIR/scene.ply` and
//! `DIR/targets.json` instead, as `attn run` would.
//!
//! Ids, 2 threads:
//! - `session/map_update`: one frame of the cumulative attention map (the kernel), the log's
//!   poses in turn, turned onto the eyes' line of sight as `attn run`'s map grows;
//! - `session/map_update_many_32`: 32 such frames in one batch, as `attn run` updates the map;
//! - `session/sight_hmm`: one frame of the tracker with `attn run`'s defaults (sight evidence,
//!   the HMM, the head–eye model calibrated on the first frames).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;

use attn_core::{AttentionMap, HeadEyeModel, HeadPose, NamedTarget, PointCloud, RunOptions, Tracker};
use criterion::{Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64;

/// The scene's points, the poses with a pose and the targets.
fn session() -> (Vec<[f32; 3]>, Vec<HeadPose>, Vec<NamedTarget>) {
    if let Some(dir) = std::env::var_os("ATTN_BENCH_SESSION") {
        let dir = Path::new(&dir);
        let logs =
            attn_io::poses::read_poses(&dir.join("poses.mcap"), &attn_io::poses::PoseOptions::default()).unwrap();
        let poses = logs.into_iter().next().expect("a pose log").poses;
        let cloud = attn_io::cloud::read_cloud(&dir.join("scene.ply")).unwrap();
        let targets = attn_io::targets::read_targets(&dir.join("targets.json")).unwrap().targets;
        eprintln!("session: {} ({} points, {} frames)", dir.display(), cloud.points.len(), poses.len());
        return (cloud.points, poses.into_iter().filter(|p| p.world_from_head.is_some()).collect(), targets);
    }
    let s = attn_sim::simulate(&attn_sim::SimParams {
        minutes: 2.0,
        ..attn_sim::SimParams::new(attn_sim::Preset::Office, 2)
    })
    .unwrap();
    let mut rng = Pcg64::seed_from_u64(0);
    let jitter = Normal::new(0.0f32, 0.004).unwrap();
    let n = 300_000;
    let points = (0..n)
        .map(|i| {
            let p = s.points[i % s.points.len()];
            if i < s.points.len() { p } else { p.map(|x| x + jitter.sample(&mut rng)) }
        })
        .collect();
    let poses = s.frames.measured_poses().into_iter().filter(|p| p.world_from_head.is_some()).collect();
    eprintln!("session: office seed 2, 2 minutes, its scene repeated to {n} points");
    (points, poses, s.targets)
}

fn bench_session(c: &mut Criterion) {
    let (points, poses, targets) = session();
    let cloud = Arc::new(PointCloud::new(&points).unwrap());
    // the parameters `attn run` builds with its defaults
    let attn_core::Pipeline { fov, protocol: params } = RunOptions::default().build(cloud.bounds()).unwrap();
    let fov = fov.check().unwrap();
    let head_eye = HeadEyeModel::calibrate(&poses[..poses.len().min(1800)], &targets);
    let eyes: Vec<HeadPose> = poses.iter().map(|p| head_eye.eyes_pose(p)).collect();
    let map_params = attn_core::MapParams { accumulation: attn_core::Accumulation::Cumulative, ..params.map };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let mut group = c.benchmark_group("session");
    group.sample_size(20).measurement_time(std::time::Duration::from_secs(5));

    let mut map = AttentionMap::new(cloud.clone(), fov, map_params).unwrap();
    let mut k = 0usize;
    group.bench_function("map_update", |b| {
        pool.install(|| {
            b.iter(|| {
                k += 1;
                let pose = HeadPose { timestamp_ns: k as u64 * 33_333_333, ..eyes[k % eyes.len()] };
                black_box(map.update(&pose).unwrap())
            })
        })
    });

    let mut map = AttentionMap::new(cloud.clone(), fov, map_params).unwrap();
    let mut batch = Vec::with_capacity(attn_core::attention::BATCH_FRAMES);
    let mut k = 0usize;
    group.bench_function("map_update_many_32", |b| {
        pool.install(|| {
            b.iter(|| {
                batch.clear();
                for _ in 0..attn_core::attention::BATCH_FRAMES {
                    k += 1;
                    batch.push(HeadPose { timestamp_ns: k as u64 * 33_333_333, ..eyes[k % eyes.len()] });
                }
                map.update_many(&batch).unwrap();
            })
        })
    });

    let mut tracker = Tracker::named(cloud.clone(), fov, &targets, params.tracker).unwrap();
    tracker.set_head_eye(head_eye);
    let mut k = 0usize;
    group.bench_function("sight_hmm", |b| {
        pool.install(|| {
            b.iter(|| {
                k += 1;
                let pose = HeadPose { timestamp_ns: k as u64 * 33_333_333, ..poses[k % poses.len()] };
                black_box(tracker.update(&pose).unwrap())
            })
        })
    });
    group.finish();
}

criterion_group!(benches, bench_session);
criterion_main!(benches);
