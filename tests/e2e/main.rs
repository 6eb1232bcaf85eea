//! End to end: the simulator's files, the CLI's commands (in-process, through `attn_cli`), the
//! readers, and the evaluation, checked against independent truths: the simulator's labels,
//! geometry, and scikit-learn's `cohen_kappa_score` (frozen in tests/reference/).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use attn_cli::{cli, commands, context};
use attn_core::eval::{Confusion, Label, Predicted, evaluate};
use attn_sim::{Behaviour, Preset, SimParams, simulate};
use clap::Parser;

/// Runs `attn ARGS…` in-process, as the binary would.
fn attn(args: &[&str]) {
    let parsed = cli::Args::try_parse_from(std::iter::once("attn").chain(args.iter().copied()))
        .unwrap_or_else(|e| panic!("bad arguments {args:?}: {e}"));
    let outcome =
        commands::dispatch(&context::Ctx::quiet(), parsed.command).unwrap_or_else(|e| panic!("attn {args:?}: {e:#}"));
    assert_eq!(outcome, commands::Outcome::Success, "attn {args:?} skipped input");
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn simulate_to(dir: &Path, preset: &str, seed: u32, minutes: f64) {
    attn(&[
        "simulate",
        "--preset",
        preset,
        "--seed",
        &seed.to_string(),
        "--minutes",
        &minutes.to_string(),
        "--out",
        s(dir),
    ]);
}

fn files(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .map(|p| (p.file_name().unwrap().into(), std::fs::read(&p).unwrap()))
        .collect();
    v.sort();
    v
}

#[test]
fn the_simulator_is_deterministic_for_a_seed() {
    let tmp = tempfile::tempdir().unwrap();
    for preset in ["office", "search", "family"] {
        let (a, b, c) = (
            tmp.path().join(format!("{preset}a")),
            tmp.path().join(format!("{preset}b")),
            tmp.path().join(format!("{preset}c")),
        );
        simulate_to(&a, preset, 4, 0.5);
        simulate_to(&b, preset, 4, 0.5);
        simulate_to(&c, preset, 5, 0.5);
        let (mut fa, mut fb, mut fc) = (files(&a), files(&b), files(&c));
        if preset == "family" {
            let read = |d: &Path| -> attn_sim::Conditions {
                serde_json::from_str(&std::fs::read_to_string(d.join("conditions.json")).unwrap()).unwrap()
            };
            let (ca, cc) = (read(&a), read(&c));
            assert_ne!(ca, cc, "seeds 4 and 5 drew the same conditions");
            for cond in [ca, cc] {
                assert!((0.6..=1.0).contains(&cond.head_share_yaw) && (0.4..=1.0).contains(&cond.head_share_pitch));
                // drawn over 0.25–4, at least (2.5 cm / 3 cm)² in effect: the objects' spacing is capped
                assert!((0.69..=4.0 + 1e-9).contains(&cond.background_density), "{}", cond.background_density);
                assert!((3..=8).contains(&cond.targets.len()));
                assert!(cond.targets.iter().all(|t| (0.4..=3.0).contains(&t.distance_m) && t.size_m <= 0.6 + 1e-9));
            }
        }
        let names: Vec<_> = fa.iter().map(|(n, _)| n.to_str().unwrap().to_owned()).collect();
        if preset == "family" {
            // each draw writes the conditions it drew beside its labels
            assert_eq!(names, ["conditions.json", "labels.csv", "poses.mcap", "scene.ply", "targets.json"]);
            fa.remove(0);
            fb.remove(0);
            fc.remove(0);
        } else {
            assert_eq!(names, ["labels.csv", "poses.mcap", "scene.ply", "targets.json"], "{preset}");
        }
        assert_eq!(fa, fb, "{preset}: the same seed wrote different files");
        // another seed changes the session (and the layout)
        assert_ne!(fa[0].1, fc[0].1, "{preset}: seeds 4 and 5 gave the same labels");
        assert_ne!(fa[1].1, fc[1].1, "{preset}: seeds 4 and 5 gave the same poses");
    }
}

/// Whether a ray from `eye` along `dir` meets `shape`, sampling every 2 mm up to 15 m (the search
/// room is 10 × 10 m).
fn ray_hits(shape: &attn_core::TargetShape, eye: [f64; 3], dir: [f64; 3], margin: f64) -> bool {
    (0..7500).any(|k| {
        let t = k as f64 * 0.002;
        let p = [0, 1, 2].map(|a| eye[a] + t * dir[a]);
        // a point just inside the surface counts: step the sample `margin` further along the ray
        shape.contains(p) || shape.contains([0, 1, 2].map(|a| p[a] + margin * dir[a]))
    })
}

#[test]
fn with_an_ideal_head_the_line_of_sight_meets_the_labelled_target() {
    for (preset, seed) in
        [(Preset::Office, 1), (Preset::Office, 2), (Preset::Search, 1), (Preset::Family, 3), (Preset::Family, 7)]
    {
        let sc = simulate(&SimParams { minutes: 2.0, behaviour: Behaviour::ideal(), ..SimParams::new(preset, seed) })
            .unwrap();
        let f = &sc.frames;
        let t0 = f.t_ns[0];
        let (mut checked, mut hits, mut first_miss) = (0, 0, None);
        for (n, fx) in sc.fixations.iter().enumerate() {
            let Some(k) = fx.target else { continue };
            let end = sc.fixations.get(n + 1).map_or(f64::INFINITY, |x| x.start_s);
            // frames of the fixation once the head turn (≤ 1.4 s for the widest turns) is over
            for i in 0..f.t_ns.len() {
                let t = (f.t_ns[i] - t0) as f64 * 1e-9;
                if t < fx.start_s + 1.5 || t >= end {
                    continue;
                }
                assert_eq!(f.label[i], Some(k), "frame {i} inside a fixation on {k}");
                assert!(f.pose_valid[i] && f.measured[i].is_some(), "an ideal tracker always has a valid pose");
                let pose = attn_core::HeadPose::new(f.t_ns[i], f.truth[i]);
                let eye = pose.eye().unwrap();
                let dir = pose.line_of_sight().unwrap();
                let (eye, dir) = ([eye.x, eye.y, eye.z].map(f64::from), [dir.x, dir.y, dir.z].map(f64::from));
                checked += 1;
                if ray_hits(&sc.targets[k].shape, eye, dir, 0.01) {
                    hits += 1;
                } else if first_miss.is_none() {
                    first_miss =
                        Some(format!("t = {t:.2} s, fixation {n} on {} from {:.2} s", sc.targets[k].name, fx.start_s));
                }
            }
        }
        assert!(checked > 50, "{preset:?}: only {checked} resting frames");
        assert_eq!(
            hits,
            checked,
            "{preset:?} seed {seed}: {} of {checked} labelled frames look elsewhere",
            checked - hits
        );
    }
}

#[test]
fn kappa_matches_scikit_learn() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("reference/kappa_sklearn.json");
    let reference: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let cases = reference["cases"].as_array().unwrap();
    assert!(cases.len() >= 8);
    for case in cases {
        let strings =
            |k: &str| case[k].as_array().unwrap().iter().map(|v| v.as_str().unwrap().to_owned()).collect::<Vec<_>>();
        let (truth, predicted) = (strings("truth"), strings("predicted"));
        let c = Confusion::from_pairs(&[], truth.iter().map(String::as_str).zip(predicted.iter().map(String::as_str)));
        let name = case["name"].as_str().unwrap();
        assert!(
            (c.kappa() - case["kappa"].as_f64().unwrap()).abs() < 1e-12,
            "{name}: κ {} vs {}",
            c.kappa(),
            case["kappa"]
        );
        assert!((c.accuracy() - case["accuracy"].as_f64().unwrap()).abs() < 1e-12, "{name}");
        // the same through `evaluate`, frames matched by timestamp
        let labels: Vec<Label> = truth
            .iter()
            .enumerate()
            .map(|(i, t)| Label { timestamp_ns: i as u64 * 1000, target: t.clone(), pose_valid: true })
            .collect();
        let pred: Vec<Predicted> = predicted
            .iter()
            .enumerate()
            .map(|(i, p)| Predicted { timestamp_ns: i as u64 * 1000 + 3, target: p.clone() })
            .collect();
        let e = evaluate(&labels, &pred, 0, 10);
        assert!((e.kappa_valid - case["kappa"].as_f64().unwrap()).abs() < 1e-12, "{name}");
    }
}

