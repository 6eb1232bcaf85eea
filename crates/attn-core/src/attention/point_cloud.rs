//! The scene's point cloud, reordered into BVH leaves (DESIGN §9).

use std::ops::Range;

use parry3d::bounding_volume::Aabb;
use parry3d::partitioning::{Bvh, BvhBuildStrategy};

use crate::error::{Error, Result};
use crate::math::{GVec3, Real};

/// Points per BVH leaf. Each leaf is one contiguous range of the reordered points.
pub const LEAF_SIZE: usize = 256;

/// Bits per axis of the Morton code (3 × 21 = 63 bits).
const MORTON_BITS: u32 = 21;

/// A static point cloud (the scan of the scene), indexed for fast field-of-view queries.
///
/// At construction the finite points are sorted in Morton (Z-order) order and cut into leaves
/// of [`LEAF_SIZE`] consecutive points, stored as three coordinate arrays (so that a frame's
/// per-point loop vectorises); a parry3d [`Bvh`] is built over the leaves' bounding
/// boxes. Each point's index in the input is kept, so results can be returned in input order.
/// Non-finite points are dropped and counted ([`dropped_non_finite`](Self::dropped_non_finite));
/// they read back as zero attention.
///
/// # Performance
/// Building is `O(n log n)` (a parallel sort). Memory beyond the points themselves (12 bytes
/// each): 4 bytes per point for the input index, plus 24 bytes per leaf AABB and the BVH's
/// nodes (about 1.3 bytes per point in all).
///
/// # Example
/// ```
/// use attn_core::PointCloud;
/// let cloud = PointCloud::new(&[[0.0, 0.0, 1.0], [f32::NAN, 0.0, 0.0], [1.0, 0.0, 1.0]])?;
/// assert_eq!((cloud.len(), cloud.input_len(), cloud.dropped_non_finite()), (2, 3, 1));
/// # Ok::<(), attn_core::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct PointCloud {
    xs: Vec<Real>,
    ys: Vec<Real>,
    zs: Vec<Real>,
    original_index: Vec<u32>,
    input_len: usize,
    leaf_aabbs: Vec<Aabb>,
    bvh: Bvh,
    bounds: Aabb,
}

impl PointCloud {
    /// Builds the cloud from points in world coordinates (metres).
    ///
    /// # Errors
    /// [`Error::EmptyCloud`] when no point is finite; [`Error::CloudTooLarge`] beyond `u32::MAX`
    /// points.
    pub fn new(points: &[[Real; 3]]) -> Result<Self> {
        Self::from_points_iter(points.iter().copied())
    }

    /// Builds the cloud from an iterator of points.
    ///
    /// # Errors
    /// As [`new`](Self::new).
    pub fn from_points_iter(points: impl IntoIterator<Item = [Real; 3]>) -> Result<Self> {
        let mut finite = Vec::new();
        let mut index = Vec::new();
        let mut input_len = 0usize;
        for (i, p) in points.into_iter().enumerate() {
            input_len = i + 1;
            if p.iter().all(|c| c.is_finite()) {
                finite.push(GVec3::from_array(p));
                index.push(i);
            }
        }
        if input_len > u32::MAX as usize {
            return Err(Error::CloudTooLarge { len: input_len, max: u32::MAX as usize });
        }
        if finite.is_empty() {
            return Err(Error::EmptyCloud { dropped: input_len });
        }
        let bounds = Aabb::from_points(finite.iter().copied());
        let order = morton_order(&finite, &bounds);
        let sorted: Vec<GVec3> = order.iter().map(|&k| finite[k as usize]).collect();
        drop(finite);
        let original_index: Vec<u32> = order.iter().map(|&k| index[k as usize] as u32).collect();
        let leaf_aabbs: Vec<Aabb> = sorted.chunks(LEAF_SIZE).map(|c| Aabb::from_points(c.iter().copied())).collect();
        let bvh = Bvh::from_leaves(BvhBuildStrategy::Binned, &leaf_aabbs);
        let (xs, ys, zs) = (
            sorted.iter().map(|p| p.x).collect(),
            sorted.iter().map(|p| p.y).collect(),
            sorted.iter().map(|p| p.z).collect(),
        );
        Ok(PointCloud { xs, ys, zs, original_index, input_len, leaf_aabbs, bvh, bounds })
    }

