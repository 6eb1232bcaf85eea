//! [`Evidence::Sight`](crate::Evidence::Sight): where the line of sight passes each region, and
//! the head–eye model that turns the head's line of sight into the eyes'.
//!
//! People turn their heads only part of the way to what they look at (the head's share of a
//! gaze shift is 0.3–1.0 and differs between people, tasks and axes), and their eyes rest below
//! the head's axis when they read or work at a desk. [`HeadEyeModel`] models both:
//! `gaze_yaw = rest_yaw + (yaw − rest_yaw) / gain_yaw`,
//! `gaze_pitch = rest_pitch + (pitch − rest_pitch) / gain_pitch + pitch_offset`, angles taken
//! about the world's up direction (estimated from the head poses: people keep their heads
//! upright), the rest direction being the head's mean direction. [`HeadEyeModel::calibrate`]
//! fits the gains and the offsets to a stretch of poses without labels: the model under which
//! the head's directions are best explained as fixations on the named targets (a mixture, one
//! component a target, against the head's own spread for `none`).

use nalgebra::{Matrix3, Vector3};

use crate::fov::HeadPose;
use crate::math::wrap_pi;
use crate::targets::NamedTarget;

/// A region for [`Evidence::Sight`](crate::Evidence::Sight): an ellipsoid in world coordinates,
/// `{x : (x − μ)ᵀ Σ⁻¹ (x − μ) ≤ extent²}`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Region {
    pub(crate) mean: Vector3<f64>,
    pub(crate) covariance: Matrix3<f64>,
    /// The ellipsoid's size in standard deviations: √3 for a target's volume (a box's faces
    /// lie √3 σ from its centre), [`COMPONENT_EXTENT`] for a component.
    pub(crate) extent: f64,
    /// The state it scores for.
    pub(crate) state: usize,
}

/// A component's region reaches this many standard deviations.
pub(crate) const COMPONENT_EXTENT: f64 = 2.0;

impl Region {
    /// The region of a named target's volume.
    pub(crate) fn of_target(t: &NamedTarget, state: usize) -> Region {
        let (mean, covariance) = t.shape.gaussian();
        Region {
            mean: Vector3::from(mean),
            covariance: Matrix3::from_fn(|r, c| covariance[r][c]),
            extent: 3f64.sqrt(),
            state,
        }
    }

    /// Where a line of sight from `eye` along the unit vector `sight` passes the region:
    /// `Some(distance)` when it passes through (the distance to the region's centre), else the
    /// angle between the line and the region's outline as seen from the eye (the angle to its
    /// centre less its angular radius towards the line), radians.
    pub(crate) fn gap(&self, eye: &Vector3<f64>, sight: &Vector3<f64>) -> Result<f64, f64> {
        let to = self.mean - eye;
        let distance = to.norm();
        if distance <= 1e-6 {
            return Ok(0.0);
        }
        let a = to / distance;
        let cos = sight.dot(&a).clamp(-1.0, 1.0);
        let angle = cos.acos();
        // the region's angular radius towards the line of sight: its extent along the
        // direction, perpendicular to the way to its centre, in which the line lies
        let across = sight - a * cos;
        let radius = match across.try_normalize(1e-9) {
            Some(w) => (self.extent * (w.transpose() * self.covariance * w)[(0, 0)].max(0.0).sqrt()).atan2(distance),
            None if cos > 0.0 => return Ok(distance), // straight at its centre
            None => return Err(std::f64::consts::PI),
        };
        if angle <= radius { Ok(distance) } else { Err(angle - radius) }
    }
}

/// How the eyes' line of sight follows from the head's (see the [module](self)).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HeadEyeModel {
    /// The world's up direction (unit).
    pub up: [f64; 3],
    /// The head's rest direction: yaw about `up` (radians, from the world axis most
    /// perpendicular to `up`, counter-clockwise) and pitch (radians, up positive).
    pub rest_yaw: f64,
    /// See `rest_yaw`.
    pub rest_pitch: f64,
    /// The head's share of a gaze shift in yaw, (0, 1].
    pub gain_yaw: f64,
    /// The head's share of a gaze shift in pitch, (0, 1].
    pub gain_pitch: f64,
    /// The eyes' elevation about the head's axis, degrees, negative below.
    pub pitch_offset_deg: f64,
    /// The eyes' azimuth about the head's axis, degrees, counter-clockwise about `up`.
    #[serde(default)]
    pub yaw_offset_deg: f64,
    /// The head's fitted scatter about where it points while the eyes fixate a target
    /// (σ_h, degrees; tracker noise included), when the model was calibrated. The eyes'
    /// spread about the model's line is then [`SCATTER_TO_SPREAD`] · σ_h / gain on each axis,
    /// within bounds ([`HeadEyeModel::gaze_sd_axes_deg`]).
    #[serde(default)]
    pub head_sd_deg: Option<f64>,
}

/// The eyes' spread about the model's line of sight, in units of the head's fitted scatter
/// over the gain: with `none` at 2 σ, a fixation is scored a fixation out to 4 σ_h / gain
/// from the target's outline, about 99.97 % of a Gaussian scatter.
pub const SCATTER_TO_SPREAD: f64 = 2.0;
/// The least spread the fitted scatter may set, degrees.
pub const MIN_GAZE_SD_DEG: f64 = 3.0;
/// The most, as a multiple of the configured spread (`--gaze-sd-deg`). Chosen between 1 (the
/// configured spread a ceiling, on both axes) and 2 on the selection draws (docs/evaluation.md).
pub const MAX_SPREAD_FACTOR: f64 = 2.0;

impl Default for HeadEyeModel {
    fn default() -> Self {
        HeadEyeModel::identity()
    }
}

