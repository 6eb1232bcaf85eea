//! `attn live` as a user runs it: poses piped in or followed in a growing file, one JSON line
//! out per frame, the answers of `attn track` on the same poses.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

mod common;
use common::{ok, text};

use attn_sim::{Preset, SimParams, simulate};

/// A simulated office session (scene.ply, targets.json) with its poses as a pose table
/// (poses.csv: dropouts are rows without a pose).
fn session(dir: &Path, minutes: f64) {
    let sc = simulate(&SimParams { minutes, ..SimParams::new(Preset::Office, 2) }).unwrap();
    attn_cli::commands::simulate::write_scenario(dir, &sc, false, false).unwrap();
    attn_io::poses::write_pose_csv(&dir.join("poses.csv"), &sc.frames.measured_poses(), attn_core::HeadAxes::Optical)
        .unwrap();
}

/// [`session`] of half a minute, and its pose table's text.
fn session_table(dir: &Path) -> String {
    session(dir, 0.5);
    std::fs::read_to_string(dir.join("poses.csv")).unwrap()
}

/// `attn live ARGS… --scene … --targets …` over the session in `dir`.
fn live_in(dir: &Path, args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_attn"));
    c.arg("live").args(args).args(["--scene", s(&dir.join("scene.ply")), "--targets", s(&dir.join("targets.json"))]);
    c
}

/// Ctrl-C (SIGINT) to a child process.
fn interrupt(child: &std::process::Child) {
    let kill = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(kill.success());
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The rows of JSON lines: (timestamp_ns, target, confidence, state, posterior by name).
type Row = (u64, Option<String>, f64, String, Vec<(String, f64)>);

fn rows(jsonl: &str) -> Vec<Row> {
    jsonl
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}"));
            let posterior = v["posterior"].as_object().unwrap().iter().map(|(k, p)| (k.clone(), p.as_f64().unwrap()));
            (
                v["timestamp_ns"].as_u64().unwrap(),
                v["target"].as_str().map(str::to_owned),
                v["confidence"].as_f64().unwrap(),
                v["state"].as_str().unwrap().to_owned(),
                posterior.collect(),
            )
        })
        .collect()
}

/// `attn live` on `input` (standard input), with `extra` options; its stdout and stderr.
fn live(dir: &Path, input: &[u8], extra: &[&str]) -> (String, String, Option<i32>) {
    let scene = dir.join("scene.ply");
    let targets = dir.join("targets.json");
    let mut args = vec!["--scene", s(&scene), "--targets", s(&targets)];
    args.extend_from_slice(extra);
    attn_live(&args, input)
}

/// `attn live --poses - ARGS` on `input`; its stdout and stderr.
fn attn_live(args: &[&str], input: &[u8]) -> (String, String, Option<i32>) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_attn"))
        .args(["live", "--poses", "-"])
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let input = input.to_vec();
    let writer = std::thread::spawn(move || stdin.write_all(&input));
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap().unwrap();
    (text(&out.stdout), text(&out.stderr), out.status.code())
}

#[test]
fn live_answers_as_attn_track_does() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    session(dir, 1.5);
    let poses = std::fs::read(dir.join("poses.csv")).unwrap();
    // the defaults (eye lead, head-turn rule, the head–eye calibration on the first 60 s), and
    // without any of them: live answers every frame exactly as the batch does
    for extra in
        [&[][..], &["--calibrate-head-eye", "false", "--eye-lead", "0", "--settle-speed-deg-s", "0", "--hmm", "false"]]
    {
        let (out, table, scene, targets) =
            (dir.join("track"), dir.join("poses.csv"), dir.join("scene.ply"), dir.join("targets.json"));
        let mut args = vec!["track", "--poses", s(&table), "--scene", s(&scene), "--targets", s(&targets)];
        args.extend(["--format", "jsonl", "--out", s(&out)]);
        args.extend_from_slice(extra);
        ok(&args);
        let batch = rows(&std::fs::read_to_string(out.join("track.jsonl")).unwrap());
        let (stdout, stderr, code) = live(dir, &poses, extra);
        assert_eq!(code, Some(0), "{stderr}");
        let streamed = rows(&stdout);
        assert_eq!(streamed.len(), batch.len(), "{extra:?}: {stderr}");
        for (a, b) in streamed.iter().zip(&batch) {
            assert_eq!(a, b, "{extra:?}");
        }
        assert!(batch.iter().filter(|r| r.1.as_deref().is_some_and(|t| t != "none")).count() > batch.len() / 2);
        assert!(stderr.contains("answered"), "{stderr}");
    }
}

