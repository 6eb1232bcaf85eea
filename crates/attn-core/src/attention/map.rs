//! The attention map: the cloud plus the accumulated attention `V` (DESIGN §3).

use std::collections::VecDeque;
use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::attention::frame::{FrameWorkspace, LeafStats, map_leaf_chunks, score_leaf};
use crate::attention::params::{Accumulation, MapParams};
use crate::attention::point_cloud::{LEAF_SIZE, PointCloud, check_len};
use crate::error::{Error, Result};
use crate::fov::{FieldOfView, HeadPose, Visibility};
use crate::math::{Iso3, Real};

/// What happened in a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FrameStatus {
    /// The pose was valid and some point received attention.
    Ok,
    /// The head tracker gave no pose (failure, NaN).
    NoPose,
    /// The pose was valid but no point of the cloud was in view.
    EmptyView,
}

impl FrameStatus {
    /// The name written to files: `ok`, `no_pose`, `empty_view`.
    pub fn name(self) -> &'static str {
        match self {
            FrameStatus::Ok => "ok",
            FrameStatus::NoPose => "no_pose",
            FrameStatus::EmptyView => "empty_view",
        }
    }
}

/// Statistics of one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameStats {
    /// The frame's time, ns.
    pub timestamp_ns: u64,
    /// Whether the frame had a pose and anything in view.
    pub status: FrameStatus,
    /// Points inside the envelope (and not occluded).
    pub points_in_view: u32,
    /// Σ v over the frame's points.
    pub attention_mass: f64,
    /// BVH leaves (of [`LEAF_SIZE`] points) that were scored.
    pub leaves_visited: u32,
    /// Wall time the frame took to compute.
    pub compute_time: Duration,
}

/// Running totals over the frames a map has seen.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct MapTotals {
    /// All frames.
    pub frames: u64,
    /// Frames without a pose.
    pub no_pose: u64,
    /// Frames with a pose but nothing in view.
    pub empty_view: u64,
}

/// Decay-mode cell: the accumulated value as of `last_ns`.
#[derive(Debug, Clone, Copy, Default)]
struct DecayCell {
    value: Real,
    last_ns: u64,
}

/// The per-point storage of each accumulation mode, in leaf order.
#[derive(Debug)]
enum Store {
    /// The current frame's `v` (valid in the visible leaves only; others read as 0).
    Immediate(Vec<Real>),
    Cumulative(Vec<Real>),
    Decay {
        cells: Vec<DecayCell>,
        half_life_ns: f64,
    },
    /// The map plus the poses of the frames inside the window, whose contributions are
    /// recomputed and subtracted when they leave it (no per-frame storage of `v`).
    Window {
        values: Vec<Real>,
        width_ns: u64,
        frames: VecDeque<(u64, Iso3)>,
    },
}

/// Poses the window ring holds before it has to grow (30 Hz for 10 s).
const WINDOW_RING_CAPACITY: usize = 300;

/// Frames of one pass of [`AttentionMap::update_many`].
pub const BATCH_FRAMES: usize = 32;

/// An attention map over a static point cloud, updated frame by frame from head poses.
///
/// # Example
/// ```
/// use std::sync::Arc;
/// use attn_core::{AttentionMap, FovParams, HeadPose, MapParams, PointCloud, look_at};
/// use nalgebra::Vector3;
///
/// let cloud = Arc::new(PointCloud::new(&[[0.0, 2.0, 1.0], [3.0, 0.0, 1.0]])?);
/// let fov = FovParams::default().check()?;
/// let mut map = AttentionMap::new(cloud, fov, MapParams::default())?;
/// let pose = look_at(Vector3::new(0.0, 0.0, 1.0), Vector3::new(0.0, 2.0, 1.0), Vector3::z()).unwrap();
/// let stats = map.update(&HeadPose::new(0, pose))?;
/// assert_eq!(stats.points_in_view, 1);
/// let v = map.values();
/// assert!(v[0] > 0.0 && v[1] == 0.0);
/// # Ok::<(), attn_core::Error>(())
/// ```
///
/// # Performance
/// A frame costs the BVH traversal plus one pass over the points of the visible leaves, spread
/// over rayon's threads; it allocates nothing (see `tests/no_alloc.rs`). Memory per point: 4 bytes
/// (8 + 8 for decay). The window mode also keeps the poses inside the window (a ring that grows,
/// never shrinks) and recomputes a frame's attention when it leaves the window, so each frame
/// costs two passes.
#[derive(Debug)]
pub struct AttentionMap {
    cloud: Arc<PointCloud>,
    fov: FieldOfView,
    params: MapParams,
    store: Store,
    ws: FrameWorkspace,
    /// One workspace per frame of a batch ([`AttentionMap::update_many`]), made on first use.
    batch: Vec<FrameWorkspace>,
    last_ns: Option<u64>,
    totals: MapTotals,
}

