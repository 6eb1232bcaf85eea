//! The common timeline: every person's pose at the same instants.

use crate::fov::HeadPose;
use crate::math::{Iso3, Vec3};
use crate::meeting::{MeetingError, Person};

/// Every person's pose at the times of one regular timeline.
#[derive(Debug, Clone, PartialEq)]
pub struct Timeline {
    /// The frame times, ns: from the first pose of anyone to the last, every `period_ns`.
    pub times: Vec<u64>,
    /// The timeline's period, ns.
    pub period_ns: u64,
    /// `poses[person][frame]`: the pose at that time, or `None` (no sample near enough, or the
    /// tracker gave none).
    pub poses: Vec<Vec<Option<Iso3>>>,
    /// `positions[person][frame]`: where the person's head is as a target for the others: the
    /// pose's position, or across a gap of at most [`TARGET_GAP_S`] between two poses (a face
    /// the tracker lost for a moment, turned away from the camera), or a longer one the tracker
    /// watched and after which the person is back in place ([`TARGET_STAY_M`]), the positions
    /// either side interpolated; `None` otherwise (the person has left).
    pub positions: Vec<Vec<Option<Vec3>>>,
}

/// A person stays a target for the others across a gap in their poses of at most this many
/// seconds.
pub const TARGET_GAP_S: f64 = 5.0;

/// A longer gap is bridged when the tracker kept reporting the person without a pose
/// throughout (rows at most [`WATCHED_ROWS_S`] apart: a face turned from the camera, which the
/// tracker looked for and did not find) and the poses resume within this distance of where
/// they stopped, metres: the person stayed in their seat. A person who leaves has no rows
/// meanwhile, or comes back elsewhere.
pub const TARGET_STAY_M: f32 = 0.3;
/// See [`TARGET_STAY_M`].
pub const WATCHED_ROWS_S: f64 = 1.0;

/// A pose is interpolated between two samples at most this many times the person's median
/// interval apart (the gap tolerance of [`AttentionLedger`](crate::AttentionLedger)); a longer
/// interval is time without a pose.
const GAP_FACTOR: f64 = 1.5;

/// The most frames a timeline holds (a week at 100 Hz).
pub const MAX_FRAMES: u64 = 60_480_000;

/// The median of the intervals between a person's consecutive samples, ns (`None` with fewer
/// than two samples).
fn median_interval(poses: &[HeadPose]) -> Option<u64> {
    let mut dt: Vec<u64> = poses.windows(2).map(|w| w[1].timestamp_ns - w[0].timestamp_ns).filter(|&d| d > 0).collect();
    if dt.is_empty() {
        return None;
    }
    let mid = dt.len() / 2;
    Some(*dt.select_nth_unstable(mid).1)
}

/// Puts every person on one timeline: the period is `period_s` or the median of the people's
/// median intervals; at each time a person's pose is the sample at that time, or interpolated
/// (positions linearly, orientations by slerp) between the samples either side when both have
/// a pose and lie within 1.5 of the person's median intervals of each other.
///
/// `people`'s poses must be in time order ([`Person::new`] sorts them).
///
/// # Errors
/// [`MeetingError::NoPose`] when nobody has a pose; [`MeetingError::TooLong`] when the
/// timeline would hold more than [`MAX_FRAMES`] frames (stamps in the wrong unit, or far
/// apart).
pub fn align(people: &[Person], period_s: Option<f64>) -> Result<Timeline, MeetingError> {
    let with_pose = |p: &Person| p.poses.iter().filter(|q| q.has_pose()).map(|q| q.timestamp_ns).collect::<Vec<_>>();
    let stamps: Vec<Vec<u64>> = people.iter().map(with_pose).collect();
    let first = stamps.iter().filter_map(|s| s.first()).min().copied().ok_or(MeetingError::NoPose)?;
    let last = stamps.iter().filter_map(|s| s.last()).max().copied().ok_or(MeetingError::NoPose)?;
    let intervals: Vec<Option<u64>> = people.iter().map(|p| median_interval(&p.poses)).collect();
    let period_ns = match period_s {
        Some(s) => (s * 1e9).round().max(1.0) as u64,
        None => {
            let mut known: Vec<u64> = intervals.iter().flatten().copied().collect();
            if known.is_empty() {
                100_000_000
            } else {
                let mid = known.len() / 2;
                *known.select_nth_unstable(mid).1
            }
        }
    };
    let frames = (last - first) / period_ns + 1;
    if frames > MAX_FRAMES {
        return Err(MeetingError::TooLong { span_s: (last - first) as f64 * 1e-9, period_s: period_ns as f64 * 1e-9 });
    }
    let frames = frames as usize;
    let times: Vec<u64> = (0..frames as u64).map(|k| first + k * period_ns).collect();
    let poses: Vec<Vec<Option<Iso3>>> = people
        .iter()
        .zip(&intervals)
        .map(|(person, interval)| {
            let gap = (interval.unwrap_or(period_ns) as f64 * GAP_FACTOR) as u64;
            times.iter().map(|&t| pose_at(&person.poses, t, gap, period_ns)).collect()
        })
        .collect();
    let positions = poses
        .iter()
        .zip(people)
        .map(|(p, person)| positions_across_gaps(p, &person.poses, &times, period_ns))
        .collect();
    Ok(Timeline { times, period_ns, poses, positions })
}

