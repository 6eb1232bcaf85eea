//! `viz.mcap` for Foxglove: the attention map as a `foxglove.PointCloud`, the targets as
//! `foxglove.SceneUpdate` ellipsoids (2σ) with labels, the head pose and field of view per frame,
//! and the per-frame posterior on a JSON channel.
//!
//! | topic | schema | what |
//! |---|---|---|
//! | `/attn/attention_map` | `foxglove.PointCloud` | points with `attention` (f32) and RGBA (viridis): the map as it grows (at evenly spaced times, one colour scale), then the whole log's at the last frame |
//! | `/attn/targets` | `foxglove.SceneUpdate` | one ellipsoid per GMM component, named |
//! | `/attn/head` | `foxglove.PoseInFrame` | the head pose (REP 103 axes: x forward) |
//! | `/attn/transforms` | `foxglove.FrameTransform` | `world → head`, so that a 3D panel can follow the head |
//! | `/attn/fov` | `foxglove.SceneUpdate` | the envelope's edges at the head pose; deleted on frames without a pose |
//! | `/attn/posterior` | JSON (its schema lists every field and name, for plot panels) | `{timestamp_ns, target, confidence, state, posterior: {name: p}}` |

use std::path::Path;

use attn_core::{Envelope, FovParams, GaussianMixture, HeadAxes, HeadPose, NamedTarget, TargetShape};
use foxglove::messages::{
    Color, CubePrimitive, FrameTransform, KeyValuePair, LinePrimitive, PackedElementField, Point3, PointCloud, Pose,
    PoseInFrame, Quaternion, SceneEntity, SceneEntityDeletion, SceneUpdate, SpherePrimitive, TextPrimitive, Timestamp,
    Vector3, line_primitive, packed_element_field, scene_entity_deletion,
};
use nalgebra::{Matrix3, Rotation3, SymmetricEigen, UnitQuaternion};

use crate::error::Result;
use crate::write::mcap_out::McapOut;
use crate::write::track::{TrackRow, TrackTable};

const FRAME: &str = "world";

fn stamp(ns: u64) -> Timestamp {
    Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32)
}

fn pose(p: [f64; 3], q: UnitQuaternion<f64>) -> Pose {
    Pose {
        position: Some(Vector3 { x: p[0], y: p[1], z: p[2] }),
        orientation: Some(Quaternion { x: q.i, y: q.j, z: q.k, w: q.w }),
    }
}

/// The contents of `viz.mcap`.
#[derive(Debug, Clone, Copy)]
pub struct VizInput<'a> {
    /// Points (world).
    pub points: &'a [[f32; 3]],
    /// Attention per point (same order).
    pub attention: &'a [f32],
    /// The fitted model, if any.
    pub model: Option<&'a GaussianMixture>,
    /// The frames.
    pub poses: &'a [HeadPose],
    /// The field of view drawn at each pose.
    pub fov: &'a FovParams,
    /// The track (one row per pose).
    pub track: &'a TrackTable,
    /// The map as it grew: `(time ns, attention)` at times before the end.
    pub snapshots: &'a [(u64, Vec<f32>)],
}

/// An ellipsoid at `k` standard deviations: centre, orientation, full axis lengths.
pub fn ellipsoid(mean: [f64; 3], cov: [[f64; 3]; 3], k: f64) -> ([f64; 3], UnitQuaternion<f64>, [f64; 3]) {
    let m = Matrix3::from_fn(|r, c| cov[r][c]);
    let eig = SymmetricEigen::new(m);
    let mut vecs = eig.eigenvectors;
    if vecs.determinant() < 0.0 {
        vecs.set_column(2, &(-vecs.column(2)));
    }
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(vecs));
    let size = [0, 1, 2].map(|a| 2.0 * k * eig.eigenvalues[a].max(0.0).sqrt());
    (mean, q, size)
}

