//! The `office` preset (Veronese et al.'s study): a person seated at a desk with a screen on the
//! left, question sheets in front, a building-blocks object on the right, the keyboard in front of
//! the screen and the mouse right of the sheets.

use attn_core::{NamedTarget, TargetShape};
use nalgebra::Vector3;
use rand::Rng;

use rand_pcg::Pcg64;

use crate::behaviour::{Fixation, dwell_time, pick_by_weight};
use crate::surfaces::box_surface;

/// The seated person's eye.
pub const EYE: [f64; 3] = [0.0, 0.0, 1.2];

/// An object of the desk: its boxes (for points) and its target volume.
struct Object {
    name: &'static str,
    boxes: Vec<(Vector3<f64>, Vector3<f64>, f64)>,
    target: TargetShape,
    /// Selection weight, mean dwell (s), whether it is read.
    weight: f64,
    dwell_s: f64,
    reading: bool,
}

pub(crate) struct Office {
    pub(crate) points: Vec<[f32; 3]>,
    pub(crate) targets: Vec<NamedTarget>,
    objects: Vec<Object>,
}

fn jitter(rng: &mut Pcg64, amount: f64) -> f64 {
    rng.random_range(-amount..=amount)
}

/// The volume around a box (2 cm margin), turned as the box.
fn around(center: Vector3<f64>, size: Vector3<f64>, yaw: f64) -> TargetShape {
    TargetShape::box_with_yaw(center.into(), (size + Vector3::repeat(0.04)).into(), yaw.to_degrees())
}

pub(crate) fn build(rng: &mut Pcg64) -> Office {
    let eye = Vector3::from(EYE);
    let mut objects = Vec::new();
    // screen on the left, facing the person
    let sc = Vector3::new(-0.5 + jitter(rng, 0.06), 0.75 + jitter(rng, 0.05), 1.05 + jitter(rng, 0.03));
    let d = sc - eye;
    let yaw = (-d.x).atan2(d.y);
    let ss = Vector3::new(0.55, 0.03, 0.34);
    objects.push(Object {
        name: "screen",
        boxes: vec![(sc, ss, yaw)],
        target: around(sc, ss, yaw),
        weight: 0.30,
        dwell_s: 4.0,
        reading: false,
    });
    // the question sheets in front
    let hc = Vector3::new(jitter(rng, 0.05), 0.42 + jitter(rng, 0.03), 0.755);
    let hs = Vector3::new(0.30, 0.21, 0.01);
    objects.push(Object {
        name: "sheet",
        boxes: vec![(hc, hs, 0.0)],
        target: around(hc, hs, 0.0),
        weight: 0.30,
        dwell_s: 5.0,
        reading: true,
    });
    // the building blocks on the right: six small cubes
    let bc = Vector3::new(0.45 + jitter(rng, 0.06), 0.55 + jitter(rng, 0.05), 0.75);
    let cubes: Vec<(Vector3<f64>, Vector3<f64>, f64)> =
        [(-0.05, -0.03, 0), (0.0, -0.03, 0), (0.05, -0.03, 0), (-0.025, 0.03, 0), (0.025, 0.03, 0), (0.0, 0.0, 1)]
            .iter()
            .map(|&(x, y, level): &(f64, f64, i32)| {
                (bc + Vector3::new(x, y, 0.025 + 0.05 * f64::from(level)), Vector3::repeat(0.05), 0.3)
            })
            .collect();
    objects.push(Object {
        name: "blocks",
        boxes: cubes,
        target: TargetShape::box_with_yaw((bc + Vector3::new(0.0, 0.0, 0.05)).into(), [0.2, 0.16, 0.12], 17.0),
        weight: 0.25,
        dwell_s: 4.0,
        reading: false,
    });
    // keyboard in front of the screen, turned towards the person; the mouse right of the sheets.
    // Every object and its target volume keep clear of the others for any seed's jitter (see
    // the test `objects_do_not_overlap`).
    let kc = Vector3::new(-0.48, 0.42, 0.76);
    let ks = Vector3::new(0.44, 0.14, 0.025);
    objects.push(Object {
        name: "keyboard",
        boxes: vec![(kc, ks, 0.35)],
        target: around(kc, ks, 0.35),
        weight: 0.10,
        dwell_s: 1.2,
        reading: false,
    });
    let mc = Vector3::new(0.28, 0.30, 0.765);
    let ms = Vector3::new(0.06, 0.10, 0.035);
    objects.push(Object {
        name: "mouse",
        boxes: vec![(mc, ms, 0.0)],
        target: around(mc, ms, 0.0),
        weight: 0.05,
        dwell_s: 0.8,
        reading: false,
    });

    let mut points = Vec::new();
    for o in &objects {
        for &(c, s, y) in &o.boxes {
            box_surface(c, s, y, 0.02, rng, &mut points);
        }
    }
    // the desk, the room
    box_surface(Vector3::new(0.0, 0.6, 0.735), Vector3::new(1.6, 0.8, 0.03), 0.0, 0.04, rng, &mut points);
    box_surface(Vector3::new(0.0, 1.8, 1.25), Vector3::new(4.0, 0.02, 2.5), 0.0, 0.06, rng, &mut points);
    box_surface(Vector3::new(-1.6, 0.6, 1.25), Vector3::new(0.02, 2.8, 2.5), 0.0, 0.06, rng, &mut points);
    box_surface(Vector3::new(1.6, 0.6, 1.25), Vector3::new(0.02, 2.8, 2.5), 0.0, 0.06, rng, &mut points);
    box_surface(Vector3::new(0.0, 0.6, 0.0), Vector3::new(3.2, 2.8, 0.02), 0.0, 0.08, rng, &mut points);
    let targets = objects
        .iter()
        .map(|o| NamedTarget {
            name: o.name.into(),
            shape: o.target.clone(),
            action: o.reading.then(|| "reading".to_owned()),
        })
        .collect();
    Office { points, targets, objects }
}

