//! One frame's view: the world-to-head transform and the culling planes in world coordinates.

use parry3d::math::Mat3 as GMat3;

use crate::fov::FieldOfView;
use crate::math::{GVec3, Iso3, Real, rotation_to_glam, to_glam};

/// Margin (metres) by which the culling tests are made conservative, so that rounding never
/// culls a point the exact test would keep, nor skips the exact test for a point on the boundary.
const CULL_MARGIN: Real = 1.0e-5;

/// How a bounding box lies with respect to the envelope.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum Visibility {
    /// Entirely outside: its points get no attention.
    #[default]
    Outside = 0,
    /// Straddles the boundary: each point is tested.
    Partial = 1,
    /// Entirely inside: the per-point test is skipped.
    Inside = 2,
}

/// The per-frame geometry of a field of view placed at a head pose.
#[derive(Debug, Clone, Copy)]
pub struct ViewFrame {
    head_from_world: GMat3,
    translation: GVec3,
    planes: [(GVec3, Real); 6],
    planes_are_exact: bool,
}

impl ViewFrame {
    /// Places the field of view at the head pose `T_world_head`.
    pub fn new(fov: &FieldOfView, world_from_head: &Iso3) -> Self {
        let r = rotation_to_glam(&world_from_head.rotation);
        let t = to_glam(&world_from_head.translation.vector);
        let head_from_world = r.transpose();
        let planes = fov.head_planes().map(|(n, d)| {
            let nw = r * n;
            (nw, d - nw.dot(t))
        });
        ViewFrame {
            head_from_world,
            translation: -(head_from_world * t),
            planes,
            planes_are_exact: fov.planes_are_exact(),
        }
    }

    /// A world point in the head frame: `q = T⁻¹ p`.
    #[inline]
    pub fn to_head(&self, p: GVec3) -> GVec3 {
        self.head_from_world * p + self.translation
    }

    /// Whether the box `[mins, maxs]` (world coordinates) is outside, straddling or inside.
    #[inline]
    pub fn classify(&self, fov: &FieldOfView, mins: GVec3, maxs: GVec3) -> Visibility {
        let mut all_planes_inside = true;
        for (n, d) in &self.planes {
            let positive = n.cmpge(GVec3::ZERO);
            // p-vertex: the corner furthest along n; n-vertex: the nearest.
            let p = GVec3::select(positive, maxs, mins);
            if n.dot(p) + d < -CULL_MARGIN {
                return Visibility::Outside;
            }
            let q = GVec3::select(positive, mins, maxs);
            all_planes_inside &= n.dot(q) + d >= CULL_MARGIN;
        }
        if !all_planes_inside {
            return Visibility::Partial;
        }
        if self.planes_are_exact {
            return Visibility::Inside;
        }
        // The envelope is convex, so the box is inside iff its 8 corners are.
        let corners_inside = (0..8u8).all(|c| {
            let corner = GVec3::new(
                if c & 1 == 0 { mins.x } else { maxs.x },
                if c & 2 == 0 { mins.y } else { maxs.y },
                if c & 4 == 0 { mins.z } else { maxs.z },
            );
            fov.contains_with_margin(self.to_head(corner), CULL_MARGIN)
        });
        if corners_inside { Visibility::Inside } else { Visibility::Partial }
    }
}
