//! Head poses and the conventions they arrive in.
//!
//! attn's head frame H (DESIGN §2): origin between the eyes, +z the line of sight, +x the
//! person's right, +y down. A pose is the isometry `T_world_head`; a world point `p` is seen at
//! `q = T⁻¹ p`. Sources use other axes; [`HeadAxes`] converts them by one fixed rotation.

use std::fmt;
use std::str::FromStr;

use nalgebra::{Matrix3, Rotation3, Translation3};

use crate::error::{Error, Result};
use crate::math::{Iso3, Real, UnitQuat, Vec3};

/// How far a quaternion's norm may be from 1 before it is rejected rather than normalised.
pub const QUATERNION_NORM_TOLERANCE: f64 = 1.0e-3;

/// The axis convention of a pose source, converted to attn's head frame H.
///
/// With `R` the source pose's rotation (its columns are the source frame's axes in world
/// coordinates), the head rotation is `R_H = R · C` with the fixed `C` of each convention:
///
/// | convention | source | line of sight z_H | down y_H | right x_H |
/// |---|---|---|---|---|
/// | [`Rep103`](HeadAxes::Rep103) | ROS REP 103, Foxglove: x forward, y left, z up | `R·x̂` | `−R·ẑ` | `−R·ŷ` |
/// | [`Optical`](HeadAxes::Optical) | camera-style: z forward, x right, y down | `R·ẑ` | `R·ŷ` | `R·x̂` |
/// | [`OpenFace`](HeadAxes::OpenFace) | OpenFace head pose (R = I faces the camera) | `−R·ẑ` | `R·ŷ` | `−R·x̂` |
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum HeadAxes {
    /// ROS body frame (REP 103): +x forward, +y left, +z up. Also Foxglove poses.
    Rep103,
    /// Optical / camera frame: +z forward, +x right, +y down (attn's own head frame).
    Optical,
    /// OpenFace: the pose's −z is the line of sight, +y down (R = I faces the camera).
    #[serde(rename = "openface")]
    OpenFace,
}

impl HeadAxes {
    /// Every convention, in the order `--help` lists them.
    pub const ALL: [HeadAxes; 3] = [HeadAxes::Rep103, HeadAxes::Optical, HeadAxes::OpenFace];

    /// The name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            HeadAxes::Rep103 => "rep103",
            HeadAxes::Optical => "optical",
            HeadAxes::OpenFace => "openface",
        }
    }

    /// The fixed rotation `C` with `R_H = R · C`; its columns are H's axes in the source frame.
    pub fn source_from_head(self) -> UnitQuat {
        #[rustfmt::skip]
        let m = match self {
            // columns: x_H = −ŷ, y_H = −ẑ, z_H = x̂
            HeadAxes::Rep103 => Matrix3::new(
                0.0, 0.0, 1.0,
                -1.0, 0.0, 0.0,
                0.0, -1.0, 0.0,
            ),
            HeadAxes::Optical => Matrix3::identity(),
            // columns: x_H = −x̂, y_H = ŷ, z_H = −ẑ
            HeadAxes::OpenFace => Matrix3::new(
                -1.0, 0.0, 0.0,
                0.0, 1.0, 0.0,
                0.0, 0.0, -1.0,
            ),
        };
        UnitQuat::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
    }

    /// Converts a source rotation `R` (world from source frame) to `R_H` (world from head).
    pub fn to_head(self, world_from_source: &UnitQuat) -> UnitQuat {
        world_from_source * self.source_from_head()
    }
}

impl fmt::Display for HeadAxes {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(self.name())
    }
}

/// Error of [`HeadAxes::from_str`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown head axes `{0}`: expected rep103, optical or openface")]
pub struct UnknownHeadAxes(pub String);

impl FromStr for HeadAxes {
    type Err = UnknownHeadAxes;
    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        HeadAxes::ALL
            .into_iter()
            .find(|a| a.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| UnknownHeadAxes(s.to_owned()))
    }
}

