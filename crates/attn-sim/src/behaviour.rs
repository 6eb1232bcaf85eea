//! How the simulated person moves: fixations with dwell times, minimum-jerk head turns, head–eye
//! decoupling, tracker noise, dropouts and glitches. Every parameter is documented with its
//! default; `Behaviour::ideal` turns all imperfections off (for consistency tests).

use attn_core::HeadPose;
use attn_core::math::{Iso3, UnitQuat, Vec3};
use nalgebra::Vector3;
use rand::Rng;
use rand_distr::{Distribution, LogNormal, Normal};
use rand_pcg::Pcg64;

/// Parameters of the person and of their head tracker.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Behaviour {
    /// Fraction of a gaze shift the head makes in yaw (the eyes do the rest; default 0.9).
    pub head_gain_yaw: f64,
    /// The same in pitch (default 0.8: people lower their eyes more than their head).
    pub head_gain_pitch: f64,
    /// Pitch gain while reading (default 0.5: the head points above the page, the paper's
    /// worst case).
    pub reading_gain_pitch: f64,
    /// Head turn duration = `turn_base_s + angle / turn_speed_deg_s` (defaults 0.15 s, 150°/s).
    pub turn_base_s: f64,
    /// See `turn_base_s`.
    pub turn_speed_deg_s: f64,
    /// The eyes reach the new target this long after the head starts turning (default 0.08 s);
    /// the label changes then.
    pub saccade_s: f64,
    /// Tracker noise, degrees (an AR(1) process per axis, OpenFace-like; default 2°).
    pub noise_deg: f64,
    /// Frame-to-frame correlation of the noise (default 0.9).
    pub noise_correlation: f64,
    /// Position noise, metres (default 0.005).
    pub position_noise_m: f64,
    /// Head-tracker dropouts per minute (no message; default 2).
    pub dropouts_per_min: f64,
    /// Dropout length range, seconds (default 0.3–1.5).
    pub dropout_s: (f64, f64),
    /// Glitches per minute (1–3 frames with a wild orientation; default 1).
    pub glitches_per_min: f64,
    /// Probability that a fixation is a glance at nothing in particular (default 0.08).
    pub glance_probability: f64,
    /// How far the head points above where the eyes look, degrees, at every fixation: the eyes
    /// rest below the head's axis (default 0).
    #[serde(default)]
    pub head_pitch_bias_deg: f64,
}

impl Default for Behaviour {
    fn default() -> Self {
        Behaviour {
            head_gain_yaw: 0.9,
            head_gain_pitch: 0.8,
            reading_gain_pitch: 0.5,
            turn_base_s: 0.15,
            turn_speed_deg_s: 150.0,
            saccade_s: 0.08,
            noise_deg: 2.0,
            noise_correlation: 0.9,
            position_noise_m: 0.005,
            dropouts_per_min: 2.0,
            dropout_s: (0.3, 1.5),
            glitches_per_min: 1.0,
            glance_probability: 0.08,
            head_pitch_bias_deg: 0.0,
        }
    }
}

impl Behaviour {
    /// A perfect head: it points exactly where the eyes look, no noise, no dropouts.
    pub fn ideal() -> Self {
        Behaviour {
            head_gain_yaw: 1.0,
            head_gain_pitch: 1.0,
            reading_gain_pitch: 1.0,
            noise_deg: 0.0,
            position_noise_m: 0.0,
            dropouts_per_min: 0.0,
            glitches_per_min: 0.0,
            glance_probability: 0.0,
            ..Behaviour::default()
        }
    }
}

/// One fixation: where the eyes rest, on which target, from when.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fixation {
    /// Start, seconds from the session's start.
    pub start_s: f64,
    /// The target looked at, or `None` (elsewhere).
    pub target: Option<usize>,
    /// The point looked at.
    pub gaze: Vector3<f64>,
    /// Whether the person reads there (pitch decoupling).
    pub reading: bool,
    /// Where the head aims relative to the point looked at, metres (for example above or
    /// beyond a page being read); zero for most fixations.
    pub aim_offset: Vector3<f64>,
}