/// The gains and offsets [`HeadEyeModel::calibrate`] tries first.
const GAINS_YAW: [f64; 6] = [0.5, 0.6, 0.7, 0.8, 0.9, 1.0];
const GAINS_PITCH: [f64; 7] = [0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0];
const PITCH_OFFSETS_DEG: [f64; 7] = [-20.0, -15.0, -10.0, -5.0, 0.0, 5.0, 10.0];
const YAW_OFFSETS_DEG: [f64; 5] = [-8.0, -4.0, 0.0, 4.0, 8.0];
/// The bounds of the search. The eyes' azimuth about the head's axis stays within
/// `MAX_YAW_OFFSET_DEG` (people centre their eyes in azimuth; a larger offset maps a cluster
/// of head directions onto the wrong target).
const MIN_GAIN: f64 = 0.3;
const MAX_PITCH_OFFSET_DEG: f64 = 30.0;
const MAX_YAW_OFFSET_DEG: f64 = 10.0;
/// Calibration's prior: the objective (a mean log-likelihood per frame, nats) loses this much
/// per unit of gain below 1. Chosen among 0, 0.2 and 0.5 (docs/evaluation.md).
const PRIOR_PER_GAIN: f64 = 0.2;
/// Calibration uses at most this many frames (evenly spaced).
pub(crate) const CALIBRATION_FRAMES: usize = 800;
/// EM iterations of [`fixation_likelihood`] per candidate model.
const EM_ITERATIONS: usize = 10;
/// The smallest head scatter about a fixation [`fixation_likelihood`] fits, degrees.
const MIN_HEAD_SD_DEG: f64 = 0.5;
/// The largest, degrees: a head scattered wider than this about where it points is not
/// fixating anything. Without the bound, a noisy, glitchy head (heavy tails the Gaussian
/// `none` does not fit) is explained best by one wide "fixation" placed anywhere, the
/// offsets run to their bounds and the tracker follows that model (family draw 1042: σ_h
/// 11.9°, κ 0.25; bounded at 8°, κ 0.89).
const MAX_HEAD_SD_DEG: f64 = 8.0;
/// The least share of the calibration frames the fitted model must explain as fixations on
/// the targets; below it the calibration keeps the identity.
const MIN_FIXATION_SHARE: f64 = 0.1;

impl HeadEyeModel {
    /// The eyes look where the head points.
    pub fn identity() -> Self {
        HeadEyeModel {
            up: [0.0, 0.0, 1.0],
            rest_yaw: 0.0,
            rest_pitch: 0.0,
            gain_yaw: 1.0,
            gain_pitch: 1.0,
            pitch_offset_deg: 0.0,
            yaw_offset_deg: 0.0,
            head_sd_deg: None,
        }
    }

    /// The eyes' spread about the model's line in yaw and in pitch, degrees, for a configured
    /// spread of `configured`: a calibrated model propagates the head's fitted scatter through
    /// each axis' gain, `SCATTER_TO_SPREAD · σ_h / gain`, at least [`MIN_GAZE_SD_DEG`] and at
    /// most [`MAX_SPREAD_FACTOR`] times `configured` (a head that makes a third of each vertical
    /// shift triples its noise in the eyes' pitch); without a calibration, `configured` on both.
    pub fn gaze_sd_axes_deg(&self, configured: f64) -> (f64, f64) {
        match self.head_sd_deg {
            Some(h) => {
                // (not `clamp`: a configured spread under 1.5° puts the ceiling below the floor)
                let axis = |gain: f64| {
                    (SCATTER_TO_SPREAD * h / gain.max(MIN_GAIN))
                        .max(MIN_GAZE_SD_DEG)
                        .min(MAX_SPREAD_FACTOR * configured)
                };
                (axis(self.gain_yaw), axis(self.gain_pitch))
            }
            None => (configured, configured),
        }
    }

    /// How much of the way from the line of sight `sight` to the direction `to` (unit
    /// vectors) lies along yaw and along pitch: the shares of the squared angle, summing to 1.
    pub(crate) fn axis_shares(&self, sight: &Vector3<f64>, to: &Vector3<f64>) -> (f64, f64) {
        let basis = self.basis();
        let (ys, ps) = Self::angles(&basis, sight);
        let (yt, pt) = Self::angles(&basis, to);
        let dy = wrap_pi(yt - ys) * ps.cos();
        let dp = pt - ps;
        let n = dy * dy + dp * dp;
        if n <= 1e-18 { (0.5, 0.5) } else { (dy * dy / n, dp * dp / n) }
    }

    /// Whether the model is the identity (the eyes look where the head points).
    pub fn is_identity(&self) -> bool {
        self.gain_yaw == 1.0 && self.gain_pitch == 1.0 && self.pitch_offset_deg == 0.0 && self.yaw_offset_deg == 0.0
    }

    /// Two unit vectors completing `up` to a right-handed basis (`e1`, `e2`, `up`).
    fn basis(&self) -> Basis {
        let up = Vector3::from(self.up).try_normalize(1e-9).unwrap_or_else(Vector3::z);
        // the world axis most perpendicular to up
        let axis = [Vector3::x(), Vector3::y(), Vector3::z()]
            .into_iter()
            .min_by(|a, b| a.dot(&up).abs().total_cmp(&b.dot(&up).abs()))
            .unwrap_or_else(Vector3::x);
        let e1 = (axis - up * axis.dot(&up)).normalize();
        (e1, up.cross(&e1), up)
    }

    /// Yaw and pitch of a unit direction in the basis (`e1`, `e2`, `up`).
    fn angles(basis: &Basis, d: &Vector3<f64>) -> (f64, f64) {
        let (e1, e2, up) = basis;
        (d.dot(e2).atan2(d.dot(e1)), d.dot(up).clamp(-1.0, 1.0).asin())
    }

    fn direction(basis: &Basis, yaw: f64, pitch: f64) -> Vector3<f64> {
        let (e1, e2, up) = basis;
        (e1 * yaw.cos() + e2 * yaw.sin()) * pitch.cos() + up * pitch.sin()
    }

    /// The eyes' yaw and pitch for the head's.
    fn gaze_angles(&self, yaw: f64, pitch: f64) -> (f64, f64) {
        let dy = wrap_pi(yaw - self.rest_yaw);
        let yaw = self.rest_yaw + dy / self.gain_yaw + self.yaw_offset_deg.to_radians();
        let pitch =
            (self.rest_pitch + (pitch - self.rest_pitch) / self.gain_pitch + self.pitch_offset_deg.to_radians())
                .clamp(-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2);
        (yaw, pitch)
    }