#[test]
fn bad_lines_are_counted_and_the_stream_goes_on() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    session(dir, 0.5);
    let good = std::fs::read_to_string(dir.join("poses.csv")).unwrap();
    let mut lines: Vec<&str> = good.lines().collect();
    let n = lines.len() - 1;
    // a non-numeric cell, a line cut short, an earlier time, a quaternion of norm 2 (1 ns after
    // the frame before it)
    let t: u64 = lines[399].split(',').next().unwrap().parse().unwrap();
    let unnormed = format!("{},0,0,1,0,0,0,2", t + 1);
    lines.insert(400, &unnormed);
    lines.insert(300, "5,0,0,1,0,0,0,1");
    lines.insert(200, "123456");
    lines.insert(100, "123,abc,0,0,0,0,0,1");
    let (stdout, stderr, code) = live(dir, lines.join("\n").as_bytes(), &["--train-seconds", "10"]);
    assert_eq!(code, Some(3), "data skipped exits 3: {stderr}");
    // every good frame answered, and the unit-norm failure as a frame without a pose
    let rows = rows(&stdout);
    assert_eq!(rows.len(), n + 1, "{stderr}");
    assert_eq!(rows.iter().filter(|r| r.0 == t + 1).map(|r| r.3.as_str()).collect::<Vec<_>>(), ["no_pose"]);
    for what in ["non-numeric", "older than the frame before", "unit quaternion"] {
        assert!(stderr.contains(what), "{what}: {stderr}");
    }
}

#[test]
fn follow_reads_a_file_written_in_bursts_with_a_torn_last_line() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    session(dir, 0.5);
    let all = std::fs::read(dir.join("poses.csv")).unwrap();
    let growing = dir.join("growing.csv");
    std::fs::write(&growing, b"").unwrap();
    let child = Command::new(env!("CARGO_BIN_EXE_attn"))
        .args(["live", "--poses", s(&growing), "--follow", "--idle-exit", "1.5"])
        .args(["--scene", s(&dir.join("scene.ply")), "--targets", s(&dir.join("targets.json"))])
        .args(["--calibrate-head-eye", "false", "--eye-lead", "0", "--settle-speed-deg-s", "0"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // bursts of 700 bytes, each cutting a line somewhere, 30 ms apart
    let mut file = std::fs::OpenOptions::new().append(true).open(&growing).unwrap();
    for chunk in all.chunks(700) {
        file.write_all(chunk).unwrap();
        file.flush().unwrap();
        std::thread::sleep(std::time::Duration::from_millis(30));
    }
    // a torn last line that is never finished
    file.write_all(b"999,0.1,0.2").unwrap();
    let out = child.wait_with_output().unwrap();
    let stderr = text(&out.stderr);
    let rows = rows(&text(&out.stdout));
    let frames = all.iter().filter(|&&b| b == b'\n').count() - 1;
    assert_eq!(rows.len(), frames, "{stderr}");
    // the line never finished is reported, not taken
    assert_eq!(out.status.code(), Some(3), "{stderr}");
    assert!(stderr.contains("never finished"), "{stderr}");
    // in time order, as written
    assert!(rows.windows(2).all(|w| w[0].0 <= w[1].0));
}

#[test]
fn ctrl_c_answers_the_frames_waiting_and_leaves_whole_lines() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let all = session_table(dir);
    let lines: Vec<&str> = all.lines().collect();
    // the header and 300 frames, then the stream stalls (the file is followed)
    let growing = dir.join("growing.csv");
    std::fs::write(&growing, lines[..301].join("\n") + "\n").unwrap();
    let child = live_in(dir, &["--poses", s(&growing), "--follow", "--out", s(&dir.join("out"))])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // the default lag and training window: nothing can be answered yet, all 300 frames wait
    std::thread::sleep(std::time::Duration::from_millis(1500));
    interrupt(&child);
    let out = child.wait_with_output().unwrap();
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("interrupted"), "{stderr}");
    // every frame read is answered, each on a whole JSON line
    let stdout = text(&out.stdout);
    assert!(stdout.ends_with('\n'));
    assert_eq!(rows(&stdout).len(), 300, "{stderr}");
    // and the outputs are whole: renamed from their .partial files, track.csv a header and 300
    // rows, the set listed by a manifest that checks out
    let track = std::fs::read_to_string(dir.join("out/track.csv")).unwrap();
    assert_eq!(track.lines().count(), 301);
    assert!(!dir.join("out/track.csv.partial").exists());
    assert!(!dir.join("out/viz.mcap.partial").exists());
    let manifest = attn_io::manifest::verify(&dir.join("out")).unwrap();
    for f in ["track.csv", "visits.csv", "summary.json", "attention_map.ply", "viz.mcap", "map_top.png"] {
        assert!(manifest.files.iter().any(|m| m.file == f), "{f}");
    }
}

