//! OpenFace 2.x FeatureExtraction CSV (and the older layout without `face_id`).
//!
//! Columns are found by name (OpenFace writes `", "` or `","` between them; names are trimmed).
//! `pose_Tx, pose_Ty, pose_Tz` are millimetres in the camera frame (x right, y down, z away from
//! the camera); `pose_Rx, pose_Ry, pose_Rz` are radians with `R = Rx·Ry·Rz`. Frames with
//! `success = 0` or a `confidence` below the threshold are kept as "no pose".
//!
//! With [`SightAxis::Gaze`], the line of sight is the eyes' gaze instead of the head's axis:
//! OpenFace's `gaze_0_x, gaze_0_y, gaze_0_z` (left eye) and `gaze_1_*` (right eye) are unit
//! vectors in the camera frame (the same frame as `pose_T*`: a look into the camera has
//! negative z); their mean, normalised, is the line of sight. The pose keeps the head's
//! position and turns the head's orientation by the smallest rotation that brings its axis
//! (−z of `R`) onto the gaze, so that roll is the head's.

use std::collections::BTreeMap;
use std::path::Path;

use attn_core::HeadAxes;
use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::error::{Error, Place, Result};
use crate::poses::{PoseLog, PoseOptions, RawFrame, SightAxis, to_head_poses};
use crate::report::Report;

/// The columns an OpenFace CSV must have.
pub const OPENFACE_REQUIRED: [&str; 7] =
    ["timestamp", "pose_Tx", "pose_Ty", "pose_Tz", "pose_Rx", "pose_Ry", "pose_Rz"];

/// Where an OpenFace CSV's columns are, from its header.
#[derive(Debug, Clone)]
pub(crate) struct Columns {
    required: [usize; 7],
    success: Option<usize>,
    confidence: Option<usize>,
    face: Option<usize>,
    gaze: Option<[usize; 6]>,
}

const GAZE: [&str; 6] = ["gaze_0_x", "gaze_0_y", "gaze_0_z", "gaze_1_x", "gaze_1_y", "gaze_1_z"];

impl Columns {
    /// The columns of `headers`, or the message naming one missing.
    pub(crate) fn of(headers: &csv::StringRecord, axis: SightAxis) -> std::result::Result<Columns, String> {
        let col = |name: &str| headers.iter().position(|h| h == name);
        let mut required = [0usize; 7];
        for (slot, name) in required.iter_mut().zip(OPENFACE_REQUIRED) {
            *slot = col(name).ok_or_else(|| format!("missing OpenFace column `{name}`"))?;
        }
        let gaze = match axis {
            SightAxis::Head => None,
            SightAxis::Gaze => {
                let mut idx = [0usize; 6];
                for (slot, name) in idx.iter_mut().zip(GAZE) {
                    *slot = col(name)
                        .ok_or_else(|| format!("axis gaze needs OpenFace's gaze columns; `{name}` is missing"))?;
                }
                Some(idx)
            }
        };
        Ok(Columns { required, success: col("success"), confidence: col("confidence"), face: col("face_id"), gaze })
    }

    /// Whether the table tells faces apart (a `face_id` column).
    pub(crate) fn has_faces(&self) -> bool {
        self.face.is_some()
    }

