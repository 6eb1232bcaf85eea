//! Evaluation against ground truth (DESIGN §8): confusion matrix, accuracy, Cohen's κ (overall
//! and per target, one-vs-rest), and the three failure rates of Veronese et al.'s Table 1.

/// A confusion matrix: `counts[truth][predicted]` over `names`.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Confusion {
    /// Row and column names.
    pub names: Vec<String>,
    /// `counts[t][p]`: frames with truth `t` predicted as `p`.
    pub counts: Vec<Vec<u64>>,
}

impl Confusion {
    /// Counts pairs `(truth, predicted)`; names are collected in order of first appearance,
    /// after `names` given in advance.
    pub fn from_pairs<'a>(names: &[String], pairs: impl IntoIterator<Item = (&'a str, &'a str)>) -> Self {
        let mut names = names.to_vec();
        let mut entries = Vec::new();
        let index = |n: &str, names: &mut Vec<String>| match names.iter().position(|x| x == n) {
            Some(i) => i,
            None => {
                names.push(n.to_owned());
                names.len() - 1
            }
        };
        for (t, p) in pairs {
            let (i, j) = (index(t, &mut names), index(p, &mut names));
            entries.push((i, j));
        }
        let mut counts = vec![vec![0u64; names.len()]; names.len()];
        for (i, j) in entries {
            counts[i][j] += 1;
        }
        Confusion { names, counts }
    }

    /// Frames counted.
    pub fn total(&self) -> u64 {
        self.counts.iter().flatten().sum()
    }

    /// Fraction on the diagonal.
    pub fn accuracy(&self) -> f64 {
        let diag: u64 = (0..self.names.len()).map(|i| self.counts[i][i]).sum();
        ratio(diag, self.total())
    }

    /// Cohen's κ = (p_o − p_e) / (1 − p_e) (1 when both raters use a single class and agree).
    pub fn kappa(&self) -> f64 {
        let n = self.total() as f64;
        if n == 0.0 {
            return f64::NAN;
        }
        let k = self.names.len();
        let po = self.accuracy();
        let pe: f64 = (0..k)
            .map(|i| {
                let row: u64 = self.counts[i].iter().sum();
                let col: u64 = (0..k).map(|r| self.counts[r][i]).sum();
                row as f64 * col as f64 / (n * n)
            })
            .sum();
        if (1.0 - pe).abs() < 1e-15 { if po >= 1.0 { 1.0 } else { 0.0 } } else { (po - pe) / (1.0 - pe) }
    }

    /// κ of "is it `name`?" against "is it anything else?" (one-vs-rest).
    pub fn kappa_one_vs_rest(&self, name: &str) -> f64 {
        let Some(c) = self.names.iter().position(|n| n == name) else { return f64::NAN };
        let k = self.names.len();
        let tp = self.counts[c][c];
        let fn_: u64 = (0..k).filter(|&j| j != c).map(|j| self.counts[c][j]).sum();
        let fp: u64 = (0..k).filter(|&i| i != c).map(|i| self.counts[i][c]).sum();
        let tn = self.total() - tp - fn_ - fp;
        Confusion { names: vec![name.into(), "rest".into()], counts: vec![vec![tp, fn_], vec![fp, tn]] }.kappa()
    }
}

fn ratio(a: u64, b: u64) -> f64 {
    if b == 0 { f64::NAN } else { a as f64 / b as f64 }
}

/// A frame of ground truth.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Label {
    /// Time, ns.
    pub timestamp_ns: u64,
    /// The attended target, or `none`.
    pub target: String,
    /// Whether the head pose of this frame is trustworthy.
    pub pose_valid: bool,
}

/// A tracked frame as written in `track.csv`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Predicted {
    /// Time, ns.
    pub timestamp_ns: u64,
    /// The tracked target, or `none`.
    pub target: String,
}

/// One target's scores.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TargetScore {
    /// The target.
    pub name: String,
    /// Frames it is the truth (valid poses).
    pub support: u64,
    /// κ one-vs-rest over all evaluated frames.
    pub kappa: f64,
    /// κ one-vs-rest over the frames with a valid pose.
    pub kappa_valid: f64,
    /// Recall over the valid frames.
    pub recall: f64,
    /// Precision over the valid frames.
    pub precision: f64,
}