#[test]
fn ctrl_c_ends_a_stream_on_standard_input_that_waits_for_a_line() {
    use std::io::Read;
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let all = session_table(dir);
    let lines: Vec<&str> = all.lines().collect();
    let mut child = live_in(dir, &["--poses", "-"])
        .args(["--calibrate-head-eye", "false", "--eye-lead", "0", "--settle-speed-deg-s", "0"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // the header and 100 frames, then standard input stays open with nothing more on it
    let mut stdin = child.stdin.take().unwrap();
    stdin.write_all((lines[..101].join("\n") + "\n").as_bytes()).unwrap();
    stdin.flush().unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    interrupt(&child);
    // it ends without the end of its input
    let asked = std::time::Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if asked.elapsed() > std::time::Duration::from_secs(20) {
            child.kill().unwrap();
            panic!("attn live still waits for a line 20 s after Ctrl-C");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    let (mut stdout, mut stderr) = (String::new(), String::new());
    child.stdout.take().unwrap().read_to_string(&mut stdout).unwrap();
    child.stderr.take().unwrap().read_to_string(&mut stderr).unwrap();
    assert_eq!(status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("interrupted"), "{stderr}");
    assert!(stdout.ends_with('\n'));
    assert_eq!(rows(&stdout).len(), 100, "{stderr}");
    drop(stdin);
}

#[test]
fn replay_paces_a_recorded_log_and_answers_as_attn_track() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let o = common::attn(&["simulate", "--preset", "office", "--seed", "3", "--minutes", "0.5", "--out", s(dir)]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let (mcap, scene, targets, out) =
        (dir.join("poses.mcap"), dir.join("scene.ply"), dir.join("targets.json"), dir.join("track"));
    ok(&[
        "track",
        "--poses",
        s(&mcap),
        "--scene",
        s(&scene),
        "--targets",
        s(&targets),
        "--format",
        "jsonl",
        "--out",
        s(&out),
    ]);
    let batch = rows(&std::fs::read_to_string(out.join("track.jsonl")).unwrap());
    // 30 s of poses at 30 times their rate: at least a second
    let clock = std::time::Instant::now();
    let o = common::attn(&[
        "live",
        "--poses",
        s(&mcap),
        "--replay",
        "--speed",
        "30",
        "--scene",
        s(&scene),
        "--targets",
        s(&targets),
    ]);
    let took = clock.elapsed().as_secs_f64();
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(took >= 0.95, "replayed in {took:.2} s");
    assert!(text(&o.stderr).contains("replaying"), "{}", text(&o.stderr));
    assert_eq!(rows(&text(&o.stdout)), batch);
}

#[test]
fn out_writes_the_files_of_attn_run_as_the_frames_come() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    session(dir, 1.0);
    let (table, scene, targets) = (dir.join("poses.csv"), dir.join("scene.ply"), dir.join("targets.json"));
    let (batch, streamed) = (dir.join("batch"), dir.join("live"));
    // attn run tracking the named targets (no GMM) with the head–eye model fitted once, as
    // attn live does, with its viz.mcap and pictures
    ok(&[
        "run",
        "--no-gmm",
        "--refit-every",
        "0",
        "--poses",
        s(&table),
        "--scene",
        s(&scene),
        "--targets",
        s(&targets),
        "--out",
        s(&batch),
    ]);
    let input = std::fs::read(&table).unwrap();
    let (stdout, stderr, code) = live(dir, &input, &["--out", s(&streamed)]);
    assert_eq!(code, Some(0), "{stderr}");
    let frames = rows(&stdout).len();
    // the set is whole: every file of the batch run's, listed by a manifest that checks out,
    // nothing partial left
    let manifest = attn_io::manifest::verify(&streamed).unwrap();
    let listed = |m: &attn_io::manifest::Manifest| {
        let mut f: Vec<String> = m.files.iter().map(|f| f.file.clone()).collect();
        f.sort();
        f
    };
    assert_eq!(listed(&manifest), listed(&attn_io::manifest::verify(&batch).unwrap()));
    let left: Vec<String> = std::fs::read_dir(&streamed)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".partial") || n.starts_with(".attn"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
    // the tables are the batch run's, byte for byte
    let read = |d: &Path, f: &str| std::fs::read_to_string(d.join(f)).unwrap();
    assert_eq!(read(&streamed, "track.csv"), read(&batch, "track.csv"));
    assert_eq!(read(&streamed, "visits.csv"), read(&batch, "visits.csv"));
    // summary.json: the same frames, dwell, visits and transitions
    let json = |d: &Path| serde_json::from_str::<serde_json::Value>(&read(d, "summary.json")).unwrap();
    let (live_summary, batch_summary) = (json(&streamed), json(&batch));
    for key in ["frames", "targets", "none_s", "unknown_s", "duration_s", "transitions", "view"] {
        assert_eq!(live_summary[key], batch_summary[key], "summary.json's {key}");
    }
    assert_eq!(live_summary["config"]["protocol"]["start"], "named_targets");
    assert_eq!(live_summary["poses"]["source"], "pose CSV lines");
    // the map: the batch run's, to float rounding (the same frames, added in other batches)
    let map = |d: &Path| attn_io::cloud::read_cloud(&d.join("attention_map.ply")).unwrap().attention.unwrap();
    let (a, b) = (map(&streamed), map(&batch));
    assert_eq!(a.len(), b.len());
    let max = b.iter().copied().fold(0.0f32, f32::max);
    assert!(max > 0.0);
    let worst = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0f32, f32::max);
    assert!(worst <= 1e-4 * max, "the maps differ by {worst} (max {max})");
    // viz.mcap: the channels of the batch run's, the posterior a message a frame, the map at
    // 1, 2, 4, 8, 16 and 32 s into the minute and at its end
    let (inspection, _) = attn_io::inspect::inspect(&streamed.join("viz.mcap")).unwrap();
    let attn_io::inspect::Inspection::Mcap { topics, .. } = inspection else { panic!("not an MCAP") };
    let count = |topic: &str| topics.iter().find(|t| t.topic == topic).map_or(0, |t| t.messages);
    assert_eq!(count("/attn/posterior"), frames as u64);
    assert_eq!(count("/attn/attention_map"), 7, "{topics:?}");
    assert!(count("/attn/head") > frames as u64 / 2);
    let (batch_inspection, _) = attn_io::inspect::inspect(&batch.join("viz.mcap")).unwrap();
    let attn_io::inspect::Inspection::Mcap { topics: batch_topics, .. } = batch_inspection else { panic!() };
    let schemas = |t: &[attn_io::inspect::TopicReport]| {
        let mut v: Vec<(String, String)> = t.iter().map(|t| (t.topic.clone(), t.schema.clone())).collect();
        v.sort();
        v
    };
    // every channel of the batch run's, and the targets' outlines (which the batch run's viz
    // shows only for a model's components)
    let live_schemas = schemas(&topics);
    for channel in schemas(&batch_topics) {
        assert!(live_schemas.contains(&channel), "{channel:?} missing from {live_schemas:?}");
    }
    assert!(count("/attn/targets") >= 7);
    // --no-viz --no-pictures: the tables alone
    let plain = dir.join("plain");
    let (_, stderr, code) = live(dir, &input, &["--out", s(&plain), "--no-viz", "--no-pictures"]);
    assert_eq!(code, Some(0), "{stderr}");
    let mut files = listed(&attn_io::manifest::verify(&plain).unwrap());
    files.sort();
    assert_eq!(files, ["attention_map.ply", "summary.json", "track.csv", "visits.csv"]);
}

#[test]
fn an_openface_csv_streams_as_attn_track_reads_it() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let o = common::attn(&[
        "simulate",
        "--preset",
        "office",
        "--seed",
        "5",
        "--minutes",
        "1",
        "--format",
        "openface",
        "--out",
        s(dir),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let (openface, camera, scene, targets, out) = (
        dir.join("poses.csv"),
        dir.join("camera.json"),
        dir.join("scene.ply"),
        dir.join("targets.json"),
        dir.join("track"),
    );
    ok(&[
        "track",
        "--poses",
        s(&openface),
        "--camera-pose",
        s(&camera),
        "--scene",
        s(&scene),
        "--targets",
        s(&targets),
    ]
    .iter()
    .chain(&["--format", "jsonl", "--out", s(&out)])
    .copied()
    .collect::<Vec<_>>());
    let batch = rows(&std::fs::read_to_string(out.join("track.jsonl")).unwrap());
    let (stdout, stderr, code) = live(dir, &std::fs::read(&openface).unwrap(), &["--camera-pose", s(&camera)]);
    assert_eq!(code, Some(0), "{stderr}");
    assert_eq!(rows(&stdout), batch);
}

/// A Foxglove WebSocket client (protocol `foxglove.sdk.v1`) connected to `port`.
type Client = tungstenite::WebSocket<tungstenite::stream::MaybeTlsStream<std::net::TcpStream>>;

fn foxglove_client(port: u16) -> Client {
    use tungstenite::client::IntoClientRequest;
    let mut request = format!("ws://127.0.0.1:{port}").into_client_request().unwrap();
    request.headers_mut().insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
    let (client, response) = tungstenite::connect(request).unwrap();
    assert_eq!(response.headers()["sec-websocket-protocol"], "foxglove.sdk.v1");
    if let tungstenite::stream::MaybeTlsStream::Plain(tcp) = client.get_ref() {
        tcp.set_read_timeout(Some(std::time::Duration::from_secs(60))).unwrap();
    }
    client
}

#[test]
fn serve_sends_the_viz_channels_to_a_foxglove_client_as_frames_are_answered() {
    use std::collections::BTreeMap;
    use std::io::BufRead;
    use tungstenite::Message;

    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    session(dir, 1.0);
    let poses = std::fs::read(dir.join("poses.csv")).unwrap();
    let scene = dir.join("scene.ply");
    let targets = dir.join("targets.json");
    let mut child = Command::new(env!("CARGO_BIN_EXE_attn"))
        .args(["live", "--poses", "-", "--scene", s(&scene), "--targets", s(&targets)])
        .args(["--serve", "127.0.0.1:0", "--calibrate-head-eye", "false"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // the port it picked, from its note
    let mut stderr = std::io::BufReader::new(child.stderr.take().unwrap());
    let port = loop {
        let mut line = String::new();
        assert!(stderr.read_line(&mut line).unwrap() > 0, "attn live ended before it served");
        if let Some((_, rest)) = line.split_once("ws://127.0.0.1:") {
            break rest.split(|c: char| !c.is_ascii_digit()).next().unwrap().parse::<u16>().unwrap();
        }
    };
    let stderr = std::thread::spawn(move || std::io::read_to_string(stderr).unwrap());
    let stdout = child.stdout.take().unwrap();
    let stdout = std::thread::spawn(move || std::io::read_to_string(stdout).unwrap());

    // the channels advertised, then subscribed to, one subscription each
    let mut client = foxglove_client(port);
    let mut channels: BTreeMap<u64, (String, String)> = BTreeMap::new();
    while channels.len() < 6 {
        let Message::Text(text) = client.read().unwrap() else { continue };
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        if v["op"] == "advertise" {
            for c in v["channels"].as_array().unwrap() {
                let schema = c["schemaName"].as_str().unwrap().to_owned();
                channels.insert(c["id"].as_u64().unwrap(), (c["topic"].as_str().unwrap().to_owned(), schema));
            }
        }
    }
    let schemas: BTreeMap<&str, &str> = channels.values().map(|(t, s)| (t.as_str(), s.as_str())).collect();
    assert_eq!(
        schemas,
        BTreeMap::from([
            ("/attn/attention_map", "foxglove.PointCloud"),
            ("/attn/fov", "foxglove.SceneUpdate"),
            ("/attn/head", "foxglove.PoseInFrame"),
            ("/attn/posterior", "attn.Posterior"),
            ("/attn/targets", "foxglove.SceneUpdate"),
            ("/attn/transforms", "foxglove.FrameTransform"),
        ])
    );
    let subscriptions: Vec<serde_json::Value> =
        channels.keys().map(|&id| serde_json::json!({"id": id, "channelId": id})).collect();
    let subscribe = serde_json::json!({"op": "subscribe", "subscriptions": subscriptions});
    client.send(Message::text(subscribe.to_string())).unwrap();
    // the protocol has no acknowledgement: give the server a moment to take the subscriptions
    std::thread::sleep(std::time::Duration::from_secs(1));
    // the poses in bursts, as a source would send them
    let mut stdin = child.stdin.take().unwrap();
    let input = poses.clone();
    let writer = std::thread::spawn(move || {
        for burst in input.chunks(16 << 10) {
            stdin.write_all(burst)?;
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        Ok::<_, std::io::Error>(())
    });

    // every message until the server stops: (topic, log time, payload)
    let mut received: Vec<(String, u64, Vec<u8>)> = Vec::new();
    loop {
        match client.read() {
            Ok(Message::Binary(data)) if data[0] == 1 => {
                let subscription = u32::from_le_bytes(data[1..5].try_into().unwrap());
                let time = u64::from_le_bytes(data[5..13].try_into().unwrap());
                received.push((channels[&u64::from(subscription)].0.clone(), time, data[13..].to_vec()));
            }
            Ok(Message::Close(_)) | Err(_) => break,
            Ok(_) => {}
        }
    }
    writer.join().unwrap().unwrap();
    assert!(child.wait().unwrap().success(), "{}", stderr.join().unwrap());
    let answers = rows(&stdout.join().unwrap());
    let on = |topic: &'static str| received.iter().filter(move |(t, _, _)| t == topic);

    // a head, a transform and a field of view per pose with a pose (a deletion of the field of
    // view without one), at the pose's own time
    let log = attn_io::poses::read_poses(&dir.join("poses.csv"), &Default::default()).unwrap().remove(0).poses;
    let with_pose: Vec<u64> = log.iter().filter(|p| p.world_from_head.is_some()).map(|p| p.timestamp_ns).collect();
    assert!(with_pose.len() > 400 && with_pose.len() < log.len(), "{} of {}", with_pose.len(), log.len());
    assert_eq!(on("/attn/head").map(|m| m.1).collect::<Vec<_>>(), with_pose);
    assert_eq!(on("/attn/transforms").count(), with_pose.len());
    assert_eq!(
        on("/attn/fov").map(|m| m.1).collect::<Vec<_>>(),
        log.iter().map(|p| p.timestamp_ns).collect::<Vec<_>>()
    );
    let head = <foxglove::messages::PoseInFrame as foxglove::Decode>::decode(&on("/attn/head").next().unwrap().2[..]);
    assert_eq!(head.unwrap().frame_id, "world");

    // the posterior of every frame, the answer written on standard output
    let posterior: Vec<serde_json::Value> =
        on("/attn/posterior").map(|m| serde_json::from_slice(&m.2).unwrap()).collect();
    assert_eq!(posterior.len(), answers.len());
    assert_eq!(answers.len(), log.len());
    for (p, (t, target, confidence, state, by_name)) in posterior.iter().zip(&answers) {
        assert_eq!(p["timestamp_ns"].as_u64(), Some(*t));
        assert_eq!(p["target"].as_str().filter(|s| !s.is_empty()), target.as_deref());
        assert_eq!(p["confidence"].as_f64(), Some(*confidence));
        assert_eq!(p["state"].as_str(), Some(state.as_str()));
        for (name, value) in by_name {
            assert_eq!(p["posterior"][name].as_f64(), Some(*value), "{name} at {t}");
        }
    }

    // the map, at least the final one, over every scene point, its attention grown by the
    // poses; and the targets with it, by name
    let maps: Vec<foxglove::messages::PointCloud> =
        on("/attn/attention_map").map(|m| foxglove::Decode::decode(&m.2[..]).unwrap()).collect();
    let last = maps.last().expect("a map");
    let scene_points = attn_io::cloud::read_cloud(&scene).unwrap().points.len();
    assert_eq!(last.data.len(), scene_points * last.point_stride as usize);
    let attention = |m: &foxglove::messages::PointCloud| -> f64 {
        m.data.chunks(20).map(|p| f64::from(f32::from_le_bytes(p[12..16].try_into().unwrap()))).sum()
    };
    assert!(attention(last) > 0.0);
    assert!(maps.windows(2).all(|w| attention(&w[1]) >= attention(&w[0])), "a cumulative map only grows");
    let update: foxglove::messages::SceneUpdate =
        foxglove::Decode::decode(&on("/attn/targets").next_back().unwrap().2[..]).unwrap();
    let named = attn_io::targets::read_targets(&targets).unwrap().targets;
    let names: Vec<&str> = update.entities.iter().map(|e| e.metadata[0].value.as_str()).collect();
    assert_eq!(names, named.iter().map(|t| t.name.as_str()).collect::<Vec<_>>());
}

#[test]
fn serve_names_a_bad_address_and_a_port_in_use() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    session(dir, 0.1);
    let (_, err, code) = live(dir, b"", &["--serve", "localhost"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("--serve localhost: give host:port"), "{err}");
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = taken.local_addr().unwrap().to_string();
    let (_, err, code) = live(dir, b"", &["--serve", &addr]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains(&format!("--serve {addr}: cannot start the Foxglove WebSocket server")), "{err}");
}

#[test]
fn live_with_a_model_answers_as_attn_track_model_does() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    session(dir, 1.5);
    let (table, scene, targets) = (dir.join("poses.csv"), dir.join("scene.ply"), dir.join("targets.json"));
    // a model fitted by attn run, then tracked by the batch and by live
    let run = dir.join("run");
    ok(&["run", "--poses", s(&table), "--scene", s(&scene), "--targets", s(&targets), "--out", s(&run), "-q"]);
    let model = run.join("model.json");
    let track = dir.join("track");
    ok(&[
        "track",
        "--poses",
        s(&table),
        "--scene",
        s(&scene),
        "--model",
        s(&model),
        "--targets",
        s(&targets),
        "--format",
        "jsonl",
        "--out",
        s(&track),
    ]);
    let batch = rows(&std::fs::read_to_string(track.join("track.jsonl")).unwrap());
    let input = std::fs::read(&table).unwrap();
    let mut args = vec!["--scene", s(&scene), "--model", s(&model), "--targets", s(&targets)];
    let (stdout, stderr, code) = attn_live(&args, &input);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(stderr.contains("a model of"), "{stderr}");
    let streamed = rows(&stdout);
    assert_eq!(streamed.len(), batch.len(), "{stderr}");
    assert_eq!(streamed, batch);
    assert!(batch.iter().filter(|r| r.1.as_deref().is_some_and(|t| t != "none")).count() > batch.len() / 2);
    // the model alone (its component names; no calibration without targets)
    args.truncate(4);
    let track_alone = dir.join("track_alone");
    ok(&[
        "track",
        "--poses",
        s(&table),
        "--scene",
        s(&scene),
        "--model",
        s(&model),
        "--format",
        "jsonl",
        "--out",
        s(&track_alone),
    ]);
    let batch = rows(&std::fs::read_to_string(track_alone.join("track.jsonl")).unwrap());
    let (stdout, stderr, code) = attn_live(&args, &input);
    assert_eq!(code, Some(0), "{stderr}");
    assert_eq!(rows(&stdout), batch);
}

#[test]
fn live_learns_its_model_as_attn_run_does() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    session(dir, 1.5);
    let (table, scene, targets) = (dir.join("poses.csv"), dir.join("scene.ply"), dir.join("targets.json"));
    let input = std::fs::read(&table).unwrap();
    // fitted once on a 30 s window: the answers of attn run, frame for frame; with targets (the
    // components named after them) and without (the components' own names)
    for with_targets in [true, false] {
        let run = dir.join(format!("run_{with_targets}"));
        let mut args = vec!["run", "--poses", s(&table), "--scene", s(&scene), "--out", s(&run)];
        args.extend(["--train-seconds", "30", "--refit-every", "0", "--format", "jsonl", "--no-viz", "-q"]);
        let mut live_args = vec!["--scene", s(&scene), "--train-seconds", "30", "--refit-every", "0"];
        if with_targets {
            args.extend(["--targets", s(&targets)]);
            live_args.extend(["--targets", s(&targets), "--learn"]);
        }
        ok(&args);
        let batch = rows(&std::fs::read_to_string(run.join("track.jsonl")).unwrap());
        let (stdout, stderr, code) = attn_live(&live_args, &input);
        assert_eq!(code, Some(0), "{stderr}");
        assert!(stderr.contains("a model learned on the stream (fitted once)"), "{stderr}");
        assert_eq!(rows(&stdout), batch, "with targets: {with_targets}");
        let tracked = batch.iter().filter(|r| r.1.as_deref().is_some_and(|t| t != "none")).count();
        assert!(tracked > batch.len() / 2, "{tracked} of {} frames on a target", batch.len());
        if !with_targets {
            assert!(batch.iter().any(|r| r.1.as_deref().is_some_and(|t| t.starts_with("target_"))));
        }
    }
    // without targets the output names come with the model, when the window closes: --out's
    // track.csv takes them (its header written again at the end) and agrees with the lines
    let out = dir.join("out");
    let args = ["--scene", s(&scene), "--train-seconds", "30", "--out", s(&out), "--no-viz", "--no-pictures"];
    let (stdout, stderr, code) = attn_live(&args, &input);
    assert_eq!(code, Some(0), "{stderr}");
    let streamed = rows(&stdout);
    let written = attn_io::write::read_track(&out.join("track.csv")).unwrap();
    assert!(written.names.len() > 2 && written.names[0] == "target_0", "{:?}", written.names);
    assert_eq!(written.rows.len(), streamed.len());
    for (w, (t, target, confidence, _, posterior)) in written.rows.iter().zip(&streamed) {
        assert_eq!((w.timestamp_ns, &w.target, w.confidence), (*t, &target.clone().unwrap_or_default(), *confidence));
        for (name, p) in posterior {
            let k = written.names.iter().position(|n| n == name).unwrap();
            assert_eq!(w.posterior[k], *p, "{name} at {t}");
        }
    }
    assert!(out.join("manifest.json").exists() && !out.join("track.csv.partial").exists());
}
