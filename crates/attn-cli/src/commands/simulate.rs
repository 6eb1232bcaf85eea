//! `attn simulate`: a scenario with ground truth, in the formats of real logs.

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result};
use attn_sim::{Behaviour, Scenario, SimParams, simulate};

use crate::cli::{PoseFormat, SimulateArgs};
use crate::commands::Outcome;
use crate::context::Ctx;

/// Runs `write` on a staging folder inside `dir` and renames what it wrote into `dir`
/// ([`attn_io::pipeline::write_staged`]): a simulation stopped mid-write leaves the previous
/// files or the new ones, never a half-written one. Returns `write`'s value.
fn staged<T>(dir: &Path, write: impl FnOnce(&Path) -> Result<T>) -> Result<T> {
    let mut value = None;
    attn_io::pipeline::write_staged(dir, |staging| {
        let v = write(staging).map_err(|e| attn_io::Error::Write {
            path: dir.to_path_buf(),
            source: std::io::Error::other(format!("{e:#}")),
        })?;
        value = Some(v);
        let entries =
            std::fs::read_dir(staging).map_err(|e| attn_io::Error::Write { path: staging.to_path_buf(), source: e })?;
        Ok(entries.filter_map(|e| e.ok().map(|e| e.path())).collect())
    })?;
    value.context("the simulation wrote nothing")
}

/// Writes a scenario into `dir`: poses (mcap PoseStamped, TF or OpenFace CSV), scene.ply,
/// targets.json, labels.csv. Returns the pose file. The labels are on the pose file's clock: an
/// OpenFace CSV's `timestamp` starts at 0 with the first frame, and so do its labels.
pub fn write_scenario(dir: &Path, s: &Scenario, tf: bool, openface: bool) -> Result<std::path::PathBuf> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let poses = s.frames.measured_poses();
    let pose_file = if openface {
        let p = dir.join("poses.csv");
        let cam: nalgebra::Isometry3<f64> = nalgebra::convert(s.camera);
        attn_io::write::write_openface_csv(&p, &poses, &cam)?;
        attn_io::targets::write_camera_pose(&dir.join("camera.json"), &cam)?;
        p
    } else if tf {
        let p = dir.join("poses.mcap");
        attn_io::write::write_tf_chain(&p, "world", "base", "head", &poses)?;
        p
    } else {
        let p = dir.join("poses.mcap");
        attn_io::write::write_pose_stamped(&p, "/head/pose", "world", &poses, 5_000_000)?;
        p
    };
    attn_io::cloud::write_ply(&dir.join("scene.ply"), &s.points, None)?;
    attn_io::targets::write_targets(
        &dir.join("targets.json"),
        &attn_io::targets::Targets { frame_id: "world".into(), targets: s.targets.clone() },
    )?;
    let mut labels = s.labels();
    if openface {
        let t0 = poses.first().map_or(0, |p| p.timestamp_ns);
        for l in &mut labels {
            l.timestamp_ns -= t0;
        }
    }
    attn_io::write::write_labels(&dir.join("labels.csv"), &labels)?;
    if let Some(c) = &s.conditions {
        attn_io::write::write_json(&dir.join("conditions.json"), c)?;
    }
    Ok(pose_file)
}