/// The scores of a track (the keys of `attn eval --json`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Evaluation {
    /// Label frames evaluated (after the skipped start).
    pub frames: u64,
    /// Of those, frames the track has a row for.
    pub matched: u64,
    /// Accuracy over all evaluated frames (a frame without a track row counts as `none`).
    pub accuracy: f64,
    /// κ over all evaluated frames.
    pub kappa: f64,
    /// Accuracy over the frames with a valid pose.
    pub accuracy_valid: f64,
    /// κ over the frames with a valid pose (the paper's "without head-tracker failures").
    pub kappa_valid: f64,
    /// Head-tracker failure %: frames whose pose is not valid.
    pub head_tracker_failure_pct: f64,
    /// Tracker failure %: wrong targets among the frames with a valid pose.
    pub tracker_failure_pct: f64,
    /// Framework failure %: wrong targets among all frames (head-tracker failures included).
    pub framework_failure_pct: f64,
    /// Per target.
    pub targets: Vec<TargetScore>,
    /// Confusion matrix over the frames with a valid pose.
    pub confusion_valid: Confusion,
    /// Confusion matrix over all frames.
    pub confusion: Confusion,
}

/// Matches predictions to labels by time (exact, or the nearest within `tolerance_ns`) and
/// scores them. Labels before `skip_until_ns` are left out.
pub fn evaluate(labels: &[Label], predicted: &[Predicted], skip_until_ns: u64, tolerance_ns: u64) -> Evaluation {
    let mut sorted: Vec<&Predicted> = predicted.iter().collect();
    sorted.sort_by_key(|p| p.timestamp_ns);
    let lookup = |t: u64| -> Option<&str> {
        let i = sorted.partition_point(|p| p.timestamp_ns < t);
        [i.checked_sub(1), Some(i)]
            .into_iter()
            .flatten()
            .filter_map(|k| sorted.get(k))
            .filter(|p| p.timestamp_ns.abs_diff(t) <= tolerance_ns)
            .min_by_key(|p| p.timestamp_ns.abs_diff(t))
            .map(|p| p.target.as_str())
    };
    let mut all = Vec::new();
    let mut valid = Vec::new();
    let (mut frames, mut matched, mut invalid) = (0u64, 0u64, 0u64);
    for l in labels.iter().filter(|l| l.timestamp_ns >= skip_until_ns) {
        frames += 1;
        let p = lookup(l.timestamp_ns);
        matched += u64::from(p.is_some());
        let p = p.unwrap_or("none");
        all.push((l.target.as_str(), p));
        if l.pose_valid {
            valid.push((l.target.as_str(), p));
        } else {
            invalid += 1;
        }
    }
    let mut names: Vec<String> = Vec::new();
    for (t, _) in &all {
        if !names.iter().any(|n| n == t) {
            names.push((*t).to_owned());
        }
    }
    names.sort_by(|a, b| (a == "none").cmp(&(b == "none")).then(a.cmp(b)));
    let confusion = Confusion::from_pairs(&names, all.iter().copied());
    let confusion_valid = Confusion::from_pairs(&confusion.names, valid.iter().copied());
    let wrong = |c: &Confusion| c.total() - (0..c.names.len()).map(|i| c.counts[i][i]).sum::<u64>();
    let targets = confusion
        .names
        .iter()
        .filter(|n| n.as_str() != "none")
        .map(|n| {
            let c = &confusion_valid;
            let i = c.names.iter().position(|x| x == n).unwrap_or(0);
            let support: u64 = c.counts[i].iter().sum();
            let predicted: u64 = c.counts.iter().map(|row| row[i]).sum();
            TargetScore {
                name: n.clone(),
                support,
                kappa: confusion.kappa_one_vs_rest(n),
                kappa_valid: c.kappa_one_vs_rest(n),
                recall: ratio(c.counts[i][i], support),
                precision: ratio(c.counts[i][i], predicted),
            }
        })
        .collect();
    Evaluation {
        frames,
        matched,
        accuracy: confusion.accuracy(),
        kappa: confusion.kappa(),
        accuracy_valid: confusion_valid.accuracy(),
        kappa_valid: confusion_valid.kappa(),
        head_tracker_failure_pct: 100.0 * ratio(invalid, frames),
        tracker_failure_pct: 100.0 * ratio(wrong(&confusion_valid), confusion_valid.total()),
        framework_failure_pct: 100.0 * ratio(wrong(&confusion), confusion.total()),
        targets,
        confusion_valid,
        confusion,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kappa_of_a_hand_worked_table() {
        // 2×2: [[20, 5], [10, 15]]: p_o = 0.7, p_e = (25·30 + 25·20)/2500 = 0.5, κ = 0.4
        let c = Confusion { names: vec!["a".into(), "b".into()], counts: vec![vec![20, 5], vec![10, 15]] };
        assert!((c.accuracy() - 0.7).abs() < 1e-12);
        assert!((c.kappa() - 0.4).abs() < 1e-12);
    }

    #[test]
    fn failure_rates_follow_veronese_table_1() {
        let l = |t: u64, target: &str, valid: bool| Label { timestamp_ns: t, target: target.into(), pose_valid: valid };
        let p = |t: u64, target: &str| Predicted { timestamp_ns: t, target: target.into() };
        // 10 frames: 2 with an invalid pose (one of them has no track row), 1 wrong among the valid
        let labels: Vec<Label> =
            (0..10).map(|i| l(i * 10, if i < 5 { "a" } else { "b" }, !(i == 3 || i == 7))).collect();
        let mut predicted: Vec<Predicted> =
            (0..10).filter(|&i| i != 7).map(|i| p(i * 10, if i < 5 { "a" } else { "b" })).collect();
        predicted[5].target = "a".into(); // frame 5 (valid, truth b) wrong
        predicted[3].target = "b".into(); // frame 3 (invalid pose) wrong
        let e = evaluate(&labels, &predicted, 0, 1);
        assert_eq!((e.frames, e.matched), (10, 9));
        assert!((e.head_tracker_failure_pct - 20.0).abs() < 1e-9);
        assert!((e.tracker_failure_pct - 12.5).abs() < 1e-9, "{}", e.tracker_failure_pct); // 1 of 8
        assert!((e.framework_failure_pct - 30.0).abs() < 1e-9); // frames 3, 5 and 7 (no row → none)
    }

    #[test]
    fn a_meetings_confusions_are_pooled_over_its_people() {
        let label = |t: u64, target: &str| Label { timestamp_ns: t * 100, target: target.into(), pose_valid: true };
        let row = |t: u64, target: &str| Predicted { timestamp_ns: t * 100, target: target.into() };
        // ann: truth bob bob, tracked bob none; bob: truth ann ann, tracked ann ann
        let labels = vec![
            ("ann".to_owned(), vec![label(0, "bob"), label(1, "bob")]),
            ("bob".to_owned(), vec![label(0, "ann"), label(1, "ann")]),
        ];
        let predicted = vec![
            ("ann".to_owned(), vec![row(0, "bob"), row(1, "none")]),
            ("bob".to_owned(), vec![row(0, "ann"), row(1, "ann")]),
        ];
        let e = score_meeting(&labels, &predicted, 0.0);
        assert_eq!((e.frames, e.matched), (4, 4));
        assert!((e.accuracy_valid - 0.75).abs() < 1e-12);
        // pooled by hand: rows truth (bob, ann, none), columns tracked:
        // bob: 1 0 1; ann: 0 2 0; none: 0 0 0 → p_o = 3/4, p_e = (2·1 + 2·2 + 0·1)/16 = 6/16
        assert_eq!(e.confusion_valid.names, ["bob", "ann", "none"]);
        let kappa = (0.75 - 6.0 / 16.0) / (1.0 - 6.0 / 16.0);
        assert!((e.kappa_valid - kappa).abs() < 1e-12, "{}", e.kappa_valid);
        assert_eq!(e.people[0].person, "ann");
        assert!((e.people[1].evaluation.accuracy_valid - 1.0).abs() < 1e-12);
    }
}

/// The tolerance within which a label is matched to a track row: half the labels' median frame
/// interval (in time order, whatever the file's order), ns.
pub fn matching_tolerance(labels: &[Label]) -> u64 {
    let mut t: Vec<u64> = labels.iter().map(|l| l.timestamp_ns).collect();
    t.sort_unstable();
    let mut dt: Vec<u64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    dt.sort_unstable();
    dt.get(dt.len() / 2).copied().unwrap_or(0) / 2
}

/// [`evaluate`] as `attn eval` scores: the first `skip_seconds` after the first label left out,
/// labels matched within [`matching_tolerance`].
pub fn score(labels: &[Label], predicted: &[Predicted], skip_seconds: f64) -> Evaluation {
    evaluate(labels, predicted, scored_from(labels, skip_seconds), matching_tolerance(labels))
}

/// The first time [`score`] scores: `skip_seconds` after the first label (saturating).
pub fn scored_from(labels: &[Label], skip_seconds: f64) -> u64 {
    let first = labels.iter().map(|l| l.timestamp_ns).min().unwrap_or(0);
    let skip_ns = (skip_seconds.max(0.0) * 1e9).min(u64::MAX as f64) as u64;
    first.saturating_add(skip_ns)
}

/// One person's scores in a meeting.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PersonEvaluation {
    /// The person.
    pub person: String,
    /// Their scores.
    pub evaluation: Evaluation,
}