/// The envelope's edges in the head frame (for drawing), capped at `depth` metres.
pub(crate) fn fov_lines(fov: &FovParams, depth: f64) -> Vec<[f64; 3]> {
    let z = fov.far.min(depth);
    let mut lines = Vec::new();
    let ring: Vec<[f64; 3]> = match fov.envelope {
        Envelope::Pyramid { aperture_h, aperture_v } => {
            let (x, y) = (z * (aperture_h / 2.0).tan(), z * (aperture_v / 2.0).tan());
            vec![[x, y, z], [-x, y, z], [-x, -y, z], [x, -y, z]]
        }
        Envelope::Cone { aperture } => {
            let r = z * (aperture / 2.0).tan();
            (0..16)
                .map(|i| {
                    let a = i as f64 / 16.0 * std::f64::consts::TAU;
                    [r * a.cos(), r * a.sin(), z]
                })
                .collect()
        }
        Envelope::Cylinder { radius } => (0..16)
            .map(|i| {
                let a = i as f64 / 16.0 * std::f64::consts::TAU;
                [radius * a.cos(), radius * a.sin(), z]
            })
            .collect(),
    };
    let apex = |p: [f64; 3]| match fov.envelope {
        Envelope::Cylinder { .. } => [p[0], p[1], fov.near],
        _ => [0.0, 0.0, 0.0],
    };
    for (i, p) in ring.iter().enumerate() {
        let next = ring[(i + 1) % ring.len()];
        lines.extend([*p, next, apex(*p), *p]);
    }
    lines
}

/// The JSON schema of `/attn/posterior`, listing its fields and the track's names, so that
/// Foxglove's plot panel offers `posterior.<name>`.
pub(crate) fn posterior_schema(names: &[String]) -> Vec<u8> {
    let names: serde_json::Map<String, serde_json::Value> =
        names.iter().map(|n| (n.clone(), serde_json::json!({"type": "number"}))).collect();
    let schema = serde_json::json!({
        "type": "object",
        "title": "attn.Posterior",
        "properties": {
            "timestamp_ns": {"type": "integer"},
            "target": {"type": "string", "description": "the tracked name; empty without evidence"},
            "confidence": {"type": "number"},
            "state": {"type": "string", "enum": ["ok", "no_pose", "empty_view"]},
            "posterior": {"type": "object", "properties": names},
        },
    });
    schema.to_string().into_bytes()
}

/// One frame's `/attn/posterior` message.
pub(crate) fn posterior_message(names: &[String], row: &TrackRow) -> Vec<u8> {
    let posterior: serde_json::Map<String, serde_json::Value> =
        names.iter().zip(&row.posterior).map(|(n, p)| (n.clone(), serde_json::json!(p))).collect();
    let v = serde_json::json!({
        "timestamp_ns": row.timestamp_ns,
        "target": row.target,
        "confidence": row.confidence,
        "state": row.state,
        "posterior": posterior,
    });
    v.to_string().into_bytes()
}

/// The map as a `foxglove.PointCloud` at time `t`: x, y, z, attention and its viridis colour
/// scaled by `max`.
pub(crate) fn map_cloud(points: &[[f32; 3]], attention: &[f32], max: f32, t: u64) -> PointCloud {
    let mut data = Vec::with_capacity(points.len() * 20);
    for (p, &a) in points.iter().zip(attention) {
        if !p.iter().all(|c| c.is_finite()) {
            continue;
        }
        for c in p {
            data.extend_from_slice(&c.to_le_bytes());
        }
        data.extend_from_slice(&a.to_le_bytes());
        let v = if max > 0.0 { (a / max).clamp(0.0, 1.0) } else { 0.0 };
        let [r, g, b] = crate::render::viridis(v);
        data.extend_from_slice(&[r, g, b, 255]);
    }
    let field = |name: &str, offset, t: packed_element_field::NumericType| PackedElementField {
        name: name.into(),
        offset,
        r#type: t as i32,
    };
    use packed_element_field::NumericType as N;
    PointCloud {
        timestamp: Some(stamp(t)),
        frame_id: FRAME.into(),
        pose: Some(pose([0.0; 3], UnitQuaternion::identity())),
        point_stride: 20,
        fields: vec![
            field("x", 0, N::Float32),
            field("y", 4, N::Float32),
            field("z", 8, N::Float32),
            field("attention", 12, N::Float32),
            field("red", 16, N::Uint8),
            field("green", 17, N::Uint8),
            field("blue", 18, N::Uint8),
            field("alpha", 19, N::Uint8),
        ],
        data: data.into(),
    }
}

