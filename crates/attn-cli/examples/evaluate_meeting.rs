//! The meeting-mode evaluation behind docs/evaluation.md ("Meetings"): chooses `attn meeting`'s
//! default method on some draws of the simulated meeting family and reports every method on
//! others, held out.
//!
//! ```text
//! cargo run --release -p attn-cli --example evaluate_meeting -- [--select N] [--report N] [--minutes M]
//! ```
//!
//! - selection: meeting seeds 1..=N (default 20); the chosen configuration maximises the mean
//!   κ plus the mean of the worst decile;
//! - report: seeds 1001..1000+N (default 40).
//!
//! κ is Cohen's κ over every person's labelled frames of a draw (people, static targets and
//! `none`), each label matched to the nearest frame of the common timeline, as `attn eval`
//! scores a meeting track.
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
            let k = (((pose.timestamp_ns.saturating_sub(t0)) as f64 / period as f64).round() as usize)
                .min(r.timeline.times.len() - 1);
            let predicted = r.people[p].frames[k].target.map_or("none", |j| r.names[j].as_str());
            pairs.push((truth.map_or("none".to_owned(), |j| s.names[j].clone()), predicted.to_owned()));
        }
    }
    let c = Confusion::from_pairs(&[], pairs.iter().map(|(a, b)| (a.as_str(), b.as_str())));
    (c.kappa(), c.accuracy())
}

fn summarise(k: &[f64]) -> (f64, f64) {
    let mut sorted = k.to_vec();
    sorted.sort_by(f64::total_cmp);
    let tenth = (sorted.len() / 10).max(1);
    (sorted.iter().sum::<f64>() / sorted.len() as f64, sorted[..tenth].iter().sum::<f64>() / tenth as f64)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |name: &str, default: f64| {
        args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).map_or(default, |v| v.parse().unwrap())
    };
    let (select, report, minutes) = (arg("--select", 20.0) as u64, arg("--report", 40.0) as u64, arg("--minutes", 4.0));
    let mut configs = configs();
    // ATTN_MEETING_DEFAULTS_ONLY: the defaults alone (a quick check of a change)
    if std::env::var("ATTN_MEETING_DEFAULTS_ONLY").is_ok() {
        configs = vec![Config { name: "**defaults**".into(), params: MeetingParams::default() }];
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

    let held = draws(1001..=1000 + report);
    println!("## Held out (meeting seeds 1001–{}, {minutes} min)\n", 1000 + report);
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
}
