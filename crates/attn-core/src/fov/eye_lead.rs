//! The eyes lead the head: a gaze shift lands on its target while the head is still turning.
//!
//! In a natural gaze shift the eyes move first and fast (a saccade of 50–150 ms) and the head
//! follows, reaching its new orientation several hundred milliseconds later (Freedman & Sparks
//! 1997; Guitton 1992). A head pose therefore shows where attention *was going*: while the head
//! turns, the person already looks at the new target. Offline, over a whole log, the simplest
//! model of this coordination is a fixed lead: the attention of the frame at time `t` is
//! computed from the head pose at `t + lead`, interpolated between the frames around it.
//!
//! [`lead_poses`] rewrites a pose sequence that way and keeps every frame's own timestamp, so a
//! track written from it lines up with the input frame by frame. A frame whose own pose is
//! missing (a head-tracker dropout) stays missing. When the pose at `t + lead` is missing — a
//! "no pose" frame, or a gap of more than [`MAX_INTERPOLATION_GAP_S`] between two frames (a
//! dropout in a log that sends no message then) — the newest pose at or before it (back to the
//! frame's own) stands in; at the end of the log, where there is no pose `lead` ahead, the
//! newest pose of the log does.

use crate::error::{Error, Result};
use crate::fov::HeadPose;

/// Two frames further apart than this (seconds) are not interpolated between: the gap is a
/// head-tracker dropout, not a frame interval.
pub const MAX_INTERPOLATION_GAP_S: f64 = 0.5;

/// Poses advanced by `lead_s` seconds: frame `i` (at `t_i`) gets the pose at `t_i + lead_s`,
/// linearly interpolated in position and spherically in rotation between the two frames around
/// that time. `lead_s = 0` returns the poses unchanged.
///
/// `poses` must be in time order (as [`crate::run_protocol`] requires).
///
/// # Errors
/// [`Error::InvalidParameter`] when `lead_s` is negative or not finite.
pub fn lead_poses(poses: &[HeadPose], lead_s: f64) -> Result<Vec<HeadPose>> {
    let mut out = Vec::with_capacity(poses.len());
    lead_poses_into(poses, lead_s, &mut out)?;
    Ok(out)
}

/// [`lead_poses`] into `out` (cleared first), which keeps its capacity: no allocation once it
/// has held as many poses.
pub(crate) fn lead_poses_into(poses: &[HeadPose], lead_s: f64, out: &mut Vec<HeadPose>) -> Result<()> {
    if !(lead_s.is_finite() && lead_s >= 0.0) {
        return Err(Error::InvalidParameter { name: "eye_lead_s", value: lead_s, expected: "finite and ≥ 0" });
    }
    out.clear();
    let lead_ns = (lead_s * 1e9).round() as u64;
    if lead_ns == 0 {
        out.extend_from_slice(poses);
        return Ok(());
    }
    let max_gap_ns = (MAX_INTERPOLATION_GAP_S * 1e9) as u64;
    // `j`: the first frame later than the current frame's `t + lead` (non-decreasing in `i`)
    let mut j = 0usize;
    for (i, pose) in poses.iter().enumerate() {
        let Some(own) = pose.world_from_head else {
            out.push(*pose);
            continue;
        };
        let target = pose.timestamp_ns.saturating_add(lead_ns);
        j = j.max(i + 1);
        while j < poses.len() && poses[j].timestamp_ns <= target {
            j += 1;
        }
        // frames i..j lie at or before `target` (frame i's own pose among them), poses[j] after it
        let (t0, p0) = (i..j)
            .rev()
            .find_map(|k| poses[k].world_from_head.map(|p| (poses[k].timestamp_ns, p)))
            .unwrap_or((pose.timestamp_ns, own));
        // interpolate towards poses[j] when it is tracked, follows p0 with no dropout between
        // them (p0 is then poses[j − 1]) and is not a gap away
        let next = poses
            .get(j)
            .filter(|_| poses[j - 1].world_from_head.is_some())
            .and_then(|p| p.world_from_head.map(|iso| (p.timestamp_ns, iso)))
            .filter(|&(t1, _)| t1 - t0 <= max_gap_ns);
        let led = next.map_or(p0, |(t1, p1)| {
            let s = (target - t0) as f64 / (t1 - t0).max(1) as f64;
            p0.lerp_slerp(&p1, s as f32)
        });
        out.push(HeadPose::new(pose.timestamp_ns, led));
    }
    Ok(())
}

/// The time on each side over which [`settle_poses`] measures the head's angular speed, ns:
/// 0.1 s, three frames at 30 Hz (where it was chosen), and the same time at any rate, so that
/// a 10 Hz log does not blur a turn over 0.6 s nor a 90 Hz log read tracker noise as one.
pub(crate) const SPEED_WINDOW_NS: u64 = 100_000_000;