/// A meeting track's scores (the keys of `attn eval --json` for a meeting).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MeetingEvaluation {
    /// Label frames evaluated, over every person.
    pub frames: u64,
    /// Of those, frames the track has a row for.
    pub matched: u64,
    /// Accuracy over every person's frames with a valid pose.
    pub accuracy_valid: f64,
    /// Cohen's κ over every person's frames with a valid pose (their confusions pooled).
    pub kappa_valid: f64,
    /// The pooled confusion matrix over the frames with a valid pose.
    pub confusion_valid: Confusion,
    /// Per person, in the labels' order.
    pub people: Vec<PersonEvaluation>,
}

impl Confusion {
    /// The sum of several confusion matrices, their names merged (in order of first
    /// appearance, `none` last as [`Confusion::from_pairs`] keeps them).
    pub fn pooled(parts: &[Confusion]) -> Confusion {
        let mut names: Vec<String> = Vec::new();
        for c in parts {
            for n in &c.names {
                if !names.contains(n) {
                    names.push(n.clone());
                }
            }
        }
        if let Some(i) = names.iter().position(|n| n == "none") {
            let none = names.remove(i);
            names.push(none);
        }
        let mut counts = vec![vec![0u64; names.len()]; names.len()];
        for c in parts {
            let at: Vec<usize> = c.names.iter().map(|n| names.iter().position(|m| m == n).unwrap_or(0)).collect();
            for (i, row) in c.counts.iter().enumerate() {
                for (j, &v) in row.iter().enumerate() {
                    counts[at[i]][at[j]] += v;
                }
            }
        }
        Confusion { names, counts }
    }
}

