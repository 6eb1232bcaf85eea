//! The `family` preset: every seed draws its own scene and person from documented ranges, so
//! that a method chosen on some draws can be judged on others it has not seen.
//!
//! What a draw varies ([`Conditions`], written beside the labels as `conditions.json`):
//! - the person: the head's share of a gaze shift (0.6–1.0 in yaw, 0.4–1.0 in pitch), the eyes'
//!   latency (when the label switches during a turn), the turn speed, how far the head points
//!   above the eyes (0–15°), and while reading where the head aims (0–15 cm above or beyond
//!   the page);
//! - the scene: 3–8 targets (boxes and spheres, 5–60 cm, 0.4–3 m away, some small and close
//!   together), a desk, walls, floor and untargeted clutter sampled at 0.25×–4× the objects'
//!   point density, scan noise and holes;
//! - the tracker: pose noise, dropouts, glitches; and how often the person glances elsewhere.

use attn_core::{NamedTarget, TargetShape};
use nalgebra::Vector3;
use rand::Rng;

use rand_pcg::Pcg64;

use crate::behaviour::{Behaviour, Fixation, dwell_time, pick_by_weight};
use crate::surfaces::{box_surface, sphere_surface};

/// The conditions of one draw of the family.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Conditions {
    /// The head's share of a gaze shift in yaw (0.6–1.0).
    pub head_share_yaw: f64,
    /// The head's share of a gaze shift in pitch (0.4–1.0).
    pub head_share_pitch: f64,
    /// Eye–head latency: the label switches this long after the head starts turning (0.03–0.3 s).
    pub label_switch_s: f64,
    /// Head turn speed, degrees per second (100–250).
    pub turn_speed_deg_s: f64,
    /// While reading, the head aims this far beyond (away from the person along the page) or
    /// above the point read, metres (0–0.15).
    pub reading_offset_m: f64,
    /// Whether the reading offset is above the page (else beyond it).
    pub reading_offset_above: bool,
    /// The head points this far above where the eyes look, at every fixation, degrees (0–15):
    /// the eyes rest below the head's axis.
    pub head_pitch_bias_deg: f64,
    /// The seated (1.2 m) or standing (1.6 m) eye height, metres.
    pub eye_height_m: f64,
    /// Spacing of the objects' points, metres (0.006–0.03).
    pub object_spacing_m: f64,
    /// Background (desk, walls, floor, clutter) point density over the objects' (drawn 0.25–4,
    /// at least 0.7 in effect since the objects' spacing is capped at 3 cm; the
    /// background is sampled 2.5–4.5 cm apart).
    pub background_density: f64,
    /// The targets: name, largest size (m), distance from the eye (m).
    pub targets: Vec<TargetDraw>,
    /// Untargeted clutter boxes.
    pub clutter: usize,
    /// Scan noise σ, metres (0–0.008).
    pub scan_noise_m: f64,
    /// Holes cut out of the scan (spheres of 5–20 cm).
    pub holes: usize,
    /// Pose noise, degrees (0.5–4).
    pub pose_noise_deg: f64,
    /// Dropouts per minute (0–4).
    pub dropouts_per_min: f64,
    /// Glitches per minute (0–2).
    pub glitches_per_min: f64,
    /// Probability that a fixation is a glance elsewhere (0.03–0.2).
    pub glance_probability: f64,
}

/// One drawn target.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TargetDraw {
    /// Its name.
    pub name: String,
    /// Its largest dimension, metres.
    pub size_m: f64,
    /// Its centre's distance from the eye, metres.
    pub distance_m: f64,
    /// Whether the person reads it.
    pub reading: bool,
}

/// A drawn object: its target volume, how it is looked at.
struct Object {
    target: TargetShape,
    weight: f64,
    dwell_s: f64,
    reading: bool,
    /// The page's "beyond" direction (away from the person, in the page's plane), for reading.
    beyond: Vector3<f64>,
}

pub(crate) struct Family {
    pub(crate) points: Vec<[f32; 3]>,
    pub(crate) targets: Vec<NamedTarget>,
    pub(crate) eye: Vector3<f64>,
    pub(crate) conditions: Conditions,
    pub(crate) behaviour: Behaviour,
    objects: Vec<Object>,
    /// Clutter centres (glances may land there).
    clutter: Vec<Vector3<f64>>,
}

fn u(rng: &mut Pcg64, lo: f64, hi: f64) -> f64 {
    rng.random_range(lo..=hi)
}

