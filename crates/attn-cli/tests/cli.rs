//! The `attn` process at its boundary: exit codes, help, errors on stderr, files written.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
mod common;

use common::{attn, text};
use std::process::Command;

fn shared(name: &str) -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data").join(name);
    if p.exists() {
        Some(p)
    } else {
        eprintln!(
            "skipped: {} not found (the shared data folder ../shared/data is not beside this checkout)",
            p.display()
        );
        None
    }
}

fn simulate(dir: &Path, extra: &[&str]) {
    let out = dir.to_str().unwrap();
    let mut args = vec!["simulate", "--preset", "office", "--seed", "4", "--minutes", "2.5", "--out", out];
    args.extend_from_slice(extra);
    let o = attn(&args);
    assert!(o.status.success(), "{}", text(&o.stderr));
}

#[test]
fn help_teaches_every_command() {
    let o = attn(&["--help"]);
    assert_eq!(o.status.code(), Some(0));
    let help = text(&o.stdout);
    for c in ["demo", "run", "map", "fit", "track", "live", "meeting", "inspect", "simulate", "eval"] {
        assert!(help.contains(c), "{help}");
    }
    for c in ["run", "map", "fit", "track", "live", "meeting", "render", "inspect", "simulate", "eval", "demo"] {
        let o = attn(&[c, "--help"]);
        assert!(o.status.success());
        assert!(text(&o.stdout).contains("Example"), "{c} --help has examples");
    }
    let run = text(&attn(&["run", "--help"]).stdout);
    assert!(run.contains("--head-axes") && run.contains("rep103") && run.contains("--aperture-deg"));
}

