//! One frame's pass over the cloud: BVH culling, optional occlusion, per-point attention.
//!
//! These are the building blocks that [`AttentionMap`](crate::AttentionMap) and the trackers
//! share: [`FrameWorkspace::prepare`] culls the leaves against the envelope (and fills the depth
//! buffer), then each visible leaf is scored with [`score_leaf`], in parallel over leaves.

use parry3d::partitioning::TraversalAction;

use crate::attention::occlusion::{DepthBuffer, OcclusionParams};
use crate::attention::point_cloud::{LEAF_SIZE, PointCloud};
use crate::error::Result;
use crate::fov::params::with_shape_and_kernel;
use crate::fov::pointwise::{HeadTransform, lane_sum, score_points};
use crate::fov::{FieldOfView, ViewFrame, Visibility};
use crate::math::{GVec3, Iso3, Real};

/// Points in view and attention mass of part of a frame.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LeafStats {
    /// Points inside the envelope (and not occluded).
    pub in_view: u32,
    /// Sum of their attention.
    pub mass: f64,
}

impl std::ops::Add for LeafStats {
    type Output = LeafStats;
    fn add(self, o: LeafStats) -> LeafStats {
        LeafStats { in_view: self.in_view + o.in_view, mass: self.mass + o.mass }
    }
}

/// Scratch memory of a frame, allocated once for a cloud.
///
/// # Performance
/// One byte per leaf for the visibility flags, four per leaf for the list of visible leaves, and
/// the depth buffer when occlusion is on. Nothing is allocated per frame.
#[derive(Debug)]
pub struct FrameWorkspace {
    flags: Vec<Visibility>,
    visible: Vec<u32>,
    depth: Option<DepthBuffer>,
}

impl FrameWorkspace {
    /// Scratch for `cloud`, with a depth buffer when `occlusion` is given.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`](crate::Error::InvalidParameter) for bad occlusion parameters.
    pub fn new(cloud: &PointCloud, occlusion: Option<&OcclusionParams>) -> Result<Self> {
        if let Some(o) = occlusion {
            o.validate()?;
        }
        Ok(FrameWorkspace {
            flags: vec![Visibility::Outside; cloud.leaf_count()],
            visible: Vec::with_capacity(cloud.leaf_count()),
            depth: occlusion.map(DepthBuffer::new),
        })
    }

    /// The leaves that the last [`prepare`](Self::prepare) found (partly) in view.
    pub fn visible_leaves(&self) -> &[u32] {
        &self.visible
    }

    /// How leaf `leaf` lay in the last prepared frame.
    pub fn visibility(&self, leaf: usize) -> Visibility {
        self.flags[leaf]
    }

    /// Culls the cloud's leaves against the field of view at `world_from_head` and, with
    /// occlusion on, fills the depth buffer. Returns the frame's geometry for [`score_leaf`].
    pub fn prepare(
        &mut self,
        cloud: &PointCloud,
        fov: &FieldOfView,
        world_from_head: &Iso3,
        parallel: bool,
    ) -> ViewFrame {
        let view = ViewFrame::new(fov, world_from_head);
        for &leaf in &self.visible {
            self.flags[leaf as usize] = Visibility::Outside;
        }
        self.visible.clear();
        let (flags, visible) = (&mut self.flags, &mut self.visible);
        let bvh = cloud.bvh();
        bvh.traverse_indexed(None, |node, index| {
            let vis = view.classify(fov, node.mins(), node.maxs());
            match (vis, node.leaf_data()) {
                (Visibility::Outside, _) => TraversalAction::Prune,
                (_, Some(leaf)) => {
                    flags[leaf as usize] = vis;
                    visible.push(leaf);
                    TraversalAction::Continue
                }
                (Visibility::Inside, None) => {
                    // Everything below is inside too: collect its leaves without testing them.
                    bvh.traverse_indexed(Some(index), |n, _| {
                        if let Some(leaf) = n.leaf_data() {
                            flags[leaf as usize] = Visibility::Inside;
                            visible.push(leaf);
                        }
                        TraversalAction::Continue
                    });
                    TraversalAction::Prune
                }
                (Visibility::Partial, None) => TraversalAction::Continue,
            }
        });
        if let Some(depth) = &mut self.depth {
            depth.clear();
            let shared = &*depth;
            let splat_leaf = |leaf: &u32| {
                for p in cloud.leaf_range(*leaf as usize).map(|i| cloud.point(i)) {
                    let q = view.to_head(p);
                    if fov.contains(q) {
                        shared.splat(fov, q);
                    }
                }
            };
            for_each_maybe_parallel(&self.visible, parallel, splat_leaf);
            depth.finish();
        }
        view
    }