    /// The eyes' line of sight (unit) for the head's.
    pub fn gaze(&self, head: &Vector3<f64>) -> Vector3<f64> {
        if self.is_identity() {
            return *head;
        }
        let basis = self.basis();
        let (yaw, pitch) = Self::angles(&basis, head);
        let (yaw, pitch) = self.gaze_angles(yaw, pitch);
        Self::direction(&basis, yaw, pitch)
    }

    /// The pose that looks along the eyes' line of sight: the head pose turned by the least
    /// rotation that takes the head's axis (+z of H) onto [`gaze`](Self::gaze), the position
    /// kept. This is what the attention map grows by once the model is calibrated, so that the
    /// map, and the mixture fitted to it, show where the eyes went rather than where the head
    /// pointed. A frame without a pose, and the identity model, give the pose unchanged.
    pub fn eyes_pose(&self, pose: &HeadPose) -> HeadPose {
        let Some(world_from_head) = pose.world_from_head.filter(|_| !self.is_identity()) else {
            return *pose;
        };
        let head = world_from_head.rotation * crate::math::Vec3::z();
        let sight = self.gaze(&head.cast::<f64>()).cast::<crate::math::Real>();
        // a line of sight opposite the head's axis (a head turned far from its rest, a low
        // gain) has no least rotation: the head's pose is kept
        let turn =
            crate::math::UnitQuat::rotation_between(&head, &sight).unwrap_or_else(crate::math::UnitQuat::identity);
        let rotation = turn * world_from_head.rotation;
        HeadPose::new(pose.timestamp_ns, crate::math::Iso3::from_parts(world_from_head.translation, rotation))
    }

    /// Fits the model to `poses` (no labels): the up direction and the rest direction from
    /// the head poses, then the gains and offsets, from a grid and a pattern search, that
    /// maximise the likelihood of the head's angles under [`fixation_likelihood`] less a small
    /// prior towards gains of 1. Returns the identity without targets or valid poses.
    pub fn calibrate(poses: &[HeadPose], targets: &[NamedTarget]) -> HeadEyeModel {
        let frames: Vec<(Vector3<f64>, Vector3<f64>, Vector3<f64>)> = poses
            .iter()
            .filter_map(|p| p.world_from_head.as_ref())
            .map(|iso| {
                let r = iso.rotation.to_rotation_matrix().matrix().cast::<f64>();
                (iso.translation.vector.cast::<f64>(), r * Vector3::z(), -(r * Vector3::y()))
            })
            .collect();
        if targets.is_empty() || frames.is_empty() {
            return HeadEyeModel::identity();
        }
        let step = frames.len().div_ceil(CALIBRATION_FRAMES).max(1);
        let frames: Vec<_> = frames.into_iter().step_by(step).collect();
        let mut model = HeadEyeModel { up: estimate_up(&frames).into(), ..HeadEyeModel::identity() };
        let basis = model.basis();
        let heads: Vec<(f64, f64)> = frames.iter().map(|f| Self::angles(&basis, &f.1)).collect();
        // the rest direction: the circular mean of yaw, the mean of pitch
        let (mut s, mut c, mut p) = (0.0, 0.0, 0.0);
        for &(yaw, pitch) in &heads {
            s += yaw.sin();
            c += yaw.cos();
            p += pitch;
        }
        model.rest_yaw = s.atan2(c);
        model.rest_pitch = p / frames.len() as f64;
        // per frame and target, what does not depend on the model: the yaw and pitch of the
        // direction from the eye to the target's centre, and the target's angular radius (its
        // extent across that direction, averaged over the two axes across it)
        let regions: Vec<Region> = targets.iter().map(|t| Region::of_target(t, 0)).collect();
        let seen: Vec<Seen> = frames
            .iter()
            .flat_map(|(eye, _, _)| {
                regions.iter().map(move |r| {
                    let to = r.mean - eye;
                    let distance = to.norm().max(1e-6);
                    let a = to / distance;
                    let across = r.covariance.trace() - (a.transpose() * r.covariance * a)[(0, 0)];
                    let (yaw, pitch) = Self::angles(&basis, &a);
                    Seen { yaw, pitch, radius: (r.extent * (across / 2.0).max(0.0).sqrt()).atan2(distance) }
                })
            })
            .collect();
        // `none` cannot be sharper than a fixation: its variance per axis is at least that of
        // a fixation on a target of the median angular size with the least head scatter (else
        // a head held level, as when every target is at eye height and the poses are clean, is
        // explained best by `none` and the offsets are left to chance)
        let mut radii: Vec<f64> = seen.iter().map(|t| t.radius).collect();
        let mid = radii.len() / 2;
        let median_radius = if radii.is_empty() { 0.0 } else { *radii.select_nth_unstable_by(mid, f64::total_cmp).1 };
        let floor = MIN_HEAD_SD_DEG.to_radians().powi(2) + median_radius.powi(2) / 4.0;
        let background = head_spread(&heads, &model, floor);
        // a gain can only be told from the data along an axis on which the targets lie apart
        // (further than they are wide): with every target at one pitch, a pitch gain and a pitch
        // offset predict the same head, and a low gain would only amplify the head's noise
        let (free_yaw, free_pitch) = identifiable_axes(&seen, regions.len(), median_radius);
        let gains_yaw: &[f64] = if free_yaw { &GAINS_YAW } else { &[1.0] };
        let gains_pitch: &[f64] = if free_pitch { &GAINS_PITCH } else { &[1.0] };
        let objective = |m: &HeadEyeModel, scratch: &mut Scratch| {
            fixation_likelihood(m, &heads, &seen, &background, scratch)
                - PRIOR_PER_GAIN * ((1.0 - m.gain_yaw) + (1.0 - m.gain_pitch))
        };
        let new_scratch = || Scratch::new(heads.len(), regions.len());
        // the grid, in parallel (one scratch per worker); the first best in grid order wins,
        // so the fit does not depend on the number of threads
        let grid: Vec<HeadEyeModel> = std::iter::once(model)
            .chain(gains_yaw.iter().flat_map(|&gain_yaw| {
                gains_pitch.iter().flat_map(move |&gain_pitch| {
                    PITCH_OFFSETS_DEG.iter().flat_map(move |&pitch_offset_deg| {
                        YAW_OFFSETS_DEG.iter().map(move |&yaw_offset_deg| HeadEyeModel {
                            gain_yaw,
                            gain_pitch,
                            pitch_offset_deg,
                            yaw_offset_deg,
                            ..model
                        })
                    })
                })
            }))
            .collect();
        #[cfg(feature = "rayon")]
        let scores: Vec<f64> = {
            use rayon::prelude::*;
            grid.par_iter().map_init(new_scratch, |scratch, m| objective(m, scratch)).collect()
        };
        #[cfg(not(feature = "rayon"))]
        let scores: Vec<f64> = {
            let mut scratch = new_scratch();
            grid.iter().map(|m| objective(m, &mut scratch)).collect()
        };
        let mut best = (scores[0], grid[0]);
        for (&o, &m) in scores.iter().zip(&grid) {
            if o > best.0 {
                best = (o, m);
            }
        }
        let mut scratch = new_scratch();
        let mut score = |m: &HeadEyeModel| objective(m, &mut scratch);
        // then a pattern search about the best grid point, halving the steps
        let (mut gain_step, mut degree_step) = (0.05, 2.5);
        for _ in 0..4 {
            let mut improved = true;
            let mut rounds = 0;
            while improved && rounds < 12 {
                improved = false;
                rounds += 1;
                let m = best.1;
                let moves = [
                    HeadEyeModel { gain_yaw: (m.gain_yaw + gain_step).min(1.0), ..m },
                    HeadEyeModel { gain_yaw: (m.gain_yaw - gain_step).max(MIN_GAIN), ..m },
                    HeadEyeModel { gain_pitch: (m.gain_pitch + gain_step).min(1.0), ..m },
                    HeadEyeModel { gain_pitch: (m.gain_pitch - gain_step).max(MIN_GAIN), ..m },
                    HeadEyeModel {
                        pitch_offset_deg: (m.pitch_offset_deg + degree_step).min(MAX_PITCH_OFFSET_DEG),
                        ..m
                    },
                    HeadEyeModel {
                        pitch_offset_deg: (m.pitch_offset_deg - degree_step).max(-MAX_PITCH_OFFSET_DEG),
                        ..m
                    },
                    HeadEyeModel { yaw_offset_deg: (m.yaw_offset_deg + degree_step).min(MAX_YAW_OFFSET_DEG), ..m },
                    HeadEyeModel { yaw_offset_deg: (m.yaw_offset_deg - degree_step).max(-MAX_YAW_OFFSET_DEG), ..m },
                ];
                for m in moves {
                    if (!free_yaw && m.gain_yaw != 1.0) || (!free_pitch && m.gain_pitch != 1.0) {
                        continue;
                    }
                    let o = score(&m);
                    if o > best.0 + 1e-9 {
                        best = (o, m);
                        improved = true;
                    }
                }
            }
            gain_step /= 2.0;
            degree_step /= 2.0;
        }
        let mut fitted = best.1;
        let mut scratch = new_scratch();
        fixation_likelihood(&fitted, &heads, &seen, &background, &mut scratch);
        // a model under which the eyes fixate the targets in almost no frame has found no
        // fixations, only a second background: the eyes are then taken to look where the
        // head points
        let fixating = 1.0 - scratch.weights[regions.len()];
        if fixating < MIN_FIXATION_SHARE {
            return HeadEyeModel {
                up: model.up,
                rest_yaw: model.rest_yaw,
                rest_pitch: model.rest_pitch,
                ..HeadEyeModel::identity()
            };
        }
        fitted.head_sd_deg = Some(scratch.head_var.sqrt().to_degrees());
        fitted
    }
}