/// The direction of yaw (about +z, 0 = +y ahead) and pitch (up positive).
fn direction(yaw: f64, pitch: f64) -> Vector3<f64> {
    Vector3::new(-yaw.sin() * pitch.cos(), yaw.cos() * pitch.cos(), pitch.sin())
}

/// Whether two target volumes come closer than `gap` metres (by their bounding spheres, with
/// boxes taken at their half-diagonal).
fn too_close(a: &TargetShape, b: &TargetShape, gap: f64) -> bool {
    (Vector3::from(a.center()) - Vector3::from(b.center())).norm() < bounding_radius(a) + bounding_radius(b) + gap
}

/// A bounding radius: a box's half-diagonal, a sphere's radius.
fn bounding_radius(s: &TargetShape) -> f64 {
    match s {
        TargetShape::Box { size, .. } => 0.5 * (size[0] * size[0] + size[1] * size[1] + size[2] * size[2]).sqrt(),
        TargetShape::Sphere { radius, .. } => *radius,
    }
}

/// Whether, seen from `eye`, the nearer of two targets covers the other's centre (within 2°).
fn hides(a: &TargetShape, b: &TargetShape, eye: Vector3<f64>) -> bool {
    let (da, db) = (Vector3::from(a.center()) - eye, Vector3::from(b.center()) - eye);
    let (near, dn) = if da.norm() <= db.norm() { (a, da) } else { (b, db) };
    let angle = da.angle(&db);
    angle < (bounding_radius(near) / dn.norm()).atan() + 2f64.to_radians()
}

