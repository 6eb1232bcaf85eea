//! Times tracker frames on the benchmark scene, serial and parallel: `cargo run --release -p
//! attn-core --example profile_tracker`. A tool for working on the frame loop, not a benchmark.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::Arc;
use std::time::Instant;

use attn_core::math::{Iso3, UnitQuat, Vec3};
use attn_core::{FovParams, HeadPose, NamedTarget, PointCloud, TargetShape, Tracker, TrackerParams};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

fn main() {
    let n = 1_000_000;
    let mut rng = Pcg64::seed_from_u64(42);
    let pts: Vec<[f32; 3]> = (0..n)
        .map(|_| [rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0), rng.random_range(0.0..2.0)])
        .collect();
    let cloud = Arc::new(PointCloud::new(&pts).unwrap());
    let base = UnitQuat::from_euler_angles(-std::f32::consts::FRAC_PI_2, 0.0, 0.0);
    let pose = Iso3::from_parts(Vec3::new(0.0, -3.0, 1.0).into(), base);
    let fov = FovParams::default().check().unwrap();
    let targets: Vec<NamedTarget> = (0..8)
        .map(|j| NamedTarget {
            name: format!("t{j}"),
            shape: TargetShape::Sphere { center: [j as f64 * 0.4 - 1.5, 0.0, 1.0], radius: 0.3 },
            action: None,
        })
        .collect();
    let pts_leaf: Vec<[f32; 3]> = cloud.points().map(|p| p.to_array()).collect();
    let w: Vec<f32> = pts_leaf.iter().map(|p| (p[0] + 2.0) * (p[2] + 0.1)).collect();
    let model = attn_core::fit_gmm(&pts_leaf, &w, &attn_core::GmmParams::new(attn_core::Components::Fixed(8))).unwrap();
    for parallel in [false, true] {
        let mut t = Tracker::new(cloud.clone(), fov, &model, TrackerParams::paper().parallel(parallel)).unwrap();
        let frames = 200;
        let start = Instant::now();
        for k in 0..frames {
            t.update(&HeadPose::new(k, pose)).unwrap();
        }
        println!("gmm k8 parallel={parallel}: {:.3} ms/frame", start.elapsed().as_secs_f64() * 1e3 / frames as f64);
    }
    for parallel in [false, true] {
        let mut t = Tracker::named(cloud.clone(), fov, &targets, TrackerParams::paper().parallel(parallel)).unwrap();
        let frames = 200;
        let start = Instant::now();
        for k in 0..frames {
            t.update(&HeadPose::new(k, pose)).unwrap();
        }
        println!("named parallel={parallel}: {:.3} ms/frame", start.elapsed().as_secs_f64() * 1e3 / frames as f64);
    }
}