    /// Forgets the last frame (every leaf becomes outside).
    pub fn clear(&mut self) {
        for &leaf in &self.visible {
            self.flags[leaf as usize] = Visibility::Outside;
        }
        self.visible.clear();
    }
}

/// Computes the attention of each point of `leaf` into `out` (length = the leaf's size), for a
/// frame prepared by [`FrameWorkspace::prepare`].
#[inline]
pub fn score_leaf(
    cloud: &PointCloud,
    fov: &FieldOfView,
    view: &ViewFrame,
    ws: &FrameWorkspace,
    leaf: usize,
    out: &mut [Real],
) -> LeafStats {
    let (xs, ys, zs) = cloud.leaf_coords(leaf);
    debug_assert_eq!(xs.len(), out.len());
    let m = &view.transform;
    let in_view = match (ws.flags[leaf], &ws.depth) {
        (Visibility::Outside, _) => {
            out.fill(0.0);
            0
        }
        (Visibility::Inside, None) => score_points_simd(fov, m, false, xs, ys, zs, out),
        (Visibility::Partial, None) => score_points_simd(fov, m, true, xs, ys, zs, out),
        (_, Some(depth)) => {
            let mut n = 0u32;
            for (i, o) in out.iter_mut().enumerate() {
                let q = view.to_head(GVec3::new(xs[i], ys[i], zs[i]));
                let seen = fov.contains(q) && depth.is_visible(fov, q);
                *o = if seen { fov.kernel_inside(q) } else { 0.0 };
                n += u32::from(seen);
            }
            n
        }
    };
    let mass = if in_view == 0 { 0.0 } else { lane_sum(out) };
    LeafStats { in_view, mass: f64::from(mass) }
}

/// [`score_points`] for the field of view's envelope and kernel, compiled for several SIMD
/// levels (SSE2, AVX2, AVX-512) and chosen at run time (multiversion). The results are
/// bit-identical across levels: only IEEE add, mul, div, sqrt, min and max are used, never a
/// fused multiply-add.
#[multiversion::multiversion(targets("x86_64+avx512f+avx512vl+avx512dq+avx512bw", "x86_64+avx2+avx"))]
fn score_points_simd(
    fov: &FieldOfView,
    m: &HeadTransform,
    test: bool,
    xs: &[Real],
    ys: &[Real],
    zs: &[Real],
    out: &mut [Real],
) -> u32 {
    if test {
        with_shape_and_kernel!(fov, |s, k| score_points::<_, _, true>(m, s, k, xs, ys, zs, out))
    } else {
        with_shape_and_kernel!(fov, |s, k| score_points::<_, _, false>(m, s, k, xs, ys, zs, out))
    }
}

/// Runs `f(leaf, chunk)` for every leaf of a per-point buffer in leaf order (`chunk` = the leaf's
/// slice), in parallel when asked, and sums the returned statistics.
pub(crate) fn map_leaf_chunks<C, F>(cells: &mut [C], parallel: bool, f: F) -> LeafStats
where
    C: Send,
    F: Fn(usize, &mut [C]) -> LeafStats + Sync + Send,
{
    #[cfg(feature = "rayon")]
    if parallel {
        use rayon::prelude::*;
        return cells
            .par_chunks_mut(LEAF_SIZE)
            .enumerate()
            .map(|(k, c)| f(k, c))
            .reduce(LeafStats::default, |a, b| a + b);
    }
    let _ = parallel;
    cells.chunks_mut(LEAF_SIZE).enumerate().fold(LeafStats::default(), |acc, (k, c)| acc + f(k, c))
}