/// Scores a meeting: each person's labels against their rows of the track, as [`score`] does,
/// a label matched within half the larger of the labels' and the track's median intervals
/// (the track is on the common timeline, the labels on each person's clock); the people's
/// confusions pooled for the overall κ. People without rows score every label as `none`.
pub fn score_meeting(
    labels: &[(String, Vec<Label>)],
    predicted: &[(String, Vec<Predicted>)],
    skip_seconds: f64,
) -> MeetingEvaluation {
    let first = labels.iter().flat_map(|(_, l)| l.iter().map(|l| l.timestamp_ns)).min().unwrap_or(0);
    let skip_ns = (skip_seconds.max(0.0) * 1e9).min(u64::MAX as f64) as u64;
    let mut people = Vec::with_capacity(labels.len());
    for (person, l) in labels {
        let rows = predicted.iter().find(|(p, _)| p == person).map_or(&[][..], |(_, r)| r.as_slice());
        let mut stamps: Vec<u64> = rows.iter().map(|r| r.timestamp_ns).collect();
        stamps.sort_unstable();
        stamps.dedup();
        let mut dt: Vec<u64> = stamps.windows(2).map(|w| w[1] - w[0]).collect();
        dt.sort_unstable();
        let track_half = dt.get(dt.len() / 2).copied().unwrap_or(0) / 2;
        let tolerance = matching_tolerance(l).max(track_half);
        people.push(PersonEvaluation {
            person: person.clone(),
            evaluation: evaluate(l, rows, first.saturating_add(skip_ns), tolerance),
        });
    }
    let confusion_valid =
        Confusion::pooled(&people.iter().map(|p| p.evaluation.confusion_valid.clone()).collect::<Vec<_>>());
    MeetingEvaluation {
        frames: people.iter().map(|p| p.evaluation.frames).sum(),
        matched: people.iter().map(|p| p.evaluation.matched).sum(),
        accuracy_valid: confusion_valid.accuracy(),
        kappa_valid: confusion_valid.kappa(),
        confusion_valid,
        people,
    }
}

