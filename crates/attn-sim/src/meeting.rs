//! Meetings: several people round a table, each looking at the speaker, the others, a robot
//! or screen, or the table, with head poses from their own irregular clocks.
//!
//! Each seed draws its conditions ([`MeetingConditions`]) from ranges that vary what the
//! meeting-mode methods assume (DESIGN §6, issue 13):
//! - 2–6 people seated on a circle of 0.8–1.5 m radius; on half the seeds one of them walks
//!   round the table for part of the session, and on half of them one leaves for 10 s
//!   (meanwhile nobody looks at them and they do not speak);
//! - per person, the head's share of a gaze shift in pan 0.5–0.9 (one person of each meeting
//!   at 0.45–0.55, about half-way) and in tilt 0.1–0.6, the head landing 0–4° off its aim at
//!   each fixation;
//! - tracker noise of 1–5° in pan and 3–10° in tilt (tilt nearly useless), white plus a slow
//!   drift; a clock at 20–25 Hz with irregular intervals; a panoramic camera at the table's
//!   centre loses a face turned more than 45–70° (drawn per meeting) away from it (no pose);
//! - fixations of 0.4–20 s: the listeners mostly on the speaker (who changes every 3–15 s),
//!   some long stretches on one target, some on the table in front (`none`); a static robot
//!   or screen on half the seeds.
//!
//! The label switches when the eyes land, 30–150 ms after the head starts to turn.

use attn_core::math::{Iso3, wrap_pi};
use attn_core::{HeadPose, NamedTarget, TargetShape};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use rand_pcg::Pcg64;

use crate::behaviour::head_rotation;

/// What one seed of the meeting family drew.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MeetingConditions {
    /// The seed.
    pub seed: u64,
    /// The people's names.
    pub people: Vec<String>,
    /// The table's radius, metres (the people sit on it).
    pub radius_m: f64,
    /// Per person, the head's share of a gaze shift in pan.
    pub pan_share: Vec<f64>,
    /// Per person, in tilt.
    pub tilt_share: Vec<f64>,
    /// Per person, σ of where the head lands about its aim at a fixation, degrees.
    pub landing_sd_deg: Vec<f64>,
    /// σ of the tracker's pan noise, degrees.
    pub pan_noise_deg: f64,
    /// σ of the tracker's tilt noise, degrees.
    pub tilt_noise_deg: f64,
    /// The clock's rate range, Hz (each interval drawn uniformly in its inverse).
    pub hz: (f64, f64),
    /// The person who walks round the table, and from when to when (seconds).
    pub walker: Option<(String, f64, f64)>,
    /// The person who leaves for 10 s, and when (seconds).
    pub absent: Option<(String, f64)>,
    /// The static target, if any.
    pub static_target: Option<String>,
    /// A face turned further than this from the camera (degrees) has no pose.
    #[serde(default)]
    pub camera_limit_deg: f64,
}

/// One simulated person.
#[derive(Debug, Clone, PartialEq)]
pub struct MeetingPerson {
    /// The name.
    pub name: String,
    /// The measured head poses on the person's own clock (no rows while absent; "no pose"
    /// while the face is turned away from the camera).
    pub poses: Vec<HeadPose>,
    /// The true focus at each pose: an index into [`MeetingScenario::names`], or `None`.
    pub focus: Vec<Option<usize>>,
}

/// A simulated meeting.
#[derive(Debug, Clone, PartialEq)]
pub struct MeetingScenario {
    /// The people, then the static targets: what a focus indexes.
    pub names: Vec<String>,
    /// The people.
    pub people: Vec<MeetingPerson>,
    /// The static targets (for targets.json).
    pub targets: Vec<NamedTarget>,
    /// What was drawn.
    pub conditions: MeetingConditions,
    /// The panoramic camera at the table's centre (`T_world_camera`, optical axes, looking along
    /// world +x), for the OpenFace form.
    pub camera: Iso3,
}

impl MeetingScenario {
    /// The ground truth: per person, a label per pose (`pose_valid` false where the camera
    /// lost the face).
    pub fn labels(&self) -> Vec<(String, attn_core::eval::Label)> {
        self.people
            .iter()
            .flat_map(|p| {
                p.poses.iter().zip(&p.focus).map(|(pose, f)| {
                    let target = f.map_or_else(|| "none".to_owned(), |j| self.names[j].clone());
                    (
                        p.name.clone(),
                        attn_core::eval::Label {
                            timestamp_ns: pose.timestamp_ns,
                            target,
                            pose_valid: pose.world_from_head.is_some(),
                        },
                    )
                })
            })
            .collect()
    }
}