/// One frame of the head tracker: a time and, unless tracking failed, `T_world_head`.
///
/// A frame without a pose (the tracker lost the face, the value was NaN) is kept: maps skip it
/// and trackers report it as `none` with the reason [`FrameStatus::NoPose`](crate::FrameStatus).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadPose {
    /// Time of the frame, nanoseconds since the source's epoch.
    pub timestamp_ns: u64,
    /// `T_world_head` in attn's head frame H, or `None` when the head tracker failed.
    pub world_from_head: Option<Iso3>,
}

impl HeadPose {
    /// A frame with a pose already in attn's head frame H.
    pub fn new(timestamp_ns: u64, world_from_head: Iso3) -> Self {
        HeadPose { timestamp_ns, world_from_head: Some(world_from_head) }
    }

    /// A frame where the head tracker failed.
    pub fn no_pose(timestamp_ns: u64) -> Self {
        HeadPose { timestamp_ns, world_from_head: None }
    }

    /// A frame from a source's position and orientation quaternion `[x, y, z, w]` in the
    /// source's `axes` convention.
    ///
    /// Non-finite values give a "no pose" frame (this is how trackers report failure). A
    /// quaternion whose norm is within [`QUATERNION_NORM_TOLERANCE`] of 1 is normalised.
    ///
    /// # Errors
    /// [`Error::NonUnitQuaternion`] when the norm is further from 1 (for example all zeros).
    ///
    /// # Example
    /// ```
    /// use attn_core::{HeadAxes, HeadPose};
    /// // A ROS pose facing along world +y: its +x axis (forward) is rotated 90° about z.
    /// let h = std::f64::consts::FRAC_1_SQRT_2;
    /// let pose = HeadPose::from_position_xyzw(0, [0.0, 0.0, 1.2], [0.0, 0.0, h, h], HeadAxes::Rep103)?;
    /// let sight = pose.line_of_sight().unwrap();
    /// assert!((sight.y - 1.0).abs() < 1e-6);
    /// # Ok::<(), attn_core::Error>(())
    /// ```
    pub fn from_position_xyzw(timestamp_ns: u64, position: [f64; 3], xyzw: [f64; 4], axes: HeadAxes) -> Result<Self> {
        if position.iter().chain(xyzw.iter()).any(|v| !v.is_finite()) {
            return Ok(HeadPose::no_pose(timestamp_ns));
        }
        let norm = xyzw.iter().map(|v| v * v).sum::<f64>().sqrt();
        if (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
            return Err(Error::NonUnitQuaternion { norm });
        }
        let [x, y, z, w] = xyzw.map(|v| (v / norm) as Real);
        let q = UnitQuat::new_normalize(nalgebra::Quaternion::new(w, x, y, z));
        let t = Translation3::new(position[0] as Real, position[1] as Real, position[2] as Real);
        Ok(HeadPose::new(timestamp_ns, Iso3::from_parts(t, axes.to_head(&q))))
    }

    /// Whether the frame has a pose.
    pub fn has_pose(&self) -> bool {
        self.world_from_head.is_some()
    }

    /// The eye position in world coordinates.
    pub fn eye(&self) -> Option<Vec3> {
        self.world_from_head.map(|p| p.translation.vector)
    }

    /// The line of sight (+z of H) in world coordinates.
    pub fn line_of_sight(&self) -> Option<Vec3> {
        self.world_from_head.map(|p| p.rotation * Vec3::z())
    }

    /// The person's right (+x of H) in world coordinates.
    pub fn right(&self) -> Option<Vec3> {
        self.world_from_head.map(|p| p.rotation * Vec3::x())
    }
}