/// Up, from frames of (eye, head's line of sight, head's up): a level head's right axis is
/// horizontal whatever its yaw and pitch, so up is the direction most perpendicular to the
/// right axes (the scatter matrix's least eigenvector), on the side of the heads' up axes. A
/// world axis within 15° is taken as up (most worlds have one; heads tilt a little).
pub(crate) fn estimate_up(frames: &[(Vector3<f64>, Vector3<f64>, Vector3<f64>)]) -> Vector3<f64> {
    let scatter = frames.iter().fold(Matrix3::zeros(), |acc, (_, head, up)| {
        let right = up.cross(head);
        acc + right * right.transpose()
    });
    let eigen = scatter.symmetric_eigen();
    let least = eigen.eigenvalues.imin();
    let mean_up = frames.iter().map(|f| f.2).sum::<Vector3<f64>>();
    let mut up = eigen.eigenvectors.column(least).into_owned();
    if up.dot(&mean_up) < 0.0 {
        up = -up;
    }
    let mut up = up.try_normalize(1e-9).unwrap_or_else(Vector3::z);
    for axis in [Vector3::x(), Vector3::y(), Vector3::z()] {
        for axis in [axis, -axis] {
            if up.dot(&axis) > 15f64.to_radians().cos() {
                up = axis;
            }
        }
    }
    up
}

