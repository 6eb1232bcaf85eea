//! Occlusion: a point behind a wall gets no attention; in front of it, it does.

use std::sync::Arc;

use attn_core::{Accumulation, AttentionMap, FovParams, MapParams, OcclusionParams, PointCloud};

use crate::util::{at, looking};

/// A dense wall at x = 2 (y, z ∈ [−1, 1] + 1), a point in front at x = 1.5 and one behind at x = 3.
fn scene() -> (Vec<[f32; 3]>, usize, usize) {
    let mut pts = Vec::new();
    for i in 0..=100 {
        for j in 0..=100 {
            pts.push([2.0, -1.0 + 0.02 * i as f32, 0.0 + 0.02 * j as f32]);
        }
    }
    let front = pts.len();
    pts.push([1.5, 0.01, 1.01]);
    let behind = pts.len();
    pts.push([3.0, 0.01, 1.01]);
    (pts, front, behind)
}

#[test]
fn a_point_behind_a_wall_is_not_attended() {
    let (pts, front, behind) = scene();
    let cloud = Arc::new(PointCloud::new(&pts).unwrap());
    let fov = FovParams::default().check().unwrap();
    let pose = at(0.0, looking([0.0, 0.0, 1.0], [1.0, 0.0, 1.0]));

    let mut seeing_through = AttentionMap::new(cloud.clone(), fov, MapParams::new(Accumulation::Immediate)).unwrap();
    seeing_through.update(&pose).unwrap();
    let v = seeing_through.values();
    assert!(v[front] > 0.0 && v[behind] > 0.0, "without occlusion both are attended");

    let params = MapParams::new(Accumulation::Immediate).occlusion(OcclusionParams::default());
    let mut occluded = AttentionMap::new(cloud.clone(), fov, params).unwrap();
    let stats = occluded.update(&pose).unwrap();
    let w = occluded.values();
    assert!(w[front] > 0.0, "a point in front of the wall is attended");
    assert_eq!(w[behind], 0.0, "a point behind the wall is hidden");
    // The wall stays visible, except right behind the front point, which (like any point of a
    // cloud) stands for a piece of surface as wide as the depth buffer's filter: 3 cells of
    // 60°/128 = 1.4°, i.e. ±0.7° ≈ ±2.5 cm on the wall 2 m away.
    let wall_seen = (0..front).filter(|&i| v[i] > 0.0).count();
    let wall_kept = (0..front).filter(|&i| w[i] > 0.0).count();
    assert_eq!(wall_seen, 101 * 101);
    for i in (0..front).filter(|&i| w[i] == 0.0) {
        let (dy, dz) = (pts[i][1] - pts[front][1] * 2.0 / 1.5, pts[i][2] - 1.0 - (pts[front][2] - 1.0) * 2.0 / 1.5);
        assert!(dy.abs() < 0.06 && dz.abs() < 0.06, "wall point {:?} hidden", pts[i]);
    }
    assert!(wall_seen - wall_kept <= 9);
    assert_eq!(stats.points_in_view as usize, wall_kept + 1);
    // from behind the wall, the far point is in front and attended
    let mut other_side = AttentionMap::new(cloud, fov, params).unwrap();
    other_side.update(&at(0.0, looking([4.0, 0.0, 1.0], [3.0, 0.0, 1.0]))).unwrap();
    let u = other_side.values();
    assert!(u[behind] > 0.0);
    assert_eq!(u[front], 0.0);
}