/// A pose at `eye` whose line of sight points at `target`, with the person's "up" as close to
/// `up` as possible (a helper for tests, simulators and demos).
///
/// Returns `None` when `target == eye` or the sight line is parallel to `up`.
pub fn look_at(eye: Vec3, target: Vec3, up: Vec3) -> Option<Iso3> {
    let z = (target - eye).try_normalize(1.0e-9)?;
    // y_H points down: the component of −up orthogonal to z.
    let down = -up;
    let y = (down - z * z.dot(&down)).try_normalize(1.0e-9)?;
    let x = y.cross(&z);
    let m = Matrix3::from_columns(&[x, y, z]);
    let r = UnitQuat::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m));
    Some(Iso3::from_parts(Translation3::from(eye), r))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3, b: Vec3) -> bool {
        (a - b).norm() < 1e-6
    }

    #[test]
    fn identity_source_pose_maps_each_conventions_forward_to_head_z() {
        let q = UnitQuat::identity();
        // rep103: forward = +x, left = +y, up = +z  ⇒ sight +x, right −y, down −z
        let r = HeadAxes::Rep103.to_head(&q);
        assert!(close(r * Vec3::z(), Vec3::x()));
        assert!(close(r * Vec3::x(), -Vec3::y()));
        assert!(close(r * Vec3::y(), -Vec3::z()));
        // optical: the same frame
        let r = HeadAxes::Optical.to_head(&q);
        assert!(close(r * Vec3::z(), Vec3::z()));
        assert!(close(r * Vec3::x(), Vec3::x()));
        // openface: R = I faces the camera, i.e. looks along camera −z; the person's right is
        // the camera's −x (a mirror view), down is camera +y.
        let r = HeadAxes::OpenFace.to_head(&q);
        assert!(close(r * Vec3::z(), -Vec3::z()));
        assert!(close(r * Vec3::x(), -Vec3::x()));
        assert!(close(r * Vec3::y(), Vec3::y()));
    }

    #[test]
    fn conversions_are_proper_rotations() {
        for axes in HeadAxes::ALL {
            let c = axes.source_from_head().to_rotation_matrix();
            assert!((c.matrix().determinant() - 1.0).abs() < 1e-6, "{axes}");
        }
    }

    #[test]
    fn rotated_rep103_pose_looks_where_its_x_axis_points() {
        // yaw 90° about world z: the body's +x points along world +y
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let p = HeadPose::from_position_xyzw(5, [1.0, 2.0, 3.0], [0.0, 0.0, h, h], HeadAxes::Rep103).unwrap();
        assert!(close(p.line_of_sight().unwrap(), Vec3::y()));
        // its left (+y body) is world −x, so its right is world +x
        assert!(close(p.right().unwrap(), Vec3::x()));
        assert!(close(p.eye().unwrap(), Vec3::new(1.0, 2.0, 3.0)));
    }

    #[test]
    fn nan_is_no_pose_and_zero_quaternion_is_an_error() {
        let p = HeadPose::from_position_xyzw(1, [f64::NAN, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], HeadAxes::Optical).unwrap();
        assert!(!p.has_pose());
        let e = HeadPose::from_position_xyzw(1, [0.0; 3], [0.0; 4], HeadAxes::Optical).unwrap_err();
        assert!(matches!(e, Error::NonUnitQuaternion { .. }));
        let e = HeadPose::from_position_xyzw(1, [0.0; 3], [0.0, 0.0, 0.0, 2.0], HeadAxes::Optical);
        assert!(e.is_err());
        // slightly off unit norm is normalised
        let p = HeadPose::from_position_xyzw(1, [0.0; 3], [0.0, 0.0, 0.0, 1.0004], HeadAxes::Optical).unwrap();
        assert!(p.has_pose());
    }

    #[test]
    fn parse_head_axes() {
        assert_eq!("REP103".parse::<HeadAxes>().unwrap(), HeadAxes::Rep103);
        assert_eq!("openface".parse::<HeadAxes>().unwrap(), HeadAxes::OpenFace);
        assert!("ned".parse::<HeadAxes>().is_err());
    }

    #[test]
    fn look_at_points_z_at_target_and_y_down() {
        let eye = Vec3::new(0.0, 0.0, 1.0);
        let p = look_at(eye, Vec3::new(2.0, 0.0, 1.0), Vec3::z()).unwrap();
        assert!(close(p.rotation * Vec3::z(), Vec3::x()));
        assert!(close(p.rotation * Vec3::y(), -Vec3::z()));
        // right of someone looking along +x with z up is −y
        assert!(close(p.rotation * Vec3::x(), -Vec3::y()));
    }
}
