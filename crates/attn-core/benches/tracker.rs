//! Frame cost of the trackers on the attention benchmark's scene (1M points, 60° pyramid,
//! τ = 8, far 5 m, about 76 % of the points in view), and of fitting the weighted GMM.
//!
//! Run: `cargo bench -p attn-core --bench tracker`. Ids: `tracker/<kind>/<view>/<threads>/<size>`,
//! `gmm/fit/<k>/<size>` and `head_eye/calibrate/<targets>` (the head–eye fit on 800 frames).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;
use std::sync::Arc;

use attn_core::math::{Iso3, UnitQuat, Vec3};
use attn_core::{
    Components, Evidence, FovParams, GmmParams, HeadEyeModel, HeadPose, HmmParams, NamedTarget, PointCloud,
    TargetShape, Tracker, TrackerParams, fit_gmm,
};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64;

fn points(n: usize) -> Vec<[f32; 3]> {
    let mut rng = Pcg64::seed_from_u64(42);
    (0..n).map(|_| [rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0), rng.random_range(0.0..2.0)]).collect()
}

fn poses() -> Vec<HeadPose> {
    let mut rng = Pcg64::seed_from_u64(7);
    let base = UnitQuat::from_euler_angles(-std::f32::consts::FRAC_PI_2, 0.0, 0.0);
    (0..40)
        .map(|k| {
            let jitter = UnitQuat::from_euler_angles(rng.random_range(-0.05..0.05), 0.0, rng.random_range(-0.05..0.05));
            let eye = Vec3::new(rng.random_range(-0.05..0.05), -3.0, 1.0 + rng.random_range(-0.05..0.05));
            HeadPose::new(k * 33_333_333, Iso3::from_parts(eye.into(), jitter * base))
        })
        .collect()
}

/// Weighted points for the fit benchmark: `k_true` anisotropic blobs in the box, weights from a
/// smooth attention-like falloff. Also used by `examples/gmm_dataset.rs`.
fn weighted_blobs(n: usize, k_true: usize, seed: u64) -> (Vec<[f32; 3]>, Vec<f32>) {
    let mut rng = Pcg64::seed_from_u64(seed);
    let unit = Normal::new(0.0f32, 1.0).unwrap();
    let centers: Vec<[f32; 3]> = (0..k_true)
        .map(|_| [rng.random_range(-1.5..1.5), rng.random_range(-1.5..1.5), rng.random_range(0.3..1.7)])
        .collect();
    let scales: Vec<[f32; 3]> = (0..k_true)
        .map(|_| [rng.random_range(0.03..0.2), rng.random_range(0.03..0.2), rng.random_range(0.03..0.2)])
        .collect();
    let mut pts = Vec::with_capacity(n);
    let mut w = Vec::with_capacity(n);
    for i in 0..n {
        let j = i % k_true;
        let p = [0, 1, 2].map(|a| centers[j][a] + scales[j][a] * unit.sample(&mut rng));
        let d2: f32 = (0..3).map(|a| ((p[a] - centers[j][a]) / scales[j][a]).powi(2)).sum();
        pts.push(p);
        w.push((-0.25 * d2).exp() * (1.0 + j as f32));
    }
    (pts, w)
}

