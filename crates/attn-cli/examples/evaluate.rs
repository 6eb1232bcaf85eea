//! The evaluation bench behind docs/evaluation.md: chooses the tracker's defaults on one set of
//! simulated draws and reports them on others, held out, beside the paper's configuration, the
//! previous defaults and the nearest-centre rule; and on the real VR café sessions when
//! `../shared/data/vr_cafe` is there (reported, never used to choose).
//!
//! ```text
//! cargo run --release -p attn-cli --example evaluate -- [--select N] [--select-from SEED] [--report N] [--minutes M] [--out DIR] [--no-vr] [--select-only] [--select-gmm] [--vr-only]
//! python3 scripts/plot_evaluation.py DIR/runs.csv docs/img
//! ```
//!
//! - selection: `family` seeds 1..=N (default 16) and `office`/`search` seeds 1–3, every
//!   configuration of the sight grid (or those of `ATTN_EVAL_CONFIGS`, `;`-separated flag sets); the chosen one maximises the mean κ plus the mean of the
//!   worst decile;
//! - report: `family` seeds 1001..1000+N (default 50), `office` and `search` seeds 11–15, the VR
//!   sessions: the defaults (what `attn run` does without options), `--paper`, the defaults
//!   before sight evidence (`--evidence vote --hmm false --settle-speed-deg-s 0`) and the rule that picks the target whose centre is
//!   nearest the head's line of sight within 25°.
//!
//! κ is over frames with a trustworthy pose, after the 60 s training window, as `attn eval`
//! scores. Each configuration is a set of `attn run` options turned into parameters by the CLI's
//! own code (`attn_cli::options::run_options_from_args`, then `RunOptions::build`). DIR/runs.csv has one row per run with the
//! draw's conditions, for the sensitivity plots.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::print_stdout, clippy::print_stderr)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use attn_cli::options::run_options_from_args;
use attn_core::eval::mean_displacement;
use attn_core::eval::{Label, Predicted, evaluate};
use attn_core::{HeadPose, NamedTarget, PointCloud, Start, run_protocol};
use attn_sim::{Conditions, Preset, SimParams, simulate};
use rayon::prelude::*;

const USAGE: &str =
    "evaluate [--select N] [--select-from SEED] [--report N] [--minutes M] [--out DIR] [--no-vr] [--select-only] [--select-gmm] [--vr-only]

  --select N         family draws to choose the defaults on (default 16)
  --select-from SEED the first of them (default 1; the report uses 1001 on)
  --report N         held-out family draws (default 50)
  --minutes M        session length (default 4)
  --out DIR          where runs.csv goes (default target/evaluation)
  --no-vr            leave out the VR café sessions
  --select-only      stop after the selection
  --select-gmm       fit the GMM in the selection too, for its column of GMM means near the targets
  --vr-only          only the VR café sessions, with the selection's configurations
  ATTN_EVAL_CONFIGS  ';'-separated flag sets to select among instead of the grid";

/// A configuration: `attn run`'s options, exactly as a user would type them.
#[derive(Clone)]
struct Config {
    name: String,
    flags: Vec<String>,
    paper: bool,
    /// The nearest-centre rule instead of attn.
    rule: bool,
}

impl Config {
    fn attn(flags: &[&str]) -> Config {
        let name = if flags.is_empty() { "**defaults**".to_owned() } else { format!("`{}`", flags.join(" ")) };
        Config { name, flags: flags.iter().map(|s| (*s).to_owned()).collect(), paper: false, rule: false }
    }
}

/// The sight grid the defaults are chosen from.
fn selection_configs() -> Vec<Config> {
    // ATTN_EVAL_CONFIGS='--eye-lead 0.2;--hmm true' selects among these instead
    if let Ok(list) = std::env::var("ATTN_EVAL_CONFIGS") {
        return list.split(';').map(|c| Config::attn(&c.split_whitespace().collect::<Vec<_>>())).collect();
    }
    // the field around the defaults (the other options at their defaults), then what each
    // part of the method is worth
    let mut v = Vec::new();
    for sd in ["4.5", "6", "8"] {
        for none in ["1.5", "2", "3"] {
            v.push(Config::attn(&["--gaze-sd-deg", sd, "--none-sd", none]));
        }
    }
    for ablation in [
        &["--hmm", "false"][..],
        &["--settle-speed-deg-s", "0"],
        &["--hmm", "false", "--settle-speed-deg-s", "0"],
        &["--calibrate-head-eye", "false"],
        &["--eye-lead", "0"],
    ] {
        v.push(Config::attn(ablation));
    }
    v
}

