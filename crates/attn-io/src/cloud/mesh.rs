//! Meshes as scenes: OBJ (tobj), glTF / GLB (gltf) and PLY with a `face` element, sampled
//! uniformly by area at a stated density, reproducibly.
//!
//! Each triangle of area `A` gets `⌊A·ρ⌋` points, plus one with probability equal to the
//! fraction, at uniform barycentric positions (`p = (1 − √r₁)·a + √r₁(1 − r₂)·b + √r₁ r₂·c`),
//! from a PCG generator with a fixed seed, in the file's triangle order: the same file and
//! density give the same cloud.

use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

use crate::cloud::Cloud;
use crate::error::{Error, Place, Result};
use crate::report::Report;

/// The default sampling density, points per square metre (about 2 cm apart).
pub const DEFAULT_POINTS_PER_M2: f64 = 2500.0;
/// The generator's seed (fixed: sampling is reproducible).
const SEED: u64 = 0x5eed_a77e;
/// More points than this from one mesh is an error that says which density would fit.
const MAX_POINTS: f64 = 50e6;

/// Triangles, as vertex positions (metres).
pub(crate) type Triangles = Vec<[[f64; 3]; 3]>;

/// Samples `triangles` at `points_per_m2`; `format` names the source for the cloud.
pub(crate) fn sample(path: &Path, triangles: &Triangles, points_per_m2: f64, format: &str) -> Result<Cloud> {
    if !(points_per_m2.is_finite() && points_per_m2 > 0.0) {
        return Err(Error::Unsupported {
            path: path.to_path_buf(),
            reason: format!("a mesh needs a sampling density > 0 points per m², got {points_per_m2}"),
        });
    }
    let area = |t: &[[f64; 3]; 3]| {
        let (u, v) = ([0, 1, 2].map(|a| t[1][a] - t[0][a]), [0, 1, 2].map(|a| t[2][a] - t[0][a]));
        let c = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
        0.5 * (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt()
    };
    let total: f64 = triangles.iter().map(area).filter(|a| a.is_finite()).sum();
    if total * points_per_m2 > MAX_POINTS {
        return Err(Error::Unsupported {
            path: path.to_path_buf(),
            reason: format!(
                "{total:.1} m² at {points_per_m2} points per m² would be {:.0} points; give a lower density \
                 (at most {:.0} points per m²)",
                total * points_per_m2,
                MAX_POINTS / total
            ),
        });
    }
    let mut rng = Pcg64::seed_from_u64(SEED);
    let mut points = Vec::with_capacity((total * points_per_m2 * 1.01) as usize + 16);
    let mut report = Report::default();
    for t in triangles {
        let a = area(t);
        if !a.is_finite() {
            report.skip("mesh triangles with non-finite vertices", || format!("{t:?}"));
            continue;
        }
        let expected = a * points_per_m2;
        let n = expected.floor() as usize + usize::from(rng.random::<f64>() < expected.fract());
        for _ in 0..n {
            let (r1, r2): (f64, f64) = (rng.random::<f64>().sqrt(), rng.random());
            let (wa, wb, wc) = (1.0 - r1, r1 * (1.0 - r2), r1 * r2);
            points.push([0, 1, 2].map(|k| (wa * t[0][k] + wb * t[1][k] + wc * t[2][k]) as f32));
        }
    }
    report.note(&format!(
        "mesh of {} triangles, {total:.2} m², sampled at {points_per_m2} points per m²",
        triangles.len()
    ));
    Ok(Cloud {
        points,
        colors: None,
        attention: None,
        fields: vec!["x".into(), "y".into(), "z".into()],
        format: format!("{format} mesh, sampled"),
        report,
    })
}

/// The triangles of an OBJ file (every model; faces triangulated by tobj).
pub(crate) fn obj_triangles(path: &Path) -> Result<Triangles> {
    let options = tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() };
    let (models, _materials) =
        tobj::load_obj(path, &options).map_err(|e| Error::parse(path, Place::Header, format!("OBJ: {e}")))?;
    let mut triangles = Vec::new();
    for m in &models {
        let p = &m.mesh.positions;
        let vertex = |i: u32| {
            let i = i as usize * 3;
            [f64::from(p[i]), f64::from(p[i + 1]), f64::from(p[i + 2])]
        };
        for f in m.mesh.indices.chunks_exact(3) {
            if f.iter().all(|&i| (i as usize) * 3 + 2 < p.len()) {
                triangles.push([vertex(f[0]), vertex(f[1]), vertex(f[2])]);
            }
        }
    }
    Ok(triangles)
}