fn bench_trackers(c: &mut Criterion) {
    let n = 1_000_000;
    let cloud = Arc::new(PointCloud::new(&points(n)).unwrap());
    let fov = FovParams::default().check().unwrap();
    let poses = poses();
    let pts: Vec<[f32; 3]> = cloud.points().map(|p| p.to_array()).collect();
    let (blob_pts, blob_w) = weighted_blobs(200_000, 8, 3);
    let model = fit_gmm(&blob_pts, &blob_w, &GmmParams::new(Components::Fixed(8))).unwrap();
    drop(pts);
    let targets: Vec<NamedTarget> = model
        .components
        .iter()
        .enumerate()
        .map(|(j, c)| NamedTarget {
            name: format!("t{j}"),
            shape: TargetShape::Sphere { center: c.mean, radius: 0.3 },
            action: None,
        })
        .collect();
    let pools: Vec<(rayon::ThreadPool, &str)> = [(1, "1t"), (2, "2t")]
        .map(|(n, name)| (rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap(), name))
        .into();
    let mut group = c.benchmark_group("tracker");
    group.sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    for (pool, threads) in &pools {
        let kinds: [(&str, Tracker); 4] = [
            ("gmm_k8", Tracker::new(cloud.clone(), fov, &model, TrackerParams::paper()).unwrap()),
            (
                "gmm_k8_hmm",
                Tracker::new(
                    cloud.clone(),
                    fov,
                    &model,
                    TrackerParams::paper().evidence(Evidence::Normalized).hmm(Some(HmmParams::default())),
                )
                .unwrap(),
            ),
            ("named_8", Tracker::named(cloud.clone(), fov, &targets, TrackerParams::paper()).unwrap()),
            (
                // attn run's default evidence: angles to the targets, no per-point pass
                "sight_8_hmm",
                Tracker::named(
                    cloud.clone(),
                    fov,
                    &targets,
                    TrackerParams::paper()
                        .evidence(Evidence::Sight)
                        .hmm(Some(HmmParams { dwell: 0.25, ..HmmParams::default() })),
                )
                .unwrap(),
            ),
        ];
        for (name, mut tracker) in kinds {
            let mut k = 0u64;
            group.bench_function(BenchmarkId::new(format!("{name}/wide/{threads}"), "1m"), |b| {
                pool.install(|| {
                    b.iter(|| {
                        k += 1;
                        let pose = HeadPose { timestamp_ns: k * 33_333_333, ..poses[k as usize % poses.len()] };
                        black_box(tracker.update(&pose).unwrap())
                    })
                })
            });
        }
    }
    group.finish();
}

fn bench_fit(c: &mut Criterion) {
    let mut group = c.benchmark_group("gmm/fit");
    group.sample_size(10).measurement_time(std::time::Duration::from_secs(20));
    for (n, size) in [(100_000, "100k"), (1_000_000, "1m")] {
        for k in [3usize, 8] {
            let (pts, w) = weighted_blobs(n, k, 1);
            let params = GmmParams::new(Components::Fixed(k)).tolerance(1e-3).max_iterations(100);
            let m = fit_gmm(&pts, &w, &params).unwrap();
            eprintln!(
                "gmm/fit/k{k}/{size}: {} iterations, L/n = {:.4}",
                m.report.iterations,
                m.report.log_likelihood / n as f64
            );
            group.bench_function(BenchmarkId::new(format!("k{k}"), size), |b| {
                b.iter(|| black_box(fit_gmm(&pts, &w, &params).unwrap()))
            });
        }
    }
    group.finish();
}

/// The head–eye fit of a 27 s window at 30 Hz (800 frames, as many as it uses) with `n` small
/// targets on an arc 1.5 m ahead, fixated in turn by a head that makes 70 % of each shift.
fn bench_calibrate(c: &mut Criterion) {
    let mut group = c.benchmark_group("head_eye/calibrate");
    group.sample_size(10);
    for n in [3usize, 8] {
        let eye = Vec3::new(0.0, 0.0, 1.2);
        let direction =
            |yaw: f32, pitch: f32| Vec3::new(-yaw.sin() * pitch.cos(), yaw.cos() * pitch.cos(), pitch.sin());
        let angles: Vec<(f32, f32)> =
            (0..n).map(|j| ((j as f32 / (n - 1) as f32 - 0.5) * 1.2, -0.2 + 0.1 * (j % 3) as f32)).collect();
        let targets: Vec<NamedTarget> = angles
            .iter()
            .enumerate()
            .map(|(j, &(yaw, pitch))| NamedTarget {
                name: format!("t{j}"),
                shape: TargetShape::Sphere {
                    center: (eye + direction(yaw, pitch) * 1.5).cast::<f64>().into(),
                    radius: 0.05,
                },
                action: None,
            })
            .collect();
        let poses: Vec<HeadPose> = (0..800u64)
            .map(|k| {
                let (yaw, pitch) = angles[(k as usize / 30 * 7) % n];
                let head = direction(0.7 * yaw, 0.7 * pitch);
                HeadPose::new(k * 33_333_333, attn_core::look_at(eye, eye + head, Vec3::z()).unwrap())
            })
            .collect();
        group.bench_function(BenchmarkId::from_parameter(n), |b| {
            b.iter(|| black_box(HeadEyeModel::calibrate(&poses, &targets)))
        });
    }
    group.finish();
}

criterion_group!(benches, bench_trackers, bench_fit, bench_calibrate);
criterion_main!(benches);