/// Simulate → `attn run` (default configuration) → score, the way a user would.
#[test]
fn simulate_run_eval_clears_the_kappa_floor() {
    let tmp = tempfile::tempdir().unwrap();
    let sim = tmp.path().join("sim");
    simulate_to(&sim, "office", 1, 3.0);
    let out = tmp.path().join("out");
    attn(&[
        "run",
        "--poses",
        s(&sim.join("poses.mcap")),
        "--scene",
        s(&sim.join("scene.ply")),
        "--targets",
        s(&sim.join("targets.json")),
        "--out",
        s(&out),
        "--no-viz",
    ]);
    let track = attn_io::write::read_track(&out.join("track.csv")).unwrap();
    let labels = attn_io::write::read_labels(&sim.join("labels.csv")).unwrap();
    let predicted: Vec<Predicted> =
        track.rows.iter().map(|r| Predicted { timestamp_ns: r.timestamp_ns, target: r.target.clone() }).collect();
    let skip = labels[0].timestamp_ns + 60_000_000_000;
    let e = evaluate(&labels, &predicted, skip, 16_000_000);
    // a dropout sends no message, so its frames have no row; every other frame has one
    let dropped = labels.iter().filter(|l| l.timestamp_ns >= skip && !l.pose_valid).count() as u64;
    assert!(e.matched + dropped >= e.frames, "{} of {} frames have no track row", e.frames - e.matched, e.frames);
    assert!(e.kappa_valid > KAPPA_FLOOR, "κ = {:.3} (floor {KAPPA_FLOOR})", e.kappa_valid);
    let screen = e.targets.iter().find(|t| t.name == "screen").unwrap();
    assert!(screen.recall > 0.8, "screen recall {:.2}", screen.recall);
}