fn report_configs() -> Vec<Config> {
    vec![
        Config::attn(&[]),
        Config { name: "`--paper`".into(), flags: vec![], paper: true, rule: false },
        Config {
            name: "previous defaults: `--evidence vote --hmm false --settle-speed-deg-s 0`".into(),
            ..Config::attn(&["--evidence", "vote", "--hmm", "false", "--settle-speed-deg-s", "0"])
        },
        Config { name: "nearest centre within 25°".into(), flags: vec![], paper: false, rule: true },
    ]
}

/// One scene and session with ground truth.
struct Case {
    set: &'static str,
    id: String,
    points: Vec<[f32; 3]>,
    targets: Vec<NamedTarget>,
    poses: Vec<HeadPose>,
    labels: Vec<Label>,
    conditions: Option<Conditions>,
}

fn simulated(set: &'static str, preset: Preset, seed: u64, minutes: f64) -> Case {
    let s = simulate(&SimParams { minutes, ..SimParams::new(preset, seed) }).unwrap();
    Case {
        set,
        id: format!("{preset:?} {seed}").to_lowercase(),
        labels: s.labels(),
        poses: s.frames.measured_poses(),
        points: s.points,
        targets: s.targets,
        conditions: s.conditions,
    }
}

/// The VR café sessions (poses, labels), read as `attn run` and `attn eval` read them.
fn vr_cases(root: &Path) -> Vec<Case> {
    let Ok(cloud) = attn_io::cloud::read_cloud(&root.join("scene.ply")) else { return Vec::new() };
    let targets = attn_io::targets::read_targets(&root.join("targets.json")).unwrap().targets;
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(root.join("sessions")).unwrap().map(|e| e.unwrap().path()).collect();
    dirs.sort();
    dirs.iter()
        .map(|d| {
            let poses = attn_io::poses::read_poses(&d.join("poses.csv"), &attn_io::poses::PoseOptions::default())
                .unwrap()
                .remove(0)
                .poses;
            Case {
                set: "vr_cafe",
                id: d.file_name().unwrap().to_string_lossy().into_owned(),
                points: cloud.points.clone(),
                targets: targets.clone(),
                poses,
                labels: attn_io::write::read_labels(&d.join("labels.csv")).unwrap(),
                conditions: None,
            }
        })
        .collect()
}

/// What one run scored.
#[derive(Clone)]
struct Score {
    kappa: f64,
    tracker_failure: f64,
    /// Per target ≥ 10 cm with a component: the distance of its nearest component's mean from its centroid.
    displacement: Vec<f64>,
    /// The fitted head–eye model, if any.
    head_eye: Option<attn_core::HeadEyeModel>,
}

/// The nearest-centre rule: the target whose centre is nearest the head's line of sight, within
/// 25°; `none` beyond.
fn rule(case: &Case) -> Vec<Predicted> {
    case.poses
        .iter()
        .map(|p| {
            let target = p.world_from_head.as_ref().and_then(|iso| {
                let eye = iso.translation.vector.cast::<f64>();
                let sight = (iso.rotation * attn_core::math::Vec3::z()).cast::<f64>();
                case.targets
                    .iter()
                    .map(|t| {
                        let d = (nalgebra::Vector3::from(t.shape.center()) - eye).normalize();
                        (t, sight.dot(&d).clamp(-1.0, 1.0).acos())
                    })
                    .filter(|(_, a)| a.to_degrees() <= 25.0)
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .map(|(t, _)| t.name.clone())
            });
            Predicted { timestamp_ns: p.timestamp_ns, target: target.unwrap_or_else(|| "none".into()) }
        })
        .collect()
}

