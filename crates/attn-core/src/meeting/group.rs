//! The group's statistics: who looks at whom, mutual gaze, who receives the most attention.

use crate::meeting::{PersonTrack, Timeline};

/// An episode of mutual gaze: `a` looks at `b` while `b` looks at `a`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MutualGaze {
    /// One person.
    pub a: String,
    /// The other.
    pub b: String,
    /// Seconds from the timeline's first frame to the episode's first frame.
    pub start_s: f64,
    /// Seconds from the first frame to the end of the episode's last frame.
    pub end_s: f64,
    /// `end_s − start_s`.
    pub duration_s: f64,
}

/// The attention a person or target received from the others.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Received {
    /// The person or target.
    pub name: String,
    /// Seconds the others looked at it, summed over them.
    pub seconds: f64,
    /// Its share of all the time anybody looked at a person or target.
    pub share: f64,
}

/// The group's statistics (summary.json's `group`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GroupSummary {
    /// Rows of `looking_at`: the people.
    pub rows: Vec<String>,
    /// Columns of `looking_at`: the people, the static targets, then `none`.
    pub columns: Vec<String>,
    /// `looking_at[a][b]`: the share of person a's time with a pose spent looking at b.
    pub looking_at: Vec<Vec<f64>>,
    /// The same in seconds.
    pub looking_at_s: Vec<Vec<f64>>,
    /// Every episode of mutual gaze, in time order.
    pub mutual_gaze: Vec<MutualGaze>,
    /// Per person and target, the attention received, most first.
    pub received: Vec<Received>,
    /// The person or target that received the most attention (`None` when nobody looked at
    /// anybody).
    pub most_attention: Option<String>,
}

/// The group's statistics from the people's tracks: each frame counts one timeline period.
pub fn group_summary(names: &[String], people: usize, timeline: &Timeline, tracks: &[PersonTrack]) -> GroupSummary {
    let period = timeline.period_ns as f64 * 1e-9;
    let columns = names.len() + 1;
    let mut seconds = vec![vec![0.0; columns]; people];
    let mut posed = vec![0.0; people];
    for (p, track) in tracks.iter().enumerate() {
        for frame in &track.frames {
            if frame.status == crate::FrameStatus::Ok {
                posed[p] += period;
                seconds[p][frame.target.unwrap_or(names.len())] += period;
            }
        }
    }
    let looking_at = seconds
        .iter()
        .zip(&posed)
        .map(|(row, &t)| row.iter().map(|s| if t > 0.0 { s / t } else { 0.0 }).collect())
        .collect();
    let start = timeline.times.first().copied().unwrap_or(0);
    let at = |ns: u64| (ns - start) as f64 * 1e-9;
    let mut mutual_gaze = Vec::new();
    for a in 0..people {
        for b in a + 1..people {
            let mut open: Option<u64> = None;
            let mut last = 0;
            let both = |f: usize| tracks[a].frames[f].target == Some(b) && tracks[b].frames[f].target == Some(a);
            for f in 0..=timeline.times.len() {
                let on = f < timeline.times.len() && both(f);
                match (on, open) {
                    (true, None) => open = Some(timeline.times[f]),
                    (false, Some(s)) => {
                        let end = last + timeline.period_ns;
                        mutual_gaze.push(MutualGaze {
                            a: names[a].clone(),
                            b: names[b].clone(),
                            start_s: at(s),
                            end_s: at(end),
                            duration_s: (end - s) as f64 * 1e-9,
                        });
                        open = None;
                    }
                    _ => {}
                }
                if on {
                    last = timeline.times[f];
                }
            }
        }
    }
    mutual_gaze.sort_by(|x, y| x.start_s.total_cmp(&y.start_s));
    let total: f64 = seconds.iter().map(|row| row[..names.len()].iter().sum::<f64>()).sum();
    let mut received: Vec<Received> = (0..names.len())
        .map(|j| {
            let s: f64 = seconds.iter().map(|row| row[j]).sum();
            Received { name: names[j].clone(), seconds: s, share: if total > 0.0 { s / total } else { 0.0 } }
        })
        .collect();
    received.sort_by(|x, y| y.seconds.total_cmp(&x.seconds));
    let most_attention = received.first().filter(|r| r.seconds > 0.0).map(|r| r.name.clone());
    let mut column_names = names.to_vec();
    column_names.push("none".into());
    GroupSummary {
        rows: names[..people].to_vec(),
        columns: column_names,
        looking_at,
        looking_at_s: seconds,
        mutual_gaze,
        received,
        most_attention,
    }
}