#[test]
fn usage_errors_exit_2() {
    assert_eq!(attn(&["run"]).status.code(), Some(2));
    assert_eq!(attn(&["frobnicate"]).status.code(), Some(2));
    let run = ["run", "--poses", "a", "--scene", "b", "--out", "c"];
    for bad in [
        &["--envelope", "sphere"][..],
        &["--k-range", "8-2"],
        &["--eye-lead", "11"],
        &["--gaze-sd-deg", "0"],
        &["--k", "0"],
        &["--refit-every", "nan"],
    ] {
        let o = attn(&[&run[..], bad].concat());
        assert_eq!(o.status.code(), Some(2), "{bad:?}: {}", text(&o.stderr));
        assert!(text(&o.stderr).contains(bad[0]), "{bad:?}: {}", text(&o.stderr));
    }
    for bad in [&["--preset", "bogus"][..], &["--format", "x"], &["--minutes", "1e7"], &["--minutes", "0"]] {
        let o = attn(&[&["simulate", "--out", "d"][..], bad].concat());
        assert_eq!(o.status.code(), Some(2), "{bad:?}: {}", text(&o.stderr));
    }
    // bounded global and map options
    let o = attn(&["--threads", "100000", "demo"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("--threads"), "{}", text(&o.stderr));
    let o = attn(&["map", "--poses", "a", "--scene", "b", "--out", "c", "--until", "NaN"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    // three numbers are not a camera pose, nor a file
    let o = attn(&["run", "--poses", "a.csv", "--scene", "b.ply", "--out", "c", "--camera-pose", "1,2,3"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("expected 7 numbers x,y,z,qx,qy,qz,qw (or a JSON file), got 3"),
        "{}",
        text(&o.stderr)
    );
}

/// Every key path of a JSON value, with its type: `targets[].dwell_s: number`. The maps keyed
/// by data (skipped records by kind, notes) are listed as one `object`.
fn schema(v: &serde_json::Value, path: &str, out: &mut std::collections::BTreeSet<String>) {
    use serde_json::Value;
    let kind = match v {
        Value::Null => "null",
        Value::Bool(_) => "bool",
        Value::Number(_) => "number",
        Value::String(_) => "string",
        Value::Array(_) => "array",
        Value::Object(_) => "object",
    };
    out.insert(format!("{path}: {kind}"));
    let keyed_by_data = ["data_loss.skipped", "data_loss.notes"].contains(&path);
    match v {
        Value::Object(m) if !keyed_by_data => {
            for (k, x) in m {
                schema(x, &if path.is_empty() { k.clone() } else { format!("{path}.{k}") }, out);
            }
        }
        Value::Array(a) => {
            for x in a {
                schema(x, &format!("{path}[]"), out);
            }
        }
        _ => {}
    }
}

/// summary.json's keys and types against tests/summary_schema.txt (ATTN_BLESS=1 rewrites it,
/// for a change of the schema that is meant).
fn check_summary_schema(summary: &serde_json::Value) {
    let mut keys = std::collections::BTreeSet::new();
    schema(summary, "", &mut keys);
    let found: String = keys.iter().filter(|k| !k.starts_with(':')).map(|k| format!("{k}\n")).collect();
    let file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/summary_schema.txt");
    if std::env::var_os("ATTN_BLESS").is_some() {
        std::fs::write(&file, &found).unwrap();
    }
    let expected = std::fs::read_to_string(&file).unwrap();
    let (e, f): (Vec<&str>, Vec<&str>) = (expected.lines().collect(), found.lines().collect());
    let missing: Vec<_> = e.iter().filter(|k| !f.contains(k)).collect();
    let added: Vec<_> = f.iter().filter(|k| !e.contains(k)).collect();
    assert!(
        missing.is_empty() && added.is_empty(),
        "summary.json's schema changed: missing {missing:?}, new {added:?}"
    );
}

#[test]
fn errors_are_one_line_naming_the_file_and_exit_1() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nope.mcap");
    let o = attn(&["inspect", missing.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let err = text(&o.stderr);
    assert!(err.starts_with("attn: error: ") && err.contains("nope.mcap"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    let Some(talker) = shared("mcap/talker.mcap") else { return };
    let scene = dir.path().join("s.xyz");
    std::fs::write(&scene, "0 0 0\n1 1 1\n").unwrap();
    let o = attn(&[
        "run",
        "--poses",
        talker.to_str().unwrap(),
        "--scene",
        scene.to_str().unwrap(),
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = text(&o.stderr);
    assert!(err.contains("/topic (std_msgs/msg/String, cdr, 10 messages)") && err.contains("talker.mcap"), "{err}");
    let o = attn(&["inspect", talker.to_str().unwrap()]);
    assert!(o.status.success());
    assert!(text(&o.stdout).contains("rcl_interfaces/msg/Log"));
}

#[test]
fn simulate_run_and_eval_end_to_end() {
    let dir = tempfile::tempdir().unwrap();
    let sim = dir.path().join("sim");
    simulate(&sim, &[]);
    for f in ["poses.mcap", "scene.ply", "targets.json", "labels.csv"] {
        assert!(sim.join(f).exists(), "{f}");
    }
    let out = dir.path().join("out");
    let p = |f: &str| sim.join(f).to_str().unwrap().to_owned();
    let o = attn(&[
        "run",
        "--poses",
        &p("poses.mcap"),
        "--scene",
        &p("scene.ply"),
        "--targets",
        &p("targets.json"),
        "--train-seconds",
        "40",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    for f in ["track.csv", "visits.csv", "model.json", "summary.json", "attention_map.ply", "viz.mcap"] {
        assert!(out.join(f).exists(), "{f}");
    }
    // the outputs were written whole into a staging folder and renamed into place: none is left
    let left: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".attn-writing"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
    // attn render draws the pictures again from the folder, with the truth on the timeline,
    // the same map pictures as attn run drew
    let pictures = ["map_top.png", "map_view.png", "timeline.png", "dwell.png"];
    let again = dir.path().join("again");
    let o = attn(&["render", out.to_str().unwrap(), "--labels", &p("labels.csv"), "--out", again.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    for f in pictures {
        assert!(std::fs::metadata(out.join(f)).unwrap().len() > 10_000, "{f}");
        assert!(again.join(f).exists(), "{f}");
    }
    assert!(std::fs::read(out.join("map_top.png")).unwrap() == std::fs::read(again.join("map_top.png")).unwrap());
    let o = attn(&["render", sim.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "a folder that is no run");
    assert!(text(&o.stderr).contains("attention_map.ply"), "{}", text(&o.stderr));
    // `--poses -` reads standard input (here the MCAP itself): the same track
    let piped = dir.path().join("piped");
    let mut child = Command::new(env!("CARGO_BIN_EXE_attn"))
        .args(["run", "--poses", "-", "--scene", &p("scene.ply"), "--targets", &p("targets.json")])
        .args(["--train-seconds", "40", "--no-viz", "--no-pictures", "--out", piped.to_str().unwrap()])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::io::Write::write_all(&mut child.stdin.take().unwrap(), &std::fs::read(sim.join("poses.mcap")).unwrap())
        .unwrap();
    assert!(child.wait().unwrap().success());
    assert!(std::fs::read(piped.join("track.csv")).unwrap() == std::fs::read(out.join("track.csv")).unwrap());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(piped.join("summary.json")).unwrap()).unwrap();
    assert!(summary["poses"]["source"].as_str().unwrap().contains("/head/pose"), "{}", summary["poses"]);
    // the Rust API gives the same track, byte for byte (Python's test does the same)
    let library = dir.path().join("library");
    let request = attn_io::pipeline::RunRequest::new(sim.join("poses.mcap"), sim.join("scene.ply"))
        .targets(sim.join("targets.json"))
        .options(attn_core::RunOptions { train_seconds: 40.0, ..attn_core::RunOptions::default() });
    attn_io::pipeline::run(&request, Some(&attn_io::pipeline::Outputs::new(&library)), &mut ()).unwrap();
    for f in ["track.csv", "model.json"] {
        assert!(std::fs::read(out.join(f)).unwrap() == std::fs::read(library.join(f)).unwrap(), "{f} differs");
    }
    let track = std::fs::read_to_string(out.join("track.csv")).unwrap();
    let header = track.lines().next().unwrap();
    assert!(header.starts_with("timestamp_ns,time_s,target,confidence,state,p_screen,p_sheet,p_blocks"), "{header}");
    assert!(header.ends_with(",p_none"));
    let second = track.lines().nth(2).unwrap().split(',').nth(1).unwrap().parse::<f64>().unwrap();
    assert!((second - 1.0 / 30.0).abs() < 1e-6, "time_s of the second frame: {second}");
    // visits.csv: a target's rows are its visits, their durations its dwell (summary.json)
    let visits = std::fs::read_to_string(out.join("visits.csv")).unwrap();
    assert!(visits.starts_with("target,start_s,end_s,duration_s,frames,mean_confidence\n"), "{visits}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["data_loss"]["lost"], false);
    check_summary_schema(&summary);
    for t in summary["targets"].as_array().unwrap() {
        let rows: Vec<Vec<&str>> =
            visits.lines().skip(1).map(|l| l.split(',').collect::<Vec<_>>()).filter(|r| r[0] == t["name"]).collect();
        assert_eq!(rows.len() as u64, t["visits"].as_u64().unwrap(), "{}", t["name"]);
        let dwell: f64 = rows.iter().map(|r| r[3].parse::<f64>().unwrap()).sum();
        assert!((dwell - t["dwell_s"].as_f64().unwrap()).abs() < 1e-6, "{}: {dwell}", t["name"]);
    }
    assert!(
        summary["targets"]
            .as_array()
            .unwrap()
            .iter()
            .any(|t| t["name"] == "screen" && t["dwell_s"].as_f64().unwrap() > 10.0)
    );
    let o = attn(&[
        "eval",
        "--track",
        out.join("track.csv").to_str().unwrap(),
        "--labels",
        &p("labels.csv"),
        "--skip-seconds",
        "40",
        "--json",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let e: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let screen = e["targets"].as_array().unwrap().iter().find(|t| t["name"] == "screen").unwrap();
    assert!(screen["recall"].as_f64().unwrap() > 0.7, "{screen}");
    // the steps one by one: map, fit, track
    let map = dir.path().join("map.ply");
    let o = attn(&[
        "map",
        "--poses",
        &p("poses.mcap"),
        "--scene",
        &p("scene.ply"),
        "--until",
        "40",
        "--out",
        map.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let model = dir.path().join("model.json");
    let o = attn(&[
        "fit",
        "--map",
        map.to_str().unwrap(),
        "--targets",
        &p("targets.json"),
        "--out",
        model.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("screen"));
    let t2 = dir.path().join("t2");
    let o = attn(&[
        "track",
        "--poses",
        &p("poses.mcap"),
        "--scene",
        &p("scene.ply"),
        "--model",
        model.to_str().unwrap(),
        "--targets",
        &p("targets.json"),
        "--out",
        t2.to_str().unwrap(),
        "--format",
        "jsonl",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(t2.join("track.jsonl").exists());
    // named targets without a GMM
    let t3 = dir.path().join("t3");
    let o = attn(&[
        "track",
        "--poses",
        &p("poses.mcap"),
        "--scene",
        &p("scene.ply"),
        "--targets",
        &p("targets.json"),
        "--out",
        t3.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
}

#[test]
fn openface_and_tf_sessions_read_back() {
    let dir = tempfile::tempdir().unwrap();
    let of = dir.path().join("of");
    simulate(&of, &["--format", "openface"]);
    let cam = of.join("camera.json");
    let o = attn(&["inspect", of.join("poses.csv").to_str().unwrap()]);
    assert!(o.status.success() && text(&o.stdout).contains("OpenFace"), "{}", text(&o.stdout));
    let run = |out: &Path, extra: &[&str]| {
        let (poses, scene, targets) = (of.join("poses.csv"), of.join("scene.ply"), of.join("targets.json"));
        let mut args = vec!["run", "--poses", poses.to_str().unwrap(), "--camera-pose", cam.to_str().unwrap()];
        args.extend(["--scene", scene.to_str().unwrap(), "--targets", targets.to_str().unwrap()]);
        args.extend(["--train-seconds", "40", "--out", out.to_str().unwrap(), "--no-viz"]);
        args.extend_from_slice(extra);
        attn(&args)
    };
    let eval = |out: &Path, labels: &str, extra: &[&str]| {
        let (track, labels) = (out.join("track.csv"), of.join(labels));
        let mut args = vec!["eval", "--track", track.to_str().unwrap(), "--labels", labels.to_str().unwrap(), "--json"];
        args.extend_from_slice(extra);
        let o = attn(&args);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()
    };
    let out = dir.path().join("of_out");
    let o = run(&out, &[]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    // the labels are on the CSV's clock (from 0): every labelled frame meets its track row, and
    // the track is right (measured κ 0.940 on valid poses)
    let e = eval(&out, "labels.csv", &["--skip-seconds", "40"]);
    eprintln!("OpenFace: κ {} on valid poses, {} of {} matched", e["kappa_valid"], e["matched"], e["frames"]);
    assert_eq!(e["matched"], e["frames"], "{e}");
    assert!(e["kappa_valid"].as_f64().unwrap() > 0.8, "{e}");
    // --time-offset puts the CSV on labels stamped since the epoch, to the nanosecond
    let labels = std::fs::read_to_string(of.join("labels.csv")).unwrap();
    let offset = 1_700_000_000_123_456_789u64;
    let shifted: String = labels
        .lines()
        .enumerate()
        .map(|(i, line)| match (i, line.split_once(',')) {
            (0, _) | (_, None) => format!("{line}\n"),
            (_, Some((t, rest))) => format!("{},{rest}\n", t.parse::<u64>().unwrap() + offset),
        })
        .collect();
    std::fs::write(of.join("labels_epoch.csv"), shifted).unwrap();
    let shifted_out = dir.path().join("of_epoch");
    let o = run(&shifted_out, &["--time-offset", "1700000000.123456789", "--no-gmm"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let e = eval(&shifted_out, "labels_epoch.csv", &[]);
    assert_eq!(e["matched"], e["frames"], "{e}");
    // the simulated CSV has no gaze columns: the gaze as the line of sight says which is missing
    let o = run(&dir.path().join("of_gaze"), &["--axis", "gaze", "--no-gmm"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o.stderr).contains("`gaze_0_x` is missing"), "{}", text(&o.stderr));
    // an offset that moves frames before 0 is an error
    let o = run(&dir.path().join("of_negative"), &["--time-offset", "-5", "--no-gmm"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o.stderr).contains("time offset of -5.000000000 s"), "{}", text(&o.stderr));
    let tf = dir.path().join("tf");
    simulate(&tf, &["--tf"]);
    let o = attn(&["inspect", tf.join("poses.mcap").to_str().unwrap()]);
    assert!(text(&o.stdout).contains("/tf_static"));
    let out = dir.path().join("tf_out");
    let o = attn(&[
        "run",
        "--poses",
        tf.join("poses.mcap").to_str().unwrap(),
        "--frame",
        "head",
        "--scene",
        tf.join("scene.ply").to_str().unwrap(),
        "--targets",
        tf.join("targets.json").to_str().unwrap(),
        "--train-seconds",
        "40",
        "--out",
        out.to_str().unwrap(),
        "--no-viz",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    // the TF chain's head is the PoseStamped head: the track is right too
    let tf_eval = |out: &Path| {
        let (track, labels) = (out.join("track.csv"), tf.join("labels.csv"));
        let args = ["eval", "--track", track.to_str().unwrap(), "--labels", labels.to_str().unwrap()];
        let o = attn(&[&args[..], &["--skip-seconds", "40", "--json"]].concat());
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()
    };
    let e = tf_eval(&out);
    eprintln!("TF chain: κ {} on valid poses, {} of {} matched", e["kappa_valid"], e["matched"], e["frames"]);
    // a TF chain has no message for a dropped frame (62 of 3300 here), where PoseStamped has NaN
    assert!(e["matched"].as_f64().unwrap() >= 0.95 * e["frames"].as_f64().unwrap(), "{e}");
    assert!(e["kappa_valid"].as_f64().unwrap() > 0.8, "{e}");
}

#[test]
fn skipped_input_exits_3_and_says_so_in_the_summary() {
    let dir = tempfile::tempdir().unwrap();
    let sim = dir.path().join("sim");
    simulate(&sim, &[]);
    // the poses as a pose table with one broken row
    let csv = dir.path().join("poses.csv");
    let mut rows = String::from("timestamp_ns,x,y,z,qx,qy,qz,qw\n");
    for k in 0..900u64 {
        rows += &format!("{},0,0,1.2,{},0,0,{}\n", 1_000_000_000 + k * 33_333_333, -0.5f64.sqrt() * 0.0 - 0.5, 0.866);
    }
    rows += "999999999999,oops,0,0,0,0,0,1\n";
    std::fs::write(&csv, rows).unwrap();
    let out = dir.path().join("out");
    let o = attn(&[
        "run",
        "--poses",
        csv.to_str().unwrap(),
        "--scene",
        sim.join("scene.ply").to_str().unwrap(),
        "--train-seconds",
        "10",
        "--out",
        out.to_str().unwrap(),
        "--no-viz",
    ]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["data_loss"]["lost"], true);
    assert!(summary["data_loss"]["skipped"].to_string().contains("oops"));
}

#[test]
fn demo_exits_0() {
    let dir = tempfile::tempdir().unwrap();
    let o = attn(&["demo", "--minutes", "1.5", "--out", dir.path().to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let stdout = text(&o.stdout);
    assert!(stdout.contains("Cohen's κ") && stdout.contains("screen"), "{stdout}");
}

/// A score is only as good as the frames it matched. Ten frames at 10 Hz, tracked `a`; the labels
/// on the same clock score 1.0, labels on a clock that starts at 0 (an OpenFace CSV against an
/// epoch log) match nothing and are an error naming both spans, and labels of which only 4 of
/// 10 match are scored with a warning and exit 3.
#[test]
fn eval_refuses_labels_on_another_clock_and_warns_when_few_match() {
    let dir = tempfile::tempdir().unwrap();
    let epoch = 1_700_000_000_000_000_000u64;
    let mut track = String::from("timestamp_ns,target,confidence,state,p_a,p_none\n");
    for k in 0..10u64 {
        track += &format!("{},a,0.9,tracking,0.9,0.1\n", epoch + k * 100_000_000);
    }
    let track_path = dir.path().join("track.csv");
    std::fs::write(&track_path, track).unwrap();
    let labels = |start: u64, name: &str| {
        let mut text = String::from("timestamp_ns,target,pose_valid\n");
        for k in 0..10u64 {
            text += &format!("{},a,1\n", start + k * 100_000_000);
        }
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        path
    };
    let eval = |labels: &std::path::Path| {
        attn(&["eval", "--track", track_path.to_str().unwrap(), "--labels", labels.to_str().unwrap(), "--json"])
    };
    let o = eval(&labels(epoch, "same.csv"));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let e: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(e["accuracy"].as_f64(), Some(1.0));
    // a clock that starts at 0: nothing matches
    let o = eval(&labels(0, "zero.csv"));
    assert_eq!(o.status.code(), Some(1));
    let err = text(&o.stderr);
    assert!(err.contains("none of the 10 labelled frames") && err.contains("same clock"), "{err}");
    assert!(err.contains("0.000–0.900 s") && err.contains("1700000000.000–1700000000.900 s"), "{err}");
    // six frames later: the last 4 labels meet track rows, the first 6 lie before the track
    let o = eval(&labels(epoch - 600_000_000, "late.csv"));
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("only 4 of 10 labelled frames"), "{}", text(&o.stderr));
    let e: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(e["matched"].as_u64(), Some(4));
}

/// The poses' frame is carried into summary.json, and targets in another frame are said loudly.
#[test]
fn targets_in_another_frame_than_the_poses_are_a_warning_naming_both() {
    let dir = tempfile::tempdir().unwrap();
    let sim = dir.path().join("sim");
    let o =
        attn(&["simulate", "--preset", "office", "--seed", "2", "--minutes", "1.2", "--out", sim.to_str().unwrap()]);
    assert!(o.status.success());
    let targets = std::fs::read_to_string(sim.join("targets.json")).unwrap();
    std::fs::write(sim.join("map_targets.json"), targets.replace("\"world\"", "\"map\"")).unwrap();
    let run = |targets: &str, out: &str| {
        let out = dir.path().join(out);
        let (poses, scene, targets) = (sim.join("poses.mcap"), sim.join("scene.ply"), sim.join(targets));
        let o = attn(&[
            "run",
            "--poses",
            poses.to_str().unwrap(),
            "--scene",
            scene.to_str().unwrap(),
            "--targets",
            targets.to_str().unwrap(),
            "--no-gmm",
            "--no-viz",
            "--no-pictures",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
        (text(&o.stderr), summary)
    };
    let (stderr, summary) = run("targets.json", "same");
    assert_eq!(summary["poses"]["frame_id"], "world");
    assert!(!stderr.contains("but the targets in"), "{stderr}");
    let (stderr, summary) = run("map_targets.json", "other");
    assert!(stderr.contains("frame `world` but the targets in `map`"), "{stderr}");
    assert!(summary["data_loss"]["notes"].to_string().contains("targets in `map`"), "{}", summary["data_loss"]);
    // a TF chain whose tree holds the targets' frame is read in it (world → base → head here)
    let tf = dir.path().join("tf");
    let o = attn(&[
        "simulate",
        "--preset",
        "office",
        "--seed",
        "2",
        "--minutes",
        "1.2",
        "--tf",
        "--out",
        tf.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let base = std::fs::read_to_string(tf.join("targets.json")).unwrap().replace("\"world\"", "\"base\"");
    std::fs::write(tf.join("base_targets.json"), base).unwrap();
    let out = dir.path().join("tf_out");
    let (poses, scene, targets) = (tf.join("poses.mcap"), tf.join("scene.ply"), tf.join("base_targets.json"));
    let o = attn(&[
        "run",
        "--poses",
        poses.to_str().unwrap(),
        "--frame",
        "head",
        "--scene",
        scene.to_str().unwrap(),
        "--targets",
        targets.to_str().unwrap(),
        "--no-gmm",
        "--no-viz",
        "--no-pictures",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("the TF chain base → head"), "{}", text(&o.stderr));
    assert!(!text(&o.stderr).contains("but the targets in"), "{}", text(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["poses"]["frame_id"], "base");
}