    /// Number of (finite) points.
    pub fn len(&self) -> usize {
        self.xs.len()
    }

    /// Always `false`: an empty cloud is rejected at construction.
    pub fn is_empty(&self) -> bool {
        self.xs.is_empty()
    }

    /// Number of points given at construction, including the dropped non-finite ones.
    pub fn input_len(&self) -> usize {
        self.input_len
    }

    /// Number of non-finite points dropped at construction.
    pub fn dropped_non_finite(&self) -> usize {
        self.input_len - self.len()
    }

    /// Point `i` in leaf (Morton) order.
    pub fn point(&self, i: usize) -> GVec3 {
        GVec3::new(self.xs[i], self.ys[i], self.zs[i])
    }

    /// The points in leaf (Morton) order.
    pub fn points(&self) -> impl ExactSizeIterator<Item = GVec3> + '_ {
        (0..self.len()).map(|i| self.point(i))
    }

    /// The x, y and z coordinates of the points in leaf order.
    pub fn coords(&self) -> (&[Real], &[Real], &[Real]) {
        (&self.xs, &self.ys, &self.zs)
    }

    /// The coordinates of the points of leaf `leaf`.
    #[inline]
    pub fn leaf_coords(&self, leaf: usize) -> (&[Real], &[Real], &[Real]) {
        let r = self.leaf_range(leaf);
        (&self.xs[r.clone()], &self.ys[r.clone()], &self.zs[r])
    }

    /// For each point in leaf order, its index in the input.
    pub fn original_index(&self) -> &[u32] {
        &self.original_index
    }

    /// Number of BVH leaves.
    pub fn leaf_count(&self) -> usize {
        self.leaf_aabbs.len()
    }

    /// The range of [`points`](Self::points) that leaf `leaf` holds.
    pub fn leaf_range(&self, leaf: usize) -> Range<usize> {
        leaf * LEAF_SIZE..((leaf + 1) * LEAF_SIZE).min(self.len())
    }

    /// The bounding box of leaf `leaf`.
    pub fn leaf_aabb(&self, leaf: usize) -> &Aabb {
        &self.leaf_aabbs[leaf]
    }

    /// The BVH over the leaves (leaf data = leaf index).
    pub fn bvh(&self) -> &Bvh {
        &self.bvh
    }

    /// The bounding box of all points, as `(mins, maxs)`.
    pub fn bounds(&self) -> ([Real; 3], [Real; 3]) {
        (self.bounds.mins.to_array(), self.bounds.maxs.to_array())
    }

    /// Depth of the BVH (traversal stays allocation-free below 32).
    pub fn bvh_depth(&self) -> u32 {
        self.bvh.subtree_depth(0)
    }

    /// Heap memory used beyond the points themselves, in bytes.
    pub fn index_memory_bytes(&self) -> usize {
        self.original_index.capacity() * 4
            + self.leaf_aabbs.capacity() * std::mem::size_of::<Aabb>()
            + self.bvh.heap_memory_size()
    }

    /// Copies values given per point in leaf order to input order (`out[i]` for input point `i`),
    /// writing `fill` for dropped non-finite points.
    ///
    /// # Errors
    /// [`Error::BufferLength`] when `leaf_values.len() != len()` or `out.len() != input_len()`.
    pub fn scatter_to_input_order<T: Copy>(&self, leaf_values: &[T], fill: T, out: &mut [T]) -> Result<()> {
        check_len(self.len(), leaf_values.len())?;
        check_len(self.input_len, out.len())?;
        if self.input_len != self.len() {
            out.fill(fill);
        }
        for (&i, &v) in self.original_index.iter().zip(leaf_values) {
            out[i as usize] = v;
        }
        Ok(())
    }

    /// Copies values given per input point into leaf order (the inverse of
    /// [`scatter_to_input_order`](Self::scatter_to_input_order)); dropped points are skipped.
    ///
    /// # Errors
    /// [`Error::BufferLength`] on a length mismatch.
    pub fn gather_from_input_order<T: Copy>(&self, input_values: &[T], out: &mut [T]) -> Result<()> {
        check_len(self.input_len, input_values.len())?;
        check_len(self.len(), out.len())?;
        for (o, &i) in out.iter_mut().zip(&self.original_index) {
            *o = input_values[i as usize];
        }
        Ok(())
    }
}