/// Yaw (about +z) and pitch (up positive) of a direction.
pub fn yaw_pitch(d: &Vector3<f64>) -> (f64, f64) {
    (d.y.atan2(d.x), d.z.atan2((d.x * d.x + d.y * d.y).sqrt()))
}

/// The head-frame rotation (H: +z sight, +x right, +y down) looking along yaw/pitch, level.
pub fn head_rotation(yaw: f64, pitch: f64, roll: f64) -> UnitQuat {
    let sight = Vec3::new((pitch.cos() * yaw.cos()) as f32, (pitch.cos() * yaw.sin()) as f32, pitch.sin() as f32);
    let base = attn_core::look_at(Vec3::zeros(), sight, Vec3::z()).map_or(UnitQuat::identity(), |iso| iso.rotation);
    base * UnitQuat::from_axis_angle(&Vec3::z_axis(), roll as f32)
}

use attn_core::math::wrap_pi;

/// Picks one of `candidates` (index, weight) with probability ∝ weight (the first when all
/// weights are 0).
pub(crate) fn pick_by_weight(candidates: &[(usize, f64)], rng: &mut Pcg64) -> usize {
    let total: f64 = candidates.iter().map(|c| c.1).sum();
    let mut u = rng.random::<f64>() * total;
    let mut pick = candidates.first().map_or(0, |c| c.0);
    for &(j, w) in candidates {
        pick = j;
        if u < w {
            break;
        }
        u -= w;
    }
    pick
}

/// A fixation's dwell time: log-normal about `mean_s` (σ 0.5 in log space), within 0.4 s and
/// four times the mean.
pub(crate) fn dwell_time(mean_s: f64, rng: &mut Pcg64) -> f64 {
    LogNormal::new(mean_s.ln() - 0.125, 0.5).map_or(mean_s, |d| d.sample(rng)).clamp(0.4, 4.0 * mean_s)
}

fn minimum_jerk(t: f64) -> f64 {
    let t = t.clamp(0.0, 1.0);
    t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)
}

/// Frames of a session: the true poses (what the head does), the measured ones (what the tracker
/// reports, `None` for a dropout), whether the measurement is trustworthy, and the label.
#[derive(Debug, Clone, PartialEq)]
pub struct Frames {
    /// Time of each frame, ns.
    pub t_ns: Vec<u64>,
    /// The head as it really is.
    pub truth: Vec<Iso3>,
    /// The tracker's output (noise, glitches; `None` during dropouts).
    pub measured: Vec<Option<Iso3>>,
    /// Whether the measurement is trustworthy (not a dropout or glitch).
    pub pose_valid: Vec<bool>,
    /// The attended target per frame.
    pub label: Vec<Option<usize>>,
}

impl Frames {
    /// The measured frames as head poses.
    pub fn measured_poses(&self) -> Vec<HeadPose> {
        self.t_ns
            .iter()
            .zip(&self.measured)
            .map(|(&t, m)| m.map_or_else(|| HeadPose::no_pose(t), |iso| HeadPose::new(t, iso)))
            .collect()
    }
}

/// The session's clock.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timing {
    /// Length, seconds.
    pub duration_s: f64,
    /// Frame rate.
    pub hz: f64,
    /// Time of the first frame, ns.
    pub start_ns: u64,
}