impl AttentionMap {
    /// A map over `cloud` seen through `fov`, all values 0.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a non-positive half-life or window width, or bad
    /// occlusion parameters.
    pub fn new(cloud: Arc<PointCloud>, fov: FieldOfView, params: MapParams) -> Result<Self> {
        params.validate()?;
        let n = cloud.len();
        let store = match params.accumulation {
            Accumulation::Immediate => Store::Immediate(vec![0.0; n]),
            Accumulation::Cumulative => Store::Cumulative(vec![0.0; n]),
            Accumulation::Decay { half_life } => {
                Store::Decay { cells: vec![DecayCell::default(); n], half_life_ns: half_life * 1e9 }
            }
            Accumulation::Window { width } => Store::Window {
                values: vec![0.0; n],
                width_ns: (width * 1e9).round() as u64,
                frames: VecDeque::with_capacity(WINDOW_RING_CAPACITY),
            },
        };
        let ws = FrameWorkspace::new(&cloud, params.occlusion.as_ref())?;
        Ok(AttentionMap {
            cloud,
            fov,
            params,
            store,
            ws,
            batch: Vec::new(),
            last_ns: None,
            totals: MapTotals::default(),
        })
    }

    /// The cloud.
    pub fn cloud(&self) -> &Arc<PointCloud> {
        &self.cloud
    }

    /// The field of view.
    pub fn fov(&self) -> &FieldOfView {
        &self.fov
    }

    /// The parameters.
    pub fn params(&self) -> &MapParams {
        &self.params
    }

    /// Frame counts so far.
    pub fn totals(&self) -> MapTotals {
        self.totals
    }

    /// The time of the last frame, if any.
    pub fn last_timestamp_ns(&self) -> Option<u64> {
        self.last_ns
    }

