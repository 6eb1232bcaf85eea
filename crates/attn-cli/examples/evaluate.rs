//! The evaluation bench behind docs/evaluation.md: every configuration over several seeds of the
//! `office` and `search` scenarios, scored against the simulator's ground truth the way
//! `attn eval` scores (the first 60 s, the training window, are left out).
//!
//! `cargo run --release -p attn-cli --example evaluate -- [SEEDS] [MINUTES] > table.md`
//!
//! Each configuration is a set of `attn run` options, turned into parameters by the CLI's own
//! code (`attn_cli::options::pipeline_from_args`), so the rows are what those commands do.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::Arc;

use attn_cli::commands::eval::{Displacement, mean_displacement};
use attn_cli::options::pipeline_from_args;
use attn_core::eval::{Label, Predicted, evaluate};
use attn_core::{PointCloud, Start, run_protocol};
use attn_sim::{Preset, SimParams, simulate};

/// A configuration: `attn run`'s options, exactly as a user would type them.
struct Config {
    flags: &'static [&'static str],
    paper: bool,
}

impl Config {
    fn name(&self) -> String {
        match (self.paper, self.flags.is_empty()) {
            (true, true) => "`--paper`".to_owned(),
            (true, false) => format!("`--paper {}`", self.flags.join(" ")),
            (false, true) => "**defaults**".to_owned(),
            (false, false) => format!("`{}`", self.flags.join(" ")),
        }
    }
}

fn configs() -> Vec<Config> {
    let paper = |flags| Config { flags, paper: true };
    let attn = |flags| Config { flags, paper: false };
    let mut v = vec![
        paper(&[]),
        attn(&["--tau", "8", "--evidence", "raw", "--k-range", "2-8", "--refit-every", "0", "--eye-lead", "0"]),
        attn(&["--tau", "8", "--evidence", "normalized", "--k-range", "2-8", "--refit-every", "0", "--eye-lead", "0"]),
        attn(&[
            "--tau",
            "8",
            "--evidence",
            "raw",
            "--k-range",
            "2-8",
            "--refit-every",
            "0",
            "--background",
            "--background-state",
            "--eye-lead",
            "0",
        ]),
        attn(&[
            "--tau",
            "8",
            "--evidence",
            "raw",
            "--k-range",
            "2-8",
            "--refit-every",
            "0",
            "--weight-model",
            "grouped",
            "--eye-lead",
            "0",
        ]),
        attn(&[
            "--tau",
            "8",
            "--evidence",
            "raw",
            "--k-range",
            "2-8",
            "--refit-every",
            "0",
            "--hmm",
            "true",
            "--eye-lead",
            "0",
        ]),
        attn(&["--tau", "8", "--evidence", "raw", "--k-range", "2-8", "--eye-lead", "0"]),
        attn(&["--tau", "8", "--k-range", "2-8", "--refit-every", "0"]),
        attn(&["--tau", "8"]),
        attn(&[]),
        attn(&["--hmm", "true"]),
        attn(&["--refit-every", "0"]),
        attn(&["--k-range", "2-8"]),
        attn(&["--evidence", "normalized"]),
        attn(&["--weight-model", "grouped"]),
        attn(&["--background", "--background-state"]),
        attn(&["--occlusion"]),
        attn(&["--envelope", "cone"]),
        attn(&["--tau", "2"]),
        attn(&["--tau", "4"]),
        attn(&["--tau", "6"]),
        attn(&["--kernel", "uniform"]),
        attn(&["--kernel", "taper"]),
        attn(&["--tau", "4", "--background", "--background-state"]),
        attn(&["--no-gmm"]),
        attn(&["--no-gmm", "--hmm", "true"]),
        attn(&["--eye-lead", "0"]),
        attn(&["--eye-lead", "0.05"]),
        attn(&["--eye-lead", "0.15"]),
        attn(&["--eye-lead", "0.2"]),
        attn(&["--eye-lead", "0.3"]),
    ];
    // ATTN_EVAL_ONLY='tau|no-gmm' runs only the configurations whose flags contain "tau" or "no-gmm"
    v.retain(|c| std::env::var("ATTN_EVAL_ONLY").map_or(true, |f| f.split('|').any(|f| c.name().contains(f))));
    v
}

#[derive(Default, Clone)]
struct Tally {
    kappa_valid: Vec<f64>,
    tracker_failure: Vec<f64>,
    head_failure: Vec<f64>,
    framework_failure: Vec<f64>,
    per_target: std::collections::BTreeMap<String, Vec<f64>>,
    /// Per target and seed, how far its components lie from it (`None`: no component got its name).
    displacement: std::collections::BTreeMap<String, Vec<Option<Displacement>>>,
}

fn mean(v: &[f64]) -> f64 {
    let v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() { f64::NAN } else { v.iter().sum::<f64>() / v.len() as f64 }
}

