//! Times the pieces of a frame on the benchmark scene (1M points): `cargo run --release -p
//! attn-core --example profile_frame`. A tool for working on the frame loop, not a benchmark.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::Arc;
use std::time::Instant;

use attn_core::math::{Iso3, UnitQuat, Vec3};
use attn_core::{Accumulation, AttentionMap, FovParams, FrameWorkspace, HeadPose, MapParams, PointCloud};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

fn main() {
    let n: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(1_000_000);
    let mut rng = Pcg64::seed_from_u64(42);
    let pts: Vec<[f32; 3]> = (0..n)
        .map(|_| [rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0), rng.random_range(0.0..2.0)])
        .collect();
    let t0 = Instant::now();
    let cloud = Arc::new(PointCloud::new(&pts).unwrap());
    println!("build {:.1} ms", t0.elapsed().as_secs_f64() * 1e3);
    let base = UnitQuat::from_euler_angles(-std::f32::consts::FRAC_PI_2, 0.0, 0.0);
    let pose = Iso3::from_parts(Vec3::new(0.0, -3.0, 1.0).into(), base);
    let fov = FovParams::default().check().unwrap();
    let frames = 200;
    let mut ws = FrameWorkspace::new(&cloud, None).unwrap();
    let t = Instant::now();
    for _ in 0..frames {
        ws.prepare(&cloud, &fov, &pose, true);
    }
    println!(
        "cull only: {:.3} ms/frame, {} leaves visible of {}",
        t.elapsed().as_secs_f64() * 1e3 / frames as f64,
        ws.visible_leaves().len(),
        cloud.leaf_count()
    );
    for (name, mode, parallel) in [
        ("immediate serial", Accumulation::Immediate, false),
        ("cumulative serial", Accumulation::Cumulative, false),
        ("cumulative parallel", Accumulation::Cumulative, true),
        ("immediate parallel", Accumulation::Immediate, true),
    ] {
        let mut map = AttentionMap::new(cloud.clone(), fov, MapParams::new(mode).parallel(parallel)).unwrap();
        let t = Instant::now();
        let mut inview = 0;
        for k in 0..frames {
            inview = map.update(&HeadPose::new(k as u64, pose)).unwrap().points_in_view;
        }
        println!("{name}: {:.3} ms/frame ({inview} in view)", t.elapsed().as_secs_f64() * 1e3 / frames as f64);
    }
}
