//! `viz.mcap` of a meeting, for Foxglove's 3D panel.
//!
//! | topic | schema | what |
//! |---|---|---|
//! | `/attn/people` | `foxglove.SceneUpdate` | per frame, each person with a pose: a sphere at the head, a short line along the head's direction, the name, and a line to the current focus |
//! | `/attn/targets` | `foxglove.SceneUpdate` | the static targets, named |
//! | `/attn/focus` | JSON | `{timestamp_ns, focus: {person: target}}` (`none` for nobody, absent without a pose) |

use std::path::Path;

use attn_core::NamedTarget;
use attn_core::meeting::MeetingResult;
use foxglove::messages::{
    Color, LinePrimitive, Point3, Pose, Quaternion, SceneEntity, SceneUpdate, SpherePrimitive, TextPrimitive,
    Timestamp, Vector3, line_primitive,
};

use crate::error::Result;
use crate::write::mcap_out::McapOut;

const FRAME: &str = "world";
/// Frames are written at most this often (a meeting's looks last seconds).
const MAX_HZ: f64 = 15.0;

fn stamp(ns: u64) -> Timestamp {
    Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32)
}

fn at(p: [f64; 3]) -> Pose {
    Pose {
        position: Some(Vector3 { x: p[0], y: p[1], z: p[2] }),
        orientation: Some(Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 }),
    }
}

fn colour(k: usize, n: usize, a: f64) -> Color {
    let hue = k as f64 / n.max(1) as f64 * std::f64::consts::TAU;
    Color { r: 0.5 + 0.5 * hue.cos(), g: 0.5 + 0.5 * (hue + 2.1).cos(), b: 0.5 + 0.5 * (hue + 4.2).cos(), a }
}

fn line(points: [[f64; 3]; 2], color: Color, thickness: f64) -> LinePrimitive {
    LinePrimitive {
        r#type: line_primitive::Type::LineList as i32,
        pose: Some(at([0.0; 3])),
        thickness,
        scale_invariant: true,
        points: points.iter().map(|p| Point3 { x: p[0], y: p[1], z: p[2] }).collect(),
        color: Some(color),
        colors: vec![],
        indices: vec![],
    }
}

fn text(p: [f64; 3], s: &str) -> TextPrimitive {
    TextPrimitive {
        pose: Some(at([p[0], p[1], p[2] + 0.2])),
        billboard: true,
        font_size: 14.0,
        scale_invariant: true,
        color: Some(Color { r: 1.0, g: 1.0, b: 1.0, a: 1.0 }),
        text: s.to_owned(),
    }
}

/// Writes a meeting's viz.mcap (see the [module](self)).
///
/// # Errors
/// [`crate::Error::Write`].
pub fn write_meeting_viz(path: &Path, r: &MeetingResult, targets: &[NamedTarget]) -> Result<()> {
    let mut out = McapOut::create(path, "")?;
    let first = r.timeline.times.first().copied().unwrap_or(0);
    let n = r.names.len();
    let statics: Vec<[f64; 3]> = targets.iter().map(|t| t.shape.center()).collect();
    if !targets.is_empty() {
        let ch = out.foxglove_channel::<SceneUpdate>("/attn/targets")?;
        let entities = targets
            .iter()
            .enumerate()
            .map(|(k, t)| SceneEntity {
                timestamp: Some(stamp(first)),
                frame_id: FRAME.into(),
                id: format!("target_{}", t.name),
                spheres: vec![SpherePrimitive {
                    pose: Some(at(statics[k])),
                    size: Some(Vector3 { x: 0.2, y: 0.2, z: 0.2 }),
                    color: Some(colour(r.people_count + k, n, 0.8)),
                }],
                texts: vec![text(statics[k], &t.name)],
                ..Default::default()
            })
            .collect();
        out.write_foxglove(ch, first, &SceneUpdate { deletions: vec![], entities })?;
    }
    let people_ch = out.foxglove_channel::<SceneUpdate>("/attn/people")?;
    let focus_ch = out.channel(
        "/attn/focus",
        "attn.MeetingFocus",
        "jsonschema",
        br#"{"type":"object","title":"attn.MeetingFocus","properties":{"timestamp_ns":{"type":"integer"},"focus":{"type":"object","additionalProperties":{"type":"string"}}}}"#,
        "json",
    )?;
    let step = ((1e9 / MAX_HZ) / r.timeline.period_ns.max(1) as f64).ceil().max(1.0) as usize;
    for f in (0..r.timeline.times.len()).step_by(step) {
        let t = r.timeline.times[f];
        let position = |j: usize| -> Option<[f64; 3]> {
            if j < r.people_count {
                r.timeline.poses[j][f].map(|iso| {
                    let v = iso.translation.vector.cast::<f64>();
                    [v.x, v.y, v.z]
                })
            } else {
                statics.get(j - r.people_count).copied()
            }
        };
        let mut entities = Vec::new();
        let mut focus = serde_json::Map::new();
        for (p, person) in r.people.iter().enumerate() {
            let Some(iso) = r.timeline.poses[p][f] else { continue };
            let head = position(p).unwrap_or([0.0; 3]);
            let d = (iso.rotation * nalgebra::Vector3::z()).cast::<f64>() * 0.4;
            let mut lines = vec![line([head, [head[0] + d.x, head[1] + d.y, head[2] + d.z]], colour(p, n, 1.0), 3.0)];
            let frame = &person.frames[f];
            if let Some(to) = frame.target.and_then(position) {
                lines.push(line([head, to], colour(p, n, 0.9), 2.0));
            }
            focus.insert(person.name.clone(), serde_json::json!(frame.target.map_or("none", |j| r.names[j].as_str())));
            entities.push(SceneEntity {
                timestamp: Some(stamp(t)),
                frame_id: FRAME.into(),
                id: format!("person_{}", person.name),
                lifetime: Some(foxglove::messages::Duration::new(
                    0,
                    (step as u64 * r.timeline.period_ns).min(999_999_999) as u32 + 1,
                )),
                spheres: vec![SpherePrimitive {
                    pose: Some(at(head)),
                    size: Some(Vector3 { x: 0.18, y: 0.18, z: 0.22 }),
                    color: Some(colour(p, n, 0.8)),
                }],
                lines,
                texts: vec![text(head, &person.name)],
                ..Default::default()
            });
        }
        out.write_foxglove(people_ch, t, &SceneUpdate { deletions: vec![], entities })?;
        let v = serde_json::json!({"timestamp_ns": t, "focus": focus});
        out.write(focus_ch, t, v.to_string().as_bytes())?;
    }
    out.finish()
}
