//! An OpenFace-style CSV (FeatureExtraction's 2.x layout, the columns attn reads), for the
//! simulator: `frame, face_id, timestamp, confidence, success, pose_T{x,y,z}` (mm, camera frame),
//! `pose_R{x,y,z}` (radians, R = Rx·Ry·Rz, OpenFace head axes).

use std::io::Write;
use std::path::Path;

use attn_core::{HeadAxes, HeadPose};
use nalgebra::{Isometry3, UnitQuaternion};

use crate::error::{Error, Result};

/// Writes the frames as OpenFace would see them from a camera at `world_from_camera`. Frames
/// without a pose get `success = 0`.
///
/// # Errors
/// [`Error::Write`].
pub fn write_openface_csv(path: &Path, poses: &[HeadPose], world_from_camera: &Isometry3<f64>) -> Result<()> {
    write_openface_faces(path, &[(0, poses.to_vec())], world_from_camera)
}

/// Writes several faces as one OpenFace CSV (one row per face and frame, `face_id` as given), in
/// time order; `timestamp` counts from the first frame of any face (OpenFace's video clock).
///
/// # Errors
/// [`Error::Write`].
pub fn write_openface_faces(
    path: &Path,
    faces: &[(u32, Vec<HeadPose>)],
    world_from_camera: &Isometry3<f64>,
) -> Result<()> {
    let mut out = std::io::BufWriter::new(std::fs::File::create(path).map_err(|e| Error::write(path, e))?);
    let mut text = String::from(
        "frame, face_id, timestamp, confidence, success, pose_Tx, pose_Ty, pose_Tz, pose_Rx, pose_Ry, pose_Rz\n",
    );
    let cam_from_world = world_from_camera.inverse();
    let to_source: UnitQuaternion<f64> = nalgebra::convert(HeadAxes::OpenFace.source_from_head().inverse());
    let mut rows: Vec<(u64, u32, &HeadPose)> =
        faces.iter().flat_map(|(id, poses)| poses.iter().map(move |p| (p.timestamp_ns, *id, p))).collect();
    rows.sort_by_key(|r| (r.0, r.1));
    let t0 = rows.first().map_or(0, |r| r.0);
    let mut frame = 0u64;
    let mut last = None;
    for (ns, id, p) in rows {
        if last != Some(ns) {
            frame += 1;
            last = Some(ns);
        }
        let t = (ns - t0) as f64 * 1e-9;
        match p.world_from_head {
            Some(iso) => {
                let iso: Isometry3<f64> = nalgebra::convert(iso);
                let head = cam_from_world * iso;
                let r = (head.rotation * to_source).to_rotation_matrix();
                // R = Rx(a)·Ry(b)·Rz(c): b = asin(R02), a = atan2(−R12, R22), c = atan2(−R01, R00)
                let m = r.matrix();
                let b = m[(0, 2)].clamp(-1.0, 1.0).asin();
                let a = (-m[(1, 2)]).atan2(m[(2, 2)]);
                let c = (-m[(0, 1)]).atan2(m[(0, 0)]);
                let tr = head.translation.vector * 1000.0;
                text += &format!(
                    "{frame}, {id}, {t:.6}, 0.98, 1, {:.3}, {:.3}, {:.3}, {a:.6}, {b:.6}, {c:.6}\n",
                    tr.x, tr.y, tr.z
                );
            }
            None => text += &format!("{frame}, {id}, {t:.6}, 0.00, 0, 0, 0, 0, 0, 0, 0\n"),
        }
    }
    out.write_all(text.as_bytes()).and_then(|()| out.flush()).map_err(|e| Error::write(path, e))
}
