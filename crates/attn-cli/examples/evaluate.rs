//! The evaluation bench behind docs/evaluation.md: every configuration over several seeds of the
//! `office` and `search` scenarios, scored against the simulator's ground truth the way
//! `attn eval` scores (the first 60 s, the training window, are left out).
//!
//! `cargo run --release -p attn-cli --example evaluate -- [SEEDS] [MINUTES] > table.md`
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::Arc;

use attn_core::eval::{Label, Predicted, evaluate};
use attn_core::gmm::WeightModel;
use attn_core::{
    Accumulation, Components, Envelope, Evidence, FovParams, GmmParams, HmmParams, Kernel, MapParams, OcclusionParams,
    PointCloud, ProtocolParams, Refit, TrackerParams, run_protocol,
};
use attn_sim::{Preset, SimParams, simulate};

struct Config {
    name: &'static str,
    fov: FovParams,
    protocol: ProtocolParams,
}

fn configs() -> Vec<Config> {
    let fov = FovParams::default();
    let paper = ProtocolParams::paper();
    let best = {
        let mut p = ProtocolParams::paper();
        p.gmm = GmmParams::new(Components::Bic { min: 2, max: 12 });
        p.tracker = TrackerParams::paper().evidence(Evidence::Vote).hmm(Some(HmmParams::default()));
        p.refit = Refit::Every { seconds: 30.0 };
        p
    };
    let with = |f: &dyn Fn(&mut ProtocolParams)| {
        let mut p = best.clone();
        f(&mut p);
        p
    };
    let mut v = vec![
        Config { name: "paper (eq. 15, K 2–8, fit once)", fov, protocol: paper.clone() },
        Config {
            name: "paper + normalised evidence",
            fov,
            protocol: {
                let mut p = paper.clone();
                p.tracker = p.tracker.evidence(Evidence::Normalized);
                p
            },
        },
        Config {
            name: "paper + background class",
            fov,
            protocol: {
                let mut p = paper.clone();
                p.gmm = p.gmm.background([-5.0, -5.0, -1.0], [15.0, 15.0, 4.0]);
                p.tracker = p.tracker.background(true);
                p
            },
        },
        Config {
            name: "paper + HMM (normalised)",
            fov,
            protocol: {
                let mut p = paper.clone();
                p.tracker = p.tracker.evidence(Evidence::Normalized).hmm(Some(HmmParams::default()));
                p
            },
        },
        Config {
            name: "paper + refit every 30 s",
            fov,
            protocol: {
                let mut p = paper.clone();
                p.refit = Refit::Every { seconds: 30.0 };
                p
            },
        },
        Config {
            name: "paper + grouped GMM (eq. 10)",
            fov,
            protocol: {
                let mut p = paper.clone();
                p.gmm = p.gmm.weight_model(WeightModel::Grouped);
                p
            },
        },
        Config {
            name: "votes",
            fov,
            protocol: {
                let mut p = paper.clone();
                p.tracker = p.tracker.evidence(Evidence::Vote);
                p
            },
        },
        Config {
            name: "votes + K 2–12",
            fov,
            protocol: with(&|p| {
                p.tracker = p.tracker.hmm(None);
                p.refit = Refit::Once;
            }),
        },
        Config { name: "votes + K 2–12 + HMM", fov, protocol: with(&|p| p.refit = Refit::Once) },
        Config { name: "votes + K 2–12 + HMM + refit 30 s", fov, protocol: best.clone() },
        Config {
            name: "… + occlusion",
            fov,
            protocol: with(&|p| p.map = MapParams::new(Accumulation::Cumulative).occlusion(OcclusionParams::default())),
        },
        Config { name: "… cone 60°", fov: FovParams::new(Envelope::cone_deg(60.0)), protocol: best.clone() },
        Config { name: "… τ = 2", fov: fov.kernel(Kernel::Gaussian { tau: 2.0 }), protocol: best.clone() },
        Config { name: "… τ = 3", fov: fov.kernel(Kernel::Gaussian { tau: 3.0 }), protocol: best.clone() },
        Config { name: "… τ = 4", fov: fov.kernel(Kernel::Gaussian { tau: 4.0 }), protocol: best.clone() },
        Config { name: "… τ = 6", fov: fov.kernel(Kernel::Gaussian { tau: 6.0 }), protocol: best.clone() },
        Config {
            name: "… τ = 4, no HMM",
            fov: fov.kernel(Kernel::Gaussian { tau: 4.0 }),
            protocol: with(&|p| p.tracker = p.tracker.hmm(None)),
        },
        Config {
            name: "… τ = 4, fit once",
            fov: fov.kernel(Kernel::Gaussian { tau: 4.0 }),
            protocol: with(&|p| p.refit = Refit::Once),
        },
        Config {
            name: "… τ = 4 + occlusion",
            fov: fov.kernel(Kernel::Gaussian { tau: 4.0 }),
            protocol: with(&|p| p.map = MapParams::new(Accumulation::Cumulative).occlusion(OcclusionParams::default())),
        },
        Config {
            name: "… τ = 3 + occlusion",
            fov: fov.kernel(Kernel::Gaussian { tau: 3.0 }),
            protocol: with(&|p| p.map = MapParams::new(Accumulation::Cumulative).occlusion(OcclusionParams::default())),
        },
        Config { name: "… τ = 12", fov: fov.kernel(Kernel::Gaussian { tau: 12.0 }), protocol: best.clone() },
        Config { name: "… uniform kernel", fov: fov.kernel(Kernel::Uniform), protocol: best.clone() },
        Config {
            name: "… grouped GMM",
            fov,
            protocol: with(&|p| p.gmm = p.gmm.clone().weight_model(WeightModel::Grouped)),
        },
    ];
    // ATTN_EVAL_ONLY=τ runs only the configurations whose name contains "τ"
    v.retain(|c| std::env::var("ATTN_EVAL_ONLY").map_or(true, |f| c.name.contains(&f)));
    v
}

