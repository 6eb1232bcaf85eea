//! Scalar and vector types, and the one boundary between nalgebra and glam.
//!
//! Poses and linear algebra use [nalgebra] (`Iso3`, `UnitQuat`); the point cloud and the
//! bounding-volume hierarchy use parry3d's glam types ([`GVec3`]), because parry3d ≥ 0.26 is
//! glam-based. Conversions happen here and nowhere else.

use parry3d::math::{Mat3 as GMat3, Vector as GVector};

/// The scalar of geometry: points, poses, attention values (as parry3d's default).
pub type Real = f32;
/// A point in world or head coordinates (nalgebra).
pub type Point3 = nalgebra::Point3<Real>;
/// A vector (nalgebra).
pub type Vec3 = nalgebra::Vector3<Real>;
/// A rigid transform (nalgebra); a head pose is `T_world_head`.
pub type Iso3 = nalgebra::Isometry3<Real>;
/// A unit quaternion (nalgebra).
pub type UnitQuat = nalgebra::UnitQuaternion<Real>;
/// parry3d's (glam) vector type, used for the point storage and the BVH.
pub type GVec3 = GVector;

/// Tolerance for geometric comparisons.
pub const EPSILON: Real = 1.0e-6;

/// Converts a nalgebra vector to a glam vector.
#[inline]
pub(crate) fn to_glam(v: &Vec3) -> GVec3 {
    GVec3::new(v.x, v.y, v.z)
}

/// Converts a nalgebra rotation to a glam 3×3 matrix (column-major, same meaning).
#[inline]
pub(crate) fn rotation_to_glam(q: &UnitQuat) -> GMat3 {
    let m = q.to_rotation_matrix();
    let m = m.matrix();
    GMat3::from_cols(
        GVec3::new(m[(0, 0)], m[(1, 0)], m[(2, 0)]),
        GVec3::new(m[(0, 1)], m[(1, 1)], m[(2, 1)]),
        GVec3::new(m[(0, 2)], m[(1, 2)], m[(2, 2)]),
    )
}

/// An angle difference brought into [−π, π): the short way round.
pub fn wrap_pi(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_conversion_keeps_meaning() {
        let q = UnitQuat::from_euler_angles(0.3, -0.7, 1.1);
        let v = Vec3::new(0.2, -1.5, 3.0);
        let expected = q * v;
        let got = rotation_to_glam(&q) * to_glam(&v);
        assert!((got.x - expected.x).abs() < 1e-6);
        assert!((got.y - expected.y).abs() < 1e-6);
        assert!((got.z - expected.z).abs() < 1e-6);
    }
}