/// A random point inside a target box (where the eyes rest on it).
fn gaze_on(target: &TargetShape, rng: &mut Pcg64) -> Vector3<f64> {
    match target {
        TargetShape::Box { center, size, rotation_xyzw: [x, y, z, w] } => {
            let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(*w, *x, *y, *z));
            // stay in the inner 60 % so that the point is on the object, not its margin
            let local =
                Vector3::new(jitter(rng, 0.3 * size[0]), jitter(rng, 0.3 * size[1]), jitter(rng, 0.3 * size[2]));
            Vector3::from(*center) + q * local
        }
        TargetShape::Sphere { center, radius } => {
            Vector3::from(*center) + Vector3::new(jitter(rng, 0.5), jitter(rng, 0.5), jitter(rng, 0.5)) * *radius
        }
    }
}

/// The fixation plan: targets by weight, never the same twice in a row, log-normal dwell times,
/// occasional glances at the walls. With `late_blocks`, the blocks are left alone for the first
/// `late_s` seconds (a session where an object is barely seen in the training window).
pub(crate) fn plan(
    office: &Office,
    duration_s: f64,
    glance_probability: f64,
    late_blocks: Option<f64>,
    rng: &mut Pcg64,
) -> Vec<Fixation> {
    let mut out = Vec::new();
    let mut t = 0.0;
    let mut last: Option<usize> = None;
    while t < duration_s {
        if rng.random::<f64>() < glance_probability && last.is_some() {
            let gaze = Vector3::new(rng.random_range(-1.4..1.4), 1.79, rng.random_range(1.3..2.2));
            out.push(Fixation { start_s: t, target: None, gaze, reading: false, aim_offset: Vector3::zeros() });
            t += rng.random_range(0.4..0.9);
            last = None;
            continue;
        }
        let allowed = |j: usize| {
            Some(j) != last && !(office.objects[j].name == "blocks" && late_blocks.is_some_and(|late| t < late))
        };
        let candidates: Vec<(usize, f64)> =
            (0..office.objects.len()).filter(|&j| allowed(j)).map(|j| (j, office.objects[j].weight)).collect();
        let pick = pick_by_weight(&candidates, rng);
        let o = &office.objects[pick];
        let dwell = dwell_time(o.dwell_s, rng);
        out.push(Fixation {
            start_s: t,
            target: Some(pick),
            gaze: gaze_on(&o.target, rng),
            reading: o.reading,
            aim_offset: Vector3::zeros(),
        });
        t += dwell;
        last = Some(pick);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// A grid of points filling a target volume, corners included.
    fn fill(target: &TargetShape) -> Vec<[f64; 3]> {
        let TargetShape::Box { center, size, rotation_xyzw: [x, y, z, w] } = target else {
            return Vec::new();
        };
        let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(*w, *x, *y, *z));
        let steps = 8;
        let mut out = Vec::new();
        for i in 0..=steps {
            for j in 0..=steps {
                for k in 0..=steps {
                    let f = |n: usize, a: usize| (n as f64 / steps as f64 - 0.5) * size[a];
                    let local = Vector3::new(f(i, 0), f(j, 1), f(k, 2));
                    out.push((Vector3::from(*center) + q * local).into());
                }
            }
        }
        out
    }

    #[test]
    fn objects_do_not_overlap() {
        // two objects in the same space would make a frame's label a matter of chance: every
        // target volume (object + margin) stays clear of every other, whatever a seed's jitter
        for seed in 0..300 {
            let office = build(&mut Pcg64::seed_from_u64(seed));
            for (a, ta) in office.targets.iter().enumerate() {
                for p in fill(&ta.shape) {
                    for (b, tb) in office.targets.iter().enumerate() {
                        assert!(
                            a == b || !tb.shape.contains(p),
                            "seed {seed}: a point of {}'s volume lies in {}'s",
                            ta.name,
                            tb.name
                        );
                    }
                }
            }
        }
    }
}