/// Renders fixations into frames from `eye(t)` (the eye position over time).
pub fn render(
    fixations: &[Fixation],
    timing: Timing,
    eye: &dyn Fn(f64) -> Vector3<f64>,
    rest: (f64, f64),
    behaviour: &Behaviour,
    rng: &mut Pcg64,
) -> Frames {
    let Timing { duration_s, hz, start_ns } = timing;
    let n = (duration_s * hz).floor() as usize;
    let b = behaviour;
    // the head's target angles for each fixation
    let head_angles = |f: &Fixation, e: &Vector3<f64>| {
        let (gy, gp) = yaw_pitch(&(f.gaze + f.aim_offset - e));
        let mut dy = gy - rest.0;
        dy = wrap_pi(dy);
        let gain_p = if f.reading { b.reading_gain_pitch } else { b.head_gain_pitch };
        (rest.0 + b.head_gain_yaw * dy, rest.1 + gain_p * (gp - rest.1) + b.head_pitch_bias_deg.to_radians())
    };
    let mut frames = Frames {
        t_ns: Vec::with_capacity(n),
        truth: Vec::with_capacity(n),
        measured: Vec::with_capacity(n),
        pose_valid: Vec::with_capacity(n),
        label: Vec::with_capacity(n),
    };
    // tracker failures: dropout and glitch intervals
    let events = |rate: f64, len: (f64, f64), rng: &mut Pcg64| {
        let mut out = Vec::new();
        if rate <= 0.0 {
            return out;
        }
        let mut t = 0.0;
        loop {
            t += -(1.0 - rng.random::<f64>()).ln() * 60.0 / rate;
            if t >= duration_s {
                break;
            }
            out.push((t, t + rng.random_range(len.0..=len.1)));
        }
        out
    };
    let dropouts = events(b.dropouts_per_min, b.dropout_s, rng);
    let glitches = events(b.glitches_per_min, (1.0 / hz, 3.0 / hz), rng);
    let unit = Normal::new(0.0, 1.0).ok();
    let mut ar = [0.0f64; 3];
    let innovation = (1.0 - b.noise_correlation * b.noise_correlation).max(0.0).sqrt();
    let mut k = 0usize; // current fixation
    for i in 0..n {
        let t = i as f64 / hz;
        while k + 1 < fixations.len() && fixations[k + 1].start_s <= t {
            k += 1;
        }
        let e = eye(t);
        let f = &fixations[k];
        let (ty, tp) = head_angles(f, &e);
        // the head turns from the previous fixation's angles, starting at this one's start
        let (yaw, pitch) = if k > 0 {
            let (py, pp) = head_angles(&fixations[k - 1], &e);
            // turn the short way round: the yaws may differ by more than π across the ±π seam
            let dy = wrap_pi(ty - py);
            let angle = (dy.powi(2) + (tp - pp).powi(2)).sqrt().to_degrees();
            let duration = b.turn_base_s + angle / b.turn_speed_deg_s;
            let s = minimum_jerk((t - f.start_s) / duration);
            (py + s * dy, pp + s * (tp - pp))
        } else {
            (ty, tp)
        };
        let truth = Iso3::from_parts(
            nalgebra::Translation3::new(e.x as f32, e.y as f32, e.z as f32),
            head_rotation(yaw, pitch, 0.0),
        );
        // the label changes when the eyes arrive
        let label = if k > 0 && t < f.start_s + b.saccade_s { fixations[k - 1].target } else { f.target };
        // noise
        let mut noisy = truth;
        if let Some(unit) = &unit
            && b.noise_deg > 0.0
        {
            for a in &mut ar {
                *a = b.noise_correlation * *a + innovation * b.noise_deg.to_radians() * unit.sample(rng);
            }
            let (ny, np, nr) = (yaw + ar[0], pitch + ar[1], ar[2]);
            let jitter = Vector3::new(unit.sample(rng), unit.sample(rng), unit.sample(rng)) * b.position_noise_m;
            let p = e + jitter;
            noisy = Iso3::from_parts(
                nalgebra::Translation3::new(p.x as f32, p.y as f32, p.z as f32),
                head_rotation(ny, np, nr),
            );
        }
        let dropped = dropouts.iter().any(|&(a, z)| t >= a && t < z);
        let glitched = glitches.iter().any(|&(a, z)| t >= a && t < z);
        let measured = if dropped {
            None
        } else if glitched {
            let wild =
                head_rotation(rng.random_range(-3.1..3.1), rng.random_range(-1.2..1.2), rng.random_range(-1.0..1.0));
            Some(Iso3::from_parts(noisy.translation, wild))
        } else {
            Some(noisy)
        };
        frames.t_ns.push(start_ns + (t * 1e9).round() as u64);
        frames.truth.push(truth);
        frames.measured.push(measured);
        frames.pose_valid.push(!dropped && !glitched);
        frames.label.push(label);
    }
    frames
}
