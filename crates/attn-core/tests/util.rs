//! Shared helpers: seeded scenes and poses.

use attn_core::math::{Iso3, UnitQuat, Vec3};
use attn_core::{AttentionMap, FovParams, HeadPose, MapParams, PointCloud, look_at};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use std::sync::Arc;

/// `n` points uniform in the box `[-2, 2] × [-2, 2] × [0, 2]` (the benchmark's scene).
pub fn uniform_box(n: usize, seed: u64) -> Vec<[f32; 3]> {
    let mut rng = Pcg64::seed_from_u64(seed);
    (0..n).map(|_| [rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0), rng.random_range(0.0..2.0)]).collect()
}

/// A pose at `eye` looking at `target`, z up.
pub fn looking(eye: [f32; 3], target: [f32; 3]) -> Iso3 {
    look_at(Vec3::from(eye), Vec3::from(target), Vec3::z()).expect("eye != target")
}

/// A random pose: eye in the box (or near it), random orientation.
pub fn random_pose(rng: &mut Pcg64) -> Iso3 {
    let eye = Vec3::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0), rng.random_range(-0.5..2.5));
    let axis = Vec3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
    let angle = rng.random_range(0.0..std::f32::consts::PI);
    let rot = UnitQuat::from_scaled_axis(axis.normalize() * angle);
    Iso3::from_parts(eye.into(), rot)
}

/// An immediate-mode map, serial or parallel.
pub fn immediate_map(cloud: &Arc<PointCloud>, fov: FovParams, parallel: bool) -> AttentionMap {
    let params = MapParams::new(attn_core::Accumulation::Immediate).parallel(parallel);
    AttentionMap::new(cloud.clone(), fov.check().unwrap(), params).unwrap()
}

/// A frame at `t` seconds.
pub fn at(t_s: f64, pose: Iso3) -> HeadPose {
    HeadPose::new((t_s * 1e9).round() as u64, pose)
}

/// Points on the surface of a sphere (a Fibonacci lattice).
pub fn sphere_points(center: [f32; 3], radius: f32, n: usize) -> Vec<[f32; 3]> {
    let golden = std::f32::consts::PI * (3.0 - 5f32.sqrt());
    (0..n)
        .map(|i| {
            let y = 1.0 - 2.0 * (i as f32 + 0.5) / n as f32;
            let r = (1.0 - y * y).sqrt();
            let phi = golden * i as f32;
            [center[0] + radius * r * phi.cos(), center[1] + radius * y, center[2] + radius * r * phi.sin()]
        })
        .collect()
}

/// Three objects on a desk in front of a person at the origin (eye height 1.2 m, facing +y),
/// plus a back wall 3 m away. Returns the points and the objects' centres.
pub fn desk_scene() -> (Vec<[f32; 3]>, [[f32; 3]; 3]) {
    let centers = [[-0.6, 1.0, 0.9], [0.0, 1.2, 0.8], [0.6, 1.0, 0.9]];
    let mut pts = Vec::new();
    for c in centers {
        pts.extend(sphere_points(c, 0.1, 3000));
    }
    for i in 0..120 {
        for j in 0..60 {
            pts.push([-3.0 + i as f32 * 0.05, 3.0, j as f32 * 0.05]);
        }
    }
    (pts, centers)
}

/// The eye of [`desk_scene`]'s person.
pub const DESK_EYE: [f32; 3] = [0.0, 0.0, 1.2];