    /// Adds one frame.
    ///
    /// A frame without a pose adds nothing (in immediate mode it clears the map; in window mode
    /// it still moves the window).
    ///
    /// # Errors
    /// [`Error::TimeWentBackwards`] when the frame is older than the previous one; the map is
    /// unchanged.
    ///
    /// # Performance
    /// Allocation-free. Parallel over the visible leaves when [`MapParams::parallel`] is set.
    pub fn update(&mut self, pose: &HeadPose) -> Result<FrameStats> {
        let start = Instant::now();
        let t = pose.timestamp_ns;
        if let Some(prev) = self.last_ns
            && t < prev
        {
            return Err(Error::TimeWentBackwards { timestamp_ns: t, previous_ns: prev });
        }
        let parallel = self.params.parallel;
        let (cloud, fov, ws) = (&*self.cloud, &self.fov, &mut self.ws);
        let prev_ns = self.last_ns;
        // Frames leaving the window first: recompute their attention and subtract it.
        if let Store::Window { values, width_ns, frames } = &mut self.store {
            while let Some(&(tk, pk)) = frames.front() {
                if tk.saturating_add(*width_ns) > t {
                    break;
                }
                frames.pop_front();
                let view = ws.prepare(cloud, fov, &pk, parallel);
                let ws = &*ws;
                map_leaf_chunks(values, parallel, |leaf, chunk| {
                    with_leaf_values(cloud, fov, &view, ws, leaf, chunk, |cell, v| *cell = (*cell - v).max(0.0))
                });
            }
            if frames.is_empty() {
                // Every contribution has left: make the zero exact (no rounding residue).
                values.fill(0.0);
            }
        }
        let stats = match &pose.world_from_head {
            None => {
                if let Store::Immediate(_) = self.store {
                    ws.clear();
                }
                LeafStats::default()
            }
            Some(world_from_head) => {
                let view = ws.prepare(cloud, fov, world_from_head, parallel);
                let ws = &*ws;
                match &mut self.store {
                    Store::Immediate(values) => map_leaf_chunks(values, parallel, |leaf, chunk| {
                        if ws.visibility(leaf) == Visibility::Outside {
                            return LeafStats::default();
                        }
                        score_leaf(cloud, fov, &view, ws, leaf, chunk)
                    }),
                    Store::Cumulative(values) => map_leaf_chunks(values, parallel, |leaf, chunk| {
                        with_leaf_values(cloud, fov, &view, ws, leaf, chunk, |cell, v| *cell += v)
                    }),
                    Store::Decay { cells, half_life_ns } => {
                        let h = *half_life_ns;
                        let factor = |last: u64| (-((t - last) as f64) / h).exp2() as Real;
                        // Most points in view were also in view at the previous frame.
                        let (prev, prev_factor) = prev_ns.map_or((u64::MAX, 1.0), |p| (p, factor(p)));
                        map_leaf_chunks(cells, parallel, |leaf, chunk| {
                            with_leaf_values(cloud, fov, &view, ws, leaf, chunk, |cell, v| {
                                if v > 0.0 {
                                    let f = if cell.last_ns == prev { prev_factor } else { factor(cell.last_ns) };
                                    cell.value = cell.value * f + v;
                                    cell.last_ns = t;
                                }
                            })
                        })
                    }
                    Store::Window { values, frames, .. } => {
                        frames.push_back((t, *world_from_head));
                        map_leaf_chunks(values, parallel, |leaf, chunk| {
                            with_leaf_values(cloud, fov, &view, ws, leaf, chunk, |cell, v| *cell += v)
                        })
                    }
                }
            }
        };
        let status = self.count_frame(pose, &stats);
        Ok(FrameStats {
            timestamp_ns: t,
            status,
            points_in_view: stats.in_view,
            attention_mass: stats.mass,
            // (a frame without a pose scores no leaf; the workspace may still hold the last cull)
            leaves_visited: if pose.has_pose() { self.ws.visible_leaves().len() as u32 } else { 0 },
            compute_time: start.elapsed(),
        })
    }

    /// Adds several frames, in order: the same map, to the bit, as [`update`](Self::update) on
    /// each frame in turn.
    ///
    /// In cumulative mode the frames are taken [`BATCH_FRAMES`] at a time: each frame's cull on
    /// its own thread, then one pass over the leaves, in parallel, that adds every frame's
    /// attention to each point in frame order: two fork-joins per batch instead of one per
    /// frame, each task a batch's worth of work. Other modes update frame by frame.
    ///
    /// # Errors
    /// [`Error::TimeWentBackwards`] when a frame is older than the one before it; the map is then
    /// unchanged.
    ///
    /// # Performance
    /// The first call allocates a workspace per frame of a batch (a byte per leaf, and the
    /// depth buffer with occlusion); later calls allocate nothing.
    pub fn update_many(&mut self, poses: &[HeadPose]) -> Result<()> {
        self.update_many_with(poses, |_| {})
    }