/// A person's positions on the timeline, gaps of at most [`TARGET_GAP_S`] bridged, and longer
/// ones where the person was watched throughout and stayed in place ([`TARGET_STAY_M`]).
fn positions_across_gaps(
    poses: &[Option<Iso3>],
    rows: &[HeadPose],
    times: &[u64],
    period_ns: u64,
) -> Vec<Option<Vec3>> {
    let mut out: Vec<Option<Vec3>> = poses.iter().map(|p| p.map(|iso| iso.translation.vector)).collect();
    let max_gap = (TARGET_GAP_S * 1e9 / period_ns as f64) as usize;
    let watched_ns = (WATCHED_ROWS_S * 1e9) as u64;
    // whether the person's rows (with a pose or without) lie at most `watched_ns` apart from
    // one time to another
    let watched = |from: u64, to: u64| {
        let i = rows.partition_point(|r| r.timestamp_ns < from);
        let mut at = from;
        for r in rows[i..].iter().take_while(|r| r.timestamp_ns <= to) {
            if r.timestamp_ns - at > watched_ns {
                return false;
            }
            at = r.timestamp_ns;
        }
        to - at <= watched_ns
    };
    let mut last: Option<usize> = None;
    for f in 0..out.len() {
        if out[f].is_none() {
            continue;
        }
        if let Some(l) = last
            && f - l > 1
            && let (Some(a), Some(b)) = (out[l], out[f])
            && (f - l - 1 <= max_gap || ((b - a).norm() <= TARGET_STAY_M && watched(times[l], times[f])))
        {
            for g in l + 1..f {
                let s = (g - l) as f32 / (f - l) as f32;
                out[g] = Some(a + (b - a) * s);
            }
        }
        last = Some(f);
    }
    out
}

/// A person's pose at `t`: the sample at `t`, the interpolation of the samples either side
/// within `gap`, or the nearest sample within half a timeline period when `t` lies beyond
/// either end of a run of samples.
fn pose_at(poses: &[HeadPose], t: u64, gap: u64, period_ns: u64) -> Option<Iso3> {
    let i = poses.partition_point(|p| p.timestamp_ns <= t);
    let before = i.checked_sub(1).map(|k| &poses[k]);
    let after = poses.get(i);
    if let Some(b) = before
        && b.timestamp_ns == t
    {
        return b.world_from_head;
    }
    match (before, after) {
        (Some(b), Some(a)) if a.timestamp_ns - b.timestamp_ns <= gap => {
            let (pb, pa) = (b.world_from_head?, a.world_from_head?);
            let s = (t - b.timestamp_ns) as f32 / (a.timestamp_ns - b.timestamp_ns) as f32;
            Some(pb.lerp_slerp(&pa, s))
        }
        _ => {
            // at the edge of a run: the nearest sample, if close
            let near = [before, after].into_iter().flatten().min_by_key(|p| p.timestamp_ns.abs_diff(t))?;
            (near.timestamp_ns.abs_diff(t) <= period_ns / 2).then_some(near.world_from_head).flatten()
        }
    }
}
