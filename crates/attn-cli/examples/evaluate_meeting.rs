//! The meeting-mode evaluation behind docs/evaluation.md ("Meetings"): chooses `attn meeting`'s
//! default method on some draws of the simulated meeting family and reports every method on
//! others, held out.
//!
//! ```text
//! cargo run --release -p attn-cli --example evaluate_meeting -- [--select N] [--report N] [--minutes M] [--held-out-from S]
//! ```
//!
//! - selection: meeting seeds 1..=N (default 20); the chosen configuration maximises the mean
//!   κ plus the mean of the worst decile;
//! - report: seeds S..S+N−1 (default 1001–1040; `--held-out-from 2001` for a second held-out set;
//!   `--report 0`: the selection alone).
//!
//! κ is Cohen's κ over every person's labelled frames with a pose in a draw (people, static
//! targets and `none`), each label matched to the nearest frame of the common timeline, as
//! `attn eval` scores a meeting track.
//!
//! The held-out table ends with a ceiling: the Bayes rule given everything the draw's
//! simulator drew ([`ceiling`]).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::print_stdout, clippy::print_stderr)]

use attn_core::eval::Confusion;
use attn_core::meeting::{MeetingMethod, MeetingParams, Person, track_meeting};
use attn_core::tracker::HmmParams;
use attn_sim::meeting::{MeetingScenario, simulate_meeting};
use rayon::prelude::*;

#[derive(Clone)]
struct Config {
    name: String,
    params: MeetingParams,
}

fn configs() -> Vec<Config> {
    let mut out = Vec::new();
    for method in [MeetingMethod::Model, MeetingMethod::Gmm, MeetingMethod::Cone] {
        for tilt in [false, true] {
            for settle in [0.0, 60.0] {
                for dwell in [None, Some(0.25), Some(0.5)] {
                    let hmm = dwell.map(|d| HmmParams { dwell: d, max_evidence: 1.0 });
                    // every option spelled out, so that a row is exactly `attn meeting <options>`
                    let name = format!(
                        "`--method {} --tilt {tilt} --settle-speed-deg-s {settle} {}`",
                        method.name(),
                        dwell.map_or("--hmm false".to_owned(), |d| format!("--dwell {d}"))
                    );
                    let params =
                        MeetingParams { method, tilt, hmm, settle_speed_deg_s: settle, ..MeetingParams::default() };
                    out.push(Config { name, params });
                }
            }
        }
    }
    out
}

/// κ and accuracy over a draw's labelled frames.
fn kappa(s: &MeetingScenario, params: &MeetingParams) -> (f64, f64) {
    let people: Vec<Person> = s.people.iter().map(|p| Person::new(p.name.clone(), p.poses.clone())).collect();
    let r = track_meeting(&people, &s.targets, params).unwrap();
    let mut pairs: Vec<(String, String)> = Vec::new();
    let t0 = r.timeline.times[0];
    let period = r.timeline.period_ns;
    for (p, person) in s.people.iter().enumerate() {
        for (pose, truth) in person.poses.iter().zip(&person.focus) {
            // frames with a pose, as `attn eval` scores (`pose_valid`)
            if pose.world_from_head.is_none() {
                continue;
            }
            let k = (((pose.timestamp_ns.saturating_sub(t0)) as f64 / period as f64).round() as usize)
                .min(r.timeline.times.len() - 1);
            let predicted = r.people[p].frames[k].target.map_or("none", |j| r.names[j].as_str());
            pairs.push((truth.map_or("none".to_owned(), |j| s.names[j].clone()), predicted.to_owned()));
        }
    }
    let c = Confusion::from_pairs(&[], pairs.iter().map(|(a, b)| (a.as_str(), b.as_str())));
    (c.kappa(), c.accuracy())
}

/// Pan and tilt (radians) of a direction (world z up, as the simulator draws).
fn angles(d: &nalgebra::Vector3<f64>) -> (f64, f64) {
    (d.y.atan2(d.x), d.z.atan2((d.x * d.x + d.y * d.y).sqrt()))
}