/// The triangles of a glTF (`.gltf` with its `.bin` buffers beside it) or GLB file, every mesh
/// of every node of the default scene, placed by the nodes' transforms (glTF is y up: the
/// positions are kept as they are, in the file's frame).
pub(crate) fn gltf_triangles(path: &Path) -> Result<Triangles> {
    let bad = |m: String| Error::parse(path, Place::Header, format!("glTF: {m}"));
    let gltf = gltf::Gltf::open(path).map_err(|e| bad(e.to_string()))?;
    let dir = path.parent().unwrap_or_else(|| Path::new("."));
    let mut buffers = Vec::new();
    for b in gltf.buffers() {
        let data = match b.source() {
            gltf::buffer::Source::Bin => {
                gltf.blob.clone().ok_or_else(|| bad("a GLB without its binary chunk".into()))?
            }
            gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => {
                return Err(bad("embedded (data: URI) buffers are not read; export as .glb or with a .bin".into()));
            }
            gltf::buffer::Source::Uri(uri) => {
                let file = dir.join(uri);
                std::fs::read(&file).map_err(|e| Error::read(&file, e))?
            }
        };
        buffers.push(data);
    }
    let mut triangles = Vec::new();
    let scene = gltf.default_scene().or_else(|| gltf.scenes().next());
    let mut stack: Vec<(gltf::Node<'_>, nalgebra::Matrix4<f64>)> =
        scene.map(|s| s.nodes().map(|n| (n, nalgebra::Matrix4::identity())).collect()).unwrap_or_default();
    while let Some((node, parent)) = stack.pop() {
        let local = nalgebra::Matrix4::from_fn(|r, c| f64::from(node.transform().matrix()[c][r]));
        let world = parent * local;
        if let Some(mesh) = node.mesh() {
            for primitive in mesh.primitives() {
                if primitive.mode() != gltf::mesh::Mode::Triangles {
                    continue;
                }
                let reader = primitive.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
                let Some(positions) = reader.read_positions() else { continue };
                let vertices: Vec<[f64; 3]> = positions
                    .map(|p| {
                        let v = world * nalgebra::Vector4::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]), 1.0);
                        [v.x, v.y, v.z]
                    })
                    .collect();
                let indices: Vec<u32> = match reader.read_indices() {
                    Some(i) => i.into_u32().collect(),
                    None => (0..vertices.len() as u32).collect(),
                };
                for f in indices.chunks_exact(3) {
                    if f.iter().all(|&i| (i as usize) < vertices.len()) {
                        triangles.push([vertices[f[0] as usize], vertices[f[1] as usize], vertices[f[2] as usize]]);
                    }
                }
            }
        }
        stack.extend(node.children().map(|c| (c, world)));
    }
    Ok(triangles)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sampling_is_uniform_by_area_and_reproducible() {
        // a 2 × 1 m rectangle at z = 0 as two triangles, and a 1 × 1 m square at z = 1 split
        // unevenly (a thin sliver and two large): points by area, whatever the triangulation
        let triangles = vec![
            [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 1.0, 0.0]],
            [[0.0, 0.0, 0.0], [2.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
            [[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.0, 0.05, 1.0]],
            [[0.0, 0.0, 1.0], [1.0, 0.05, 1.0], [1.0, 1.0, 1.0]],
            [[0.0, 0.0, 1.0], [1.0, 1.0, 1.0], [0.0, 1.0, 1.0]],
        ];
        let a = sample(Path::new("t"), &triangles, 10_000.0, "test").unwrap();
        let b = sample(Path::new("t"), &triangles, 10_000.0, "test").unwrap();
        assert_eq!(a.points, b.points, "reproducible");
        let low = a.points.iter().filter(|p| p[2] == 0.0).count() as f64;
        let high = a.points.iter().filter(|p| p[2] == 1.0).count() as f64;
        // 20,000 and 10,000 expected; within 5 standard deviations of a Poisson count
        assert!((low - 20_000.0).abs() < 5.0 * 20_000f64.sqrt(), "{low}");
        assert!((high - 10_000.0).abs() < 5.0 * 10_000f64.sqrt(), "{high}");
        // uniform over the square: each quadrant holds a quarter
        let q = a.points.iter().filter(|p| p[2] == 1.0 && p[0] < 0.5 && p[1] < 0.5).count() as f64;
        assert!((q / high - 0.25).abs() < 0.02, "{}", q / high);
        assert!(sample(Path::new("t"), &triangles, 0.0, "test").is_err());
        let err = sample(Path::new("t"), &triangles, 1e9, "test").unwrap_err().to_string();
        assert!(err.contains("lower density"), "{err}");
    }
}