/// The `j`-th of `n` colours, spread around the hue circle, at opacity `a`.
fn hue_color(j: usize, n: usize, a: f64) -> Color {
    let hue = j as f64 / n.max(1) as f64 * std::f64::consts::TAU;
    Color { r: 0.5 + 0.5 * hue.cos(), g: 0.5 + 0.5 * (hue + 2.1).cos(), b: 0.5 + 0.5 * (hue + 4.2).cos(), a }
}

/// A billboard label `height` metres above `center`.
fn label(center: [f64; 3], height: f64, text: &str) -> TextPrimitive {
    TextPrimitive {
        pose: Some(pose([center[0], center[1], center[2] + height + 0.05], UnitQuaternion::identity())),
        billboard: true,
        font_size: 14.0,
        scale_invariant: true,
        color: Some(Color { r: 1.0, g: 1.0, b: 1.0, a: 1.0 }),
        text: text.to_owned(),
    }
}

/// `/attn/targets` for a fitted model: one ellipsoid (2σ) per component, with its name.
pub(crate) fn components_update(model: &GaussianMixture, t: u64) -> SceneUpdate {
    let entities = model
        .components
        .iter()
        .enumerate()
        .map(|(j, c)| {
            let (center, q, size) = ellipsoid(c.mean, c.covariance, 2.0);
            SceneEntity {
                timestamp: Some(stamp(t)),
                frame_id: FRAME.into(),
                id: format!("component_{j}"),
                metadata: vec![
                    KeyValuePair { key: "name".into(), value: c.name.clone() },
                    KeyValuePair { key: "weight".into(), value: format!("{:.4}", c.weight) },
                ],
                spheres: vec![SpherePrimitive {
                    pose: Some(pose(center, q)),
                    size: Some(Vector3 { x: size[0], y: size[1], z: size[2] }),
                    color: Some(hue_color(j, model.k(), 0.35)),
                }],
                texts: vec![label(center, size.iter().copied().fold(0.0, f64::max) / 2.0, &c.name)],
                ..Default::default()
            }
        })
        .collect();
    SceneUpdate { deletions: vec![], entities }
}

/// `/attn/targets` for named targets: each one's box or sphere, with its name.
pub(crate) fn named_targets_update(targets: &[NamedTarget], t: u64) -> SceneUpdate {
    let entities = targets
        .iter()
        .enumerate()
        .map(|(j, target)| {
            let color = Some(hue_color(j, targets.len(), 0.35));
            let mut entity = SceneEntity {
                timestamp: Some(stamp(t)),
                frame_id: FRAME.into(),
                id: format!("target_{j}"),
                metadata: vec![KeyValuePair { key: "name".into(), value: target.name.clone() }],
                ..Default::default()
            };
            match target.shape {
                TargetShape::Box { center, size, rotation_xyzw: [x, y, z, w] } => {
                    let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
                    entity.cubes.push(CubePrimitive {
                        pose: Some(pose(center, q)),
                        size: Some(Vector3 { x: size[0], y: size[1], z: size[2] }),
                        color,
                    });
                    entity.texts.push(label(center, size.iter().copied().fold(0.0, f64::max) / 2.0, &target.name));
                }
                TargetShape::Sphere { center, radius } => {
                    let d = 2.0 * radius;
                    entity.spheres.push(SpherePrimitive {
                        pose: Some(pose(center, UnitQuaternion::identity())),
                        size: Some(Vector3 { x: d, y: d, z: d }),
                        color,
                    });
                    entity.texts.push(label(center, radius, &target.name));
                }
            }
            entity
        })
        .collect();
    SceneUpdate { deletions: vec![], entities }
}

/// One frame's messages about the head.
#[allow(clippy::large_enum_variant, reason = "built and taken apart at once, never stored")]
pub(crate) enum HeadMessages {
    /// A pose: `/attn/head`, `/attn/transforms` and the field of view on `/attn/fov`.
    Pose { head: PoseInFrame, transform: FrameTransform, fov: SceneUpdate },
    /// No pose: the field of view deleted from `/attn/fov` (rather than the last one left on
    /// screen).
    NoPose { fov: SceneUpdate },
}