/// Runs `f` on each item, in parallel when asked.
pub(crate) fn for_each_maybe_parallel<T: Sync, F: Fn(&T) + Sync + Send>(items: &[T], parallel: bool, f: F) {
    #[cfg(feature = "rayon")]
    if parallel {
        use rayon::prelude::*;
        items.par_iter().for_each(f);
        return;
    }
    let _ = parallel;
    items.iter().for_each(f);
}

/// Items per task of [`fold_chunks`]: enough that the accumulator's copies and the task's
/// overhead are small against the task's work.
pub(crate) const FOLD_CHUNK: usize = 32;

/// Folds the items [`FOLD_CHUNK`] at a time, each chunk from `identity`, and combines the
/// chunks' results in chunk order, so that the sum has the same bits serial or in parallel (and
/// on any number of threads). In parallel (when asked) the chunks' results go to `partials`,
/// which must hold `items.len().div_ceil(FOLD_CHUNK)` of them; serial, it is not used.
pub(crate) fn fold_chunks<T, A, F, R>(
    items: &[T],
    parallel: bool,
    partials: &mut [A],
    identity: A,
    fold: F,
    reduce: R,
) -> A
where
    T: Sync,
    A: Copy + Send + Sync,
    F: Fn(&mut A, &T) + Sync + Send,
    R: Fn(A, A) -> A + Sync + Send,
{
    let run = |chunk: &[T]| {
        let mut acc = identity;
        for item in chunk {
            fold(&mut acc, item);
        }
        acc
    };
    #[cfg(feature = "rayon")]
    if parallel {
        use rayon::prelude::*;
        let partials = &mut partials[..items.len().div_ceil(FOLD_CHUNK)];
        partials.par_iter_mut().zip(items.par_chunks(FOLD_CHUNK)).for_each(|(p, chunk)| *p = run(chunk));
        return partials.iter().fold(identity, |a, &p| reduce(a, p));
    }
    let _ = (parallel, partials);
    items.chunks(FOLD_CHUNK).fold(identity, |a, chunk| reduce(a, run(chunk)))
}

/// The attention-weighted moments of a leaf about `c`: `Σ v d` (3) and `Σ v d dᵀ` (xx, xy, xz,
/// yy, yz, zz) with `d = x − c`, compiled for several SIMD levels.
#[multiversion::multiversion(targets("x86_64+avx512f+avx512vl+avx512dq+avx512bw", "x86_64+avx2+avx"))]
pub(crate) fn leaf_moments(v: &[Real], xs: &[Real], ys: &[Real], zs: &[Real], c: [Real; 3]) -> [Real; 9] {
    let n = v.len();
    let (xs, ys, zs) = (&xs[..n], &ys[..n], &zs[..n]);
    // eight lanes per moment, so that the sums vectorise without reassociation
    let mut acc = [[0.0 as Real; 8]; 9];
    let chunks = v.chunks_exact(8).zip(xs.chunks_exact(8)).zip(ys.chunks_exact(8)).zip(zs.chunks_exact(8));
    for (((v8, x8), y8), z8) in chunks {
        for l in 0..8 {
            let (w, dx, dy, dz) = (v8[l], x8[l] - c[0], y8[l] - c[1], z8[l] - c[2]);
            let (wx, wy, wz) = (w * dx, w * dy, w * dz);
            acc[0][l] += wx;
            acc[1][l] += wy;
            acc[2][l] += wz;
            acc[3][l] += wx * dx;
            acc[4][l] += wx * dy;
            acc[5][l] += wx * dz;
            acc[6][l] += wy * dy;
            acc[7][l] += wy * dz;
            acc[8][l] += wz * dz;
        }
    }
    let i = n - n % 8;
    let mut out = acc.map(|lanes| lanes.iter().sum::<Real>());
    for j in i..n {
        let (w, dx, dy, dz) = (v[j], xs[j] - c[0], ys[j] - c[1], zs[j] - c[2]);
        let (wx, wy, wz) = (w * dx, w * dy, w * dz);
        let terms = [wx, wy, wz, wx * dx, wx * dy, wx * dz, wy * dy, wy * dz, wz * dz];
        for (o, t) in out.iter_mut().zip(terms) {
            *o += t;
        }
    }
    out
}