    /// [`update_many`](Self::update_many), calling `each` with every frame's statistics in frame
    /// order, as [`update`](Self::update) returns them; a batched frame's `compute_time` is its
    /// share of its batch's.
    ///
    /// # Errors
    /// As [`update_many`](Self::update_many); `each` is then not called.
    pub fn update_many_with(&mut self, poses: &[HeadPose], mut each: impl FnMut(&FrameStats)) -> Result<()> {
        let mut prev = self.last_ns;
        for p in poses {
            if let Some(prev) = prev
                && p.timestamp_ns < prev
            {
                return Err(Error::TimeWentBackwards { timestamp_ns: p.timestamp_ns, previous_ns: prev });
            }
            prev = Some(p.timestamp_ns);
        }
        if !matches!(self.store, Store::Cumulative(_)) {
            for p in poses {
                each(&self.update(p)?);
            }
            return Ok(());
        }
        while self.batch.len() < BATCH_FRAMES.min(poses.len()) {
            self.batch.push(FrameWorkspace::new(&self.cloud, self.params.occlusion.as_ref())?);
        }
        let parallel = self.params.parallel;
        for frames in poses.chunks(BATCH_FRAMES) {
            let start = Instant::now();
            let (cloud, fov) = (&*self.cloud, &self.fov);
            let workspaces = &mut self.batch[..frames.len()];
            let mut views = [None; BATCH_FRAMES];
            let cull = |(ws, pose): (&mut FrameWorkspace, &HeadPose)| match &pose.world_from_head {
                Some(w) => Some(ws.prepare(cloud, fov, w, false)),
                None => {
                    ws.clear();
                    None
                }
            };
            #[cfg(feature = "rayon")]
            if parallel {
                use rayon::prelude::*;
                let views = &mut views[..frames.len()];
                views.par_iter_mut().zip(workspaces.par_iter_mut().zip(frames)).for_each(|(v, item)| *v = cull(item));
            }
            if !parallel || cfg!(not(feature = "rayon")) {
                for (k, item) in workspaces.iter_mut().zip(frames).enumerate() {
                    views[k] = cull(item);
                }
            }
            let workspaces = &*workspaces;
            let Store::Cumulative(values) = &mut self.store else { unreachable!("checked above") };
            let stats = batch_leaf_chunks(values, parallel, |leaf, chunk, stats| {
                for (k, (view, ws)) in views.iter().zip(workspaces).enumerate() {
                    if let Some(view) = view {
                        stats[k] = stats[k] + with_leaf_values(cloud, fov, view, ws, leaf, chunk, |cell, v| *cell += v);
                    }
                }
            });
            let mut leaves = [0u32; BATCH_FRAMES];
            for (n, ws) in leaves.iter_mut().zip(workspaces) {
                *n = ws.visible_leaves().len() as u32;
            }
            let share = start.elapsed() / frames.len() as u32;
            for ((pose, s), &leaves_visited) in frames.iter().zip(&stats).zip(&leaves) {
                let status = self.count_frame(pose, s);
                each(&FrameStats {
                    timestamp_ns: pose.timestamp_ns,
                    status,
                    points_in_view: s.in_view,
                    attention_mass: s.mass,
                    leaves_visited,
                    compute_time: share,
                });
            }
        }
        Ok(())
    }

    /// The frame's status from what it added; counted in the totals, and the last frame's time.
    fn count_frame(&mut self, pose: &HeadPose, stats: &LeafStats) -> FrameStatus {
        let status = match (&pose.world_from_head, stats.in_view) {
            (None, _) => FrameStatus::NoPose,
            (Some(_), 0) => FrameStatus::EmptyView,
            _ if stats.mass <= 0.0 => FrameStatus::EmptyView,
            _ => FrameStatus::Ok,
        };
        self.totals.frames += 1;
        self.totals.no_pose += u64::from(status == FrameStatus::NoPose);
        self.totals.empty_view += u64::from(status == FrameStatus::EmptyView);
        self.last_ns = Some(pose.timestamp_ns);
        status
    }

    /// Writes `V` for every point in leaf order ([`PointCloud::points`]) into `out`.
    ///
    /// In decay mode the values are decayed to the time of the last frame.
    ///
    /// # Errors
    /// [`Error::BufferLength`] unless `out.len() == cloud.len()`.
    pub fn values_leaf_order_into(&self, out: &mut [Real]) -> Result<()> {
        check_len(self.cloud.len(), out.len())?;
        match &self.store {
            Store::Immediate(values) => {
                for (leaf, (o, v)) in out.chunks_mut(LEAF_SIZE).zip(values.chunks(LEAF_SIZE)).enumerate() {
                    if self.ws.visibility(leaf) == Visibility::Outside {
                        o.fill(0.0);
                    } else {
                        o.copy_from_slice(v);
                    }
                }
            }
            Store::Cumulative(values) | Store::Window { values, .. } => out.copy_from_slice(values),
            Store::Decay { cells, half_life_ns } => {
                let now = self.last_ns.unwrap_or(0);
                for (o, c) in out.iter_mut().zip(cells) {
                    *o = if c.value == 0.0 {
                        0.0
                    } else {
                        c.value * (-((now - c.last_ns) as f64) / half_life_ns).exp2() as Real
                    };
                }
            }
        }
        Ok(())
    }