/// The eyes arrive at the end of a head turn: each frame taken while the head turns faster than
/// `speed_deg_s` is tracked from the pose where the turn ends (the first later frame slower than
/// that, within `max_s`), when that lies beyond `lead_s`; every other frame as [`lead_poses`]
/// does. The speed of a frame is the angle between the lines of sight of the furthest frames
/// within 0.1 s before and after it (at least the neighbours) over the time between them (so
/// that tracker noise of a few degrees does not read as a turn). `speed_deg_s = 0` is
/// [`lead_poses`].
///
/// # Errors
/// [`Error::InvalidParameter`] for a negative or non-finite parameter.
pub fn settle_poses(poses: &[HeadPose], lead_s: f64, speed_deg_s: f64, max_s: f64) -> Result<Vec<HeadPose>> {
    let (mut out, mut speed) = (Vec::with_capacity(poses.len()), Vec::new());
    settle_poses_into(poses, lead_s, speed_deg_s, max_s, &mut out, &mut speed)?;
    Ok(out)
}

/// [`settle_poses`] into `out` (cleared first), with `speed` as scratch: both keep their
/// capacity, so a caller that reuses them allocates nothing once they have held as many poses
/// (the live tracker's lag buffer).
pub(crate) fn settle_poses_into(
    poses: &[HeadPose],
    lead_s: f64,
    speed_deg_s: f64,
    max_s: f64,
    out: &mut Vec<HeadPose>,
    speed: &mut Vec<f64>,
) -> Result<()> {
    lead_poses_into(poses, lead_s, out)?;
    for (name, v) in [("settle_speed_deg_s", speed_deg_s), ("settle_max_s", max_s)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(Error::InvalidParameter { name, value: v, expected: "finite and ≥ 0" });
        }
    }
    if speed_deg_s == 0.0 {
        return Ok(());
    }
    let sight = |p: &HeadPose| p.world_from_head.map(|iso| iso.rotation * crate::math::Vec3::z());
    let (mut a, mut b) = (0usize, 0usize);
    speed.clear();
    speed.extend((0..poses.len()).map(|i| {
        // the window: the furthest frames within SPEED_WINDOW_NS, at least one on each side
        let t = poses[i].timestamp_ns;
        while a < i && t - poses[a].timestamp_ns > SPEED_WINDOW_NS {
            a += 1;
        }
        b = b.max(i);
        while b + 1 < poses.len() && poses[b + 1].timestamp_ns - t <= SPEED_WINDOW_NS {
            b += 1;
        }
        let (a, b) = (a.min(i.saturating_sub(1)), b.max((i + 1).min(poses.len() - 1)));
        match (sight(&poses[a]), sight(&poses[b])) {
            (Some(da), Some(db)) if b > a => {
                let dt = poses[b].timestamp_ns.saturating_sub(poses[a].timestamp_ns) as f64 * 1e-9;
                if dt > 0.0 { f64::from(da.angle(&db)).to_degrees() / dt } else { 0.0 }
            }
            _ => 0.0,
        }
    }));
    let (lead_ns, max_ns) = ((lead_s * 1e9) as u64, (max_s * 1e9) as u64);
    for i in 0..poses.len() {
        if speed[i] <= speed_deg_s || poses[i].world_from_head.is_none() {
            continue;
        }
        let t = poses[i].timestamp_ns;
        let settled = (i + 1..poses.len())
            .take_while(|&j| poses[j].timestamp_ns.saturating_sub(t) <= max_ns)
            .find(|&j| speed[j] <= speed_deg_s && poses[j].world_from_head.is_some());
        if let Some(j) = settled
            && poses[j].timestamp_ns > t.saturating_add(lead_ns)
            && let Some(iso) = poses[j].world_from_head
        {
            out[i] = HeadPose::new(t, iso);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Iso3, UnitQuat, Vec3};

    fn yaw_pose(t_ms: u64, yaw_deg: f32) -> HeadPose {
        let r = UnitQuat::from_axis_angle(&Vec3::y_axis(), yaw_deg.to_radians());
        HeadPose::new(t_ms * 1_000_000, Iso3::from_parts(Vec3::new(yaw_deg / 100.0, 0.0, 0.0).into(), r))
    }

    fn yaw_of(p: &HeadPose) -> f32 {
        p.world_from_head.map_or(f32::NAN, |iso| iso.rotation.scaled_axis().y.to_degrees())
    }

    #[test]
    fn a_lead_reads_the_pose_that_much_later_interpolated() {
        // frames every 100 ms, the head turning 10° per frame; a lead of 150 ms reads half-way
        // between the frames 100 and 200 ms later: 15° ahead, position likewise
        let poses: Vec<HeadPose> = (0..6).map(|k| yaw_pose(100 * k, 10.0 * k as f32)).collect();
        let led = lead_poses(&poses, 0.15).unwrap();
        assert_eq!(led.len(), poses.len());
        for (k, p) in led.iter().enumerate().take(4) {
            assert_eq!(p.timestamp_ns, poses[k].timestamp_ns, "timestamps are kept");
            assert!((yaw_of(p) - (10.0 * k as f32 + 15.0)).abs() < 1e-3, "frame {k}: {}", yaw_of(p));
            let x = p.world_from_head.unwrap().translation.vector.x;
            assert!((x - (10.0 * k as f32 + 15.0) / 100.0).abs() < 1e-5);
        }
        // the end of the log: no pose 150 ms ahead, the last pose stands in
        assert!((yaw_of(&led[4]) - 50.0).abs() < 1e-3);
        assert!((yaw_of(&led[5]) - 50.0).abs() < 1e-3);
        // no lead: unchanged
        assert_eq!(lead_poses(&poses, 0.0).unwrap(), poses);
    }

    #[test]
    fn dropouts_stay_dropouts_and_are_not_interpolated_across() {
        let mut poses: Vec<HeadPose> = (0..6).map(|k| yaw_pose(100 * k, 10.0 * k as f32)).collect();
        poses[2] = HeadPose::no_pose(200_000_000);
        let led = lead_poses(&poses, 0.15).unwrap();
        assert!(led[2].world_from_head.is_none(), "a frame without its own pose stays without");
        // frame 0 reads 150 ms: between frame 1 (10°) and the dropout: frame 1 stands in
        assert!((yaw_of(&led[0]) - 10.0).abs() < 1e-3);
        // frame 1 reads 250 ms: between the dropout and frame 3 — across a gap, so the newest
        // pose at or before 250 ms that exists (frame 1's own) stands in
        assert!((yaw_of(&led[1]) - 10.0).abs() < 1e-3);
        assert!((yaw_of(&led[3]) - 45.0).abs() < 1e-3);
    }

    #[test]
    fn a_gap_in_the_log_is_a_dropout_too() {
        // no message for a second (a log that sends nothing during a dropout): the frame before
        // the gap keeps its own pose rather than one interpolated towards the far side
        let poses = [yaw_pose(0, 0.0), yaw_pose(100, 10.0), yaw_pose(1100, 40.0), yaw_pose(1200, 50.0)];
        let led = lead_poses(&poses, 0.15).unwrap();
        assert!((yaw_of(&led[0]) - 10.0).abs() < 1e-3);
        assert!((yaw_of(&led[1]) - 10.0).abs() < 1e-3);
        assert!((yaw_of(&led[2]) - 50.0).abs() < 1e-3);
    }

    #[test]
    fn a_negative_or_nan_lead_is_refused() {
        let poses = [yaw_pose(0, 0.0)];
        assert!(lead_poses(&poses, -0.1).is_err());
        assert!(lead_poses(&poses, f64::NAN).is_err());
    }

    #[test]
    fn frames_of_a_head_turn_take_the_pose_where_it_ends() {
        // at rest at 0° until 300 ms, a 60° turn over 300 ms (200°/s), at rest at 60° after
        let yaw = |ms: u64| match ms {
            0..=300 => 0.0,
            301..=599 => 60.0 * (ms - 300) as f32 / 300.0,
            _ => 60.0,
        };
        let poses: Vec<HeadPose> = (0..40).map(|k| yaw_pose(25 * k, yaw(25 * k))).collect();
        let settled = settle_poses(&poses, 0.0, 50.0, 0.6).unwrap();
        for (p, s) in poses.iter().zip(&settled) {
            assert_eq!(p.timestamp_ns, s.timestamp_ns);
            let ms = p.timestamp_ns / 1_000_000;
            if (350..=500).contains(&ms) {
                // mid-turn: the pose of the end of the turn
                assert!((yaw_of(s) - 60.0).abs() < 1e-3, "{ms} ms: {}", yaw_of(s));
            }
            if ms <= 200 || ms >= 700 {
                assert!((yaw_of(s) - yaw_of(p)).abs() < 1e-3, "{ms} ms at rest: {} vs {}", yaw_of(s), yaw_of(p));
            }
        }
        assert_eq!(settle_poses(&poses, 0.0, 0.0, 0.6).unwrap(), poses);
    }

    #[test]
    fn a_turn_is_found_over_the_same_time_at_any_rate() {
        // the head holds 0°, turns to 40° between two frames at 1 s, and holds: at 10 Hz and at
        // 30 Hz alike, the frames of the 0.1 s before the turn's end are tracked from the pose
        // after it, and none before (a window in frames would reach 0.3 s back at 10 Hz)
        for rate in [10u64, 30] {
            let period = 1000 / rate;
            let poses: Vec<HeadPose> =
                (0..2 * rate).map(|k| yaw_pose(k * period, if k * period < 1000 { 0.0 } else { 40.0 })).collect();
            let settled = settle_poses(&poses, 0.0, 60.0, 0.6).unwrap();
            for (p, q) in poses.iter().zip(&settled) {
                let t_ms = p.timestamp_ns / 1_000_000;
                let expected = if (899..1000).contains(&t_ms) || t_ms >= 1000 { 40.0 } else { 0.0 };
                assert!((yaw_of(q) - expected).abs() < 1e-3, "{rate} Hz, {t_ms} ms: {}", yaw_of(q));
            }
        }
    }
}