/// A planned fixation: its start (s), focus, the head's landing error in pan and tilt
/// (radians), and for `none` the direction looked in (pan about the rest, tilt).
type Planned = (f64, Option<usize>, f64, f64, (f64, f64));

const NAMES: [&str; 6] = ["ana", "ben", "chloe", "dev", "emma", "femi"];
const EYE_HEIGHT: f64 = 1.2;

/// Where a person is at time `t`: seated at their seat, or the walker on the walk.
fn position(c: &MeetingConditions, seats: &[f64], p: usize, t: f64) -> Vector3<f64> {
    let mut angle = seats[p];
    let mut r = c.radius_m;
    if let Some((name, start, end)) = &c.walker
        && *name == c.people[p]
        && t > *start
    {
        // round the table at 0.4 m/s, 0.5 m behind the seats, back to the seat at the end
        let walk_r = c.radius_m + 0.5;
        let span = end - start;
        let u = ((t - start) / span).min(1.0);
        let sweep = 0.4 * span / walk_r; // radians walked
        angle += sweep * (std::f64::consts::PI * u).sin();
        r = c.radius_m + (walk_r - c.radius_m) * (std::f64::consts::PI * u).sin();
    }
    Vector3::new(r * angle.cos(), r * angle.sin(), EYE_HEIGHT)
}

/// Pan and tilt (radians) of a direction.
fn angles(d: &Vector3<f64>) -> (f64, f64) {
    (d.y.atan2(d.x), d.z.atan2((d.x * d.x + d.y * d.y).sqrt()))
}

