//! The committed corpus of bad inputs (`tests/bad_inputs/`, written by
//! `cargo run -p attn-io --example write_bad_inputs`): `attn` run on each file as a user would,
//! each asserted to give its one clear error (exit 1, naming the file and the place) or its
//! counted loss (exit 3, the loss on stderr and in summary.json's `data_loss`). Options out of
//! range are usage errors (exit 2).
#![allow(clippy::expect_used)]

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;

use common::{attn, text};

fn corpus(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/bad_inputs").join(name)
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// `attn run` on the good session with one input replaced.
fn run_with(poses: &Path, scene: &Path, targets: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args =
        vec!["run", "--poses", s(poses), "--scene", s(scene), "--targets", s(targets), "--out", s(out), "--no-viz"];
    if !extra.contains(&"--model") {
        args.extend_from_slice(&["--train-seconds", "4"]);
    }
    args.extend_from_slice(extra);
    attn(&args)
}

/// What a case must give: the exit code and words its stderr must hold.
fn expect(o: &Output, code: i32, words: &[&str], case: &str) {
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(code), "{case}: exit code; stderr:\n{err}");
    for w in words {
        assert!(err.contains(w), "{case}: stderr lacks `{w}`:\n{err}");
    }
    if code == 1 {
        let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("attn: error")).collect();
        assert_eq!(lines.len(), 1, "{case}: one error line:\n{err}");
        assert!(!err.contains("Line "), "{case}: no parser line for a binary file:\n{err}");
    }
}

/// The skipped records summary.json counts.
fn data_loss(out: &Path) -> u64 {
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary.json")).expect("json");
    summary["data_loss"]["skipped"]
        .as_object()
        .map_or(0, |kinds| kinds.values().map(|k| k["count"].as_u64().unwrap_or(0)).sum())
}

#[test]
fn the_good_session_runs_clean() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (scene, targets) = (corpus("good/scene.ply"), corpus("good/targets.json"));
    for poses in ["good/poses.csv", "good/poses.mcap"] {
        let out = dir.path().join(poses.replace('/', "_"));
        let o = run_with(&corpus(poses), &scene, &targets, &out, &[]);
        expect(&o, 0, &[], poses);
        assert_eq!(data_loss(&out), 0, "{poses}");
        // the head aims at each box's centre: all but the frames of the turns are right
        let e =
            attn(&["eval", "--track", s(&out.join("track.csv")), "--labels", s(&corpus("good/labels.csv")), "--json"]);
        let e: serde_json::Value = serde_json::from_slice(&e.stdout).expect("eval --json");
        let accuracy = e["accuracy"].as_f64().expect("accuracy");
        assert!(accuracy > 0.95, "{poses}: accuracy {accuracy}");
    }
}

#[test]
fn counted_loss_exits_3_and_is_in_the_summary() {
    let dir = tempfile::tempdir().expect("tempdir");
    let good = |n: &str| corpus(&format!("good/{n}"));
    let cases: [(&str, PathBuf, PathBuf, &[&str]); 7] = [
        ("corrupt_chunk.mcap", corpus("corrupt_chunk.mcap"), good("scene.ply"), &["corrupt", "corrupt_chunk.mcap"]),
        ("negative_stamp.mcap", corpus("negative_stamp.mcap"), good("scene.ply"), &["negative"]),
        ("quaternion_off_unit.csv", corpus("quaternion_off_unit.csv"), good("scene.ply"), &["not a unit quaternion"]),
        (
            "more_points_than_declared.ply",
            good("poses.csv"),
            corpus("more_points_than_declared.ply"),
            &["after the header's vertex count", "declares 500 vertices, 50 more"],
        ),
        (
            "more_points_than_declared.pcd",
            good("poses.csv"),
            corpus("more_points_than_declared.pcd"),
            &["after the header's POINTS", "declares 500 points, 50 more"],
        ),
        ("infinite_points.ply", good("poses.csv"), corpus("infinite_points.ply"), &["non-finite", "point 10"]),
        ("non_finite_points.xyz", good("poses.csv"), corpus("non_finite_points.xyz"), &["non-finite", "line "]),
    ];
    for (case, poses, scene, words) in cases {
        let out = dir.path().join(case);
        let o = run_with(&poses, &scene, &good("targets.json"), &out, &[]);
        expect(&o, 3, words, case);
        assert!(data_loss(&out) > 0, "{case}: summary.json counts the loss");
    }
    // the corrupt chunk's messages are not used: fewer frames than the good bag, none invented
    let frames = |out: &Path| {
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary")).expect("json");
        summary["frames"]["total"].as_u64().expect("frames")
    };
    let clean = dir.path().join("clean");
    expect(&run_with(&good("poses.mcap"), &good("scene.ply"), &good("targets.json"), &clean, &[]), 0, &[], "clean");
    assert!(frames(&dir.path().join("corrupt_chunk.mcap")) < frames(&clean));
    // three non-finite lines of the XYZ are counted, one each
    assert_eq!(data_loss(&dir.path().join("non_finite_points.xyz")), 3);
    // two infinite points of the PLY
    assert_eq!(data_loss(&dir.path().join("infinite_points.ply")), 2);
    // a third of the frames have a scaled quaternion
    assert_eq!(data_loss(&dir.path().join("quaternion_off_unit.csv")), 120);
}