/// Writes a simulated meeting into `dir` in the four forms `attn meeting` reads: poses.csv (a
/// pose table with a `person` column, optical head axes), poses.mcap (a PoseStamped topic per
/// person, `/<name>/head_pose`), poses_tf.mcap (a TF tree with a head frame per person,
/// `world → <name>_head`), openface.csv (one `face_id` per person, in the order of
/// conditions.json, seen by the camera of camera.json; its clock starts at 0 with the first
/// frame); targets.json (the static target; empty without one), labels.csv
/// (`timestamp_ns,person,target,pose_valid`) and conditions.json.
pub fn write_meeting(dir: &Path, s: &attn_sim::meeting::MeetingScenario) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let people: Vec<(String, Vec<attn_core::HeadPose>)> =
        s.people.iter().map(|p| (p.name.clone(), p.poses.clone())).collect();
    attn_io::poses::write_people_csv(&dir.join("poses.csv"), &people, attn_core::HeadAxes::Optical)?;
    let topics: Vec<(String, Vec<attn_core::HeadPose>)> =
        people.iter().map(|(n, p)| (format!("/{n}/head_pose"), p.clone())).collect();
    attn_io::write::write_pose_stamped_topics(&dir.join("poses.mcap"), &topics, "world", 5_000_000)?;
    let heads: Vec<(String, Vec<attn_core::HeadPose>)> =
        people.iter().map(|(n, p)| (format!("{n}_head"), p.clone())).collect();
    attn_io::write::write_tf_heads(&dir.join("poses_tf.mcap"), "world", &heads)?;
    let faces: Vec<(u32, Vec<attn_core::HeadPose>)> =
        people.iter().enumerate().map(|(i, (_, p))| (i as u32, p.clone())).collect();
    let cam: nalgebra::Isometry3<f64> = nalgebra::convert(s.camera);
    attn_io::write::write_openface_faces(&dir.join("openface.csv"), &faces, &cam)?;
    attn_io::targets::write_camera_pose(&dir.join("camera.json"), &cam)?;
    attn_io::targets::write_targets(
        &dir.join("targets.json"),
        &attn_io::targets::Targets { frame_id: "world".into(), targets: s.targets.clone() },
    )?;
    attn_io::write::write_person_labels(&dir.join("labels.csv"), &s.labels())?;
    attn_io::write::write_json(&dir.join("conditions.json"), &s.conditions)?;
    Ok(())
}

fn run_meeting(args: &SimulateArgs) -> Result<Outcome> {
    let start = std::time::Instant::now();
    let s = attn_sim::meeting::simulate_meeting(args.seed, args.minutes, 1_700_000_000_000_000_000);
    let took = start.elapsed();
    staged(&args.out, |dir| write_meeting(dir, &s))?;
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "Meeting seed {}: {} people ({}) and {} static target(s), {} poses at 20–25 Hz, simulated in {:.0} ms",
        args.seed,
        s.people.len(),
        s.conditions.people.join(", "),
        s.targets.len(),
        s.people.iter().map(|p| p.poses.len()).sum::<usize>(),
        took.as_secs_f64() * 1e3
    )?;
    writeln!(
        out,
        "wrote poses.csv, poses.mcap, poses_tf.mcap, openface.csv, camera.json, targets.json, labels.csv, conditions.json \
         in {}",
        args.out.display()
    )?;
    writeln!(
        out,
        "track it with: attn meeting --poses {} --targets {} --out {}",
        args.out.join("poses.csv").display(),
        args.out.join("targets.json").display(),
        args.out.join("out").display()
    )?;
    // the OpenFace CSV's clock starts at 0: its offset onto the labels' clock, exact
    let t0 = s.people.iter().filter_map(|p| p.poses.first()).map(|p| p.timestamp_ns).min().unwrap_or(0);
    let names: Vec<String> = s.conditions.people.iter().enumerate().map(|(i, n)| format!("--person {n}={i}")).collect();
    writeln!(
        out,
        "or from openface.csv: --camera-pose {} --time-offset {}.{:09} {}",
        args.out.join("camera.json").display(),
        t0 / 1_000_000_000,
        t0 % 1_000_000_000,
        names.join(" ")
    )?;
    Ok(Outcome::Success)
}

/// A simulated screen session's frames as the rows of an OpenFace CSV.
pub fn openface_rows(s: &attn_sim::screen::ScreenScenario) -> Vec<attn_io::screen::OpenFaceGazeRow> {
    s.frames
        .iter()
        .map(|f| attn_io::screen::OpenFaceGazeRow {
            timestamp_s: f.timestamp_s,
            success: f.success,
            confidence: f.confidence,
            gaze_0: f.gaze_0,
            gaze_1: f.gaze_1,
            angle: f.angle,
            eyes_mm: f.eyes_mm,
            blink: f.blink,
        })
        .collect()
}