/// The default configuration measures κ = 0.963 (valid poses) on this session (docs/evaluation.md
/// has the averages over seeds); without the eye lead (`--eye-lead 0`) 0.958, and `--paper`
/// 0.111. The floor leaves room for platform rounding and small changes, not for a
/// regression to the paper's evidence.
const KAPPA_FLOOR: f64 = 0.88;

/// Runs `attn run` with its defaults on a scenario written to `dir`, and scores it as `attn eval
/// --skip-seconds 60` does.
fn run_and_score(dir: &Path, extra: &[&str]) -> attn_core::eval::Evaluation {
    run_and_score_poses(dir, &dir.join("poses.mcap"), extra)
}

fn run_and_score_poses(dir: &Path, poses: &Path, extra: &[&str]) -> attn_core::eval::Evaluation {
    let (out, scene, targets) = (dir.join("out"), dir.join("scene.ply"), dir.join("targets.json"));
    let mut args =
        vec!["run", "--poses", s(poses), "--scene", s(&scene), "--targets", s(&targets), "--out", s(&out), "--no-viz"];
    args.extend_from_slice(extra);
    attn(&args);
    let track = attn_io::write::read_track(&out.join("track.csv")).unwrap();
    let labels = attn_io::write::read_labels(&dir.join("labels.csv")).unwrap();
    attn_io::write::score_track(&track, &labels, 60.0)
}

/// Four draws of the family the defaults were not chosen on (the evaluation selects on seeds
/// 1–24), each with a floor about 0.1 below what the defaults measure (κ on valid poses after
/// 60 s):
/// - 2001: a 7 cm object beside a background 3.5× denser than the objects, the head making 42 %
///   of each vertical gaze shift and pointing 12° above the eyes: 0.470 (the previous defaults,
///   `--evidence vote --hmm false --settle-speed-deg-s 0`: 0.065);
/// - 2002 with the head turning all the way to each target (head share 1.0): 0.967;
/// - 2003: 0.546 (0.453 with one spread for both axes). The calibration fits the head's
///   vertical share at 0.39 where the draw has 0.53 (its reading aims 14 cm above the page, and
///   a 32 cm box 0.4 m away spans 40°); the calibration before the mixture likelihood scored
///   0.783 here, and 0.842 against 0.878 on the held-out draws;
/// - 1042 (a held-out draw of the evaluation, looked at for this diagnosis): 4° of wandering
///   pose noise, glitches and looks at unnamed things, where the calibration once explained the
///   training window by one "fixation" 12° wide with its offsets at their bounds (σ_h now at
///   most 8°, and a model that explains under a tenth of the frames as fixations is no
///   calibration): κ 0.380 before, 0.886 after.
///
/// docs/evaluation.md has the mean and worst decile over 50 held-out draws.
#[test]
fn the_defaults_hold_across_draws_of_the_family() {
    let tmp = tempfile::tempdir().unwrap();
    let full = Some((1.0, 1.0));
    let cases = [(2001, None, 0.37), (2002, full, 0.86), (2003, None, 0.35), (1042, None, 0.75)];
    let mut found_small_on_dense = false;
    for (seed, head_share, floor) in cases {
        let sc = simulate(&SimParams { minutes: 3.0, head_share, ..SimParams::new(Preset::Family, seed) }).unwrap();
        let c = sc.conditions.clone().unwrap();
        found_small_on_dense |= c.background_density > 1.0 && c.targets.iter().any(|t| t.size_m <= 0.08);
        let dir = tmp.path().join(seed.to_string());
        commands::simulate::write_scenario(&dir, &sc, false, false).unwrap();
        let e = run_and_score(&dir, &[]);
        eprintln!("family seed {seed}, head share {head_share:?}: κ {:.3}", e.kappa_valid);
        assert!(e.kappa_valid > floor, "seed {seed} ({c:?}): κ = {:.3} (floor {floor})", e.kappa_valid);
    }
    assert!(found_small_on_dense, "the draws should include a small object on a dense background");
}

