//! One frame's view: the world-to-head transform and the culling planes in world coordinates.

use parry3d::math::Mat3 as GMat3;

use crate::fov::FieldOfView;
use crate::fov::pointwise::HeadTransform;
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
    pub(crate) transform: HeadTransform,
    planes: Planes,
    planes_are_exact: bool,
}

/// The six bounding planes in world coordinates, as columns of eight lanes (two padding planes
/// that every box passes), so that a box test is a few vector operations.
#[derive(Debug, Clone, Copy)]
struct Planes {
    n: [[Real; 8]; 3],
    abs_n: [[Real; 8]; 3],
    d: [Real; 8],
}

impl ViewFrame {
    /// Places the field of view at the head pose `T_world_head`.
    pub fn new(fov: &FieldOfView, world_from_head: &Iso3) -> Self {
        let r = rotation_to_glam(&world_from_head.rotation);
        let t = to_glam(&world_from_head.translation.vector);
        let head_from_world: GMat3 = r.transpose();
        let translation = -(head_from_world * t);
        let row = |i: usize| [head_from_world.x_axis[i], head_from_world.y_axis[i], head_from_world.z_axis[i]];
        let [r0, r1, r2] = [row(0), row(1), row(2)];
        let transform = HeadTransform {
            r: [r0[0], r0[1], r0[2], r1[0], r1[1], r1[2], r2[0], r2[1], r2[2]],
            t: translation.to_array(),
        };
        let mut planes = Planes { n: [[0.0; 8]; 3], abs_n: [[0.0; 8]; 3], d: [1.0; 8] };
        for (j, (n, d)) in fov.head_planes().into_iter().enumerate() {
            let nw = r * n;
            for axis in 0..3 {
                planes.n[axis][j] = nw[axis];
                planes.abs_n[axis][j] = nw[axis].abs();
            }
            planes.d[j] = d - nw.dot(t);
        }
        ViewFrame { transform, planes, planes_are_exact: fov.planes_are_exact() }
    }

    /// A world point in the head frame: `q = T⁻¹ p`.
    #[inline]
    pub fn to_head(&self, p: GVec3) -> GVec3 {
        let (x, y, z) = self.transform.apply(p.x, p.y, p.z);
        GVec3::new(x, y, z)
    }

    /// Whether the box `[mins, maxs]` (world coordinates) is outside, straddling or inside.
    #[inline]
    pub fn classify(&self, fov: &FieldOfView, mins: GVec3, maxs: GVec3) -> Visibility {
        let (c, e) = ((mins + maxs) * 0.5, (maxs - mins) * 0.5);
        let p = &self.planes;
        let (mut outside, mut inside) = (false, true);
        for j in 0..8 {
            // signed distance of the centre, and the box's half-extent along the normal
            let dist = p.n[0][j] * c.x + p.n[1][j] * c.y + p.n[2][j] * c.z + p.d[j];
            let radius = p.abs_n[0][j] * e.x + p.abs_n[1][j] * e.y + p.abs_n[2][j] * e.z;
            outside |= dist + radius < -CULL_MARGIN;
            inside &= dist - radius >= CULL_MARGIN;
        }
        if outside {
            return Visibility::Outside;
        }
        if !inside {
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
