//! Gradient slicing of an attention map into regions of interest (STAM Algorithm 2).

use crate::attention::{PointCloud, check_len};
use crate::error::Result;

/// The slice levels T of STAM: 20, 40, 60, 80 and 100 %.
pub const SLICE_LEVELS: [f64; 5] = [0.2, 0.4, 0.6, 0.8, 1.0];

/// One region of interest: the points with `V ≥ (1 − T)·max V` (and `V > 0`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Slice {
    /// T, as a fraction.
    pub level: f64,
    /// The attention threshold `(1 − T)·max V`.
    pub threshold: f64,
    /// Points in the region.
    pub points: usize,
    /// Their centroid (unweighted), world coordinates.
    pub centroid: [f64; 3],
    /// Their bounding box.
    pub mins: [f64; 3],
    /// Their bounding box.
    pub maxs: [f64; 3],
}

/// Slices the map `values` (leaf order, as [`AttentionMap::values_leaf_order`](crate::AttentionMap::values_leaf_order))
/// at each level, so that an object classifier can be run on each region. Levels with no point
/// are omitted (an all-zero map gives no slice).
///
/// # Errors
/// [`Error::BufferLength`](crate::Error::BufferLength) when `values` does not match the cloud.
pub fn gradient_slices(cloud: &PointCloud, values: &[f32], levels: &[f64]) -> Result<Vec<Slice>> {
    check_len(cloud.len(), values.len())?;
    let max = values.iter().copied().fold(0.0f32, f32::max);
    if max <= 0.0 {
        return Ok(Vec::new());
    }
    let mut out = Vec::new();
    for &level in levels {
        let threshold = (1.0 - level) * f64::from(max);
        let mut n = 0usize;
        let mut sum = [0.0f64; 3];
        let (mut mins, mut maxs) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for (p, &v) in cloud.points().zip(values) {
            if v > 0.0 && f64::from(v) >= threshold {
                let p = [f64::from(p.x), f64::from(p.y), f64::from(p.z)];
                n += 1;
                for a in 0..3 {
                    sum[a] += p[a];
                    mins[a] = mins[a].min(p[a]);
                    maxs[a] = maxs[a].max(p[a]);
                }
            }
        }
        if n > 0 {
            out.push(Slice { level, threshold, points: n, centroid: sum.map(|s| s / n as f64), mins, maxs });
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slices_grow_with_the_level() {
        // values 1..=10 on points along x
        let pts: Vec<[f32; 3]> = (1..=10).map(|i| [i as f32, 0.0, 0.0]).collect();
        let cloud = PointCloud::new(&pts).unwrap();
        let mut values = vec![0.0; 10];
        for (k, &i) in cloud.original_index().iter().enumerate() {
            values[k] = (i + 1) as f32;
        }
        let s = gradient_slices(&cloud, &values, &SLICE_LEVELS).unwrap();
        // 20 %: V ≥ 8 → points 8, 9, 10
        assert_eq!(s[0].points, 3);
        assert_eq!(s[0].centroid, [9.0, 0.0, 0.0]);
        assert_eq!((s[0].mins[0], s[0].maxs[0]), (8.0, 10.0));
        // 100 %: every point with V > 0
        assert_eq!(s[4].points, 10);
        assert!(s.windows(2).all(|w| w[0].points <= w[1].points));
    }
}