/// A head that turns only 60 % of the way to each target points beside and short of it. Once
/// the head–eye model is fitted, the map grows along the eyes' line of sight and puts more of
/// its attention on the targets than the map of the head's axis (`--map-sight head`), and the
/// GMM fitted to it finds at least as many targets within 5 cm; summary.json says which line
/// the map followed.
#[test]
fn the_map_follows_the_eyes_once_the_head_eye_model_is_fitted() {
    let tmp = tempfile::tempdir().unwrap();
    let sc = simulate(&SimParams { minutes: 2.0, head_share: Some((0.6, 0.6)), ..SimParams::new(Preset::Office, 3) })
        .unwrap();
    let dir = tmp.path().join("sim");
    commands::simulate::write_scenario(&dir, &sc, false, false).unwrap();
    let on_targets = |sight: &str, seeds: &str| -> (f64, usize) {
        let out = dir.join(format!("{sight}-{seeds}"));
        let (poses, scene, targets) = (dir.join("poses.mcap"), dir.join("scene.ply"), dir.join("targets.json"));
        attn(&[
            "run",
            "--poses",
            s(&poses),
            "--scene",
            s(&scene),
            "--targets",
            s(&targets),
            "--map-sight",
            sight,
            "--seed-at-targets",
            seeds,
            "--no-viz",
            "--no-pictures",
            "--out",
            s(&out),
        ]);
        let summary: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
        assert_eq!(summary["map_sight"], sight);
        let map = attn_io::cloud::read_cloud(&out.join("attention_map.ply")).unwrap();
        let attention = map.attention.unwrap();
        let total: f64 = attention.iter().map(|&a| f64::from(a)).sum();
        let inside: f64 = map
            .points
            .iter()
            .zip(&attention)
            .filter(|(p, _)| sc.targets.iter().any(|t| t.shape.contains(p.map(f64::from))))
            .map(|(_, &a)| f64::from(a))
            .sum();
        // the targets with a component named after them within 5 cm of their centroid
        let model = attn_io::pipeline::read_model(&out.join("model.json")).unwrap();
        let near = attn_core::eval::mean_displacement(&model, &sc.targets, &sc.points);
        for d in &near {
            eprintln!("--map-sight {sight} --seed-at-targets {seeds}: {} {d}", d.name);
        }
        (inside / total, near.iter().filter(|d| d.nearest_m <= 0.05).count())
    };
    let ((eyes, eyes_near), (head, head_near)) = (on_targets("eyes", "false"), on_targets("head", "false"));
    eprintln!("share of the map's attention on the targets: eyes {eyes:.3}, head {head:.3}");
    // measured: 0.623 against 0.574, and 3 targets against 2
    assert!(eyes > 1.05 * head, "eyes {eyes:.3}, head {head:.3}");
    assert!(eyes_near >= head_near, "eyes {eyes_near}, head {head_near} targets with a component within 5 cm");
    // components started at the attended targets (the default) stay on them (measured: 4
    // targets within 5 cm against 3; the mouse gains a component 2.8 cm from it)
    let (seeded, seeded_near) = on_targets("eyes", "true");
    assert_eq!(seeded, eyes, "the seeds change the mixture, not the map");
    eprintln!("targets with a component within 5 cm: {seeded_near} seeded, {eyes_near} by k-means++");
    assert!(seeded_near > eyes_near, "seeded {seeded_near}, k-means++ {eyes_near}");
}

/// With named targets, sight evidence reads the targets' volumes and the head–eye model, not
/// the GMM: tracking with `--no-gmm` gives the same track, which the evaluation bench relies on
/// to choose among configurations quickly.
#[test]
fn sight_tracks_the_same_without_a_gmm() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("sim");
    simulate_to(&dir, "family", 5, 2.0);
    let read = |sub: &str| attn_io::write::read_track(&dir.join(sub).join("track.csv")).unwrap();
    run_and_score(&dir, &[]);
    std::fs::rename(dir.join("out"), dir.join("gmm")).unwrap();
    run_and_score(&dir, &["--no-gmm"]);
    let (a, b) = (read("gmm"), read("out"));
    assert_eq!(a.names, b.names);
    assert_eq!(a.rows, b.rows);
}

