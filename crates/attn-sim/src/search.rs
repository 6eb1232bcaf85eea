//! The `search` preset (Johnson & Parker): a person walking through a 10 × 10 m room with
//! furniture and bottles, one of them hidden behind a shelf so that it is seen only from behind
//! it (occlusion matters).

use attn_core::{NamedTarget, TargetShape};
use nalgebra::Vector3;
use rand::Rng;
use rand_pcg::Pcg64;

use crate::behaviour::Fixation;
use crate::surfaces::{box_surface, cylinder_surface};

/// Eye height while walking.
const EYE_HEIGHT: f64 = 1.6;
/// Walking speed, m/s.
const SPEED: f64 = 0.8;

pub(crate) struct Search {
    pub(crate) points: Vec<[f32; 3]>,
    pub(crate) targets: Vec<NamedTarget>,
    /// Furniture boxes (centre, size): the occluders.
    furniture: Vec<(Vector3<f64>, Vector3<f64>)>,
    bottles: Vec<Vector3<f64>>,
    path: Vec<Vector3<f64>>,
}

pub(crate) fn build(rng: &mut Pcg64) -> Search {
    let j = |rng: &mut Pcg64| rng.random_range(-0.15..0.15);
    // furniture: tables and shelves
    let furniture = vec![
        (Vector3::new(2.0 + j(rng), 2.0 + j(rng), 0.375), Vector3::new(1.2, 0.6, 0.75)),
        (Vector3::new(8.0 + j(rng), 2.5 + j(rng), 0.375), Vector3::new(0.6, 1.2, 0.75)),
        (Vector3::new(5.0 + j(rng), 5.0 + j(rng), 0.9), Vector3::new(1.6, 0.4, 1.8)), // the shelf in the middle
        (Vector3::new(2.5 + j(rng), 8.0 + j(rng), 0.375), Vector3::new(1.2, 0.6, 0.75)),
        (Vector3::new(8.0 + j(rng), 8.0 + j(rng), 0.9), Vector3::new(0.4, 1.6, 1.8)),
    ];
    let top = |k: usize| furniture[k].0 + Vector3::new(0.0, 0.0, furniture[k].1.z / 2.0);
    // bottles on tables, one on the shelf's far side (hidden from the south), one by the wall
    let bottles = vec![
        top(0) + Vector3::new(0.3, 0.0, 0.0),
        top(1) + Vector3::new(0.0, -0.3, 0.0),
        furniture[2].0 + Vector3::new(0.3, 0.45, -0.9), // on the floor behind the shelf (north side)
        top(3) + Vector3::new(-0.3, 0.1, 0.0),
        Vector3::new(9.6, 5.0 + j(rng), 0.0),
    ];
    let mut points = Vec::new();
    for (c, s) in &furniture {
        box_surface(*c, *s, 0.0, 0.05, rng, &mut points);
    }
    for b in &bottles {
        cylinder_surface(*b, 0.04, 0.25, 0.015, rng, &mut points);
    }
    // walls and floor
    box_surface(Vector3::new(5.0, 5.0, 0.0), Vector3::new(10.0, 10.0, 0.02), 0.0, 0.12, rng, &mut points);
    for (c, s) in [
        (Vector3::new(5.0, 0.0, 1.25), Vector3::new(10.0, 0.02, 2.5)),
        (Vector3::new(5.0, 10.0, 1.25), Vector3::new(10.0, 0.02, 2.5)),
        (Vector3::new(0.0, 5.0, 1.25), Vector3::new(0.02, 10.0, 2.5)),
        (Vector3::new(10.0, 5.0, 1.25), Vector3::new(0.02, 10.0, 2.5)),
    ] {
        box_surface(c, s, 0.0, 0.1, rng, &mut points);
    }
    let targets = bottles
        .iter()
        .enumerate()
        .map(|(k, b)| NamedTarget {
            name: format!("bottle_{k}"),
            shape: TargetShape::Sphere { center: (b + Vector3::new(0.0, 0.0, 0.125)).into(), radius: 0.2 },
            action: None,
        })
        .collect();
    // a loop through the room, passing behind the shelf once
    let path = vec![
        Vector3::new(1.0, 1.0, EYE_HEIGHT),
        Vector3::new(5.0, 1.5, EYE_HEIGHT),
        Vector3::new(9.0, 1.0, EYE_HEIGHT),
        Vector3::new(9.0, 6.5, EYE_HEIGHT),
        Vector3::new(6.5, 6.5, EYE_HEIGHT),
        Vector3::new(3.5, 6.5, EYE_HEIGHT),
        Vector3::new(1.0, 9.0, EYE_HEIGHT),
        Vector3::new(1.0, 4.0, EYE_HEIGHT),
    ];
    Search { points, targets, furniture, bottles, path }
}