/// How far a target's GMM components lie from the target's centroid (the centroid of the scene
/// points inside the target), metres.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Displacement {
    /// The target.
    pub name: String,
    /// Components named after it.
    pub components: usize,
    /// The nearest of their means.
    pub nearest_m: f64,
    /// Their means averaged by weight: the mean of the target's part of the mixture. It differs
    /// from `nearest_m` when the target is split over several components (a 55 cm screen is
    /// often split in two; the sheets get one component on the page and one where the attention
    /// of reading lands, beyond it).
    pub combined_m: f64,
}

/// [`Displacement`] of every target a component is named after.
pub fn mean_displacement(
    model: &crate::GaussianMixture,
    targets: &[crate::NamedTarget],
    points: &[[f32; 3]],
) -> Vec<Displacement> {
    let mut out = Vec::new();
    for t in targets {
        let inside: Vec<[f64; 3]> = points.iter().map(|p| p.map(f64::from)).filter(|p| t.shape.contains(*p)).collect();
        if inside.is_empty() {
            continue;
        }
        let c = [0, 1, 2].map(|a| inside.iter().map(|p| p[a]).sum::<f64>() / inside.len() as f64);
        let dist = |m: [f64; 3]| ((0..3).map(|a| (m[a] - c[a]).powi(2)).sum::<f64>()).sqrt();
        let named: Vec<&crate::gmm::Component> = model.components.iter().filter(|m| m.name == t.name).collect();
        let weight: f64 = named.iter().map(|m| m.weight).sum();
        let Some(nearest_m) = named.iter().map(|m| dist(m.mean)).min_by(f64::total_cmp) else { continue };
        let combined_m = if weight > 0.0 {
            dist([0, 1, 2].map(|a| named.iter().map(|m| m.weight * m.mean[a]).sum::<f64>() / weight))
        } else {
            nearest_m
        };
        out.push(Displacement { name: t.name.clone(), components: named.len(), nearest_m, combined_m });
    }
    out
}

impl std::fmt::Display for Displacement {
    /// "mean 0.7 cm from its centroid", or for a split target "nearest mean 3.7 cm, weighted mean
    /// 17.4 cm from its centroid".
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.components > 1 {
            write!(
                f,
                "nearest mean {:.1} cm, weighted mean {:.1} cm from its centroid",
                self.nearest_m * 100.0,
                self.combined_m * 100.0
            )
        } else {
            write!(f, "mean {:.1} cm from its centroid", self.nearest_m * 100.0)
        }
    }
}

#[cfg(test)]
mod tolerance_tests {
    use super::*;

    #[test]
    fn the_tolerance_is_half_the_median_interval_in_time_order() {
        let label = |t: u64| Label { timestamp_ns: t, target: "a".into(), pose_valid: true };
        let in_order: Vec<Label> = [0, 10, 20, 30, 40, 100].map(label).into();
        assert_eq!(matching_tolerance(&in_order), 5);
        let mut shuffled = in_order.clone();
        shuffled.swap(0, 4);
        shuffled.swap(1, 5);
        assert_eq!(matching_tolerance(&shuffled), 5);
        assert_eq!(matching_tolerance(&[label(7)]), 0);
    }
}