/// track.csv agrees with itself: on frames with evidence the target is the name with the largest
/// `p_` and the confidence its `p_`; frames without evidence have no target (not `none`).
#[test]
fn the_track_agrees_with_itself() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("sim");
    simulate_to(&dir, "office", 2, 1.5);
    // the poses as a table, where the tracker's dropouts are rows without a pose (NaN)
    let sc = simulate(&SimParams { minutes: 1.5, ..SimParams::new(Preset::Office, 2) }).unwrap();
    let table = dir.join("poses.csv");
    attn_io::poses::write_pose_csv(&table, &sc.frames.measured_poses(), attn_core::HeadAxes::Optical).unwrap();
    for extra in [&[][..], &["--evidence", "vote"][..], &["--paper"][..]] {
        run_and_score_poses(&dir, &table, extra);
        let text = std::fs::read_to_string(dir.join("out/track.csv")).unwrap();
        // shortest round-trip numbers: no field as long as Rust's fixed notation for 1e-300
        let longest = text.lines().skip(1).flat_map(|l| l.split(',')).map(str::len).max().unwrap();
        assert!(longest <= 24, "{extra:?}: a field of {longest} characters");
        let track = attn_io::write::read_track(&dir.join("out/track.csv")).unwrap();
        let (mut ok, mut without) = (0, 0);
        for r in &track.rows {
            if r.state == "ok" {
                ok += 1;
                let (k, &p) = r.posterior.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).unwrap();
                assert_eq!(r.target, track.names[k], "{extra:?} at {}", r.timestamp_ns);
                assert_eq!(r.confidence, p, "{extra:?} at {}", r.timestamp_ns);
                assert!((r.posterior.iter().sum::<f64>() - 1.0).abs() < 1e-9);
            } else {
                without += 1;
                assert_eq!(r.target, "", "{extra:?}: a `{}` frame has a target", r.state);
                assert!(r.posterior.iter().all(|&p| p == 0.0));
            }
        }
        assert!(ok > 1000 && without > 0, "{extra:?}: {ok} frames with evidence, {without} without");
    }
}

/// A scene far from the origin (UTM-like coordinates, 500 km east and 300 m up) tracks as the
/// same scene at the origin. Points and head positions are f32, whose spacing there is 3 cm;
/// a UTM northing (4,000 km) would quantise them to 25 cm, so such logs should be given in a
/// local frame (docs: the conventions).
#[test]
fn a_scene_500_km_from_the_origin_tracks_as_at_the_origin() {
    use std::sync::Arc;

    use attn_core::{PointCloud, RunOptions, Start, TargetShape, run_protocol};
    let sc = simulate(&SimParams { minutes: 1.5, ..SimParams::new(Preset::Office, 2) }).unwrap();
    let track = |offset: [f64; 3]| {
        let points: Vec<[f32; 3]> =
            sc.points.iter().map(|p| [0, 1, 2].map(|i| (f64::from(p[i]) + offset[i]) as f32)).collect();
        let mut targets = sc.targets.clone();
        for t in &mut targets {
            match &mut t.shape {
                TargetShape::Box { center, .. } | TargetShape::Sphere { center, .. } => {
                    for i in 0..3 {
                        center[i] += offset[i];
                    }
                }
            }
        }
        let mut poses = sc.frames.measured_poses();
        for p in &mut poses {
            if let Some(iso) = &mut p.world_from_head {
                for i in 0..3 {
                    iso.translation.vector[i] = (f64::from(iso.translation.vector[i]) + offset[i]) as f32;
                }
            }
        }
        let cloud = Arc::new(PointCloud::new(&points).unwrap());
        let mut pipe = RunOptions::default().build(cloud.bounds()).unwrap();
        pipe.protocol.start = Start::NamedTargets;
        let r = run_protocol(cloud, pipe.fov.check().unwrap(), &poses, &targets, &pipe.protocol).unwrap();
        r.target_names.iter().map(|&j| r.names[j].clone()).collect::<Vec<_>>()
    };
    let (here, far) = (track([0.0; 3]), track([500_000.0, 0.0, 300.0]));
    assert_eq!(here.len(), far.len());
    let same = here.iter().zip(&far).filter(|(a, b)| a == b).count() as f64 / here.len() as f64;
    eprintln!("500 km away: {:.1} % of frames track the same target", 100.0 * same);
    assert!(same >= 0.97, "only {:.1} % of frames agree", 100.0 * same);
}