fn main() {
    let seeds: u64 = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(10);
    let minutes: f64 = std::env::args().nth(2).and_then(|s| s.parse().ok()).unwrap_or(6.0);
    let configs = configs();
    println!("Seeds 1–{seeds}, {minutes} minutes each, 30 Hz; κ and failure rates after the 60 s training window.\n");
    for preset in [Preset::Office, Preset::Search] {
        let mut tallies = vec![Tally::default(); configs.len()];
        for seed in 1..=seeds {
            let s = simulate(&SimParams { minutes, ..SimParams::new(preset, seed) }).unwrap();
            let cloud = Arc::new(PointCloud::new(&s.points).unwrap());
            let poses = s.frames.measured_poses();
            let labels: Vec<Label> = attn_cli::commands::simulate::labels(&s);
            let skip = s.frames.t_ns[0] + 60_000_000_000;
            for (c, tally) in configs.iter().zip(&mut tallies) {
                // `--no-gmm` is an option of `attn run` itself (track the named targets directly)
                let no_gmm = c.flags.contains(&"--no-gmm");
                let flags: Vec<&str> = c.flags.iter().copied().filter(|f| *f != "--no-gmm").collect();
                let mut pipe = pipeline_from_args(&flags, c.paper, cloud.bounds()).unwrap();
                if no_gmm {
                    pipe.protocol.start = Start::NamedTargets;
                }
                let fov = pipe.fov.check().unwrap();
                let r = match run_protocol(cloud.clone(), fov, &poses, &s.targets, &pipe.protocol) {
                    Ok(r) => r,
                    Err(e) => {
                        eprintln!("{preset:?} seed {seed} {}: {e}", c.name());
                        continue;
                    }
                };
                let predicted: Vec<Predicted> = r
                    .frames
                    .iter()
                    .zip(&r.target_names)
                    .map(|(f, &n)| Predicted { timestamp_ns: f.timestamp_ns, target: r.names[n].clone() })
                    .collect();
                let e = evaluate(&labels, &predicted, skip, 16_000_000);
                tally.kappa_valid.push(e.kappa_valid);
                tally.tracker_failure.push(e.tracker_failure_pct);
                tally.head_failure.push(e.head_tracker_failure_pct);
                tally.framework_failure.push(e.framework_failure_pct);
                for t in &e.targets {
                    tally.per_target.entry(t.name.clone()).or_default().push(t.recall);
                }
                if let Some(m) = &r.model {
                    // as `attn eval --targets` measures it
                    let found = mean_displacement(m, &s.targets, &s.points);
                    for t in &s.targets {
                        let d = found.iter().find(|x| x.name == t.name).cloned();
                        tally.displacement.entry(t.name.clone()).or_default().push(d);
                    }
                }
            }
            eprintln!("{preset:?} seed {seed} done");
        }
        let names: Vec<String> = tallies
            .iter()
            .flat_map(|t| t.per_target.keys().cloned())
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect();
        println!("### {preset:?}\n");
        print!(
            "| configuration | κ (valid poses) | tracker failure % | framework failure % | head-tracker failure % |"
        );
        for n in &names {
            print!(" recall {n} |");
        }
        println!();
        println!("|---|---|---|---|---|{}", "---|".repeat(names.len()));
        for (c, t) in configs.iter().zip(&tallies) {
            print!(
                "| {} | {:.3} | {:.2} | {:.2} | {:.2} |",
                c.name(),
                mean(&t.kappa_valid),
                mean(&t.tracker_failure),
                mean(&t.framework_failure),
                mean(&t.head_failure)
            );
            for n in &names {
                print!(" {:.2} |", mean(t.per_target.get(n).map_or(&[][..], |v| &v[..])));
            }
            println!();
        }
        println!();
        if preset == Preset::Office {
            let tnames: Vec<String> = tallies
                .iter()
                .flat_map(|t| t.displacement.keys().cloned())
                .collect::<std::collections::BTreeSet<_>>()
                .into_iter()
                .collect();
            for (title, nearest) in [
                ("the nearest component named after the target", true),
                ("the weighted mean of the components named after the target", false),
            ] {
                println!(
                    "GMM mean to target centroid, {title} (cm; mean / largest over the seeds where the target got a component; in brackets how many did, and in how many it got several):\n"
                );
                print!("| configuration |");
                for n in &tnames {
                    print!(" {n} |");
                }
                println!("\n|---|{}", "---|".repeat(tnames.len()));
                for (c, t) in configs.iter().zip(&tallies) {
                    print!("| {} |", c.name());
                    for n in &tnames {
                        let seeds = t.displacement.get(n).map_or(&[][..], |v| &v[..]);
                        let found: Vec<f64> =
                            seeds.iter().flatten().map(|d| if nearest { d.nearest_m } else { d.combined_m }).collect();
                        let largest = found.iter().copied().fold(f64::NAN, f64::max);
                        let split = seeds.iter().flatten().filter(|d| d.components > 1).count();
                        print!(
                            " {:.1} / {:.1} ({}/{}, {split} split) |",
                            100.0 * mean(&found),
                            100.0 * largest,
                            found.len(),
                            seeds.len()
                        );
                    }
                    println!();
                }
                println!();
            }
            println!();
        }
    }
}