#[test]
fn unusable_files_are_one_line_errors_naming_file_and_place() {
    let dir = tempfile::tempdir().expect("tempdir");
    let good = |n: &str| corpus(&format!("good/{n}"));
    let cases: [(&str, PathBuf, PathBuf, PathBuf, &[&str]); 9] = [
        (
            "truncated.mcap",
            corpus("truncated.mcap"),
            good("scene.ply"),
            good("targets.json"),
            &["truncated or corrupt", "byte 45", "truncated.mcap"],
        ),
        (
            "truncated_binary.ply",
            good("poses.csv"),
            corpus("truncated_binary.ply"),
            good("targets.json"),
            &["ends after 300 of the 500 vertices", "byte ", "truncated_binary.ply"],
        ),
        (
            "width_not_points.pcd",
            good("poses.csv"),
            corpus("width_not_points.pcd"),
            good("targets.json"),
            &["WIDTH × HEIGHT (400 × 1) is not POINTS (500)", "width_not_points.pcd"],
        ),
        (
            "quaternion_zero.csv",
            corpus("quaternion_zero.csv"),
            good("scene.ply"),
            good("targets.json"),
            &["none of the 360 frames has a usable pose", "not a unit quaternion", "quaternion_zero.csv"],
        ),
        (
            "stamps_in_seconds.csv",
            corpus("stamps_in_seconds.csv"),
            good("scene.ply"),
            good("targets.json"),
            &["not a whole number of nanoseconds", "line 2", "stamps_in_seconds.csv"],
        ),
        (
            "stamps_in_milliseconds.csv",
            corpus("stamps_in_milliseconds.csv"),
            good("scene.ply"),
            good("targets.json"),
            &["not nanoseconds", "stamps_in_milliseconds.csv"],
        ),
        (
            "targets_65.json",
            good("poses.csv"),
            good("scene.ply"),
            corpus("targets_65.json"),
            &["65 targets", "at most 64", "targets_65.json"],
        ),
        (
            "targets_duplicate_name.json",
            good("poses.csv"),
            good("scene.ply"),
            corpus("targets_duplicate_name.json"),
            &["target 1 has the same name", "record 2", "targets_duplicate_name.json"],
        ),
        (
            "model_not_a_model.json",
            good("poses.csv"),
            good("scene.ply"),
            good("targets.json"),
            &["not an attn model", "model_not_a_model.json"],
        ),
    ];
    let model = corpus("model_not_a_model.json");
    for (case, poses, scene, targets, words) in cases {
        let out = dir.path().join(case);
        let extra: &[&str] = if case.starts_with("model") { &["--model", s(&model)] } else { &[] };
        expect(&run_with(&poses, &scene, &targets, &out, extra), 1, words, case);
        assert!(!out.join("track.csv").exists(), "{case}: no outputs");
    }
}

