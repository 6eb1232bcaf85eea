//! Frame cost of the attention map, against a brute-force loop over every point.
//!
//! Scene (issue #2): N points uniform in a 4 × 4 × 2 m box, the head 1 m in front of it looking
//! in, 60° pyramid, Gaussian τ = 8. "wide": far 5 m (about 70 % of the points in view);
//! "narrow": far 2.2 m (about 12 %). Ids: `attention/<path>/<view>/<threads>/<size>`.
//!
//! Run: `cargo bench -p attn-core --bench attention` (ATTN_BENCH_SIZES=100k,1m to choose sizes).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;
use std::sync::Arc;

use attn_core::fov::ViewFrame;
use attn_core::math::{GVec3, Iso3, UnitQuat, Vec3};
use attn_core::{Accumulation, AttentionMap, FovParams, HeadPose, MapParams, OcclusionParams, PointCloud};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use rayon::prelude::*;

fn sizes() -> Vec<(usize, &'static str)> {
    let all = [(100_000, "100k"), (1_000_000, "1m"), (4_000_000, "4m")];
    let wanted = std::env::var("ATTN_BENCH_SIZES").unwrap_or_else(|_| "100k,1m,4m".into());
    all.into_iter().filter(|(_, name)| wanted.split(',').any(|w| w == *name)).collect()
}

fn points(n: usize) -> Vec<[f32; 3]> {
    let mut rng = Pcg64::seed_from_u64(42);
    (0..n).map(|_| [rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0), rng.random_range(0.0..2.0)]).collect()
}

/// 40 poses 1 m in front of the box (y = −3), looking along +y with a few degrees of jitter.
fn poses() -> Vec<HeadPose> {
    let mut rng = Pcg64::seed_from_u64(7);
    let base = UnitQuat::from_euler_angles(-std::f32::consts::FRAC_PI_2, 0.0, 0.0); // optical z → world +y
    (0..40)
        .map(|k| {
            let jitter = UnitQuat::from_euler_angles(rng.random_range(-0.05..0.05), 0.0, rng.random_range(-0.05..0.05));
            let eye = Vec3::new(rng.random_range(-0.05..0.05), -3.0, 1.0 + rng.random_range(-0.05..0.05));
            HeadPose::new(k * 33_333_333, Iso3::from_parts(eye.into(), jitter * base))
        })
        .collect()
}

fn fov(far: f64) -> attn_core::FieldOfView {
    FovParams::default().far(far).check().unwrap()
}

/// The baseline: every point transformed and tested, accumulated into V, rayon over points.
fn brute_force(pts: &[GVec3], values: &mut [f32], fov: &attn_core::FieldOfView, pose: &Iso3, parallel: bool) {
    let view = ViewFrame::new(fov, pose);
    if parallel {
        values.par_iter_mut().zip(pts.par_iter()).for_each(|(v, p)| *v += fov.attention(view.to_head(*p)));
    } else {
        values.iter_mut().zip(pts).for_each(|(v, p)| *v += fov.attention(view.to_head(*p)));
    }
}

fn bench_frames(c: &mut Criterion) {
    let poses = poses();
    let pools: Vec<(rayon::ThreadPool, &str)> = [(1, "1t"), (2, "2t")]
        .map(|(n, name)| (rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap(), name))
        .into();
    let mut group = c.benchmark_group("attention");
    group.sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    for (n, size) in sizes() {
        let pts = points(n);
        let cloud = Arc::new(PointCloud::new(&pts).unwrap());
        for (view_name, far) in [("wide", 5.0), ("narrow", 2.2)] {
            let f = fov(far);
            let mut probe = AttentionMap::new(cloud.clone(), f, MapParams::new(Accumulation::Immediate)).unwrap();
            let share = probe.update(&poses[0]).unwrap().points_in_view as f64 / n as f64;
            eprintln!("attention/{view_name}/{size}: {:.1} % of the points in view", 100.0 * share);
            for (pool, threads) in &pools {
                let mut map = AttentionMap::new(cloud.clone(), f, MapParams::default()).unwrap();
                let mut k = 0usize;
                group.bench_function(BenchmarkId::new(format!("bvh/{view_name}/{threads}"), size), |b| {
                    pool.install(|| {
                        b.iter(|| {
                            k += 1;
                            let p = &poses[k % poses.len()];
                            // keep time increasing across criterion's repetitions
                            let pose = HeadPose { timestamp_ns: k as u64, ..*p };
                            black_box(map.update(&pose).unwrap())
                        })
                    })
                });
                let glam_pts: Vec<GVec3> = pts.iter().map(|p| GVec3::from_array(*p)).collect();
                let mut values = vec![0.0f32; n];
                let parallel = *threads != "1t";
                group.bench_function(BenchmarkId::new(format!("brute/{view_name}/{threads}"), size), |b| {
                    pool.install(|| {
                        b.iter(|| {
                            k += 1;
                            let pose = poses[k % poses.len()].world_from_head.unwrap();
                            brute_force(&glam_pts, &mut values, &f, &pose, parallel);
                        })
                    })
                });
            }
        }
    }
    group.finish();
}

fn bench_modes(c: &mut Criterion) {
    let poses = poses();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let mut group = c.benchmark_group("attention/mode");
    group.sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    let n = 1_000_000;
    let cloud = Arc::new(PointCloud::new(&points(n)).unwrap());
    let modes = [
        ("cumulative", MapParams::new(Accumulation::Cumulative)),
        ("immediate", MapParams::new(Accumulation::Immediate)),
        ("decay", MapParams::new(Accumulation::Decay { half_life: 2.0 })),
        ("window", MapParams::new(Accumulation::Window { width: 1.0 })),
        ("occlusion", MapParams::new(Accumulation::Cumulative).occlusion(OcclusionParams::default())),
    ];
    for (name, params) in modes {
        let mut map = AttentionMap::new(cloud.clone(), fov(5.0), params).unwrap();
        let mut k = 0u64;
        group.bench_function(BenchmarkId::new(format!("{name}/wide/2t"), "1m"), |b| {
            pool.install(|| {
                b.iter(|| {
                    k += 1;
                    // 30 Hz time stamps so that the window holds 30 frames
                    let pose = HeadPose { timestamp_ns: k * 33_333_333, ..poses[k as usize % poses.len()] };
                    black_box(map.update(&pose).unwrap())
                })
            })
        });
    }
    group.finish();
}

fn bench_build(c: &mut Criterion) {
    let mut group = c.benchmark_group("attention/build");
    group.sample_size(10).measurement_time(std::time::Duration::from_secs(4));
    for (n, size) in sizes() {
        let pts = points(n);
        let cloud = PointCloud::new(&pts).unwrap();
        eprintln!(
            "attention/build/{size}: {} leaves, BVH depth {}, index memory {:.2} bytes/point",
            cloud.leaf_count(),
            cloud.bvh_depth(),
            cloud.index_memory_bytes() as f64 / n as f64
        );
        group.bench_function(BenchmarkId::new("2t", size), |b| b.iter(|| black_box(PointCloud::new(&pts).unwrap())));
    }
    group.finish();
}

criterion_group!(benches, bench_frames, bench_modes, bench_build);
criterion_main!(benches);