/// Draws and renders one meeting of `minutes`.
pub fn simulate_meeting(seed: u64, minutes: f64, start_ns: u64) -> MeetingScenario {
    let mut rng = Pcg64::seed_from_u64(seed ^ 0x006d_6565_7469_6e67);
    let n = rng.random_range(2..=6usize);
    let duration = minutes * 60.0;
    let half_way = rng.random_range(0..n);
    let conditions = MeetingConditions {
        seed,
        people: NAMES[..n].iter().map(|s| (*s).to_owned()).collect(),
        radius_m: rng.random_range(0.8..1.5),
        pan_share: (0..n)
            .map(|p| if p == half_way { rng.random_range(0.45..0.55) } else { rng.random_range(0.5..0.9) })
            .collect(),
        tilt_share: (0..n).map(|_| rng.random_range(0.1..0.6)).collect(),
        landing_sd_deg: (0..n).map(|_| rng.random_range(0.0..4.0)).collect(),
        pan_noise_deg: rng.random_range(1.0..5.0),
        tilt_noise_deg: rng.random_range(3.0..10.0),
        hz: (20.0, 25.0),
        walker: rng.random_bool(0.5).then(|| {
            let start = rng.random_range(0.2..0.6) * duration;
            (NAMES[rng.random_range(0..n)].to_owned(), start, (start + 20.0).min(duration))
        }),
        absent: rng
            .random_bool(0.5)
            .then(|| (NAMES[rng.random_range(0..n)].to_owned(), rng.random_range(0.2..0.8) * duration)),
        static_target: rng.random_bool(0.5).then(|| if rng.random_bool(0.5) { "robot" } else { "screen" }.to_owned()),
        camera_limit_deg: rng.random_range(45.0..70.0),
    };
    let camera_at = Vector3::new(0.0, 0.0, 0.9);
    // optical axes: z forward = world +x, x right = world −y, y down = world −z
    let camera_rotation = nalgebra::Rotation3::from_matrix_unchecked(nalgebra::Matrix3::new(
        0.0, 0.0, 1.0, //
        -1.0, 0.0, 0.0, //
        0.0, -1.0, 0.0,
    ));
    let camera = Iso3::from_parts(
        nalgebra::Translation3::from(camera_at.cast::<f32>()),
        nalgebra::UnitQuaternion::from_rotation_matrix(&camera_rotation.cast::<f32>()),
    );
    // seats evenly round the table, jittered; the static target at the table's edge between
    // two seats
    let seats: Vec<f64> =
        (0..n).map(|p| std::f64::consts::TAU * p as f64 / n as f64 + rng.random_range(-0.15..0.15)).collect();
    let mut names = conditions.people.clone();
    let mut targets = Vec::new();
    let mut statics = Vec::new();
    if let Some(name) = &conditions.static_target {
        let a = std::f64::consts::TAU * (n as f64 - 0.5) / n as f64;
        let centre = Vector3::new(conditions.radius_m * a.cos(), conditions.radius_m * a.sin(), 0.9);
        targets.push(NamedTarget {
            name: name.clone(),
            shape: TargetShape::Sphere { center: centre.into(), radius: 0.15 },
            action: None,
        });
        statics.push(centre);
        names.push(name.clone());
    }
    let people_n = n;
    // whether person `j` (a static target never) is away at `t`
    let away = |j: usize, t: f64| {
        j < people_n
            && conditions
                .absent
                .as_ref()
                .is_some_and(|(who, at)| *who == conditions.people[j] && t >= *at && t < at + 10.0)
    };
    let where_is =
        |j: usize, t: f64| if j < people_n { position(&conditions, &seats, j, t) } else { statics[j - people_n] };

    // the speaker changes every 3–15 s
    let mut speakers = Vec::new();
    let mut t = 0.0;
    while t < duration {
        speakers.push((t, rng.random_range(0..n)));
        t += rng.random_range(3.0..15.0);
    }
    let speaker_at = |t: f64| speakers.iter().rev().find(|s| s.0 <= t).map_or(0, |s| s.1);

    let gauss = |rng: &mut Pcg64, sd_deg: f64| sd_deg.to_radians() * rng.sample::<f64, _>(StandardNormal);
    let mut people = Vec::with_capacity(n);
    for p in 0..n {
        let g = conditions.pan_share[p];
        let gt = conditions.tilt_share[p];
        let landing = conditions.landing_sd_deg[p];
        // the fixation plan: nobody looks at a person who has left, and they do not speak
        let mut plan: Vec<Planned> = Vec::new();
        let mut t = 0.0;
        while t < duration {
            let speaker = speaker_at(t);
            let others: Vec<usize> = (0..names.len()).filter(|&j| j != p && !away(j, t)).collect();
            let u: f64 = rng.random();
            let focus = if speaker != p && !away(speaker, t) && u < 0.6 {
                Some(speaker)
            } else if u < 0.85 && !others.is_empty() {
                Some(others[rng.random_range(0..others.len())])
            } else {
                None
            };
            let long = rng.random_bool(0.1);
            let mut dur = if long {
                rng.random_range(8.0..20.0)
            } else {
                (-2.0 * (1.0 - rng.random::<f64>()).ln()).clamp(0.4, 8.0)
            };
            // a look at someone ends when they leave
            if let (Some(j), Some((who, at))) = (focus, &conditions.absent)
                && j < n
                && *who == conditions.people[j]
                && t < *at
            {
                dur = dur.min(at - t);
            }
            // nobody: the table in front, somewhere within ±35° of the centre
            let none_dir = (rng.random_range(-0.6..0.6), rng.random_range(-0.7..-0.4));
            plan.push((t, focus, gauss(&mut rng, landing), gauss(&mut rng, landing), none_dir));
            t += dur;
        }
        let rest = |t: f64| {
            let here = position(&conditions, &seats, p, t);
            angles(&(Vector3::new(0.0, 0.0, EYE_HEIGHT) - here)).0
        };
        // the true gaze aim at time t (pan, tilt) for fixation k
        let aim = |k: usize, t: f64| -> (f64, f64) {
            let (_, focus, dp, dt, none_dir) = plan[k];
            let here = position(&conditions, &seats, p, t);
            let r = rest(t);
            match focus {
                Some(j) => {
                    let (a, e) = angles(&(where_is(j, t) - here));
                    (r + g * wrap_pi(a - r) + dp, gt * e + dt)
                }
                None => (r + g * none_dir.0 + dp, gt * none_dir.1 + dt),
            }
        };
        // the clock, and the head's turn (0.2–0.5 s, minimum jerk) to each new aim
        let latency: Vec<f64> = plan.iter().map(|_| rng.random_range(0.03..0.15)).collect();
        let turn: Vec<f64> = plan.iter().map(|_| rng.random_range(0.2..0.5)).collect();
        let mut poses = Vec::new();
        let mut focus = Vec::new();
        let mut t = rng.random_range(0.0..0.05);
        let mut k = 0;
        let (mut drift_pan, mut drift_tilt) = (0.0, 0.0);
        while t < duration {
            while k + 1 < plan.len() && plan[k + 1].0 <= t {
                k += 1;
            }
            let since = t - plan[k].0;
            let (mut pan, mut tilt) = aim(k, t);
            if k > 0 && since < turn[k] {
                let (p0, t0) = aim(k - 1, t);
                let s = since / turn[k];
                let s = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
                pan = p0 + s * wrap_pi(pan - p0);
                tilt = t0 + s * (tilt - t0);
            }
            let label = if k > 0 && since < latency[k] { plan[k - 1].1 } else { plan[k].1 };
            // tracker noise: white plus a slow drift
            drift_pan = 0.98 * drift_pan + 0.2 * gauss(&mut rng, conditions.pan_noise_deg);
            drift_tilt = 0.98 * drift_tilt + 0.2 * gauss(&mut rng, conditions.tilt_noise_deg);
            let mp = pan + gauss(&mut rng, conditions.pan_noise_deg) + drift_pan;
            let mt = (tilt + gauss(&mut rng, conditions.tilt_noise_deg) + drift_tilt).clamp(-1.4, 1.4);
            let absent = conditions
                .absent
                .as_ref()
                .is_some_and(|(who, at)| *who == conditions.people[p] && t >= *at && t < at + 10.0);
            if !absent {
                let here = position(&conditions, &seats, p, t);
                let iso =
                    Iso3::from_parts(nalgebra::Translation3::from(here.cast::<f32>()), head_rotation(mp, mt, 0.0));
                let t_ns = start_ns + (t * 1e9).round() as u64;
                // the camera sees a face turned less than its limit away from it
                let sight = (iso.rotation * Vector3::z()).cast::<f64>();
                let to_camera = (camera_at - here).normalize();
                let seen = sight.dot(&to_camera) >= conditions.camera_limit_deg.to_radians().cos();
                poses.push(if seen { HeadPose::new(t_ns, iso) } else { HeadPose::no_pose(t_ns) });
                // a person looks only at those present
                let present = |j: usize| {
                    j >= n
                        || conditions
                            .absent
                            .as_ref()
                            .is_none_or(|(who, at)| *who != conditions.people[j] || t < *at || t >= at + 10.0)
                };
                focus.push(label.filter(|&j| present(j)));
            }
            t += 1.0 / rng.random_range(conditions.hz.0..conditions.hz.1);
        }
        people.push(MeetingPerson { name: conditions.people[p].clone(), poses, focus });
    }
    MeetingScenario { names, people, targets, conditions, camera }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_seed_is_deterministic_and_draws_within_its_ranges() {
        let a = simulate_meeting(7, 0.5, 0);
        let b = simulate_meeting(7, 0.5, 0);
        assert_eq!(a, b);
        let c = &a.conditions;
        assert!((2..=6).contains(&c.people.len()));
        assert!(c.pan_share.iter().all(|g| (0.45..=0.9).contains(g)));
        assert!(c.pan_share.iter().any(|g| (0.45..=0.55).contains(g)), "one person turns about half-way");
        for p in &a.people {
            assert!(p.poses.windows(2).all(|w| {
                let dt = w[1].timestamp_ns - w[0].timestamp_ns;
                // 20–25 Hz, or a 10 s absence
                (40_000_000..=50_000_001).contains(&dt) || dt > 9_900_000_000
            }));
            assert_eq!(p.poses.len(), p.focus.len());
        }
    }

    #[test]
    fn the_head_points_part_of_the_way_to_the_focus() {
        // averaged over a person's frames on a target, the head's pan lies between the rest
        // direction (the table's centre) and the target, at about the drawn share
        let s = (1..)
            .map(|seed| simulate_meeting(seed, 2.0, 0))
            .find(|s| s.conditions.walker.is_none() && s.conditions.people.len() >= 4)
            .unwrap();
        let c = &s.conditions;
        let p = 0;
        let person = &s.people[p];
        let (mut num, mut den) = (0.0, 0.0);
        for (pose, f) in person.poses.iter().zip(&person.focus) {
            let (Some(j), Some(iso)) = (f, pose.world_from_head) else { continue };
            if *j >= c.people.len() {
                continue;
            }
            let here = iso.translation.vector.cast::<f64>();
            let sight = (iso.rotation * Vector3::z()).cast::<f64>();
            let rest = angles(&(Vector3::new(0.0, 0.0, EYE_HEIGHT) - here)).0;
            let Some(other) = s.people[*j].poses.iter().find_map(|q| q.world_from_head) else { continue };
            let other = other.translation.vector.cast::<f64>();
            let a = wrap_pi(angles(&(other - here)).0 - rest);
            if a.abs() < 10f64.to_radians() {
                continue;
            }
            let h = wrap_pi(angles(&sight).0 - rest);
            num += h * a;
            den += a * a;
        }
        assert!(den > 0.0);
        let share = num / den;
        assert!((share - c.pan_share[p]).abs() < 0.15, "share {share} against {}", c.pan_share[p]);
    }
}