fn run(case: &Case, config: &Config, fast: bool) -> Option<Score> {
    let skip = case.labels.iter().map(|l| l.timestamp_ns).min()? + 60_000_000_000;
    let tolerance = attn_core::eval::matching_tolerance(&case.labels);
    let (predicted, model, head_eye) = if config.rule {
        (rule(case), None, None)
    } else {
        let cloud = Arc::new(PointCloud::new(&case.points).ok()?);
        let flags: Vec<&str> = config.flags.iter().map(String::as_str).collect();
        let mut pipe = run_options_from_args(&flags, config.paper).unwrap().build(cloud.bounds()).unwrap();
        pipe.protocol.tracker.parallel = false;
        if fast {
            // with named targets, sight evidence does not use the GMM: the track is the same
            // without one (tests/e2e: `sight_tracks_the_same_without_a_gmm`)
            pipe.protocol.start = Start::NamedTargets;
        }
        let fov = pipe.fov.check().unwrap();
        let r = match run_protocol(cloud, fov, &case.poses, &case.targets, &pipe.protocol) {
            Ok(r) => r,
            Err(e) => {
                eprintln!("{} {}: {e}", case.id, config.name);
                return None;
            }
        };
        let predicted = r
            .frames
            .iter()
            .zip(&r.target_names)
            .map(|(f, &n)| Predicted { timestamp_ns: f.timestamp_ns, target: r.names[n].clone() })
            .collect();
        (predicted, r.model, r.head_eye)
    };
    let e = evaluate(&case.labels, &predicted, skip, tolerance);
    let mut displacement = Vec::new();
    if let Some(m) = &model {
        for d in mean_displacement(m, &case.targets, &case.points) {
            let size = case.targets.iter().find(|t| t.name == d.name).map_or(0.0, largest_size);
            if size >= 0.10 {
                displacement.push(d.nearest_m);
            }
        }
    }
    Some(Score { kappa: e.kappa_valid, tracker_failure: e.tracker_failure_pct, displacement, head_eye })
}

/// How many of the displacements are within 5 cm, "k/n" ("—" for none).
fn within_5_cm(d: &[f64]) -> String {
    if d.is_empty() { "—".to_owned() } else { format!("{}/{}", d.iter().filter(|&&x| x <= 0.05).count(), d.len()) }
}

fn largest_size(t: &NamedTarget) -> f64 {
    match &t.shape {
        attn_core::TargetShape::Box { size, .. } => size.iter().copied().fold(0.0, f64::max),
        attn_core::TargetShape::Sphere { radius, .. } => 2.0 * radius,
    }
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() { f64::NAN } else { v.iter().sum::<f64>() / v.len() as f64 }
}

/// The mean of the lowest tenth (at least one value).
fn worst_decile(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len().div_ceil(10).max(1).min(s.len());
    mean(&s[..n])
}

/// Runs every (case, config) pair, in parallel over the pairs.
fn run_all(cases: &[Case], configs: &[Config], fast: bool) -> Vec<Vec<Option<Score>>> {
    let jobs: Vec<(usize, usize)> = (0..cases.len()).flat_map(|c| (0..configs.len()).map(move |k| (c, k))).collect();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let scores: Vec<Option<Score>> = jobs
        .par_iter()
        .map(|&(c, k)| {
            let s = run(&cases[c], &configs[k], fast);
            let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            if n.is_multiple_of(10) || n == jobs.len() {
                eprintln!("{n}/{} runs", jobs.len());
            }
            s
        })
        .collect();
    scores.chunks(configs.len()).map(<[_]>::to_vec).collect()
}

fn arg(name: &str) -> Option<String> {
    let args: Vec<String> = std::env::args().collect();
    args.iter().position(|a| a == name).and_then(|i| args.get(i + 1).cloned())
}

