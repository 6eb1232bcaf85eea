//! The targets file: named objects of the scene.
//!
//! ```json
//! {"frame_id": "world",
//!  "targets": [
//!    {"name": "screen", "box": {"center": [0.6, 0.4, 1.0], "size": [0.5, 0.05, 0.3], "yaw_deg": 25}},
//!    {"name": "sheet", "box": {"center": [0, 0.45, 0.75], "size": [0.3, 0.2, 0.02], "rotation_xyzw": [0, 0, 0, 1]},
//!     "action": "reading"},
//!    {"name": "ball", "sphere": {"center": [1, 0, 0.5], "radius": 0.12}}]}
//! ```
//! Centres and sizes in metres (world frame); a box is turned by `yaw_deg` about +z, or by the
//! quaternion `rotation_xyzw`; neither means axis-aligned.

use std::path::Path;

use attn_core::{NamedTarget, TargetShape};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Place, Result};

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct BoxSpec {
    center: [f64; 3],
    size: [f64; 3],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    yaw_deg: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    rotation_xyzw: Option<[f64; 4]>,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SphereSpec {
    center: [f64; 3],
    radius: f64,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TargetSpec {
    name: String,
    #[serde(rename = "box", default, skip_serializing_if = "Option::is_none")]
    box_: Option<BoxSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    sphere: Option<SphereSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    action: Option<String>,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TargetsFile {
    #[serde(default = "world")]
    frame_id: String,
    targets: Vec<TargetSpec>,
}

fn world() -> String {
    "world".to_owned()
}

/// The targets of a scene, with the frame they are given in.
#[derive(Debug, Clone, PartialEq)]
pub struct Targets {
    /// The frame of the coordinates (informative).
    pub frame_id: String,
    /// The targets.
    pub targets: Vec<NamedTarget>,
}

/// Reads a targets file.
///
/// # Errors
/// [`Error::Parse`] with the JSON line for malformed JSON, a target with both or neither of
/// `box` and `sphere`, both `yaw_deg` and `rotation_xyzw`; [`Error::Core`] for invalid sizes or
/// duplicate names.
pub fn read_targets(path: &Path) -> Result<Targets> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::read(path, e))?;
    let file: TargetsFile = serde_json::from_str(&text)
        .map_err(|e| Error::parse(path, Place::Line(e.line() as u64), crate::error::serde_message(&e)))?;
    let mut targets = Vec::with_capacity(file.targets.len());
    for (i, t) in file.targets.into_iter().enumerate() {
        let bad = |m: &str| Error::parse(path, Place::Record(i as u64 + 1), format!("target `{}`: {m}", t.name));
        let shape = match (&t.box_, &t.sphere) {
            (Some(b), None) => match (b.yaw_deg, b.rotation_xyzw) {
                (Some(_), Some(_)) => return Err(bad("give `yaw_deg` or `rotation_xyzw`, not both")),
                (Some(yaw), None) => TargetShape::box_with_yaw(b.center, b.size, yaw),
                (None, Some(q)) => TargetShape::Box { center: b.center, size: b.size, rotation_xyzw: q },
                (None, None) => TargetShape::box_with_yaw(b.center, b.size, 0.0),
            },
            (None, Some(s)) => TargetShape::Sphere { center: s.center, radius: s.radius },
            _ => return Err(bad("needs exactly one of `box` and `sphere`")),
        };
        if t.name.trim().is_empty() || t.name == "none" {
            return Err(bad("a target needs a name, and `none` is the name of looking at no target"));
        }
        if let Some(j) = targets.iter().position(|o: &NamedTarget| o.name == t.name) {
            return Err(bad(&format!("target {} has the same name (names must be unique)", j + 1)));
        }
        targets.push(NamedTarget { name: t.name, shape, action: t.action });
    }
    if targets.len() > attn_core::tracker::MAX_TRACKED_TARGETS {
        return Err(Error::parse(
            path,
            Place::Record(attn_core::tracker::MAX_TRACKED_TARGETS as u64 + 1),
            format!(
                "{} targets: attn tracks at most {} named targets",
                targets.len(),
                attn_core::tracker::MAX_TRACKED_TARGETS
            ),
        ));
    }
    attn_core::targets::validate_targets(&targets)
        .map_err(|source| Error::Core { path: path.to_path_buf(), source })?;
    Ok(Targets { frame_id: file.frame_id, targets })
}

/// Writes a targets file (boxes with `rotation_xyzw`).
///
/// # Errors
/// [`Error::Write`].
pub fn write_targets(path: &Path, targets: &Targets) -> Result<()> {
    let specs = targets
        .targets
        .iter()
        .map(|t| {
            let (box_, sphere) = match &t.shape {
                TargetShape::Box { center, size, rotation_xyzw } => (
                    Some(BoxSpec { center: *center, size: *size, yaw_deg: None, rotation_xyzw: Some(*rotation_xyzw) }),
                    None,
                ),
                TargetShape::Sphere { center, radius } => (None, Some(SphereSpec { center: *center, radius: *radius })),
            };
            TargetSpec { name: t.name.clone(), box_, sphere, action: t.action.clone() }
        })
        .collect();
    let file = TargetsFile { frame_id: targets.frame_id.clone(), targets: specs };
    let text = serde_json::to_string_pretty(&file).map_err(|e| Error::write(path, std::io::Error::other(e)))?;
    std::fs::write(path, text + "\n").map_err(|e| Error::write(path, e))
}

/// The camera pose file that [`parse_camera_pose`] reads.
#[derive(Deserialize, serde::Serialize)]
struct CameraFile {
    position: [f64; 3],
    orientation_xyzw: [f64; 4],
}

/// Writes `T_world_camera` (camera in optical axes) as the JSON file [`parse_camera_pose`]
/// reads: `{"position": [x,y,z], "orientation_xyzw": [qx,qy,qz,qw]}`.
///
/// # Errors
/// [`Error::Write`].
pub fn write_camera_pose(path: &Path, camera: &nalgebra::Isometry3<f64>) -> Result<()> {
    let (t, q) = (camera.translation.vector, camera.rotation);
    crate::write::write_json(path, &CameraFile { position: [t.x, t.y, t.z], orientation_xyzw: [q.i, q.j, q.k, q.w] })
}

/// Parses a camera pose `x,y,z,qx,qy,qz,qw` (metres; `T_world_camera`, camera in optical axes)
/// or reads it from a JSON file `{"position": [x,y,z], "orientation_xyzw": [qx,qy,qz,qw]}`.
///
/// # Errors
/// [`Error::Parse`] when the text is neither seven numbers nor such a file, or the quaternion is
/// not unit.
pub fn parse_camera_pose(text: &str) -> Result<nalgebra::Isometry3<f64>> {
    let values: std::result::Result<Vec<f64>, _> = text.split(',').map(|s| s.trim().parse::<f64>()).collect();
    let (p, q) = match values {
        Ok(v) if v.len() == 7 => ([v[0], v[1], v[2]], [v[3], v[4], v[5], v[6]]),
        // numbers, but not seven of them: not a file name either
        Ok(v) if !Path::new(text).exists() => {
            return Err(Error::parse(
                Path::new("--camera-pose"),
                Place::Record(0),
                format!("`{text}`: expected 7 numbers x,y,z,qx,qy,qz,qw (or a JSON file), got {}", v.len()),
            ));
        }
        _ => {
            let path = Path::new(text);
            let body = std::fs::read_to_string(path).map_err(|e| Error::read(path, e))?;
            let f: CameraFile = serde_json::from_str(&body)
                .map_err(|e| Error::parse(path, Place::Line(e.line() as u64), e.to_string()))?;
            (f.position, f.orientation_xyzw)
        }
    };
    let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    if (norm - 1.0).abs() > 1e-3 || p.iter().any(|v| !v.is_finite()) {
        return Err(Error::parse(
            Path::new("--camera-pose"),
            Place::Record(0),
            format!("`{text}`: the quaternion must be unit (norm {norm})"),
        ));
    }
    let rotation = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[3], q[0], q[1], q[2]));
    Ok(nalgebra::Isometry3::from_parts(nalgebra::Translation3::new(p[0], p[1], p[2]), rotation))
}