pub(crate) fn check_len(expected: usize, found: usize) -> Result<()> {
    if expected == found { Ok(()) } else { Err(Error::BufferLength { expected, found }) }
}

/// Indices of `points` sorted by Morton code within `bounds`.
fn morton_order(points: &[GVec3], bounds: &Aabb) -> Vec<u32> {
    let extent = (bounds.maxs - bounds.mins).max(GVec3::splat(1.0e-9));
    let scale = ((1u32 << MORTON_BITS) - 1) as Real / extent;
    let code = |p: &GVec3| {
        let c = ((*p - bounds.mins) * scale).as_uvec3();
        spread_bits(c.x) | (spread_bits(c.y) << 1) | (spread_bits(c.z) << 2)
    };
    let mut keyed: Vec<(u64, u32)> = points.iter().enumerate().map(|(i, p)| (code(p), i as u32)).collect();
    #[cfg(feature = "rayon")]
    {
        use rayon::slice::ParallelSliceMut;
        keyed.par_sort_unstable();
    }
    #[cfg(not(feature = "rayon"))]
    keyed.sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
}

/// Spreads the low 21 bits of `v` so that bit `k` moves to bit `3k`.
fn spread_bits(v: u32) -> u64 {
    let mut x = u64::from(v) & 0x1f_ffff;
    x = (x | (x << 32)) & 0x1f_0000_0000_ffff;
    x = (x | (x << 16)) & 0x1f_0000_ff00_00ff;
    x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
    x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
    x = (x | (x << 2)) & 0x1249_2492_4924_9249;
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_bits_matches_a_bit_by_bit_loop() {
        for v in [0u32, 1, 2, 3, 0b1011, 0x1f_ffff, 123_456, 0x15_5555] {
            let mut expected = 0u64;
            for k in 0..21 {
                expected |= u64::from((v >> k) & 1) << (3 * k);
            }
            assert_eq!(spread_bits(v), expected, "{v:#x}");
        }
    }

    #[test]
    fn leaves_are_contiguous_and_indices_are_a_permutation() {
        let pts: Vec<[f32; 3]> = (0..1000)
            .map(|i| {
                let f = i as f32;
                [(f * 0.37).sin() * 2.0, (f * 0.11).cos(), f * 0.001]
            })
            .collect();
        let cloud = PointCloud::new(&pts).unwrap();
        assert_eq!(cloud.leaf_count(), 1000usize.div_ceil(LEAF_SIZE));
        let mut seen = vec![false; 1000];
        for (k, &i) in cloud.original_index().iter().enumerate() {
            assert!(!seen[i as usize]);
            seen[i as usize] = true;
            assert_eq!(cloud.point(k).to_array(), pts[i as usize]);
        }
        for leaf in 0..cloud.leaf_count() {
            let aabb = cloud.leaf_aabb(leaf);
            for p in cloud.leaf_range(leaf).map(|i| cloud.point(i)) {
                assert!(p.cmpge(aabb.mins).all() && p.cmple(aabb.maxs).all());
            }
        }
    }

    #[test]
    fn non_finite_points_are_dropped_and_read_back_as_fill() {
        let pts = [[0.0, 0.0, 0.0], [f32::INFINITY, 0.0, 0.0], [1.0, 1.0, 1.0], [0.0, f32::NAN, 0.0]];
        let cloud = PointCloud::new(&pts).unwrap();
        assert_eq!(cloud.len(), 2);
        assert_eq!(cloud.dropped_non_finite(), 2);
        let leaf_values: Vec<f32> = cloud.original_index().iter().map(|&i| i as f32 + 10.0).collect();
        let mut out = [0.0f32; 4];
        cloud.scatter_to_input_order(&leaf_values, -1.0, &mut out).unwrap();
        assert_eq!(out, [10.0, -1.0, 12.0, -1.0]);
        let mut back = vec![0.0; 2];
        cloud.gather_from_input_order(&out, &mut back).unwrap();
        assert_eq!(back, leaf_values);
    }

    #[test]
    fn empty_or_all_nan_cloud_is_an_error() {
        assert_eq!(PointCloud::new(&[]).unwrap_err(), Error::EmptyCloud { dropped: 0 });
        assert_eq!(PointCloud::new(&[[f32::NAN; 3]]).unwrap_err(), Error::EmptyCloud { dropped: 1 });
    }
}