pub(crate) fn build(rng: &mut Pcg64) -> Family {
    let eye_height_m = if rng.random::<f64>() < 0.7 { 1.2 } else { 1.6 };
    let eye = Vector3::new(0.0, 0.0, eye_height_m);
    // the background's spacing sets the cloud's size (about 100k points); the objects' follows
    // from the drawn density ratio, within 6 mm–3 cm
    let background_spacing = u(rng, 0.025, 0.045);
    let object_spacing_m = (background_spacing / 2f64.powf(u(rng, -2.0, 2.0)).sqrt()).clamp(0.006, 0.03);
    let background_density = (background_spacing / object_spacing_m).powi(2);
    let n_targets = rng.random_range(3..=8usize);
    let desk_z = eye_height_m - 0.45;

    let mut objects: Vec<Object> = Vec::new();
    let mut draws = Vec::new();
    let mut points = Vec::new();
    let mut attempts = 0;
    while objects.len() < n_targets && attempts < 2000 {
        attempts += 1;
        // a small object near the previous one, sometimes ("some small and near each other")
        let near_previous = !objects.is_empty() && rng.random::<f64>() < 0.25;
        let (center, largest) = if near_previous {
            let prev = Vector3::from(objects[objects.len() - 1].target.center());
            let offset = Vector3::new(u(rng, -0.25, 0.25), u(rng, -0.25, 0.25), u(rng, -0.1, 0.1));
            (prev + offset, u(rng, 0.05, 0.15))
        } else {
            let distance = 0.4 + 2.6 * rng.random::<f64>().powf(1.5);
            let yaw = u(rng, -70.0, 70.0).to_radians();
            let pitch = u(rng, -45.0, 15.0).to_radians();
            // sizes log-uniform over 5–60 cm
            (eye + direction(yaw, pitch) * distance, (0.05f64.ln() + rng.random::<f64>() * (12f64).ln()).exp())
        };
        let distance = (center - eye).norm();
        if !(0.4..=3.0).contains(&distance) || center.z < 0.05 {
            continue;
        }
        let shape = if rng.random::<f64>() < 0.25 {
            TargetShape::Sphere { center: center.into(), radius: largest / 2.0 }
        } else {
            let dims = [largest, largest * u(rng, 0.3, 1.0), largest * u(rng, 0.05, 1.0)];
            let yaw = u(rng, -40.0, 40.0);
            TargetShape::box_with_yaw(center.into(), dims, yaw)
        };
        // the margin the target volume keeps from others: 2 cm; and no target hides another
        // from the eye (the person could not look at it)
        if objects.iter().any(|o| too_close(&o.target, &shape, 0.02) || hides(&o.target, &shape, eye)) {
            continue;
        }
        // a flat box below the eyes may be read (a page, a notebook)
        let flat_below = matches!(&shape, TargetShape::Box { size, .. } if size[2] < 0.3 * size[0]) && center.z < eye.z;
        let reading = flat_below && !objects.iter().any(|o| o.reading) && rng.random::<f64>() < 0.6;
        let mut beyond = center - eye;
        beyond.z = 0.0;
        let beyond = beyond.try_normalize(1e-9).unwrap_or_else(Vector3::y);
        let weight = u(rng, 0.3, 1.0) * if largest < 0.12 { 0.6 } else { 1.0 };
        let dwell_s = if reading { u(rng, 3.0, 8.0) } else { u(rng, 0.8, 4.0) };
        objects.push(Object { target: shape, weight, dwell_s, reading, beyond });
    }
    let targets: Vec<NamedTarget> = objects
        .iter()
        .enumerate()
        .map(|(j, o)| NamedTarget {
            name: format!("object_{j}"),
            shape: o.target.clone(),
            action: o.reading.then(|| "reading".to_owned()),
        })
        .collect();
    for (t, o) in targets.iter().zip(&objects) {
        let size_m = match &o.target {
            TargetShape::Box { size, .. } => size.iter().copied().fold(0.0, f64::max),
            TargetShape::Sphere { radius, .. } => 2.0 * radius,
        };
        draws.push(TargetDraw {
            name: t.name.clone(),
            size_m,
            distance_m: (Vector3::from(o.target.center()) - eye).norm(),
            reading: o.reading,
        });
        match &o.target {
            TargetShape::Box { center, size, rotation_xyzw } => {
                let yaw = 2.0 * rotation_xyzw[2].atan2(rotation_xyzw[3]);
                // the object inside its volume (the volume has a 2 cm margin on each side)
                let inner = Vector3::from(*size).map(|s| (s - 0.02).max(0.6 * s));
                box_surface(Vector3::from(*center), inner, yaw, object_spacing_m, rng, &mut points);
            }
            TargetShape::Sphere { center, radius } => {
                sphere_surface(
                    Vector3::from(*center),
                    (radius - 0.01).max(0.8 * radius),
                    object_spacing_m,
                    rng,
                    &mut points,
                );
            }
        }
    }
    // clutter: untargeted boxes, clear of the targets
    let clutter_n = rng.random_range(0..=4usize);
    let mut clutter = Vec::new();
    for _ in 0..40 {
        if clutter.len() >= clutter_n {
            break;
        }
        let c = eye + direction(u(rng, -90.0, 90.0).to_radians(), u(rng, -40.0, 10.0).to_radians()) * u(rng, 0.8, 3.0);
        let s = u(rng, 0.1, 0.5);
        let shape = TargetShape::box_with_yaw(c.into(), [s, s, s], 0.0);
        if c.z < s / 2.0 || objects.iter().any(|o| too_close(&o.target, &shape, 0.1)) {
            continue;
        }
        box_surface(c, Vector3::repeat(s), u(rng, -0.5, 0.5), background_spacing, rng, &mut points);
        clutter.push(c);
    }
    // the desk, the walls and the floor
    let bg = |c: Vector3<f64>, s: Vector3<f64>, rng: &mut Pcg64, points: &mut Vec<[f32; 3]>| {
        box_surface(c, s, 0.0, background_spacing, rng, points);
    };
    bg(Vector3::new(0.0, 0.6, desk_z - 0.015), Vector3::new(1.6, 0.8, 0.03), rng, &mut points);
    bg(Vector3::new(0.0, 3.3, 1.3), Vector3::new(7.0, 0.02, 2.6), rng, &mut points);
    bg(Vector3::new(-3.3, 0.5, 1.3), Vector3::new(0.02, 5.6, 2.6), rng, &mut points);
    bg(Vector3::new(3.3, 0.5, 1.3), Vector3::new(0.02, 5.6, 2.6), rng, &mut points);
    bg(Vector3::new(0.0, 0.5, -0.01), Vector3::new(6.6, 5.6, 0.02), rng, &mut points);
    let holes = rng.random_range(0..=3usize);
    for _ in 0..holes {
        let c = eye + direction(u(rng, -80.0, 80.0).to_radians(), u(rng, -50.0, 10.0).to_radians()) * u(rng, 0.6, 3.0);
        let r = u(rng, 0.05, 0.2);
        points.retain(|p| {
            let d = Vector3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2])) - c;
            d.norm() > r
        });
    }
    let conditions = Conditions {
        head_share_yaw: u(rng, 0.6, 1.0),
        head_share_pitch: u(rng, 0.4, 1.0),
        label_switch_s: u(rng, 0.03, 0.3),
        turn_speed_deg_s: u(rng, 100.0, 250.0),
        reading_offset_m: u(rng, 0.0, 0.15),
        reading_offset_above: rng.random::<bool>(),
        head_pitch_bias_deg: u(rng, 0.0, 15.0),
        eye_height_m,
        object_spacing_m,
        background_density,
        targets: draws,
        clutter: clutter.len(),
        scan_noise_m: u(rng, 0.0, 0.008),
        holes,
        pose_noise_deg: u(rng, 0.5, 4.0),
        dropouts_per_min: u(rng, 0.0, 4.0),
        glitches_per_min: u(rng, 0.0, 2.0),
        glance_probability: u(rng, 0.03, 0.2),
    };
    let behaviour = Behaviour {
        head_gain_yaw: conditions.head_share_yaw,
        head_gain_pitch: conditions.head_share_pitch,
        reading_gain_pitch: conditions.head_share_pitch,
        turn_speed_deg_s: conditions.turn_speed_deg_s,
        saccade_s: conditions.label_switch_s,
        noise_deg: conditions.pose_noise_deg,
        dropouts_per_min: conditions.dropouts_per_min,
        glitches_per_min: conditions.glitches_per_min,
        glance_probability: conditions.glance_probability,
        head_pitch_bias_deg: conditions.head_pitch_bias_deg,
        ..Behaviour::default()
    };
    Family { points, targets, eye, conditions, behaviour, objects, clutter }
}