/// Writes a simulated screen session into `dir`: openface.csv (the gaze columns of an
/// OpenFace CSV, its clock from 0), calib.csv, screen_labels.csv (the clips' object per frame,
/// with its section), conditions.json, frames/t_<seconds>.png (a picture of each clip
/// every second, 480 × 270, the object a white disc, for `attn screen --background`) and
/// fixations/t_<seconds>.png (the object's positions over the last second, blurred: ground-truth
/// fixation maps for `attn eval --fixation-maps`).
pub fn write_screen(dir: &Path, s: &attn_sim::screen::ScreenScenario) -> Result<()> {
    use attn_io::screen::{Picture, write_png};
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    attn_io::screen::write_openface_gaze_csv(&dir.join("openface.csv"), &openface_rows(s))?;
    attn_io::screen::write_calibration(&dir.join("calib.csv"), &s.calibration)?;
    attn_io::screen::write_screen_labels(&dir.join("screen_labels.csv"), &s.labels)?;
    attn_io::write::write_json(&dir.join("conditions.json"), &s.conditions)?;
    let frames = dir.join("frames");
    std::fs::create_dir_all(&frames).with_context(|| format!("creating {}", frames.display()))?;
    let (w, h) = (480u32, 270u32);
    let scale = f64::from(w) / f64::from(s.conditions.screen.width_px);
    for &(start, end, radius) in &s.clips {
        let mut t = start;
        while t < end {
            let mut picture = Picture { width: w, height: h, rgb: Vec::with_capacity((w * h) as usize) };
            let object = s.object_at(t);
            for y in 0..h {
                // a road-like backdrop: sky above, grey road below the horizon
                let base: [u8; 3] = if y < h / 3 { [150, 180, 210] } else { [90, 90, 95] };
                for x in 0..w {
                    let on = object.is_some_and(|p| {
                        let (dx, dy) = (f64::from(x) + 0.5 - p[0] * scale, f64::from(y) + 0.5 - p[1] * scale);
                        dx.hypot(dy) <= radius * scale
                    });
                    picture.rgb.push(if on { [250, 250, 250] } else { base });
                }
            }
            write_png(&frames.join(format!("t_{t:08.2}.png")), &picture)?;
            t += 1.0;
        }
    }
    // ground-truth fixation maps for `attn eval --fixation-maps`: every 10 s while a clip is on,
    // the object's positions over the last second blurred by 40 px (about 1°), 192 × 108
    let fixations = dir.join("fixations");
    std::fs::create_dir_all(&fixations).with_context(|| format!("creating {}", fixations.display()))?;
    let (fw, fh) = (192u32, 108u32);
    let fscale = f64::from(fw) / f64::from(s.conditions.screen.width_px);
    let sd = 40.0 * fscale;
    let last = s.frames.last().map_or(0.0, |f| f.timestamp_s);
    let mut t = 10.0;
    while t <= last {
        let end_ns = (t * 1e9).round() as u64;
        let seen: Vec<[f64; 2]> = s
            .labels
            .iter()
            .filter(|l| l.timestamp_ns > end_ns.saturating_sub(1_000_000_000) && l.timestamp_ns <= end_ns)
            .map(|l| [l.x_px * fscale, l.y_px * fscale])
            .collect();
        if !seen.is_empty() {
            let mut density = vec![0.0f64; (fw * fh) as usize];
            for y in 0..fh {
                for x in 0..fw {
                    let (cx, cy) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
                    density[(y * fw + x) as usize] = seen
                        .iter()
                        .map(|p| (-((cx - p[0]).powi(2) + (cy - p[1]).powi(2)) / (2.0 * sd * sd)).exp())
                        .sum();
                }
            }
            let max = density.iter().copied().fold(0.0, f64::max);
            let rgb = density
                .iter()
                .map(|&v| {
                    let g = (255.0 * v / max).round() as u8;
                    [g, g, g]
                })
                .collect();
            write_png(&fixations.join(format!("t_{t:08.2}.png")), &Picture { width: fw, height: fh, rgb })?;
        }
        t += 10.0;
    }
    Ok(())
}