/// Whether the targets lie apart in yaw and in pitch as seen from the eye: the median over
/// frames of the targets' spread (standard deviation of their directions' angles) exceeds
/// `radius`, the median angular radius of a target. One target is apart on neither axis.
fn identifiable_axes(seen: &[Seen], targets: usize, radius: f64) -> (bool, bool) {
    if targets < 2 || seen.is_empty() {
        return (false, false);
    }
    let spread = |angle: &dyn Fn(&Seen) -> f64| {
        let mut per_frame: Vec<f64> = seen
            .chunks_exact(targets)
            .map(|frame| {
                // yaw about the frame's first target, so that ±π does not split a cluster
                let a: Vec<f64> = frame.iter().map(|t| wrap_pi(angle(t) - angle(&frame[0]))).collect();
                let m = a.iter().sum::<f64>() / a.len() as f64;
                (a.iter().map(|x| (x - m).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
            })
            .collect();
        let mid = per_frame.len() / 2;
        *per_frame.select_nth_unstable_by(mid, f64::total_cmp).1
    };
    let yaw = spread(&|t: &Seen| t.yaw);
    let pitch = spread(&|t: &Seen| t.pitch);
    (yaw > radius, pitch > radius)
}

/// A target as seen from one frame's eye: the yaw and pitch of the direction to its centre and
/// its angular radius, radians.
#[derive(Debug, Clone, Copy)]
struct Seen {
    yaw: f64,
    pitch: f64,
    radius: f64,
}

/// The head's own spread, the background of [`fixation_likelihood`]: per frame, the density of
/// its angles under a Gaussian with the angles' mean (the rest direction) and variances, each
/// at least `floor` (rad²).
fn head_spread(heads: &[(f64, f64)], rest: &HeadEyeModel, floor: f64) -> Vec<f64> {
    let offset = |&(yaw, pitch): &(f64, f64)| (wrap_pi(yaw - rest.rest_yaw) * pitch.cos(), pitch - rest.rest_pitch);
    let n = heads.len().max(1) as f64;
    let (vy, vp) = heads.iter().map(offset).fold((0.0, 0.0), |(a, b), (dy, dp)| (a + dy * dy, b + dp * dp));
    let floor = floor.max(1e-6);
    let (vy, vp) = ((vy / n).max(floor), (vp / n).max(floor));
    heads.iter().map(offset).map(|(dy, dp)| gaussian_2d(dy, dp, vy, vp)).collect()
}

fn gaussian_2d(dx: f64, dy: f64, vx: f64, vy: f64) -> f64 {
    (-0.5 * (dx * dx / vx + dy * dy / vy)).exp() / (std::f64::consts::TAU * (vx * vy).sqrt())
}

/// Buffers of [`fixation_likelihood`], laid out once per calibration.
struct Scratch {
    /// Per frame and target: the head's offset (yaw · cos pitch, pitch) from where it would
    /// point while the eyes fixate the target's centre.
    residuals: Vec<(f64, f64)>,
    posterior: Vec<f64>,
    weights: Vec<f64>,
    totals: Vec<f64>,
    /// σ_h² of the last [`fixation_likelihood`], rad².
    head_var: f64,
}

impl Scratch {
    fn new(frames: usize, targets: usize) -> Scratch {
        Scratch {
            residuals: vec![(0.0, 0.0); frames * targets],
            posterior: vec![0.0; targets + 1],
            weights: vec![0.0; targets + 1],
            totals: vec![0.0; targets + 1],
            head_var: 0.0,
        }
    }
}

/// The mean log-likelihood per frame of the head's angles under `m` as a mixture. While the
/// eyes fixate target T, the head points at `rest + gain · (T − offset − rest)` (the inverse
/// of [`HeadEyeModel::gaze`]), scattered by a Gaussian of variance σ_h² plus the target's
/// spread, `(gain · radius)² / 4` per axis (a disc seen uniformly, shrunk by the gain); the
/// rest of the time (`none`) the head's angles follow its own spread, `background`. The
/// components' weights and σ_h are fitted by EM. The background is what makes this a fair
/// test: a model wins only by explaining the head's directions better than the head's own
/// spread does, so it cannot win by pulling every target towards where the head rests.
fn fixation_likelihood(
    m: &HeadEyeModel,
    heads: &[(f64, f64)],
    seen: &[Seen],
    background: &[f64],
    scratch: &mut Scratch,
) -> f64 {
    let n = seen.len() / heads.len().max(1);
    let (oy, op) = (m.yaw_offset_deg.to_radians(), m.pitch_offset_deg.to_radians());
    for ((&(yaw, pitch), seen), res) in
        heads.iter().zip(seen.chunks_exact(n)).zip(scratch.residuals.chunks_exact_mut(n))
    {
        for (t, r) in seen.iter().zip(res.iter_mut()) {
            let py = m.rest_yaw + m.gain_yaw * wrap_pi(t.yaw - oy - m.rest_yaw);
            let pp = m.rest_pitch + m.gain_pitch * (t.pitch - op - m.rest_pitch);
            *r = (wrap_pi(yaw - py) * pitch.cos(), pitch - pp);
        }
    }
    let Scratch { residuals, posterior, weights, totals, head_var } = scratch;
    let (gy2, gp2) = (m.gain_yaw.powi(2), m.gain_pitch.powi(2));
    weights.fill(1.0 / (n + 1) as f64);
    let mut s2 = 3f64.to_radians().powi(2);
    let mut log_likelihood = 0.0;
    for _ in 0..EM_ITERATIONS {
        totals.fill(0.0);
        let (mut squares, mut count) = (0.0, 0.0);
        log_likelihood = 0.0;
        for ((res, seen), bg) in residuals.chunks_exact(n).zip(seen.chunks_exact(n)).zip(background) {
            for (j, (&(dy, dp), t)) in res.iter().zip(seen).enumerate() {
                let spread = t.radius * t.radius / 4.0;
                let (vy, vp) = (s2 + gy2 * spread, s2 + gp2 * spread);
                posterior[j] = weights[j] * gaussian_2d(dy, dp, vy, vp);
            }
            posterior[n] = weights[n] * bg;
            let z = posterior.iter().sum::<f64>().max(1e-300);
            log_likelihood += z.ln();
            for (j, p) in posterior.iter().enumerate() {
                let w = p / z;
                totals[j] += w;
                if j < n {
                    // σ_h's update, the targets' own spread taken out
                    let ((dy, dp), spread) = (res[j], seen[j].radius * seen[j].radius / 4.0);
                    squares += w * (dy * dy + dp * dp - (gy2 + gp2) * spread);
                    count += 2.0 * w;
                }
            }
        }
        let sum: f64 = totals.iter().sum();
        for (w, t) in weights.iter_mut().zip(totals.iter()) {
            *w = (t / sum).max(1e-6);
        }
        s2 = (squares / count.max(1e-12))
            .clamp(MIN_HEAD_SD_DEG.to_radians().powi(2), MAX_HEAD_SD_DEG.to_radians().powi(2));
    }
    *head_var = s2;
    log_likelihood / heads.len() as f64
}

/// A right-handed basis (`e1`, `e2`, `up`).
type Basis = (Vector3<f64>, Vector3<f64>, Vector3<f64>);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_identity_leaves_the_line_of_sight_alone_and_gains_widen_it_about_the_rest() {
        let d = Vector3::new(0.6, 0.8, 0.0);
        assert_eq!(HeadEyeModel::identity().gaze(&d), d);
        // rest straight ahead along +x (yaw 0 in the basis of up = z: e1 = x, e2 = y)
        let m = HeadEyeModel { gain_yaw: 0.5, gain_pitch: 1.0, ..HeadEyeModel::identity() };
        let head = Vector3::new(20f64.to_radians().cos(), 20f64.to_radians().sin(), 0.0);
        let g = m.gaze(&head);
        // the head turned 20° of a 40° shift
        assert!((g.y.atan2(g.x).to_degrees() - 40.0).abs() < 1e-9, "{g:?}");
        // a pitch offset lowers the line of sight
        let m = HeadEyeModel { pitch_offset_deg: -10.0, ..HeadEyeModel::identity() };
        let g = m.gaze(&Vector3::x());
        assert!((g.z.asin().to_degrees() + 10.0).abs() < 1e-9);
    }

    #[test]
    fn the_eyes_pose_looks_along_the_models_line_of_sight_from_the_heads_position() {
        use crate::math::{Iso3, UnitQuat, Vec3};
        // a head at (1, 2, 1.5) turned 20° left of +x and 5° down (H's +z is its axis)
        let (yaw, pitch) = (20f32.to_radians(), (-5f32).to_radians());
        let axis = Vec3::new(yaw.cos() * pitch.cos(), yaw.sin() * pitch.cos(), pitch.sin());
        let rotation = UnitQuat::rotation_between(&Vec3::z(), &axis).unwrap();
        let head = HeadPose::new(7, Iso3::from_parts(nalgebra::Translation3::new(1.0, 2.0, 1.5), rotation));
        let m = HeadEyeModel { gain_yaw: 0.5, gain_pitch: 0.8, pitch_offset_deg: -10.0, ..HeadEyeModel::identity() };
        let eyes = m.eyes_pose(&head);
        assert_eq!(eyes.timestamp_ns, 7);
        let (h, e) = (head.world_from_head.unwrap(), eyes.world_from_head.unwrap());
        assert_eq!(e.translation, h.translation);
        // the eyes' yaw doubles the head's 20° (rest along +x); their pitch is −5 / 0.8 − 10
        let sight = eyes.line_of_sight().unwrap().cast::<f64>();
        assert!((sight.y.atan2(sight.x).to_degrees() - 40.0).abs() < 1e-3, "{sight:?}");
        assert!((sight.z.asin().to_degrees() - (-5.0 / 0.8 - 10.0)).abs() < 1e-3, "{sight:?}");
        assert!((sight - m.gaze(&axis.cast::<f64>())).norm() < 1e-6);
        // the least rotation: the head's right axis stays perpendicular to the turn's axis
        let turn_axis = axis.cross(&(e.rotation * Vec3::z())).normalize();
        let moved = (e.rotation * Vec3::x()) - (h.rotation * Vec3::x());
        assert!(moved.dot(&turn_axis).abs() < 1e-5);
        // the identity and a frame without a pose are left alone
        assert_eq!(HeadEyeModel::identity().eyes_pose(&head), head);
        assert_eq!(m.eyes_pose(&HeadPose::no_pose(3)), HeadPose::no_pose(3));
    }

    const EYE: Vector3<f64> = Vector3::new(0.0, 0.0, 1.2);

    /// The unit direction of yaw and pitch (degrees) about +z, yaw 0 along +y.
    fn dir(yaw: f64, pitch: f64) -> Vector3<f64> {
        let (y, p) = (yaw.to_radians(), pitch.to_radians());
        Vector3::new(-y.sin() * p.cos(), y.cos() * p.cos(), p.sin())
    }

    /// A sphere of `radius` at `distance` from the eye in the direction (`yaw`, `pitch`).
    fn sphere(name: String, (yaw, pitch): (f64, f64), distance: f64, radius: f64) -> NamedTarget {
        let center = (EYE + dir(yaw, pitch) * distance).into();
        NamedTarget { name, shape: crate::TargetShape::Sphere { center, radius }, action: None }
    }

    /// `frames` head poses at 30 Hz from [`EYE`] fixating `fixations` (yaw and pitch, degrees) in
    /// turn, `per` frames each, stepping `stride` through the list; the head makes `gains` of each
    /// shift from straight ahead (+y). Also where the eyes looked, per frame.
    fn fixating(
        fixations: &[(f64, f64)],
        frames: u64,
        (per, stride): (usize, usize),
        gains: (f64, f64),
    ) -> (Vec<HeadPose>, Vec<Vector3<f64>>) {
        let e = EYE.cast::<f32>();
        (0..frames)
            .map(|k| {
                let (yaw, pitch) = fixations[(k as usize / per * stride) % fixations.len()];
                let head = dir(gains.0 * yaw, gains.1 * pitch).cast::<f32>();
                let iso = crate::look_at(e, e + head, crate::math::Vec3::z()).unwrap();
                (HeadPose::new(k * 33_333_333, iso), dir(yaw, pitch))
            })
            .unzip()
    }

    /// A seated person looking at five small targets in turn, the head making `gains` of each
    /// shift from straight ahead (+y).
    fn undershooting_session(gains: (f64, f64)) -> (Vec<HeadPose>, Vec<NamedTarget>, Vec<Vector3<f64>>) {
        let angles = [(-30.0, -10.0), (-15.0, 5.0), (0.0, -20.0), (15.0, 0.0), (30.0, -12.0)];
        let targets = angles.iter().enumerate().map(|(j, &a)| sphere(format!("t{j}"), a, 1.0, 0.03)).collect();
        let (poses, truth) = fixating(&angles, 600, (20, 3), gains);
        (poses, targets, truth)
    }

    #[test]
    fn calibration_recovers_the_heads_share_of_gaze_shifts() {
        for gains in [(0.7, 0.8), (1.0, 1.0), (0.6, 0.5)] {
            let (poses, targets, truth) = undershooting_session(gains);
            let m = HeadEyeModel::calibrate(&poses, &targets);
            assert!((m.gain_yaw - gains.0).abs() <= 0.05, "{gains:?}: {m:?}");
            assert!((m.gain_pitch - gains.1).abs() <= 0.15, "{gains:?}: {m:?}");
            // the model's line of sight lands within a few degrees of where the eyes looked
            let worst = poses
                .iter()
                .zip(&truth)
                .map(|(p, t)| {
                    let iso = p.world_from_head.unwrap();
                    let head = (iso.rotation * crate::math::Vec3::z()).cast::<f64>();
                    m.gaze(&head).angle(t).to_degrees()
                })
                .fold(0.0, f64::max);
            assert!(worst < 3.0, "{gains:?}: {worst:.1}° ({m:?})");
        }
        // no targets, no poses: the identity
        let (poses, _, _) = undershooting_session((0.7, 0.7));
        assert!(HeadEyeModel::calibrate(&poses, &[]).is_identity());
        assert!(HeadEyeModel::calibrate(&[], &[]).is_identity());
    }

    #[test]
    fn a_large_near_target_does_not_swallow_the_calibration() {
        // a 56 cm sphere 0.6 m ahead and below (about 50° across) beside four small targets
        // 2 m away: rotating every line of sight onto the large one lands the eyes "on a
        // target" in most frames, but explains the head's directions worse than the true model
        let small = [(-35.0, 5.0), (-12.0, 15.0), (14.0, 8.0), (38.0, -5.0)];
        let mut targets: Vec<NamedTarget> =
            small.iter().enumerate().map(|(j, &a)| sphere(format!("small{j}"), a, 2.0, 0.04)).collect();
        targets.push(sphere("large".into(), (0.0, -30.0), 0.6, 0.28));
        let fixations = [small[0], small[1], (0.0, -30.0), small[2], small[3], (0.0, -30.0)];
        let gains = (0.7, 0.6);
        let (poses, truth) = fixating(&fixations, 900, (25, 5), gains);
        let m = HeadEyeModel::calibrate(&poses, &targets);
        assert!((m.gain_yaw - gains.0).abs() <= 0.1, "{m:?}");
        assert!((m.gain_pitch - gains.1).abs() <= 0.15, "{m:?}");
        // the eyes' line reaches each small target in the frames that fixate it
        let hits = poses
            .iter()
            .zip(&truth)
            .filter(|(p, t)| {
                let head = (p.world_from_head.unwrap().rotation * crate::math::Vec3::z()).cast::<f64>();
                m.gaze(&head).angle(t).to_degrees() < 4.0
            })
            .count();
        assert!(hits as f64 > 0.9 * poses.len() as f64, "{hits} of {} ({m:?})", poses.len());
    }

    #[test]
    fn a_head_that_looks_away_is_not_explained_by_one_wide_fixation() {
        // four targets 1 m away in a 55° arc below eye level, the head making 0.77 of each
        // shift in yaw and 0.61 in pitch, its angles jittered by slowly wandering noise (4° per
        // axis), and a fifth of the time spent looking at unnamed things up and to the side:
        // the head's directions are not one Gaussian about its mean, and one wide "fixation"
        // (σ_h ≈ 12°, the offsets at their bounds) reaching from a target to those looks
        // explains them better than the true model with its prior cost of the low gains
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal};
        let angles = [(-30.0, -33.0), (-12.0, -33.0), (1.0, -24.0), (23.0, -40.0)];
        let targets: Vec<NamedTarget> =
            angles.iter().enumerate().map(|(j, &a)| sphere(format!("t{j}"), a, 1.0, 0.06)).collect();
        let away = [(57.0, -15.0), (12.0, 2.0)];
        let visits =
            [angles[0], angles[3], angles[1], away[0], angles[2], angles[0], angles[3], away[1], angles[1], angles[2]];
        let gains = (0.77, 0.61);
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        let unit = Normal::new(0.0, 1.0).unwrap();
        let (rho, sd) = (0.95f64, 4.0);
        let mut wander = (0.0, 0.0);
        let e = EYE.cast::<f32>();
        let poses: Vec<HeadPose> = (0..3600u64)
            .map(|k| {
                let (yaw, pitch) = visits[(k as usize / 45) % visits.len()];
                let innovation = (1.0 - rho * rho).sqrt() * sd;
                wander.0 = rho * wander.0 + innovation * unit.sample(&mut rng);
                wander.1 = rho * wander.1 + innovation * unit.sample(&mut rng);
                let (hy, hp) = (gains.0 * yaw + wander.0, gains.1 * pitch + wander.1);
                let iso = crate::look_at(e, e + dir(hy, hp).cast::<f32>(), crate::math::Vec3::z()).unwrap();
                HeadPose::new(k * 33_333_333, iso)
            })
            .collect();
        let m = HeadEyeModel::calibrate(&poses, &targets);
        assert!(m.head_sd_deg.unwrap() <= MAX_HEAD_SD_DEG, "{m:?}");
        // where the head rests for each target, the model's line of sight finds the target
        for &(yaw, pitch) in &angles {
            let miss = m.gaze(&dir(gains.0 * yaw, gains.1 * pitch)).angle(&dir(yaw, pitch)).to_degrees();
            assert!(miss < 5.0, "({yaw}, {pitch}): {miss:.1}° ({m:?})");
        }
    }

    #[test]
    fn a_head_that_never_fixates_the_targets_keeps_the_identity() {
        // the targets ahead, the head only ever turned far to the side (looking at unnamed
        // things), with a few degrees of noise: no model explains its directions as fixations
        // on the targets, and a model that explains a handful of frames is no calibration
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal};
        let angles = [(-20.0, -10.0), (0.0, -20.0), (20.0, -5.0)];
        let targets: Vec<NamedTarget> =
            angles.iter().enumerate().map(|(j, &a)| sphere(format!("t{j}"), a, 1.0, 0.05)).collect();
        let elsewhere = [(100.0, 10.0), (130.0, -15.0), (160.0, 20.0)];
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        let noise = Normal::new(0.0, 3.0).unwrap();
        let e = EYE.cast::<f32>();
        let poses: Vec<HeadPose> = (0..1800u64)
            .map(|k| {
                let (yaw, pitch) = elsewhere[(k as usize / 60) % elsewhere.len()];
                let (hy, hp) = (yaw + noise.sample(&mut rng), pitch + noise.sample(&mut rng));
                let iso = crate::look_at(e, e + dir(hy, hp).cast::<f32>(), crate::math::Vec3::z()).unwrap();
                HeadPose::new(k * 33_333_333, iso)
            })
            .collect();
        let m = HeadEyeModel::calibrate(&poses, &targets);
        assert!(m.is_identity(), "{m:?}");
        assert_eq!(m.head_sd_deg, None, "{m:?}");
    }

    #[test]
    fn a_head_that_aims_at_targets_level_with_the_eyes_keeps_the_identity() {
        // two 30 cm targets 2 m away, at eye height, the head turning fully onto each with no
        // noise (a clean generator, a VR headset): the head's pitch never moves, so `none`
        // must not win by being sharper than a fixation, and the pitch gain, which nothing
        // here can tell, stays 1 (a low one would amplify any pitch the head makes later)
        let fixations = [(-14.0, 0.0), (14.0, 0.0)];
        let targets: Vec<NamedTarget> =
            fixations.iter().enumerate().map(|(j, &a)| sphere(format!("t{j}"), a, 2.0, 0.15)).collect();
        let (poses, truth) = fixating(&fixations, 600, (60, 1), (1.0, 1.0));
        let m = HeadEyeModel::calibrate(&poses, &targets);
        assert_eq!(m.gain_pitch, 1.0, "{m:?}");
        assert!(m.pitch_offset_deg.abs() < 2.0 && m.yaw_offset_deg.abs() < 2.0, "{m:?}");
        assert!(m.gain_yaw > 0.9, "{m:?}");
        for (p, t) in poses.iter().zip(&truth) {
            let head = (p.world_from_head.unwrap().rotation * crate::math::Vec3::z()).cast::<f64>();
            assert!(m.gaze(&head).angle(t).to_degrees() < 2.0, "{m:?}");
        }
        // the same targets spread in pitch: the pitch gain is free again and recovered
        let fixations = [(-14.0, -12.0), (14.0, 10.0), (0.0, 0.0)];
        let targets: Vec<NamedTarget> =
            fixations.iter().enumerate().map(|(j, &a)| sphere(format!("t{j}"), a, 2.0, 0.05)).collect();
        let (poses, _) = fixating(&fixations, 600, (40, 1), (0.8, 0.6));
        let m = HeadEyeModel::calibrate(&poses, &targets);
        assert!((m.gain_pitch - 0.6).abs() <= 0.15, "{m:?}");
    }

    #[test]
    fn the_eyes_spread_follows_the_heads_scatter_through_each_gain() {
        let m = |h: Option<f64>, g: f64| HeadEyeModel {
            head_sd_deg: h,
            gain_yaw: g,
            gain_pitch: 1.0,
            ..HeadEyeModel::identity()
        };
        assert_eq!(m(None, 1.0).gaze_sd_axes_deg(6.0), (6.0, 6.0));
        // 2 · 1° / 0.5 in yaw, 2 · 1° / 1 floored at 3° in pitch
        assert_eq!(m(Some(1.0), 0.5).gaze_sd_axes_deg(6.0), (4.0, MIN_GAZE_SD_DEG));
        // 2 · 4° / 0.4 = 20° in yaw, at most twice the configured 6°; 8° in pitch
        assert_eq!(m(Some(4.0), 0.4).gaze_sd_axes_deg(6.0), (12.0, 8.0));
        // a clean head's calibration reports its small scatter
        let fixations = [(-20.0, -10.0), (15.0, 5.0), (0.0, -25.0)];
        let targets: Vec<NamedTarget> =
            fixations.iter().enumerate().map(|(j, &a)| sphere(format!("t{j}"), a, 1.5, 0.04)).collect();
        let (poses, _) = fixating(&fixations, 600, (40, 1), (0.8, 0.7));
        let c = HeadEyeModel::calibrate(&poses, &targets);
        let h = c.head_sd_deg.unwrap();
        assert!((MIN_HEAD_SD_DEG..1.5).contains(&h), "{c:?}");
    }

    #[test]
    fn a_region_is_passed_through_or_missed_by_its_angular_gap() {
        // a 20 cm cube 1 m ahead along +x: its angular radius is atan(√3 · 0.2/√12 / 1) = atan(0.1)
        let t = NamedTarget {
            name: "cube".into(),
            shape: crate::TargetShape::Box {
                center: [1.0, 0.0, 0.0],
                size: [0.2; 3],
                rotation_xyzw: [0.0, 0.0, 0.0, 1.0],
            },
            action: None,
        };
        let r = Region::of_target(&t, 0);
        let eye = Vector3::zeros();
        assert_eq!(r.gap(&eye, &Vector3::x()), Ok(1.0));
        let off = |deg: f64| Vector3::new(deg.to_radians().cos(), deg.to_radians().sin(), 0.0);
        assert!(r.gap(&eye, &off(5.0)).is_ok());
        let gap = r.gap(&eye, &off(15.0)).unwrap_err();
        assert!((gap - (15f64.to_radians() - 0.1f64.atan())).abs() < 1e-9, "{gap}");
        assert!(r.gap(&eye, &-Vector3::x()).is_err());
    }
}