fn main() {
    if std::env::args().any(|a| a == "--help" || a == "-h") {
        println!("{}", USAGE);
        return;
    }
    if std::env::args().any(|a| a == "--vr-only") {
        // a check on the real sessions alone, with the selection's configurations
        let vr = vr_cases(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/vr_cafe"));
        let configs = selection_configs();
        let scores = run_all(&vr, &configs, true);
        println!("| configuration | mean κ | worst decile κ | per session |\n|---|---|---|---|");
        for (k, c) in configs.iter().enumerate() {
            let kappas: Vec<f64> = scores.iter().filter_map(|per| per[k].as_ref().map(|s| s.kappa)).collect();
            let each: Vec<String> = kappas.iter().map(|k| format!("{k:.3}")).collect();
            println!("| {} | {:.3} | {:.3} | {} |", c.name, mean(&kappas), worst_decile(&kappas), each.join(" "));
        }
        return;
    }
    let n_select: u64 = arg("--select").and_then(|s| s.parse().ok()).unwrap_or(16);
    let select_from: u64 = arg("--select-from").and_then(|s| s.parse().ok()).unwrap_or(1);
    let n_report: u64 = arg("--report").and_then(|s| s.parse().ok()).unwrap_or(50);
    let minutes: f64 = arg("--minutes").and_then(|s| s.parse().ok()).unwrap_or(4.0);
    let out = PathBuf::from(arg("--out").unwrap_or_else(|| "target/evaluation".into()));
    std::fs::create_dir_all(&out).unwrap();
    let mut rows = std::fs::File::create(out.join("runs.csv")).unwrap();
    writeln!(
        rows,
        "phase,set,case,config,kappa,tracker_failure_pct,head_share_yaw,head_share_pitch,head_pitch_bias_deg,label_switch_s,reading_offset_m,background_density,smallest_target_m,mean_distance_m,targets,pose_noise_deg,fitted_gain_yaw,fitted_gain_pitch,fitted_pitch_offset_deg,fitted_yaw_offset_deg"
    )
    .unwrap();
    let write_rows =
        |rows: &mut std::fs::File, phase: &str, cases: &[Case], configs: &[Config], scores: &[Vec<Option<Score>>]| {
            for (case, per) in cases.iter().zip(scores) {
                let c = case.conditions.as_ref();
                let f = |g: &dyn Fn(&Conditions) -> f64| c.map_or(String::new(), |c| format!("{:.4}", g(c)));
                for (config, s) in configs.iter().zip(per) {
                    let Some(s) = s else { continue };
                    writeln!(
                        rows,
                        "{phase},{},{},\"{}\",{:.4},{:.3},{},{},{},{},{},{},{},{},{},{},{}",
                        case.set,
                        case.id,
                        config.name.replace(['`', '*'], ""),
                        s.kappa,
                        s.tracker_failure,
                        f(&|c| c.head_share_yaw),
                        f(&|c| c.head_share_pitch),
                        f(&|c| c.head_pitch_bias_deg),
                        f(&|c| c.label_switch_s),
                        f(&|c| c.reading_offset_m),
                        f(&|c| c.background_density),
                        f(&|c| c.targets.iter().map(|t| t.size_m).fold(f64::INFINITY, f64::min)),
                        f(&|c| mean(&c.targets.iter().map(|t| t.distance_m).collect::<Vec<_>>())),
                        f(&|c| c.targets.len() as f64),
                        f(&|c| c.pose_noise_deg),
                        s.head_eye.map_or(",,,".into(), |m| format!(
                            "{:.3},{:.3},{:.2},{:.2}",
                            m.gain_yaw, m.gain_pitch, m.pitch_offset_deg, m.yaw_offset_deg
                        )),
                    )
                    .unwrap();
                }
            }
        };

    // 1. selection
    let family_seeds = select_from..select_from + n_select;
    let mut select: Vec<Case> = family_seeds.clone().map(|s| simulated("family", Preset::Family, s, minutes)).collect();
    for s in 1..=3 {
        select.push(simulated("office", Preset::Office, s, minutes));
        select.push(simulated("search", Preset::Search, s, minutes));
    }
    let configs = selection_configs();
    // --select-gmm: fit the GMM too (slower; κ is the same with sight evidence), for the
    // column of GMM means near the targets
    let with_gmm = std::env::args().any(|a| a == "--select-gmm");
    let scores = run_all(&select, &configs, !with_gmm);
    write_rows(&mut rows, "select", &select, &configs, &scores);
    println!(
        "## Selection: family seeds {}–{}, office and search seeds 1–3, {minutes} min each\n\n| configuration | mean κ | worst decile κ | objective |{}\n|---|---|---|---|{}",
        family_seeds.start,
        family_seeds.end - 1,
        if with_gmm { " GMM means within 5 cm (targets ≥ 10 cm) |" } else { "" },
        if with_gmm { "---|" } else { "" },
    );
    let mut best = (f64::NEG_INFINITY, 0);
    for (k, c) in configs.iter().enumerate() {
        let kappas: Vec<f64> = scores.iter().filter_map(|per| per[k].as_ref().map(|s| s.kappa)).collect();
        let objective = mean(&kappas) + worst_decile(&kappas);
        if objective > best.0 {
            best = (objective, k);
        }
        let gmm = if with_gmm {
            let d: Vec<f64> =
                scores.iter().filter_map(|per| per[k].as_ref()).flat_map(|s| s.displacement.clone()).collect();
            format!(" {} |", within_5_cm(&d))
        } else {
            String::new()
        };
        println!("| {} | {:.3} | {:.3} | {:.3} |{gmm}", c.name, mean(&kappas), worst_decile(&kappas), objective);
    }
    println!("\nChosen: {}\n", configs[best.1].name);
    drop(select);
    if std::env::args().any(|a| a == "--select-only") {
        return;
    }

    // 2. report, on draws not used above
    let mut sets: Vec<(&str, Vec<Case>)> = vec![
        (
            "family (held out)",
            (1001..=1000 + n_report).map(|s| simulated("family", Preset::Family, s, minutes)).collect(),
        ),
        ("office", (11..=15).map(|s| simulated("office", Preset::Office, s, minutes)).collect()),
        ("search", (11..=15).map(|s| simulated("search", Preset::Search, s, minutes)).collect()),
    ];
    let vr = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/vr_cafe");
    let vr = if std::env::args().any(|a| a == "--no-vr") { Vec::new() } else { vr_cases(&vr) };
    if vr.is_empty() {
        eprintln!("skipped: the VR café sessions (../shared/data/vr_cafe is absent)");
    } else {
        sets.push(("vr_cafe (real people)", vr));
    }
    let chosen = &configs[best.1];
    let params = |flags: &[String], paper| {
        let flags: Vec<&str> = flags.iter().map(String::as_str).collect();
        run_options_from_args(&flags, paper).unwrap()
    };
    let same = params(&chosen.flags, false) == params(&[], false);
    let mut report = report_configs();
    if same {
        println!("The defaults are the chosen configuration.\n");
    } else {
        println!("The defaults are NOT the chosen configuration: both are reported.\n");
        report.insert(1, Config { name: format!("chosen: {}", chosen.name.trim_matches('`')), ..chosen.clone() });
    }
    let configs = report;
    for (title, cases) in &sets {
        let scores = run_all(cases, &configs, false);
        write_rows(&mut rows, "report", cases, &configs, &scores);
        println!(
            "## {title}: {} cases\n\n| configuration | mean κ | worst decile κ | tracker failure % | GMM means within 5 cm (targets ≥ 10 cm) |\n|---|---|---|---|---|",
            cases.len()
        );
        for (k, c) in configs.iter().enumerate() {
            let runs: Vec<&Score> = scores.iter().filter_map(|per| per[k].as_ref()).collect();
            let kappas: Vec<f64> = runs.iter().map(|s| s.kappa).collect();
            let failures: Vec<f64> = runs.iter().map(|s| s.tracker_failure).collect();
            let d: Vec<f64> = runs.iter().flat_map(|s| s.displacement.iter().copied()).collect();
            let within = within_5_cm(&d);
            println!(
                "| {} | {:.3} | {:.3} | {:.2} | {within} |",
                c.name,
                mean(&kappas),
                worst_decile(&kappas),
                mean(&failures)
            );
        }
        if title.starts_with("vr") {
            println!("\nPer session (κ):\n");
            for (case, per) in cases.iter().zip(&scores) {
                let cells: Vec<String> =
                    per.iter().map(|s| s.as_ref().map_or("—".into(), |s| format!("{:.3}", s.kappa))).collect();
                println!("- {}: {}", case.id, cells.join(" / "));
            }
        }
        println!();
    }
    eprintln!("wrote {}", out.join("runs.csv").display());
}