fn run_screen(args: &SimulateArgs) -> Result<Outcome> {
    let start = std::time::Instant::now();
    let noise = if args.ideal { 0.0 } else { args.noise };
    let s = attn_sim::screen::simulate_screen(args.seed, args.minutes, noise);
    let took = start.elapsed();
    staged(&args.out, |dir| write_screen(dir, &s))?;
    let c = &s.conditions;
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "Screen seed {}: {} frames at {} Hz, {} calibration points, {} clips ({} labelled frames); eyes at {:.0} mm, gaze bias ({:.1}°, {:.1}°), noise {:.1}° σ; simulated in {:.0} ms",
        args.seed,
        s.frames.len(),
        c.hz,
        s.calibration.len(),
        s.clips.len(),
        s.labels.len(),
        c.distance_mm,
        c.bias_deg[0],
        c.bias_deg[1],
        c.noise_deg,
        took.as_secs_f64() * 1e3
    )?;
    writeln!(
        out,
        "wrote openface.csv, calib.csv, screen_labels.csv, conditions.json, frames/ and fixations/ in {}",
        args.out.display()
    )?;
    let d = args.out.display();
    writeln!(
        out,
        "track it with: attn screen --gaze {d}/openface.csv --calibration {d}/calib.csv --screen 1920x1080 --screen-mm 531x299 --background {d}/frames --out {d}/out"
    )?;
    writeln!(
        out,
        "score it with: attn eval --gaze {d}/out/gaze.csv --labels {d}/screen_labels.csv --screen 1920x1080 --screen-mm 531x299 --distance-mm {:.0}",
        c.distance_mm
    )?;
    Ok(Outcome::Success)
}

pub fn run(_ctx: &Ctx, args: SimulateArgs) -> Result<Outcome> {
    let Some(preset) = args.preset.scene_preset() else {
        return match args.preset {
            crate::cli::PresetArg::Screen => run_screen(&args),
            _ => run_meeting(&args),
        };
    };
    let openface = args.format == PoseFormat::Openface;
    let mut params = SimParams { minutes: args.minutes, hz: args.hz, ..SimParams::new(preset, args.seed) };
    if args.ideal {
        params.behaviour = Behaviour::ideal();
    }
    let start = std::time::Instant::now();
    let s = simulate(&params).map_err(|e| anyhow::anyhow!("{e}"))?;
    let took = start.elapsed();
    let pose_file = staged(&args.out, |dir| {
        let written = write_scenario(dir, &s, args.tf, openface)?;
        if args.format != PoseFormat::Csv {
            return Ok(written);
        }
        std::fs::remove_file(&written).with_context(|| format!("removing {}", written.display()))?;
        let table = dir.join("poses.csv");
        attn_io::poses::write_pose_csv(&table, &s.frames.measured_poses(), attn_core::HeadAxes::Optical)?;
        Ok(table)
    })?;
    let pose_file = args.out.join(pose_file.file_name().unwrap_or_default());
    let valid = s.frames.pose_valid.iter().filter(|v| **v).count();
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "{:?} seed {}: {} frames at {} Hz ({} with a trustworthy pose), {} scene points, {} targets ({}), simulated in {:.0} ms",
        preset,
        args.seed,
        s.frames.t_ns.len(),
        args.hz,
        valid,
        s.points.len(),
        s.targets.len(),
        s.targets.iter().map(|t| t.name.as_str()).collect::<Vec<_>>().join(", "),
        took.as_secs_f64() * 1e3
    )?;
    writeln!(
        out,
        "wrote {}, scene.ply, targets.json, labels.csv in {}",
        pose_file.file_name().map_or_else(String::new, |f| f.to_string_lossy().into_owned()),
        args.out.display()
    )?;
    if openface {
        writeln!(
            out,
            "read it with: attn run --poses {} --camera-pose {} ...",
            pose_file.display(),
            args.out.join("camera.json").display()
        )?;
    }
    Ok(Outcome::Success)
}