    /// One row (line `line` of the file): its face (when the table has a `face_id` column and
    /// the cell is a number; `Err` when it is not) and its frame, or `None` for a row skipped
    /// (counted in `report`). Notes go to `report` too.
    pub(crate) fn row(
        &self,
        record: &csv::StringRecord,
        line: u64,
        options: &PoseOptions,
        report: &mut Report,
    ) -> Option<RawFrame> {
        let cell = |idx: usize, name: &str| -> std::result::Result<f64, String> {
            let text = record.get(idx).ok_or_else(|| format!("line {line}: missing `{name}`"))?;
            text.parse::<f64>().map_err(|_| format!("line {line}, column `{name}`: `{text}` is not a number"))
        };
        let values: std::result::Result<Vec<f64>, String> =
            self.required.iter().zip(OPENFACE_REQUIRED).map(|(&idx, name)| cell(idx, name)).collect();
        let values = match values {
            Ok(v) => v,
            Err(msg) => {
                report.skip("rows with a missing or non-numeric cell", || msg);
                return None;
            }
        };
        let ok_success = self.success.is_none_or(|c| cell(c, "success").is_ok_and(|v| v > 0.5));
        let ok_confidence =
            self.confidence.is_none_or(|c| cell(c, "confidence").is_ok_and(|v| v >= options.min_confidence));
        let t = values[0];
        if !(t.is_finite() && t >= 0.0) {
            report.skip("rows with an invalid timestamp", || format!("line {line}: timestamp {t}"));
            return None;
        }
        let t_ns = (t * 1e9).round() as u64;
        // the eyes' mean gaze (camera frame), when asked for: None for a row without one
        let gaze = self.gaze.map(|idx| {
            let g: std::result::Result<Vec<f64>, String> = idx.iter().zip(GAZE).map(|(&c, n)| cell(c, n)).collect();
            g.ok().and_then(|g| Vector3::new(g[0] + g[3], g[1] + g[4], g[2] + g[5]).try_normalize(1e-9))
        });
        let camera = options.camera_pose.unwrap_or_else(Isometry3::identity);
        let pose = (ok_success && ok_confidence && gaze.is_none_or(|g| g.is_some())).then(|| {
            let tr = Vector3::new(values[1], values[2], values[3]) * 1e-3;
            let r = Rotation3::from_axis_angle(&Vector3::x_axis(), values[4])
                * Rotation3::from_axis_angle(&Vector3::y_axis(), values[5])
                * Rotation3::from_axis_angle(&Vector3::z_axis(), values[6]);
            let mut rotation = UnitQuaternion::from_rotation_matrix(&r);
            if let Some(Some(g)) = gaze {
                // the head's axis in OpenFace's convention is −z of R
                let axis = -(rotation * Vector3::z());
                let turn = UnitQuaternion::rotation_between(&axis, &g).unwrap_or_else(|| {
                    UnitQuaternion::from_axis_angle(&(rotation * Vector3::y_axis()), std::f64::consts::PI)
                });
                rotation = turn * rotation;
            }
            let cam_head = Isometry3::from_parts(Translation3::from(tr), rotation);
            let world = camera * cam_head;
            let q = world.rotation;
            (world.translation.vector.into(), [q.i, q.j, q.k, q.w])
        });
        if matches!(gaze, Some(None)) && ok_success && ok_confidence {
            report.note("frames without a usable gaze (kept as no pose)");
        }
        if pose.is_none() {
            report.note("frames OpenFace marks as failed (success = 0 or low confidence)");
        }
        Some(RawFrame { t_ns, pose })
    }

    /// The row's `face_id`: `Ok(None)` without the column, `Err(())` for a cell that is not a
    /// number.
    pub(crate) fn face_of(&self, record: &csv::StringRecord) -> std::result::Result<Option<u32>, ()> {
        match self.face {
            None => Ok(None),
            Some(c) => record.get(c).and_then(|t| t.parse::<f64>().ok()).map(|v| Some(v as u32)).ok_or(()),
        }
    }
}

pub(crate) fn read_openface(path: &Path, options: &PoseOptions) -> Result<Vec<PoseLog>> {
    let (mut reader, headers) = crate::table::open_csv(path, true)?;
    let columns = Columns::of(&headers, options.axis).map_err(|m| Error::parse(path, Place::Header, m))?;
    let mut by_face: BTreeMap<Option<u32>, Vec<RawFrame>> = BTreeMap::new();
    // what a face's own rows gave, and what rows of no known face gave (reported once, with
    // the first face, not copied into every face's report)
    let mut reports: BTreeMap<Option<u32>, Report> = BTreeMap::new();
    let mut unattributed = Report::default();
    for (i, record) in reader.records().enumerate() {
        let line = i as u64 + 2;
        let record = match record {
            Ok(r) => r,
            Err(e) => {
                unattributed.skip("unreadable CSV rows", || format!("line {line}: {e}"));
                continue;
            }
        };
        let face_id = columns.face_of(&record).ok().flatten();
        let report = if columns.has_faces() && face_id.is_none() {
            &mut unattributed
        } else {
            reports.entry(face_id).or_default()
        };
        if let Some(frame) = columns.row(&record, line, options, report) {
            by_face.entry(face_id).or_default().push(frame);
        }
    }
    // a face whose every row was skipped has no log: its report goes with the first face's
    for (face_id, rep) in std::mem::take(&mut reports) {
        if by_face.contains_key(&face_id) {
            reports.insert(face_id, rep);
        } else {
            unattributed.merge(rep);
        }
    }
    let axes = options.head_axes.unwrap_or(HeadAxes::OpenFace);
    let several = by_face.len() > 1;
    Ok(by_face
        .into_iter()
        .enumerate()
        .map(|(k, (face_id, raw))| {
            let mut rep = reports.remove(&face_id).unwrap_or_default();
            if k == 0 {
                rep.merge(std::mem::take(&mut unattributed));
            }
            let poses = to_head_poses(raw, axes, &mut rep);
            PoseLog {
                poses,
                head_axes: axes,
                source: match (face_id, several, options.axis) {
                    (Some(f), true, SightAxis::Gaze) => format!("OpenFace CSV, face {f}, gaze"),
                    (Some(f), true, SightAxis::Head) => format!("OpenFace CSV, face {f}"),
                    (_, _, SightAxis::Gaze) => "OpenFace CSV, gaze".to_owned(),
                    _ => "OpenFace CSV".to_owned(),
                },
                // with the camera's pose the frames are in its world (whatever its name is)
                frame_id: options.camera_pose.is_none().then(|| "camera".to_owned()),
                face_id,
                person: None,
                report: rep,
            }
        })
        .collect())
}