impl Search {
    /// The eye at `t` seconds: walking the loop at constant speed, bobbing 2 cm.
    pub(crate) fn eye(&self, t: f64) -> Vector3<f64> {
        let lengths: Vec<f64> =
            (0..self.path.len()).map(|i| (self.path[(i + 1) % self.path.len()] - self.path[i]).norm()).collect();
        let total: f64 = lengths.iter().sum();
        let mut s = (t * SPEED).rem_euclid(total);
        for (i, l) in lengths.iter().enumerate() {
            if s <= *l {
                let a = self.path[i];
                let b = self.path[(i + 1) % self.path.len()];
                let mut p = a + (b - a) * (s / l);
                p.z += 0.02 * (t * 2.0 * std::f64::consts::TAU).sin();
                return p;
            }
            s -= l;
        }
        self.path[0]
    }

    /// Whether the segment from `a` to `b` passes through a piece of furniture (slab test).
    fn blocked(&self, a: &Vector3<f64>, b: &Vector3<f64>) -> bool {
        let d = b - a;
        self.furniture.iter().any(|(c, s)| {
            let (lo, hi) = (c - s / 2.0, c + s / 2.0);
            let (mut t0, mut t1) = (0.0f64, 0.97f64); // stop short of the bottle itself
            for k in 0..3 {
                if d[k].abs() < 1e-12 {
                    if a[k] < lo[k] || a[k] > hi[k] {
                        return false;
                    }
                } else {
                    let (u, v) = ((lo[k] - a[k]) / d[k], (hi[k] - a[k]) / d[k]);
                    t0 = t0.max(u.min(v));
                    t1 = t1.min(u.max(v));
                }
            }
            t0 <= t1
        })
    }

    /// The fixation plan: walking, the person looks ahead (`none`); a bottle within 5 m, in front
    /// (±70°) and not hidden behind furniture draws a 1–2 s look, unless looked at in the last 15 s.
    pub(crate) fn plan(&self, duration_s: f64, rng: &mut Pcg64) -> Vec<Fixation> {
        let mut out = Vec::new();
        let mut last_seen = vec![f64::NEG_INFINITY; self.bottles.len()];
        let mut t = 0.0;
        let step = 0.1;
        while t < duration_s {
            let e = self.eye(t);
            let ahead = self.eye(t + 0.5) - e;
            let candidate = self.bottles.iter().enumerate().find(|(k, b)| {
                let c = *b + Vector3::new(0.0, 0.0, 0.12);
                let to = c - e;
                let angle = ahead.xy().angle(&to.xy());
                t - last_seen[*k] > 15.0 && to.norm() < 5.0 && angle < 70f64.to_radians() && !self.blocked(&e, &c)
            });
            if let Some((k, b)) = candidate {
                out.push(Fixation {
                    start_s: t,
                    target: Some(k),
                    gaze: b + Vector3::new(0.0, 0.0, 0.12),
                    reading: false,
                    aim_offset: Vector3::zeros(),
                });
                let dwell = rng.random_range(1.0..2.0);
                last_seen[k] = t + dwell;
                t += dwell;
            } else {
                // look ahead, a little down, along the path
                let dir = if ahead.norm() > 1e-9 { ahead.normalize() } else { Vector3::x() };
                let gaze = e + dir * 3.0 + Vector3::new(0.0, 0.0, -0.8);
                if out.last().is_none_or(|f: &Fixation| f.target.is_some() || t - f.start_s > 1.0) {
                    out.push(Fixation { start_s: t, target: None, gaze, reading: false, aim_offset: Vector3::zeros() });
                }
                t += step;
            }
        }
        out
    }
}