/// The head's messages for pose `p`, with the field of view drawn as `lines` (from
/// [`fov_lines`]).
pub(crate) fn head_messages(p: &HeadPose, lines: &[[f64; 3]]) -> HeadMessages {
    let t = p.timestamp_ns;
    let Some(iso) = p.world_from_head else {
        let deletion = SceneEntityDeletion {
            timestamp: Some(stamp(t.saturating_add(1))),
            r#type: scene_entity_deletion::Type::MatchingId as i32,
            id: "fov".into(),
        };
        return HeadMessages::NoPose { fov: SceneUpdate { deletions: vec![deletion], entities: vec![] } };
    };
    let iso: nalgebra::Isometry3<f64> = nalgebra::convert(iso);
    // the head as a REP 103 pose, so that Foxglove's axis marker points forward along x
    let q_rep =
        iso.rotation * nalgebra::convert::<_, UnitQuaternion<f64>>(HeadAxes::Rep103.source_from_head().inverse());
    let pos = [iso.translation.x, iso.translation.y, iso.translation.z];
    let head = PoseInFrame { timestamp: Some(stamp(t)), frame_id: FRAME.into(), pose: Some(pose(pos, q_rep)) };
    let transform = FrameTransform {
        timestamp: Some(stamp(t)),
        parent_frame_id: FRAME.into(),
        child_frame_id: "head".into(),
        translation: Some(Vector3 { x: pos[0], y: pos[1], z: pos[2] }),
        rotation: Some(Quaternion { x: q_rep.i, y: q_rep.j, z: q_rep.k, w: q_rep.w }),
    };
    let entity = SceneEntity {
        timestamp: Some(stamp(t)),
        frame_id: FRAME.into(),
        id: "fov".into(),
        lines: vec![LinePrimitive {
            r#type: line_primitive::Type::LineList as i32,
            pose: Some(pose(pos, iso.rotation)),
            thickness: 2.0,
            scale_invariant: true,
            points: lines.iter().map(|&q| Point3 { x: q[0], y: q[1], z: q[2] }).collect(),
            color: Some(Color { r: 1.0, g: 0.8, b: 0.2, a: 0.9 }),
            colors: vec![],
            indices: vec![],
        }],
        ..Default::default()
    };
    HeadMessages::Pose { head, transform, fov: SceneUpdate { deletions: vec![], entities: vec![entity] } }
}

/// Writes `viz.mcap`.
///
/// # Errors
/// [`crate::Error::Write`].
pub fn write_viz(path: &Path, input: &VizInput<'_>) -> Result<()> {
    let mut out = McapOut::create(path, "")?;
    let first = input.poses.first().map_or(0, |p| p.timestamp_ns);
    // the attention map: as it grows (the snapshots, on one colour scale: the final map's), and
    // the whole log's at the last frame
    let map_ch = out.foxglove_channel::<PointCloud>("/attn/attention_map")?;
    let max = input.attention.iter().copied().fold(0.0f32, f32::max);
    let last = input.poses.last().map_or(first, |p| p.timestamp_ns);
    for (t, attention) in input.snapshots.iter().map(|(t, a)| (*t, a.as_slice())).chain([(last, input.attention)]) {
        out.write_foxglove(map_ch, t, &map_cloud(input.points, attention, max, t))?;
    }
    // the targets
    if let Some(model) = input.model {
        let ch = out.foxglove_channel::<SceneUpdate>("/attn/targets")?;
        out.write_foxglove(ch, first, &components_update(model, first))?;
    }
    // the head, the field of view and the posterior
    let head_ch = out.foxglove_channel::<PoseInFrame>("/attn/head")?;
    let tf_ch = out.foxglove_channel::<FrameTransform>("/attn/transforms")?;
    let fov_ch = out.foxglove_channel::<SceneUpdate>("/attn/fov")?;
    let post_ch =
        out.channel("/attn/posterior", "attn.Posterior", "jsonschema", &posterior_schema(&input.track.names), "json")?;
    let lines = fov_lines(input.fov, 2.0);
    for (i, p) in input.poses.iter().enumerate() {
        let t = p.timestamp_ns;
        match head_messages(p, &lines) {
            HeadMessages::Pose { head, transform, fov } => {
                out.write_foxglove(head_ch, t, &head)?;
                out.write_foxglove(tf_ch, t, &transform)?;
                out.write_foxglove(fov_ch, t, &fov)?;
            }
            HeadMessages::NoPose { fov } => out.write_foxglove(fov_ch, t, &fov)?,
        }
        if let Some(row) = input.track.rows.get(i) {
            out.write(post_ch, t, &posterior_message(&input.track.names, row))?;
        }
    }
    out.finish()
}