#[test]
fn labels_that_cannot_be_scored_are_errors_and_a_cut_track_warns() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("run");
    let good = |n: &str| corpus(&format!("good/{n}"));
    expect(&run_with(&good("poses.csv"), &good("scene.ply"), &good("targets.json"), &out, &[]), 0, &[], "run");
    let track = out.join("track.csv");
    let eval = |track: &Path, labels: &Path| attn(&["eval", "--track", s(track), "--labels", s(labels)]);
    expect(&eval(&track, &corpus("labels_header_only.csv")), 1, &["no labelled frame"], "header only");
    expect(&eval(&track, &corpus("labels_other_clock.csv")), 1, &["same clock"], "other clock");
    // the whole track scores cleanly; cut at a row boundary it warns (exit 3)
    expect(&eval(&track, &good("labels.csv")), 0, &[], "whole track");
    let rows = std::fs::read_to_string(&track).expect("track");
    let cut: String = rows.lines().take(200).map(|l| format!("{l}\n")).collect();
    let cut_path = dir.path().join("cut.csv");
    std::fs::write(&cut_path, cut).expect("write");
    expect(&eval(&cut_path, &good("labels.csv")), 3, &["outside the track's time span", "cut short"], "cut");
    // past the end of everything: no frame to score
    let o = attn(&["eval", "--track", s(&track), "--labels", s(&good("labels.csv")), "--skip-seconds", "1e30"]);
    expect(&o, 1, &["no labelled frame"], "skip 1e30");
}

#[test]
fn absurd_option_values_are_usage_errors() {
    let dir = tempfile::tempdir().expect("tempdir");
    let good = |n: &str| corpus(&format!("good/{n}"));
    let out = dir.path().join("o");
    for extra in [
        &["--refit-every", "0.001"][..],
        &["--refit-every=-5"],
        &["--tau", "1e308"],
        &["--aperture-deg", "1e-6"],
        &["--until", "NaN"],
    ] {
        let o = run_with(&good("poses.csv"), &good("scene.ply"), &good("targets.json"), &out, extra);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {}", text(&o.stderr));
        let option = extra[0].split('=').next().unwrap_or_default();
        assert!(text(&o.stderr).contains(option), "{extra:?} names the option: {}", text(&o.stderr));
    }
    let (poses, scene) = (good("poses.csv"), good("scene.ply"));
    let map = |extra: &[&str]| {
        let mut args = vec!["map", "--poses", s(&poses), "--scene", s(&scene)];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--out", "/dev/null"]);
        attn(&args)
    };
    for extra in [&["--mode", "window", "--window", "1e300"][..], &["--mode", "decay", "--half-life", "NaN"]] {
        let o = map(extra);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {}", text(&o.stderr));
    }
    let o = attn(&["--threads", "100000", "inspect", s(&good("poses.csv"))]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    let o = attn(&["simulate", "--minutes", "1e7", "--out", s(&dir.path().join("sim"))]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
}

#[test]
fn ctrl_c_leaves_no_half_written_outputs_and_exits_130() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sim = dir.path().join("sim");
    let o = attn(&["-q", "simulate", "--preset", "office", "--minutes", "6", "--out", s(&sim)]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = dir.path().join("out");
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_attn"))
        .args(["run", "--poses", s(&sim.join("poses.mcap")), "--scene", s(&sim.join("scene.ply"))])
        .args(["--targets", s(&sim.join("targets.json")), "--out", s(&out)])
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("attn starts");
    std::thread::sleep(std::time::Duration::from_millis(700));
    let kill = std::process::Command::new("kill").args(["-INT", &child.id().to_string()]).status().expect("kill");
    assert!(kill.success());
    let done = child.wait_with_output().expect("attn ends");
    let err = text(&done.stderr);
    if done.status.code() == Some(0) {
        // it finished before the signal: a whole set, with its manifest
        assert!(out.join("manifest.json").exists());
        return;
    }
    assert_eq!(done.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    // nothing half-written: no staging folder, and no manifest (not a whole set)
    if out.exists() {
        let names: Vec<String> = std::fs::read_dir(&out)
            .expect("read out")
            .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().into_owned()))
            .collect();
        assert!(!names.iter().any(|n| n.starts_with(".attn-writing")), "{names:?}");
        assert!(!names.iter().any(|n| n == "manifest.json"), "{names:?}");
    }
}