/// Φ, the standard normal distribution function (Abramowitz & Stegun 7.1.26, |ε| < 1.5e-7).
fn phi(x: f64) -> f64 {
    let z = x.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.327_591_1 * z);
    let poly =
        t * (0.254_829_592 + t * (-0.284_496_736 + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let erf = 1.0 - poly * (-z * z).exp();
    if x >= 0.0 { 0.5 * (1.0 + erf) } else { 0.5 * (1.0 - erf) }
}

/// What head pose can tell in a draw: κ and accuracy of the Bayes rule that knows everything
/// the simulator drew (each person's head shares and noise, where everyone is, the rest
/// direction, how looks at the table are drawn) and each person's label frequencies, smoothed
/// by forward–backward over a sticky chain (a switch every 2 s on average). It sees no label
/// at the frame it classifies, but it is no method: attn knows none of these parameters. An
/// optimistic bound on any method that reads the head's direction.
fn ceiling(s: &MeetingScenario) -> (f64, f64) {
    use attn_core::math::wrap_pi;
    let c = &s.conditions;
    let n_people = s.people.len();
    let names = s.names.len();
    // where target j is at time t: a person's nearest pose, or a static target's centre
    let located: Vec<Vec<(u64, nalgebra::Vector3<f64>)>> = s
        .people
        .iter()
        .map(|p| {
            p.poses
                .iter()
                .filter_map(|q| q.world_from_head.map(|i| (q.timestamp_ns, i.translation.vector.cast::<f64>())))
                .collect()
        })
        .collect();
    let at = |j: usize, t: u64| -> Option<nalgebra::Vector3<f64>> {
        if j >= n_people {
            let attn_core::TargetShape::Sphere { center, .. } = &s.targets[j - n_people].shape else { return None };
            return Some(nalgebra::Vector3::from(*center));
        }
        let v = &located[j];
        let k = v.partition_point(|x| x.0 < t);
        let best =
            [k.checked_sub(1), (k < v.len()).then_some(k)].into_iter().flatten().min_by_key(|&i| v[i].0.abs_diff(t))?;
        // present: a pose within 1 s (a 10 s absence has no rows)
        (v[best].0.abs_diff(t) < 1_000_000_000).then_some(v[best].1)
    };
    let mut pairs: Vec<(String, String)> = Vec::new();
    for (p, person) in s.people.iter().enumerate() {
        let (g, gt) = (c.pan_share[p], c.tilt_share[p]);
        let landing = c.landing_sd_deg[p].to_radians();
        // white noise plus the drift, whose stationary σ is 0.2σ/√(1−0.98²) ≈ σ
        let sp = (landing.powi(2) + 2.0 * c.pan_noise_deg.to_radians().powi(2)).sqrt();
        let st = (landing.powi(2) + 2.0 * c.tilt_noise_deg.to_radians().powi(2)).sqrt();
        let gauss = |x: f64, sd: f64| (-0.5 * (x / sd).powi(2)).exp() / sd;
        let mut prior = vec![1.0; names + 1];
        for f in &person.focus {
            prior[f.unwrap_or(names)] += 1.0;
        }
        let total: f64 = prior.iter().sum();
        prior.iter_mut().for_each(|x| *x /= total);
        // per frame, the likelihood of every state (names, then none); None without a pose
        let frames: Vec<Option<Vec<f64>>> = person
            .poses
            .iter()
            .map(|pose| {
                let iso = pose.world_from_head?;
                let here = iso.translation.vector.cast::<f64>();
                let (pan, tilt) = angles(&(iso.rotation * nalgebra::Vector3::z()).cast::<f64>());
                let rest = angles(&(nalgebra::Vector3::new(0.0, 0.0, here.z) - here)).0;
                let mut l = vec![0.0; names + 1];
                for (j, lj) in l.iter_mut().enumerate().take(names) {
                    if j == p {
                        continue;
                    }
                    let Some(there) = at(j, pose.timestamp_ns) else { continue };
                    let (a, e) = angles(&(there - here));
                    let predicted = rest + g * wrap_pi(a - rest);
                    *lj = gauss(wrap_pi(pan - predicted), sp) * gauss(tilt - gt * e, st);
                }
                // the table: pan rest + g·U(−0.6, 0.6), tilt gt·U(−0.7, −0.4), each blurred
                let uniform = |x: f64, lo: f64, hi: f64, sd: f64| (phi((x - lo) / sd) - phi((x - hi) / sd)) / (hi - lo);
                let dp = wrap_pi(pan - rest);
                l[names] = uniform(dp, -0.6 * g, 0.6 * g, sp) * uniform(tilt, -0.7 * gt, -0.4 * gt, st);
                Some(l)
            })
            .collect();
        // forward–backward over frames with a pose (a switch every ~2 s at ~22 Hz)
        let stay = 1.0 - 1.0 / 45.0;
        let m = names + 1;
        let step = |from: &[f64]| -> Vec<f64> {
            let mut to = vec![0.0; m];
            for (i, &x) in from.iter().enumerate() {
                for (j, y) in to.iter_mut().enumerate() {
                    *y += x * if i == j { stay } else { (1.0 - stay) * prior[j] / (1.0 - prior[i]).max(1e-9) };
                }
            }
            to
        };
        let valid: Vec<usize> = (0..frames.len()).filter(|&k| frames[k].is_some()).collect();
        let normalise = |v: &mut Vec<f64>| {
            let z: f64 = v.iter().sum();
            if z > 0.0 {
                v.iter_mut().for_each(|x| *x /= z);
            } else {
                v.iter_mut().for_each(|x| *x = 1.0 / m as f64);
            }
        };
        let mut forward: Vec<Vec<f64>> = Vec::with_capacity(valid.len());
        for (i, &k) in valid.iter().enumerate() {
            let mut a = if i == 0 { prior.clone() } else { step(&forward[i - 1]) };
            a.iter_mut().zip(frames[k].as_ref().unwrap()).for_each(|(x, l)| *x *= l);
            normalise(&mut a);
            forward.push(a);
        }
        let mut backward = vec![1.0 / m as f64; m];
        for i in (0..valid.len()).rev() {
            let k = valid[i];
            let post: Vec<f64> = forward[i].iter().zip(&backward).map(|(a, b)| a * b).collect();
            let best = (0..m).max_by(|&a, &b| post[a].total_cmp(&post[b])).unwrap();
            let truth = person.focus[k].map_or("none".to_owned(), |j| s.names[j].clone());
            let tracked = if best == names { "none".to_owned() } else { s.names[best].clone() };
            pairs.push((truth, tracked));
            // β_{i−1} = T · (β_i ∘ l_i)
            let mut weighted: Vec<f64> = backward.iter().zip(frames[k].as_ref().unwrap()).map(|(b, l)| b * l).collect();
            normalise(&mut weighted);
            let mut prev = vec![0.0; m];
            for (i2, x) in prev.iter_mut().enumerate() {
                for (j, w) in weighted.iter().enumerate() {
                    *x += w * if i2 == j { stay } else { (1.0 - stay) * prior[j] / (1.0 - prior[i2]).max(1e-9) };
                }
            }
            normalise(&mut prev);
            backward = prev;
        }
    }
    let c = Confusion::from_pairs(&[], pairs.iter().map(|(a, b)| (a.as_str(), b.as_str())));
    (c.kappa(), c.accuracy())
}

fn summarise(k: &[f64]) -> (f64, f64) {
    let mut sorted = k.to_vec();
    sorted.sort_by(f64::total_cmp);
    if sorted.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let tenth = (sorted.len() / 10).max(1);
    (sorted.iter().sum::<f64>() / sorted.len() as f64, sorted[..tenth].iter().sum::<f64>() / tenth as f64)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |name: &str, default: f64| {
        args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).map_or(default, |v| v.parse().unwrap())
    };
    let (select, report, minutes) = (arg("--select", 20.0) as u64, arg("--report", 40.0) as u64, arg("--minutes", 4.0));
    let from = arg("--held-out-from", 1001.0) as u64;
    let mut configs = configs();
    // ATTN_MEETING_DEFAULTS_ONLY: the defaults alone (a quick check of a change)
    if std::env::var("ATTN_MEETING_DEFAULTS_ONLY").is_ok() {
        configs = vec![Config { name: "**defaults**".into(), params: MeetingParams::default() }];
    }
    // ATTN_MEETING_SMOOTH: the defaults with the forward filter against forward–backward, at
    // each dwell
    if std::env::var("ATTN_MEETING_SMOOTH").is_ok() {
        configs = Vec::new();
        for dwell in [0.25, 0.5, 1.0] {
            for smooth in [false, true] {
                let hmm = Some(HmmParams { dwell, max_evidence: 1.0 });
                let params = MeetingParams { hmm, smooth, ..MeetingParams::default() };
                configs.push(Config { name: format!("`--dwell {dwell} --smooth {smooth}`"), params });
            }
        }
    }
    let draws = |seeds: std::ops::RangeInclusive<u64>| -> Vec<MeetingScenario> {
        seeds.into_par_iter().map(|s| simulate_meeting(s, minutes, 1_700_000_000_000_000_000)).collect()
    };
    let score = |draws: &[MeetingScenario], c: &Config| -> Vec<(f64, f64)> {
        draws.par_iter().map(|s| kappa(s, &c.params)).collect()
    };
    let kappas = |v: &[(f64, f64)]| v.iter().map(|x| x.0).collect::<Vec<_>>();
    let accuracy = |v: &[(f64, f64)]| v.iter().map(|x| x.1).sum::<f64>() / v.len() as f64;

    let selection = draws(1..=select);
    println!("## Selection (meeting seeds 1–{select}, {minutes} min)\n");
    println!("| configuration | mean κ | worst decile κ | objective |\n|---|---|---|---|");
    let mut best: Option<(f64, Config)> = None;
    for c in &configs {
        let (mean, worst) = summarise(&kappas(&score(&selection, c)));
        println!("| {} | {mean:.3} | {worst:.3} | {:.3} |", c.name, mean + worst);
        if best.as_ref().is_none_or(|b| mean + worst > b.0) {
            best = Some((mean + worst, c.clone()));
        }
    }
    let chosen = best.unwrap().1;
    println!("\nchosen: {}\n", chosen.name);
    // ATTN_MEETING_PER_DRAW: the chosen configuration's κ and accuracy per draw, with the
    // draw's people and camera limit and the draw's ceiling (for the diagnosis of one draw: a
    // draw far below its ceiling is a fit gone wrong, one near it a draw head pose cannot tell)
    let per_draw = |draws: &[MeetingScenario], from: u64| {
        if std::env::var("ATTN_MEETING_PER_DRAW").is_err() {
            return;
        }
        println!(
            "| seed | people | camera limit | κ | accuracy | ceiling κ | ceiling accuracy |\n|---|---|---|---|---|---|---|"
        );
        let ceilings: Vec<(f64, f64)> = draws.par_iter().map(ceiling).collect();
        for (i, ((s, (k, a)), (ck, ca))) in draws.iter().zip(score(draws, &chosen)).zip(ceilings).enumerate() {
            let limit = s.conditions.camera_limit_deg;
            let n = s.people.len();
            println!("| {} | {n} | {limit:.0}° | {k:.3} | {a:.3} | {ck:.3} | {ca:.3} |", from + i as u64);
        }
        println!();
    };
    per_draw(&selection, 1);
    if report == 0 {
        return; // --report 0: the selection alone
    }

    let held = draws(from..=from + report - 1);
    per_draw(&held, from);
    println!("## Held out (meeting seeds {from}–{}, {minutes} min)\n", from + report - 1);
    println!("| configuration | mean κ | worst decile κ | mean accuracy |\n|---|---|---|---|");
    let defaults = Config { name: "**defaults**".into(), params: MeetingParams::default() };
    let mut shown = vec![defaults, chosen];
    for c in &configs {
        // each method bare (no tilt, head-turn rule or HMM), and with all three
        let bare = !c.params.tilt && c.params.settle_speed_deg_s == 0.0 && c.params.hmm.is_none();
        let full = c.params.tilt && c.params.settle_speed_deg_s > 0.0 && c.params.hmm.is_some_and(|h| h.dwell == 0.25);
        let turn = !c.params.tilt && c.params.settle_speed_deg_s > 0.0 && c.params.hmm.is_some_and(|h| h.dwell == 0.25);
        if !(bare || full || turn) {
            continue;
        }
        shown.push(c.clone());
    }
    for c in &shown {
        let scores = score(&held, c);
        let (mean, worst) = summarise(&kappas(&scores));
        println!("| {} | {mean:.3} | {worst:.3} | {:.3} |", c.name, accuracy(&scores));
    }
    // what the head's direction can tell, given everything the simulator drew
    let scores: Vec<(f64, f64)> = held.par_iter().map(ceiling).collect();
    let (mean, worst) = summarise(&kappas(&scores));
    println!(
        "| the Bayes rule knowing the draw (a ceiling, no method) | {mean:.3} | {worst:.3} | {:.3} |",
        accuracy(&scores)
    );
}