    /// Writes `V` for every input point, in the order the points were given, into `out`
    /// (dropped non-finite points read 0).
    ///
    /// # Errors
    /// [`Error::BufferLength`] unless `out.len() == cloud.input_len()`.
    pub fn values_into(&self, out: &mut [Real]) -> Result<()> {
        check_len(self.cloud.input_len(), out.len())?;
        match &self.store {
            Store::Cumulative(values) | Store::Window { values, .. } => {
                self.cloud.scatter_to_input_order(values, 0.0, out)
            }
            _ => {
                let mut leaf = vec![0.0; self.cloud.len()];
                self.values_leaf_order_into(&mut leaf)?;
                self.cloud.scatter_to_input_order(&leaf, 0.0, out)
            }
        }
    }

    /// `V` for every input point, in input order (allocates; see [`values_into`](Self::values_into)).
    pub fn values(&self) -> Vec<Real> {
        let mut out = vec![0.0; self.cloud.input_len()];
        // Lengths match by construction.
        self.values_into(&mut out).ok();
        out
    }

    /// `V` in leaf order (allocates; see [`values_leaf_order_into`](Self::values_leaf_order_into)).
    pub fn values_leaf_order(&self) -> Vec<Real> {
        let mut out = vec![0.0; self.cloud.len()];
        self.values_leaf_order_into(&mut out).ok();
        out
    }

    /// Sets every value back to 0 and forgets the frames seen.
    pub fn reset(&mut self) {
        match &mut self.store {
            Store::Immediate(v) | Store::Cumulative(v) => v.fill(0.0),
            Store::Decay { cells, .. } => cells.fill(DecayCell::default()),
            Store::Window { values, frames, .. } => {
                values.fill(0.0);
                frames.clear();
            }
        }
        self.ws.clear();
        self.last_ns = None;
        self.totals = MapTotals::default();
    }
}

/// Scores a leaf into a stack buffer and applies `op(cell, v)` to each of its points.
#[inline]
/// [`map_leaf_chunks`] with one [`LeafStats`] per frame of a batch: `f(leaf, chunk, stats)`.
fn batch_leaf_chunks<F>(cells: &mut [Real], parallel: bool, f: F) -> [LeafStats; BATCH_FRAMES]
where
    F: Fn(usize, &mut [Real], &mut [LeafStats; BATCH_FRAMES]) + Sync + Send,
{
    let add = |mut a: [LeafStats; BATCH_FRAMES], b: [LeafStats; BATCH_FRAMES]| {
        for (x, y) in a.iter_mut().zip(b) {
            *x = *x + y;
        }
        a
    };
    #[cfg(feature = "rayon")]
    if parallel {
        use rayon::prelude::*;
        return cells
            .par_chunks_mut(LEAF_SIZE)
            .enumerate()
            .fold(
                || [LeafStats::default(); BATCH_FRAMES],
                |mut s, (k, c)| {
                    f(k, c, &mut s);
                    s
                },
            )
            .reduce(|| [LeafStats::default(); BATCH_FRAMES], add);
    }
    let _ = (parallel, add);
    let mut s = [LeafStats::default(); BATCH_FRAMES];
    for (k, c) in cells.chunks_mut(LEAF_SIZE).enumerate() {
        f(k, c, &mut s);
    }
    s
}

fn with_leaf_values<C>(
    cloud: &PointCloud,
    fov: &FieldOfView,
    view: &crate::fov::ViewFrame,
    ws: &FrameWorkspace,
    leaf: usize,
    chunk: &mut [C],
    op: impl Fn(&mut C, Real),
) -> LeafStats {
    if ws.visibility(leaf) == Visibility::Outside {
        return LeafStats::default();
    }
    let mut buf = [0.0 as Real; LEAF_SIZE];
    let buf = &mut buf[..chunk.len()];
    let stats = score_leaf(cloud, fov, view, ws, leaf, buf);
    for (cell, &v) in chunk.iter_mut().zip(buf.iter()) {
        op(cell, v);
    }
    stats
}