/// A random point on a target where the eyes rest (its inner 60 %).
fn gaze_on(target: &TargetShape, rng: &mut Pcg64) -> Vector3<f64> {
    match target {
        TargetShape::Box { center, size, rotation_xyzw: [x, y, z, w] } => {
            let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(*w, *x, *y, *z));
            let local =
                Vector3::new(u(rng, -0.3, 0.3) * size[0], u(rng, -0.3, 0.3) * size[1], u(rng, -0.3, 0.3) * size[2]);
            Vector3::from(*center) + q * local
        }
        TargetShape::Sphere { center, radius } => {
            Vector3::from(*center) + Vector3::new(u(rng, -0.4, 0.4), u(rng, -0.4, 0.4), u(rng, -0.4, 0.4)) * *radius
        }
    }
}

impl Family {
    /// The fixation plan: targets by weight, never the same twice in a row, log-normal dwell
    /// times, glances at clutter or the walls.
    pub(crate) fn plan(&self, duration_s: f64, rng: &mut Pcg64) -> Vec<Fixation> {
        let mut out = Vec::new();
        let mut t = 0.0;
        let mut last: Option<usize> = None;
        let c = &self.conditions;
        while t < duration_s {
            if rng.random::<f64>() < c.glance_probability && last.is_some() {
                let gaze = if !self.clutter.is_empty() && rng.random::<f64>() < 0.5 {
                    self.clutter[rng.random_range(0..self.clutter.len())]
                } else {
                    Vector3::new(u(rng, -3.0, 3.0), 3.29, u(rng, 0.8, 2.4))
                };
                out.push(Fixation { start_s: t, target: None, gaze, reading: false, aim_offset: Vector3::zeros() });
                t += u(rng, 0.4, 1.2);
                last = None;
                continue;
            }
            let candidates: Vec<(usize, f64)> =
                (0..self.objects.len()).filter(|&j| Some(j) != last).map(|j| (j, self.objects[j].weight)).collect();
            let pick = pick_by_weight(&candidates, rng);
            let o = &self.objects[pick];
            let dwell = dwell_time(o.dwell_s, rng);
            let aim_offset = if o.reading {
                if c.reading_offset_above { Vector3::z() * c.reading_offset_m } else { o.beyond * c.reading_offset_m }
            } else {
                Vector3::zeros()
            };
            out.push(Fixation {
                start_s: t,
                target: Some(pick),
                gaze: gaze_on(&o.target, rng),
                reading: o.reading,
                aim_offset,
            });
            t += dwell;
            last = Some(pick);
        }
        out
    }

    /// Replaces the drawn head share of gaze shifts.
    pub(crate) fn set_head_share(&mut self, yaw: f64, pitch: f64) {
        self.conditions.head_share_yaw = yaw;
        self.conditions.head_share_pitch = pitch;
        self.behaviour.head_gain_yaw = yaw;
        self.behaviour.head_gain_pitch = pitch;
        self.behaviour.reading_gain_pitch = pitch;
    }

    /// The head's rest direction (yaw, pitch): towards the middle of the targets.
    pub(crate) fn rest(&self) -> (f64, f64) {
        let mean = self.objects.iter().map(|o| Vector3::from(o.target.center())).sum::<Vector3<f64>>()
            / self.objects.len().max(1) as f64;
        crate::behaviour::yaw_pitch(&(mean - self.eye))
    }
}
