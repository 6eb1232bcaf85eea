//! Point clouds of the scene: PLY (ascii and binary), PCD (ascii, binary, binary_compressed),
//! XYZ text, and the first `sensor_msgs/msg/PointCloud2` or `foxglove.PointCloud` of an MCAP;
//! and meshes (OBJ, glTF / GLB, PLY with faces), sampled by area ([`mesh`]).

mod mcap_cloud;
pub mod mesh;
mod pcd;
mod ply;
mod xyz;

use std::path::Path;

use crate::error::{Error, Result};
use crate::report::Report;

pub use ply::{write_ply, write_ply_with_attention};

/// A point cloud as read from a file: positions in metres, colours where the file has them.
///
/// Non-finite points (PCD marks missing depth with NaN) are kept here, so that indices match the
/// file; [`attn_core::PointCloud`] drops and counts them.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Cloud {
    /// The points.
    pub points: Vec<[f32; 3]>,
    /// RGB per point, when the file has colours.
    pub colors: Option<Vec<[u8; 3]>>,
    /// An `attention` value per point, when the file has one (attn's `attention_map.ply`).
    pub attention: Option<Vec<f32>>,
    /// The per-point fields the file declares.
    pub fields: Vec<String>,
    /// The format and its variant (`ply binary_little_endian`, `pcd binary_compressed`, …).
    pub format: String,
    /// What was skipped.
    pub report: Report,
}

impl Cloud {
    /// Points with all three coordinates finite.
    pub fn finite_count(&self) -> usize {
        self.points.iter().filter(|p| p.iter().all(|c| c.is_finite())).count()
    }

    /// The bounding box of the finite points, if any.
    pub fn bounds(&self) -> Option<([f32; 3], [f32; 3])> {
        let mut it = self.points.iter().filter(|p| p.iter().all(|c| c.is_finite()));
        let first = *it.next()?;
        Some(it.fold((first, first), |(lo, hi), p| {
            ([0, 1, 2].map(|a| lo[a].min(p[a])), [0, 1, 2].map(|a| hi[a].max(p[a])))
        }))
    }
}

/// Reads a point cloud, choosing the format by content then extension (`.ply`, `.pcd`,
/// `.xyz`/`.txt`, `.mcap`, meshes `.obj`, `.gltf`, `.glb` and PLY with faces, sampled at
/// [`mesh::DEFAULT_POINTS_PER_M2`]).
///
/// # Errors
/// The format reader's errors; [`Error::Unsupported`] for other extensions; [`Error::Empty`] for
/// a cloud without a single finite point.
pub fn read_cloud(path: &Path) -> Result<Cloud> {
    read_cloud_with(path, mesh::DEFAULT_POINTS_PER_M2)
}

/// Counts the points with a non-finite coordinate in the cloud's report. A point whose three
/// coordinates are all NaN is how PCD and `PointCloud2` mark a pixel without depth (an organised
/// cloud): a note. Any other (an infinity, a coordinate too large for `f32`, one NaN among
/// numbers) is a point the file gave and attn cannot use: skipped and counted as loss.
fn count_non_finite(path: &Path, cloud: &mut Cloud) {
    let missing_depth_convention = cloud.format.starts_with("pcd") || cloud.format.contains("PointCloud");
    for (i, p) in cloud.points.iter().enumerate() {
        if p.iter().all(|c| c.is_finite()) {
            continue;
        }
        if missing_depth_convention && p.iter().all(|c| c.is_nan()) {
            cloud.report.note("points without depth (NaN, kept out of the scene)");
        } else {
            cloud.report.skip("scene points with a non-finite coordinate", || {
                format!("point {i} of {}: {p:?}", path.display())
            });
        }
    }
}

/// [`read_cloud`], sampling a mesh (OBJ, glTF / GLB, PLY with faces) at `points_per_m2`.
///
/// # Errors
/// As [`read_cloud`]; [`Error::Unsupported`] for a density ≤ 0 or one that would give more than
/// 50 million points.
pub fn read_cloud_with(path: &Path, points_per_m2: f64) -> Result<Cloud> {
    let ext = crate::sniff::format_of(path)?;
    let cloud = match ext.as_str() {
        "ply" => ply::read_ply(path, points_per_m2)?,
        "pcd" => pcd::read_pcd(path)?,
        "xyz" | "txt" | "pts" => xyz::read_xyz(path)?,
        "mcap" => mcap_cloud::read_mcap_cloud(path)?,
        "obj" => mesh::sample(path, &mesh::obj_triangles(path)?, points_per_m2, "obj")?,
        "gltf" | "glb" => mesh::sample(path, &mesh::gltf_triangles(path)?, points_per_m2, &ext)?,
        _ => {
            return Err(Error::Unsupported {
                path: path.to_path_buf(),
                reason: format!(
                    "unknown point cloud extension `.{ext}` (expected .ply, .pcd, .xyz, .mcap, or a mesh: .obj, .gltf, .glb)"
                ),
            });
        }
    };
    let mut cloud = cloud;
    count_non_finite(path, &mut cloud);
    if cloud.finite_count() == 0 {
        return Err(Error::Empty {
            path: path.to_path_buf(),
            what: format!("no finite point among {}", cloud.points.len()),
        });
    }
    Ok(cloud)
}
