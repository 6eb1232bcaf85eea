//! Optional occlusion: a depth buffer over the envelope's image plane (not in the papers).

use std::sync::atomic::{AtomicU32, Ordering};

use crate::error::{Error, Result, check_positive};
use crate::fov::FieldOfView;
use crate::math::{GVec3, Real};

/// Parameters of the occlusion test.
///
/// Each frame, the in-view points are splatted into a `resolution × resolution` depth buffer
/// over the envelope's image plane (`x/z, y/z` for pyramid and cone, `x, y` for the cylinder),
/// keeping the nearest depth per cell. A point is visible when its depth is within
/// `abs_tolerance + rel_tolerance · z` of the nearest depth within `fill_radius` cells of its
/// own; points further behind are hidden by a nearer surface and get no attention.
///
/// A cloud samples surfaces with gaps between its points; seen from close by, a surface covers
/// more cells than it has points, and hidden points would show through the empty cells. The
/// `fill_radius` min-filter closes such holes (a surface occludes what lies behind it and up to
/// `fill_radius` cells beyond its silhouette). Choose `resolution` so that a cell is about as
/// wide as the gaps between the scan's points at the usual viewing distance, or raise
/// `fill_radius`.
///
/// # Performance
/// One extra pass over the points in view (each is transformed twice), a min-filter over the
/// buffer, and `12 · resolution²` bytes; see `docs/performance.md`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OcclusionParams {
    /// Cells per side of the depth buffer.
    pub resolution: u32,
    /// Depth tolerance in metres.
    pub abs_tolerance: f64,
    /// Depth tolerance as a fraction of the depth.
    pub rel_tolerance: f64,
    /// Radius (in cells) of the min-filter that closes the gaps between a surface's points.
    pub fill_radius: u32,
}

impl Default for OcclusionParams {
    fn default() -> Self {
        OcclusionParams { resolution: 128, abs_tolerance: 0.05, rel_tolerance: 0.02, fill_radius: 1 }
    }
}

impl OcclusionParams {
    pub(crate) fn validate(&self) -> Result<()> {
        if !(2..=4096).contains(&self.resolution) {
            return Err(Error::InvalidParameter {
                name: "occlusion.resolution",
                value: f64::from(self.resolution),
                expected: "between 2 and 4096",
            });
        }
        check_positive("occlusion.abs_tolerance", self.abs_tolerance)?;
        if self.fill_radius > 16 {
            return Err(Error::InvalidParameter {
                name: "occlusion.fill_radius",
                value: f64::from(self.fill_radius),
                expected: "at most 16",
            });
        }
        if !(self.rel_tolerance.is_finite() && self.rel_tolerance >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "occlusion.rel_tolerance",
                value: self.rel_tolerance,
                expected: "finite and ≥ 0",
            });
        }
        Ok(())
    }
}

/// The per-frame nearest-depth buffer. Cells hold `f32` depth bits; depths are positive, so
/// their bit patterns order like the values and `fetch_min` keeps the nearest. After the
/// splatting, [`finish`](DepthBuffer::finish) min-filters them into `nearest`.
#[derive(Debug)]
pub(crate) struct DepthBuffer {
    resolution: usize,
    half: Real,
    abs_tolerance: Real,
    rel_tolerance: Real,
    fill_radius: usize,
    cells: Vec<AtomicU32>,
    rows: Vec<Real>,
    nearest: Vec<Real>,
}

impl DepthBuffer {
    pub(crate) fn new(params: &OcclusionParams) -> Self {
        let resolution = params.resolution as usize;
        DepthBuffer {
            resolution,
            half: resolution as Real / 2.0,
            abs_tolerance: params.abs_tolerance as Real,
            rel_tolerance: params.rel_tolerance as Real,
            fill_radius: params.fill_radius as usize,
            cells: (0..resolution * resolution).map(|_| AtomicU32::new(Real::INFINITY.to_bits())).collect(),
            rows: vec![Real::INFINITY; resolution * resolution],
            nearest: vec![Real::INFINITY; resolution * resolution],
        }
    }

    /// Min-filters the splatted depths over a `(2r + 1)²` neighbourhood (separably: rows, then
    /// columns) into the buffer the visibility test reads.
    pub(crate) fn finish(&mut self) {
        let (n, r) = (self.resolution, self.fill_radius);
        for j in 0..n {
            let row = &self.cells[j * n..(j + 1) * n];
            for i in 0..n {
                let (lo, hi) = (i.saturating_sub(r), (i + r).min(n - 1));
                let m = row[lo..=hi]
                    .iter()
                    .map(|c| Real::from_bits(c.load(Ordering::Relaxed)))
                    .fold(Real::INFINITY, Real::min);
                self.rows[j * n + i] = m;
            }
        }
        for j in 0..n {
            let (lo, hi) = (j.saturating_sub(r), (j + r).min(n - 1));
            for i in 0..n {
                self.nearest[j * n + i] = (lo..=hi).map(|jj| self.rows[jj * n + i]).fold(Real::INFINITY, Real::min);
            }
        }
    }

    pub(crate) fn clear(&mut self) {
        let inf = Real::INFINITY.to_bits();
        for c in &mut self.cells {
            *c.get_mut() = inf;
        }
    }

    /// The cell of a point inside the envelope.
    #[inline]
    fn cell(&self, fov: &FieldOfView, q: GVec3) -> usize {
        let (u, v) = fov.image_coords(q);
        let last = self.resolution - 1;
        let i = (((u + 1.0) * self.half) as usize).min(last);
        let j = (((v + 1.0) * self.half) as usize).min(last);
        j * self.resolution + i
    }

    /// Records a point inside the envelope.
    #[inline]
    pub(crate) fn splat(&self, fov: &FieldOfView, q: GVec3) {
        self.cells[self.cell(fov, q)].fetch_min(q.z.to_bits(), Ordering::Relaxed);
    }

    /// Whether a point inside the envelope is not hidden behind a nearer surface.
    #[inline]
    pub(crate) fn is_visible(&self, fov: &FieldOfView, q: GVec3) -> bool {
        let nearest = self.nearest[self.cell(fov, q)];
        q.z <= nearest + self.abs_tolerance + self.rel_tolerance * q.z
    }
}