#[derive(Default, Clone)]
struct Tally {
    kappa_valid: Vec<f64>,
    tracker_failure: Vec<f64>,
    head_failure: Vec<f64>,
    framework_failure: Vec<f64>,
    per_target: std::collections::BTreeMap<String, Vec<f64>>,
    displacement: std::collections::BTreeMap<String, Vec<f64>>,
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
            let labels: Vec<Label> = s
                .frames
                .t_ns
                .iter()
                .zip(&s.frames.label)
                .zip(&s.frames.pose_valid)
                .map(|((&t, l), &v)| Label {
                    timestamp_ns: t,
                    target: l.map_or("none".into(), |k| s.targets[k].name.clone()),
                    pose_valid: v,
                })
                .collect();
            let skip = s.frames.t_ns[0] + 60_000_000_000;
            for (c, tally) in configs.iter().zip(&mut tallies) {
                let fov = c.fov.check().unwrap();
                let r = match run_protocol(cloud.clone(), fov, &poses, &s.targets, &c.protocol) {
                    Ok(r) => r,
                    Err(e) => {
                        eprintln!("{preset:?} seed {seed} {}: {e}", c.name);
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
                    for t in &s.targets {
                        let inside: Vec<[f64; 3]> =
                            s.points.iter().map(|p| p.map(f64::from)).filter(|p| t.shape.contains(*p)).collect();
                        if inside.is_empty() {
                            continue;
                        }
                        let c = [0, 1, 2].map(|a| inside.iter().map(|p| p[a]).sum::<f64>() / inside.len() as f64);
                        let d = m
                            .components
                            .iter()
                            .filter(|x| x.name == t.name)
                            .map(|x| ((0..3).map(|a| (x.mean[a] - c[a]).powi(2)).sum::<f64>()).sqrt())
                            .min_by(f64::total_cmp);
                        tally.displacement.entry(t.name.clone()).or_default().push(d.unwrap_or(f64::NAN));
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
                c.name,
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
            println!(
                "GMM mean to target centroid (cm; mean over seeds where the target got a component, count in brackets):\n"
            );
            let tnames: Vec<String> = tallies
                .iter()
                .flat_map(|t| t.displacement.keys().cloned())
                .collect::<std::collections::BTreeSet<_>>()
                .into_iter()
                .collect();
            print!("| configuration |");
            for n in &tnames {
                print!(" {n} |");
            }
            println!("\n|---|{}", "---|".repeat(tnames.len()));
            for (c, t) in configs.iter().zip(&tallies) {
                print!("| {} |", c.name);
                for n in &tnames {
                    let v = t.displacement.get(n).cloned().unwrap_or_default();
                    let found: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
                    print!(" {:.1} ({}/{}) |", 100.0 * mean(&found), found.len(), v.len());
                }
                println!();
            }
            println!();
        }
    }
}
