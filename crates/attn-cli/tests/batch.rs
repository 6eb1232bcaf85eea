//! `attn batch` as a user runs it: a manifest of simulated sessions (one of them broken), run in
//! parallel, run again (nothing to do), then again after one input changed.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::Path;

use common::{attn, ok, text};

/// sessions.csv as (id, status, kappa_valid) rows.
fn statuses(out: &Path) -> Vec<(String, String, String)> {
    let mut r = csv::Reader::from_path(out.join("sessions.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    r.records()
        .map(|x| {
            let x = x.unwrap();
            (x[col("id")].to_owned(), x[col("status")].to_owned(), x[col("kappa_valid")].to_owned())
        })
        .collect()
}

#[test]
fn a_batch_runs_each_session_as_attn_run_does_reports_failures_and_resumes() {
    let d = tempfile::tempdir().unwrap();
    let p = |s: &str| d.path().join(s).display().to_string();
    for seed in ["1", "2"] {
        ok(&["simulate", "--preset", "office", "--seed", seed, "--minutes", "1", "--out", &p(&format!("s{seed}"))]);
    }
    // relative paths from the manifest's folder; per-session options; a session that cannot run
    std::fs::write(
        d.path().join("sessions.csv"),
        "id,poses,scene,targets,labels,options\n\
         first,s1/poses.mcap,s1/scene.ply,s1/targets.json,s1/labels.csv,--train-seconds 20\n\
         broken,s2/missing.mcap,s2/scene.ply,,,\n\
         second,s2/poses.mcap,s2/scene.ply,s2/targets.json,s2/labels.csv,--no-gmm\n",
    )
    .unwrap();
    let (out, manifest) = (p("out"), p("sessions.csv"));
    let batch = |extra: &[&str]| {
        let mut args = vec!["batch", manifest.as_str(), "--out", out.as_str()];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--", "--no-viz", "--no-pictures"]);
        attn(&args)
    };
    let o = batch(&["--jobs", "2"]);
    // one failure: exit 1, named, the others done
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("1 of 3 sessions failed (broken)"), "{}", text(&o.stderr));
    let rows = statuses(Path::new(&out));
    assert_eq!(
        rows.iter().map(|r| (r.0.as_str(), r.1.as_str())).collect::<Vec<_>>(),
        [("first", "done"), ("broken", "failed"), ("second", "done")]
    );
    // the scores are those `attn eval` gives on the same track, with the training window left out
    let eval = ok(&[
        "eval",
        "--track",
        &p("out/first/track.csv"),
        "--labels",
        &p("s1/labels.csv"),
        "--skip-seconds",
        "20",
        "--json",
    ]);
    let e: serde_json::Value = serde_json::from_str(&eval).unwrap();
    let kappa: f64 = rows[0].2.parse().unwrap();
    assert!((kappa - e["kappa_valid"].as_f64().unwrap()).abs() < 1e-12, "{kappa} vs {e}");
    // the same bytes as `attn run` with the same options
    ok(&[
        "run",
        "--poses",
        &p("s1/poses.mcap"),
        "--scene",
        &p("s1/scene.ply"),
        "--targets",
        &p("s1/targets.json"),
        "--out",
        &p("single"),
        "--train-seconds",
        "20",
        "--no-viz",
        "--no-pictures",
    ]);
    for f in ["track.csv", "model.json", "visits.csv", "attention_map.ply"] {
        assert!(
            std::fs::read(p(&format!("single/{f}"))).unwrap() == std::fs::read(p(&format!("out/first/{f}"))).unwrap(),
            "{f}"
        );
    }

    // again: nothing to do but the broken one
    let o = batch(&[]);
    assert!(text(&o.stdout).contains("0 run, 2 up to date, 1 failed"), "{}", text(&o.stdout));
    // one input byte changed: that session runs again, the other does not
    let labels = d.path().join("s2/labels.csv");
    let mut bytes = std::fs::read(&labels).unwrap();
    bytes.extend_from_slice(b"\n");
    std::fs::write(&labels, bytes).unwrap();
    batch(&[]);
    let rows = statuses(Path::new(&out));
    assert_eq!((rows[0].1.as_str(), rows[2].1.as_str()), ("up_to_date", "done"));
    // a changed option for every session runs them all
    let o = attn(&["batch", &manifest, "--out", &out, "--", "--no-viz"]);
    assert!(text(&o.stdout).contains("2 run, 0 up to date"), "{}", text(&o.stdout));
}

#[test]
fn a_bad_manifest_or_option_stops_the_batch_before_it_starts() {
    let d = tempfile::tempdir().unwrap();
    let m = d.path().join("m.csv");
    std::fs::write(&m, "id,poses,scene\na,p.mcap,s.ply\n").unwrap();
    let out = d.path().join("out");
    let run = |extra: &[&str]| {
        let mut args = vec!["batch", m.to_str().unwrap(), "--out", out.to_str().unwrap()];
        args.extend_from_slice(extra);
        attn(&args)
    };
    for (extra, expected) in [
        (&["--", "--bogus"][..], "unexpected argument '--bogus'"),
        (&["--", "--scene", "x.ply"], "--scene is a column of the manifest"),
        (&["--", "--threads", "2"], "an option of `attn batch` itself"),
    ] {
        let o = run(extra);
        assert_eq!(o.status.code(), Some(1));
        assert!(text(&o.stderr).contains(expected), "{extra:?}: {}", text(&o.stderr));
        assert!(!out.join("sessions.csv").exists());
    }
    std::fs::write(&m, "id,poses,scene,speed\na,p.mcap,s.ply,3\n").unwrap();
    let o = run(&[]);
    assert!(text(&o.stderr).contains("unknown column `speed`"), "{}", text(&o.stderr));
}
