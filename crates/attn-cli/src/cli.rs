//! The command line: global options and the subcommands (clap derive).

use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};

use crate::options::{FovArgs, GmmArgs, MapArgs, PoseArgs, ProtocolArgs, TrackArgs};

/// attn: track where a person's visual attention goes, from head poses and a 3D scan of the scene.
///
/// attn projects a field of view (pyramid, cone or cylinder with a Gaussian attention kernel)
/// from each head pose into the scene's point cloud, accumulates an attention map, finds the
/// targets of attention with a weighted Gaussian mixture, and tracks frame by frame which target
/// the person attends to (Veronese et al. 2017; STAM bookkeeping of Johnson & Parker).
#[derive(Debug, Parser)]
#[command(
    name = "attn",
    version,
    propagate_version = true,
    after_help = "Start with `attn demo`, then `attn inspect FILE` on your own logs."
)]
pub struct Args {
    #[command(flatten)]
    pub global: GlobalArgs,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Clone, clap::Args)]
pub struct GlobalArgs {
    /// More detail on stderr (-v, -vv, -vvv).
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    pub verbose: u8,
    /// Only errors on stderr.
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    pub quiet: bool,
    /// Colour in the terminal output.
    #[arg(long, value_enum, default_value_t = Color::Auto, global = true)]
    pub color: Color,
    /// Worker threads [default: one per core].
    #[arg(long, global = true, value_name = "N", value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum Color {
    Auto,
    Always,
    Never,
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum TrackFormat {
    Csv,
    Jsonl,
}

impl From<TrackFormat> for attn_io::pipeline::TrackFormat {
    fn from(f: TrackFormat) -> Self {
        match f {
            TrackFormat::Csv => attn_io::pipeline::TrackFormat::Csv,
            TrackFormat::Jsonl => attn_io::pipeline::TrackFormat::Jsonl,
        }
    }
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Simulate an office session, run the pipeline on it and compare with the truth.
    ///
    /// Writes the simulated inputs and every output into ./attn-demo/ (or --out), prints the
    /// targets found against the scene's objects, the dwell per target, and the agreement with
    /// the ground truth. Needs no data of your own.
    #[command(after_help = "Example:\n  attn demo\n  attn demo --seed 3 --minutes 3 --out /tmp/demo")]
    Demo(DemoArgs),
    /// Run the paper's protocol end to end: map the training window, fit, track every frame.
    ///
    /// Reads a head-pose log and a point cloud of the scene; accumulates a cumulative attention
    /// map over the first --train-seconds, fits the weighted GMM (K by BIC), names its components
    /// after --targets when given, then tracks every frame. Writes track.csv, model.json,
    /// summary.json, attention_map.ply and viz.mcap (open it in Foxglove) into --out.
    #[command(
        after_help = "Examples:\n  attn run --poses session.mcap --scene room.ply --targets targets.json --out results/\n  attn run --poses face.csv --camera-pose 0,0.75,1.3,0,0,0,1 --scene desk.pcd --out results/\n  attn run --poses bag.mcap --frame head --scene room.pcd --model model.json --out results/"
    )]
    Run(RunArgs),
    /// Accumulate an attention map over a log and write it as a PLY with an `attention` property.
    #[command(
        after_help = "Example:\n  attn map --poses session.mcap --scene room.ply --mode decay --half-life 5 --out map.ply"
    )]
    Map(MapCmdArgs),
    /// Fit the weighted GMM to an attention map (a PLY with an `attention` property).
    #[command(
        after_help = "Example:\n  attn map --poses s.mcap --scene room.ply --out map.ply\n  attn fit --map map.ply --targets targets.json --out model.json"
    )]
    Fit(FitArgs),
    /// Track, frame by frame, with a fitted model or with named targets only.
    #[command(
        after_help = "Examples:\n  attn track --poses s.mcap --scene room.ply --model model.json --out results/\n  attn track --poses s.mcap --scene room.ply --targets targets.json --out results/   # no GMM"
    )]
    Track(TrackCmdArgs),
    /// Track attention while it happens: poses in as they arrive, one JSON line out per frame.
    ///
    /// Reads poses line by line from standard input (`--poses -`) or from a file another program
    /// is still writing (`--poses FILE --follow`): a pose table, CSV with the header
    /// `timestamp_ns,x,y,z,qx,qy,qz,qw` first or JSON lines with those keys, or the CSV of
    /// OpenFace's FeatureExtraction (with --camera-pose). Writes to standard
    /// output, flushed, one JSON line per frame with the fields of track.jsonl (timestamp_ns,
    /// time_s, target, confidence, state, posterior) and latency_ms, the time from reading the
    /// line that completed the frame's answer to writing it. The answers are those of `attn track
    /// --targets` on the same poses: a frame is answered once the poses its eye lead and
    /// head-turn rule look ahead to have arrived (the lag, said on stderr at the start), and,
    /// with the head–eye calibration, the training window's frames together when it closes.
    /// Bad lines are counted and skipped; the stream goes on.
    #[command(
        after_help = "Examples:\n  my_tracker | attn live --poses - --scene room.ply --targets targets.json\n  attn live --poses poses.csv --follow --scene room.ply --targets targets.json > frames.jsonl\n  attn live --poses session.mcap --replay --speed 5 --scene room.ply --targets targets.json\n  attn live --poses - --scene room.ply --targets targets.json --calibrate-head-eye false --eye-lead 0 --settle-speed-deg-s 0   # no lag, no window"
    )]
    Live(LiveArgs),
    /// Draw the pictures of a run from its folder: the attention map from above and from the mean
    /// head pose, the timeline of targets with the posterior, the dwell per target.
    ///
    /// Reads what `attn run` wrote (attention_map.ply, track.csv or track.jsonl, summary.json,
    /// model.json when there is one) and writes map_top.png, map_view.png, timeline.png and
    /// dwell.png; with --labels the timeline shows the truth beneath each tracked row.
    #[command(
        after_help = "Examples:\n  attn render results/\n  attn render results/ --labels sim/labels.csv --out pictures/"
    )]
    Render(RenderArgs),
    /// Show what a log, a point cloud or a targets file holds, and what attn can read from it.
    #[command(after_help = "Examples:\n  attn inspect session.mcap\n  attn inspect room.pcd --json")]
    Inspect(InspectArgs),
    /// Write a simulated scenario with ground truth, in the formats of real logs.
    ///
    /// Writes poses.mcap (ROS 2 PoseStamped, REP 103 head axes; --tf for a TF chain; --format
    /// openface for an OpenFace-style CSV and camera.json), scene.ply, targets.json and
    /// labels.csv (`timestamp_ns,target,pose_valid` for every frame).
    #[command(
        after_help = "Example:\n  attn simulate --preset office --seed 1 --out sim/\n  attn run --poses sim/poses.mcap --scene sim/scene.ply --targets sim/targets.json --out sim/out\n  attn eval --track sim/out/track.csv --labels sim/labels.csv"
    )]
    Simulate(SimulateArgs),
    /// Who looks at whom in a meeting, from several people's head poses (no scene needed).
    ///
    /// Each person is a target for the others, at their moving head position; --targets adds
    /// static ones (a robot, a screen). People come from a pose table with a `person` column,
    /// an OpenFace CSV with several faces, the pose topics of an MCAP (every one, or --topic /
    /// --person), or TF frames (--frame). Per person the head's pan is modelled as a share of
    /// the turn to each target (people turn their heads only part of the way), fitted without
    /// labels. A face the tracker lost stays a target for 5 s, or for as long as its rows go
    /// on without a pose (NaN in a pose table) and it comes back in its seat. Writes
    /// track.csv, visits.csv, summary.json (looking-at matrix, mutual gaze, attention
    /// received), looking_at.png, timeline.png and viz.mcap into --out.
    #[command(
        after_help = "Examples:\n  attn meeting --poses meeting.csv --out results/            # timestamp_ns,person,x,y,z,qx,qy,qz,qw\n  attn meeting --poses bag.mcap --person ana=/ana/head_pose --person ben=/ben/head_pose --targets robot.json --out results/\n  attn meeting --poses bag.mcap --frame ana_head --frame ben_head --out results/\n  attn simulate --preset meeting --out sim/ && attn meeting --poses sim/poses.csv --targets sim/targets.json --out sim/out && attn eval --track sim/out/track.csv --labels sim/labels.csv"
    )]
    Meeting(MeetingArgs),
    /// Where on a screen a person looks, from OpenFace's gaze (a webcam on the screen).
    ///
    /// Projects each frame's gaze angles at the eyes' depth (X′ = −z sin θx, Y′ = z sin θy),
    /// fits the map to pixels on the calibration points (calib.csv: x_px,y_px,start_s,end_s,
    /// the points shown and when, in seconds on the OpenFace CSV's clock), smooths the pixel
    /// track with a constant-velocity Kalman filter, and draws the paper's heat maps (the
    /// Gaussian of the last second's gaze, to 2σ). Writes gaze.csv, summary.json (the
    /// calibration's fit and residual per point), heatmap.png (the whole session) and
    /// heatmaps/heat_<t>.png every --every seconds into --out.
    #[command(
        after_help = "Examples:\n  attn screen --gaze openface.csv --calibration calib.csv --screen 1920x1080 --out results/\n  attn screen --gaze openface.csv --calibration calib.csv --screen 1920x1080 --background frames/ --every 1 --out results/\n  attn simulate --preset screen --out sim/ && attn screen --gaze sim/openface.csv --calibration sim/calib.csv --screen 1920x1080 --out sim/out && attn eval --gaze sim/out/gaze.csv --labels sim/screen_labels.csv --screen 1920x1080"
    )]
    Screen(ScreenArgs),
    /// Score a track against ground-truth labels (accuracy, Cohen's κ, failure rates).
    ///
    /// A label is matched to the track row within half the labels' median frame interval. When
    /// no label matches a row (the two files on different clocks, say an OpenFace CSV whose
    /// clock starts at 0 against labels stamped since the epoch) it is an error that shows both
    /// spans; when fewer than half match, the score is printed with a warning and exit code 3.
    #[command(
        after_help = "Example:\n  attn eval --track out/track.csv --labels sim/labels.csv --skip-seconds 60 --json"
    )]
    Eval(EvalArgs),
    /// Run many sessions listed in a manifest, several at once, resumably.
    ///
    /// The manifest is a CSV or JSON-lines file, one session per row: id,poses,scene and, when
    /// there are, targets, labels and options (that session's `attn run` options, e.g.
    /// `--topic /head`). Relative paths are taken from the manifest's folder. Each session runs as
    /// `attn run` would, into OUT/<id>/; OUT/sessions.csv has a row per session: its summary,
    /// and with labels its scores (κ after the training window). A session whose outputs are
    /// complete for the same input bytes and options (OUT/<id>/batch.json) is not run again; one
    /// that fails is a row with its error and does not stop the others. Options after `--`
    /// apply to every session.
    #[command(
        after_help = "Examples:\n  attn batch sessions.csv --out results/\n  attn batch sessions.jsonl --out results/ --jobs 2 -- --no-viz --no-pictures --train-seconds 30\n\nsessions.csv:\n  id,poses,scene,targets,labels,options\n  p01,p01/poses.mcap,room.ply,targets.json,p01/labels.csv,\n  p02,p02/face.csv,room.ply,targets.json,,\"--camera-pose 0,0.75,1.3,0,0,0,1\""
    )]
    Batch(BatchArgs),
}

#[derive(Debug, clap::Args)]
pub struct MeetingArgs {
    /// The head poses of everyone: a pose table .csv/.jsonl with a `person` column, an OpenFace
    /// .csv with several faces, an .mcap or rosbag2 bag (one pose topic per person, or TF
    /// frames with --frame); `-` reads standard input.
    #[arg(long, value_name = "FILE")]
    pub poses: PathBuf,
    /// Static targets (targets.json: a robot, a screen, a whiteboard), named as there.
    #[arg(long, value_name = "FILE")]
    pub targets: Option<PathBuf>,
    /// Where to write the outputs.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// MCAP: a pose topic, one person, named after the topic (`/ana/head_pose` is `ana`);
    /// repeat for each person [default: every pose topic of the file].
    #[arg(long, value_name = "TOPIC")]
    pub topic: Vec<String>,
    /// A person and their source, `NAME=TOPIC` for an MCAP; for a pose table or an OpenFace CSV
    /// a new name for one of its people, `NAME=PERSON` (`ana=face_0` or `ana=0` for OpenFace's
    /// face 0). Repeat for each person.
    #[arg(long, value_name = "NAME=TOPIC", value_parser = parse_named)]
    pub person: Vec<(String, String)>,
    /// MCAP: a TF frame that is a person's head, `FRAME` or `NAME=FRAME`; repeat for each person.
    #[arg(long, value_name = "[NAME=]FRAME", conflicts_with_all = ["topic", "person"])]
    pub frame: Vec<String>,
    /// MCAP with --frame: the world frame (default: the root of each head frame's tree).
    #[arg(long, value_name = "FRAME")]
    pub world_frame: Option<String>,
    /// MCAP: stamp frames with the message header (the measurement) or the log time.
    #[arg(long, value_enum, default_value_t = crate::options::TimeArg::Header)]
    pub time: crate::options::TimeArg,
    /// The axes of the source's head frame [default: rep103 for MCAP, openface for OpenFace, optical for pose tables].
    #[arg(long, value_enum)]
    pub head_axes: Option<crate::options::AxesArg>,
    /// OpenFace: the camera's pose in the world, `x,y,z,qx,qy,qz,qw`, or a JSON file.
    #[arg(long, value_name = "POSE")]
    pub camera_pose: Option<String>,
    /// OpenFace: frames with a lower confidence are "no pose".
    #[arg(long, default_value_t = 0.5, value_name = "C")]
    pub min_confidence: f64,
    /// Add this many seconds (may be negative) to every frame's time.
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true, value_parser = crate::options::parse_offset)]
    pub time_offset: Option<i64>,
    /// How each person's focus is found. `model` and `cone` fit, per person and without labels,
    /// the head's pan as a share of the turn to each target (which moves with the people):
    /// `model` takes the posterior of that mixture, with `none` for looks elsewhere; `cone` the
    /// target whose predicted pan is nearest the head's, within --cone-deg; `gmm` is the
    /// paper's, a GMM over pan with one component per target, matched by order
    /// (docs/evaluation.md compares them).
    #[arg(long, value_enum, default_value_t = MeetingMethodArg::Model)]
    pub method: MeetingMethodArg,
    /// Use the head's tilt beside its pan (`--method model`: a look at nobody, such as at the
    /// table or notes, tilts the head down in front of the person; a look away from everyone
    /// stays level).
    #[arg(long, value_name = "BOOL", default_value_t = attn_core::meeting::MeetingParams::DEFAULT_TILT, action = clap::ArgAction::Set)]
    pub tilt: bool,
    /// Smooth each person's focus with the sticky HMM.
    #[arg(long, value_name = "BOOL", default_value_t = true, action = clap::ArgAction::Set)]
    pub hmm: bool,
    /// The HMM's dwell time constant, seconds.
    #[arg(long, value_name = "SECONDS", default_value_t = attn_core::meeting::MeetingParams::DEFAULT_DWELL_S, value_parser = positive)]
    pub dwell: f64,
    /// With the HMM, each frame's focus given the whole recording (forward–backward), not only
    /// the frames up to it (the forward filter); false gives what a live tracker could know.
    #[arg(long, value_name = "BOOL", default_value_t = attn_core::meeting::MeetingParams::DEFAULT_SMOOTH, action = clap::ArgAction::Set)]
    pub smooth: bool,
    /// --method cone: the cone's half-angle about the predicted head pan, degrees.
    #[arg(long, value_name = "DEG", default_value_t = attn_core::meeting::MeetingParams::DEFAULT_CONE_DEG, value_parser = positive)]
    pub cone_deg: f64,
    /// A frame taken while the head turns faster than this (degrees per second) is tracked from
    /// the pose where the turn ends, within 0.6 s: the eyes land before the head does; 0 is off.
    #[arg(long, value_name = "DEG_PER_S", default_value_t = attn_core::meeting::MeetingParams::DEFAULT_SETTLE_SPEED_DEG_S, value_parser = non_negative)]
    pub settle_speed_deg_s: f64,
    /// The period of the common timeline, seconds [default: the median interval of the logs].
    #[arg(long, value_name = "SECONDS", value_parser = positive)]
    pub period: Option<f64>,
    /// Do not write viz.mcap.
    #[arg(long)]
    pub no_viz: bool,
    /// Do not draw looking_at.png and timeline.png.
    #[arg(long)]
    pub no_pictures: bool,
}

#[derive(Debug, clap::Args)]
pub struct ScreenArgs {
    /// The OpenFace CSV (FeatureExtraction's output: gaze_angle_x/y or gaze_0_*/gaze_1_*, and the
    /// 3-D eye landmarks eye_lmk_Z_* or pose_Tz for the eyes' distance).
    #[arg(long, value_name = "FILE")]
    pub gaze: PathBuf,
    /// The calibration: `x_px,y_px,start_s,end_s`, a point shown and when (seconds on the gaze
    /// file's clock, OpenFace's `timestamp`); four points or more (six for --model quadratic).
    #[arg(long, value_name = "FILE")]
    pub calibration: PathBuf,
    /// The screen's size in pixels, WxH.
    #[arg(long, value_name = "WxH", value_parser = parse_size_px)]
    pub screen: (u32, u32),
    /// The screen's size in millimetres, WxH (for summary.json and `attn eval`'s mm).
    #[arg(long, value_name = "WxH", value_parser = parse_size_mm)]
    pub screen_mm: Option<(f64, f64)>,
    /// Where to write the outputs.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// The calibration map: the paper's affine one, or second order (six points or more).
    #[arg(long, value_enum, default_value_t = CalibrationModelArg::Affine)]
    pub model: CalibrationModelArg,
    /// Left out at the start of each calibration window while the eyes move to the point,
    /// seconds.
    #[arg(long, value_name = "SECONDS", default_value_t = 0.3, value_parser = non_negative)]
    pub settle: f64,
    /// Smooth the pixel track with the constant-velocity Kalman filter.
    #[arg(long, value_name = "BOOL", default_value_t = true, action = clap::ArgAction::Set)]
    pub kalman: bool,
    /// The filter's acceleration σ, pixels/s² (how quickly it follows a saccade).
    #[arg(long, value_name = "PX_PER_S2", default_value_t = attn_core::screen::KalmanParams::DEFAULT_ACCEL_PX_S2, value_parser = positive)]
    pub accel_px_s2: f64,
    /// The filter's measurement σ, pixels (the gaze's noise after calibration).
    #[arg(long, value_name = "PX", default_value_t = attn_core::screen::KalmanParams::DEFAULT_MEASUREMENT_PX, value_parser = positive)]
    pub measurement_px: f64,
    /// Frames with a lower OpenFace confidence have no gaze.
    #[arg(long, default_value_t = 0.5, value_name = "C")]
    pub min_confidence: f64,
    /// The face to read when the CSV has several (`face_id`).
    #[arg(long, value_name = "N")]
    pub face: Option<u32>,
    /// The heat maps' window, seconds (the paper's 1 s).
    #[arg(long, value_name = "SECONDS", default_value_t = 1.0, value_parser = positive)]
    pub window: f64,
    /// A heat map PNG every this many seconds (heatmaps/heat_<t>.png); 0 for none.
    #[arg(long, value_name = "SECONDS", default_value_t = 10.0, value_parser = non_negative)]
    pub every: f64,
    /// Added to each window's σ so that a steady fixation is a spot, pixels.
    #[arg(long, value_name = "PX", default_value_t = 20.0, value_parser = non_negative)]
    pub min_sd_px: f64,
    /// The heat maps' width, pixels (the height in the screen's proportion).
    #[arg(long, value_name = "PX", default_value_t = 960)]
    pub heat_width: u32,
    /// Drawn behind the heat maps: a PNG, or a folder of PNG frames matched by time (the
    /// number in each name is seconds from the first gaze frame, or a frame index with
    /// --background-fps).
    #[arg(long, value_name = "PNG|DIR")]
    pub background: Option<PathBuf>,
    /// The frame rate of a --background folder whose names are frame indices.
    #[arg(long, value_name = "FPS", requires = "background", value_parser = positive)]
    pub background_fps: Option<f64>,
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum CalibrationModelArg {
    Affine,
    Quadratic,
}

impl From<CalibrationModelArg> for attn_core::screen::CalibrationModel {
    fn from(m: CalibrationModelArg) -> Self {
        match m {
            CalibrationModelArg::Affine => attn_core::screen::CalibrationModel::Affine,
            CalibrationModelArg::Quadratic => attn_core::screen::CalibrationModel::Quadratic,
        }
    }
}

/// `WxH` in whole pixels.
pub fn parse_size_px(text: &str) -> std::result::Result<(u32, u32), String> {
    let bad = || format!("`{text}`: expected WIDTHxHEIGHT in pixels, such as 1920x1080");
    let (w, h) = text.split_once(['x', 'X', '×']).ok_or_else(bad)?;
    match (w.trim().parse::<u32>(), h.trim().parse::<u32>()) {
        (Ok(w), Ok(h)) if w > 0 && h > 0 => Ok((w, h)),
        _ => Err(bad()),
    }
}

/// `WxH` in millimetres.
pub fn parse_size_mm(text: &str) -> std::result::Result<(f64, f64), String> {
    let bad = || format!("`{text}`: expected WIDTHxHEIGHT in millimetres, such as 531x299");
    let (w, h) = text.split_once(['x', 'X', '×']).ok_or_else(bad)?;
    match (w.trim().parse::<f64>(), h.trim().parse::<f64>()) {
        (Ok(w), Ok(h)) if w.is_finite() && h.is_finite() && w > 0.0 && h > 0.0 => Ok((w, h)),
        _ => Err(bad()),
    }
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum MeetingMethodArg {
    Model,
    Gmm,
    Cone,
}

impl From<MeetingMethodArg> for attn_core::meeting::MeetingMethod {
    fn from(m: MeetingMethodArg) -> Self {
        match m {
            MeetingMethodArg::Model => attn_core::meeting::MeetingMethod::Model,
            MeetingMethodArg::Gmm => attn_core::meeting::MeetingMethod::Gmm,
            MeetingMethodArg::Cone => attn_core::meeting::MeetingMethod::Cone,
        }
    }
}

/// `NAME=VALUE`.
fn parse_named(text: &str) -> std::result::Result<(String, String), String> {
    match text.split_once('=') {
        Some((name, value)) if !name.is_empty() && !value.is_empty() => Ok((name.to_owned(), value.to_owned())),
        _ => Err(format!("`{text}`: expected NAME=TOPIC (or NAME=PERSON), such as ana=/ana/head_pose or ana=face_0")),
    }
}

/// A finite number ≥ 0.
fn non_negative(text: &str) -> std::result::Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("`{text}`: expected a number of 0 or more")),
    }
}

/// A finite number > 0.
fn positive(text: &str) -> std::result::Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("`{text}`: expected a number greater than 0")),
    }
}

#[derive(Debug, clap::Args)]
pub struct DemoArgs {
    /// Where to write the inputs and outputs.
    #[arg(long, default_value = "attn-demo", value_name = "DIR")]
    pub out: PathBuf,
    /// Seed of the simulated session.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Length of the session, minutes (at most a day).
    #[arg(long, default_value_t = 4.0, value_parser = crate::options::number_in(0.05..=1440.0, "minutes between 0.05 and 1440 (a day)"))]
    pub minutes: f64,
}

#[derive(Debug, clap::Args)]
pub struct RunArgs {
    #[command(flatten)]
    pub poses: PoseArgs,
    /// The scene: .ply, .pcd, .xyz, an .mcap with a PointCloud2 / foxglove.PointCloud, or a mesh
    /// (.obj, .gltf, .glb, a PLY with faces), sampled by area at --points-per-m2.
    #[arg(long, value_name = "FILE")]
    pub scene: PathBuf,
    /// A mesh scene is sampled uniformly by area at this density (reproducibly; 2,500 is about
    /// 2 cm between points).
    #[arg(long, value_name = "N", default_value_t = attn_io::cloud::mesh::DEFAULT_POINTS_PER_M2)]
    pub points_per_m2: f64,
    /// Named targets (JSON): name the GMM's components and enable per-target bookkeeping.
    #[arg(long, value_name = "FILE")]
    pub targets: Option<PathBuf>,
    /// Start from this model instead of fitting one on the training window.
    #[arg(long, value_name = "FILE", conflicts_with = "train_seconds")]
    pub model: Option<PathBuf>,
    /// Track the --targets directly, without a GMM.
    #[arg(long, requires = "targets", conflicts_with = "model")]
    pub no_gmm: bool,
    /// Use the configuration of Veronese et al.: eq. 15 with raw evidence, τ = 8 (unless --tau), no filter, fit once, K in 2–8, no eye lead; the tracker options (--eye-lead among them) and the refit options are then ignored.
    #[arg(long)]
    pub paper: bool,
    /// Where to write the outputs.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Format of the per-frame track.
    #[arg(long, value_enum, default_value_t = TrackFormat::Csv)]
    pub format: TrackFormat,
    /// Do not write viz.mcap.
    #[arg(long)]
    pub no_viz: bool,
    /// Do not draw the pictures (map_top.png, map_view.png, timeline.png, dwell.png; `attn
    /// render` draws them later from the folder).
    #[arg(long)]
    pub no_pictures: bool,
    #[command(flatten)]
    pub fov: FovArgs,
    #[command(flatten)]
    pub gmm: GmmArgs,
    #[command(flatten)]
    pub track: TrackArgs,
    #[command(flatten)]
    pub protocol: ProtocolArgs,
}

#[derive(Debug, clap::Args)]
pub struct BatchArgs {
    /// The manifest (CSV or JSON lines): id,poses,scene[,targets][,labels][,options].
    #[arg(value_name = "MANIFEST")]
    pub manifest: PathBuf,
    /// The batch's folder: OUT/<id>/ per session and OUT/sessions.csv.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Threads for the batch, shared by the sessions running side by side [default: one per core].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub jobs: Option<u16>,
    /// With labels, leave out this many seconds at the start [default: the training window
    /// (--train-seconds) when a mixture is fitted, else 0].
    #[arg(long, value_name = "SECONDS", value_parser = crate::options::number_in(0.0..=f64::MAX, "a time in seconds, ≥ 0"))]
    pub skip_seconds: Option<f64>,
    /// Run every session again, even those whose outputs are complete.
    #[arg(long)]
    pub force: bool,
    /// `attn run` options for every session (after `--`; see `attn run --help`).
    #[arg(last = true, value_name = "RUN_OPTIONS", allow_hyphen_values = true)]
    pub run_options: Vec<String>,
}

#[derive(Debug, clap::Args)]
pub struct MapCmdArgs {
    #[command(flatten)]
    pub poses: PoseArgs,
    /// The scene (a point cloud, or a mesh sampled at --points-per-m2).
    #[arg(long, value_name = "FILE")]
    pub scene: PathBuf,
    /// A mesh scene is sampled uniformly by area at this density.
    #[arg(long, value_name = "N", default_value_t = attn_io::cloud::mesh::DEFAULT_POINTS_PER_M2)]
    pub points_per_m2: f64,
    /// The map to write (PLY with `attention`).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Only the frames up to this many seconds from the start.
    #[arg(long, value_name = "SECONDS", value_parser = crate::options::number_in(0.0..=f64::MAX, "a time in seconds, ≥ 0"))]
    pub until: Option<f64>,
    #[command(flatten)]
    pub fov: FovArgs,
    #[command(flatten)]
    pub map: MapArgs,
}

#[derive(Debug, clap::Args)]
pub struct FitArgs {
    /// The attention map: a PLY with an `attention` property (from `attn map`).
    #[arg(long, value_name = "FILE")]
    pub map: PathBuf,
    /// Named targets to name the components after.
    #[arg(long, value_name = "FILE")]
    pub targets: Option<PathBuf>,
    /// The model to write.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    #[command(flatten)]
    pub gmm: GmmArgs,
}

#[derive(Debug, clap::Args)]
pub struct TrackCmdArgs {
    #[command(flatten)]
    pub poses: PoseArgs,
    /// The scene (a point cloud, or a mesh sampled at --points-per-m2).
    #[arg(long, value_name = "FILE")]
    pub scene: PathBuf,
    /// A mesh scene is sampled uniformly by area at this density.
    #[arg(long, value_name = "N", default_value_t = attn_io::cloud::mesh::DEFAULT_POINTS_PER_M2)]
    pub points_per_m2: f64,
    /// The model (from `attn fit` or `attn run`); without it, --targets are tracked directly.
    #[arg(long, value_name = "FILE", required_unless_present = "targets")]
    pub model: Option<PathBuf>,
    /// Named targets: bookkeeping per target, or the targets to track without a model.
    #[arg(long, value_name = "FILE")]
    pub targets: Option<PathBuf>,
    /// Where to write track.csv and summary.json.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Format of the per-frame track.
    #[arg(long, value_enum, default_value_t = TrackFormat::Csv)]
    pub format: TrackFormat,
    #[command(flatten)]
    pub fov: FovArgs,
    #[command(flatten)]
    pub track: TrackArgs,
}

#[derive(Debug, clap::Args)]
pub struct LiveArgs {
    /// The poses: `-` (standard input) or a file: a pose table as CSV (header first) or JSON
    /// lines, or OpenFace FeatureExtraction's CSV; with --replay, any pose log.
    #[arg(long, value_name = "SOURCE")]
    pub poses: PathBuf,
    /// Keep reading the file as it grows, as `tail -f` does (a partly written last line waits
    /// for its end); stop with Ctrl-C or --idle-exit.
    #[arg(long)]
    pub follow: bool,
    /// With --follow: stop after SECONDS with nothing new [default: never].
    #[arg(long, value_name = "SECONDS", requires = "follow",
          value_parser = crate::options::number_in(1e-3..=1e9, "seconds, > 0"))]
    pub idle_exit: Option<f64>,
    /// Replay a recorded log (any pose file attn reads: MCAP, a rosbag2 bag, OpenFace, a pose
    /// table) at its recorded rate, for demos and tests.
    #[arg(long, conflicts_with = "follow")]
    pub replay: bool,
    /// With --replay: this many times the recorded rate (0: as fast as attn goes).
    #[arg(long, default_value_t = 1.0, value_name = "FACTOR", requires = "replay",
          value_parser = crate::options::number_in(0.0..=1e6, "a rate factor ≥ 0"))]
    pub speed: f64,
    /// With --replay, MCAP: the topic with the poses (default: the one pose-like topic).
    #[arg(long, value_name = "TOPIC", requires = "replay")]
    pub topic: Option<String>,
    /// The axes of the poses' head frame [default: the source's own: optical for pose tables,
    /// openface for OpenFace, rep103 for MCAP].
    #[arg(long, value_enum)]
    pub head_axes: Option<crate::options::AxesArg>,
    /// OpenFace: the camera's pose in the world, `x,y,z,qx,qy,qz,qw` (metres; camera in optical
    /// axes), or a JSON file.
    #[arg(long, value_name = "POSE")]
    pub camera_pose: Option<String>,
    /// OpenFace: frames with a lower confidence are "no pose".
    #[arg(long, default_value_t = 0.5, value_name = "C")]
    pub min_confidence: f64,
    /// OpenFace with several faces: the face to follow (default: the first seen).
    #[arg(long, value_name = "ID")]
    pub face_id: Option<u32>,
    /// The scene (a point cloud, or a mesh sampled at --points-per-m2).
    #[arg(long, value_name = "FILE")]
    pub scene: PathBuf,
    /// A mesh scene is sampled uniformly by area at this density.
    #[arg(long, value_name = "N", default_value_t = attn_io::cloud::mesh::DEFAULT_POINTS_PER_M2)]
    pub points_per_m2: f64,
    /// The named targets to track; with --model or --learn, the targets the components are
    /// named after (for the sight evidence's outlines and the head–eye calibration, as `attn
    /// run --targets`). Without --targets or --model, the model is learned (--learn).
    #[arg(long, value_name = "FILE")]
    pub targets: Option<PathBuf>,
    /// Track the components of this model (model.json from `attn run` or `attn fit`), with
    /// the answers of `attn track --model FILE` (`attn run --model FILE --refit-every 0`).
    #[arg(long, value_name = "FILE", conflicts_with = "learn")]
    pub model: Option<PathBuf>,
    /// Learn the model from the stream, as `attn run` does: the GMM fitted to the training
    /// window's map when the window closes (its frames are answered then), then refitted every
    /// --refit-every seconds on a thread of its own, the new model taken between two frames
    /// (the default without --model and --targets).
    #[arg(long)]
    pub learn: bool,
    /// With --learn: refit every SECONDS of the stream after the training window, when the map
    /// has changed since the last fit (0: fit once, the answers of `attn run --refit-every 0`;
    /// otherwise at least 1 s).
    #[arg(long, default_value_t = attn_core::pipeline::defaults::REFIT_EVERY, value_name = "SECONDS",
          value_parser = crate::options::refit_period)]
    pub refit_every: f64,
    /// Also write the files of `attn run` here: track.csv, visits.csv, summary.json,
    /// attention_map.ply, viz.mcap (the map at 1, 2, 4, 8 … s and at the end), model.json
    /// with --model or --learn, the pictures, and manifest.json. track.csv and viz.mcap are written as the
    /// frames come (as .partial files); at the end of the stream, or on Ctrl-C, the set is
    /// made whole and renamed into place.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// With --out: do not write viz.mcap.
    #[arg(long, requires = "out")]
    pub no_viz: bool,
    /// With --out: do not draw the pictures (`attn render DIR` draws them later).
    #[arg(long, requires = "out")]
    pub no_pictures: bool,
    /// Serve the run to Foxglove at ADDR (`host:port`; port 0 picks a free one): the channels
    /// of viz.mcap (the map as it grows, the targets, the head, its field of view, the
    /// posterior) as the frames are answered. In Foxglove: Open connection → Foxglove
    /// WebSocket → ws://ADDR.
    #[arg(long, value_name = "ADDR")]
    pub serve: Option<String>,
    /// With --serve: send the attention map every SECONDS (wall-clock; it is the largest
    /// message, 20 bytes a scene point, and the one that costs the frames time on a busy
    /// machine).
    #[arg(long, value_name = "SECONDS", default_value_t = 1.0, requires = "serve",
          value_parser = crate::options::number_in(0.05..=3600.0, "seconds, 0.05 to 3600"))]
    pub serve_map_every: f64,
    /// The training window of the head–eye calibration and of --learn: its frames are
    /// answered when it closes.
    #[arg(long, default_value_t = attn_core::pipeline::defaults::TRAIN_SECONDS, value_name = "SECONDS",
          value_parser = crate::options::number_in(1e-3..=1e9, "a training window in seconds, > 0"))]
    pub train_seconds: f64,
    #[command(flatten)]
    pub fov: FovArgs,
    #[command(flatten)]
    pub gmm: crate::options::GmmArgs,
    #[command(flatten)]
    pub track: TrackArgs,
}

#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    /// The folder `attn run` wrote.
    pub run: PathBuf,
    /// Ground truth (`timestamp_ns,target,pose_valid`) to show on the timeline.
    #[arg(long, value_name = "FILE")]
    pub labels: Option<PathBuf>,
    /// Where to write the pictures [default: the run's folder].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

#[derive(Debug, clap::Args)]
pub struct InspectArgs {
    /// The file: .mcap, .csv, .jsonl, .ply, .pcd, .xyz or a targets .json.
    pub file: PathBuf,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// The scenario: office (seated at a desk), search (walking a room with bottles), family
    /// (each seed draws its scene and person from ranges; conditions.json records the draw),
    /// meeting (2–6 people round a table, for `attn meeting`) or screen (a person at a screen,
    /// for `attn screen`).
    #[arg(long, value_enum, default_value_t = PresetArg::Office)]
    pub preset: PresetArg,
    /// The seed: varies the layout, the visit order and the durations.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Session length, minutes (at most a day).
    #[arg(long, default_value_t = 6.0, value_parser = crate::options::number_in(0.05..=1440.0, "minutes between 0.05 and 1440 (a day)"))]
    pub minutes: f64,
    /// Frame rate, Hz.
    #[arg(long, default_value_t = 30.0)]
    pub hz: f64,
    /// Write the head as a TF chain (world → base → head on /tf, /tf_static) instead of PoseStamped.
    #[arg(long)]
    pub tf: bool,
    /// Pose file format: mcap (ROS 2), openface (CSV as OpenFace writes it, plus camera.json) or csv (a pose table).
    #[arg(long, value_enum, default_value_t = PoseFormat::Mcap)]
    pub format: PoseFormat,
    /// A perfect head tracker: no noise, dropouts, glitches or head–eye decoupling (screen:
    /// no gaze bias, noise or drift).
    #[arg(long)]
    pub ideal: bool,
    /// Screen preset: the gaze noise's scale (1 is the documented default).
    #[arg(long, value_name = "SCALE", default_value_t = 1.0, value_parser = non_negative)]
    pub noise: f64,
    /// Where to write.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum PresetArg {
    Office,
    Search,
    Family,
    /// Several people round a table (meeting mode): poses.csv with a `person` column, poses.mcap
    /// with a topic per person, targets.json of the static target, labels.csv with `person`.
    Meeting,
    /// A person at a screen seen by a webcam (screen mode): openface.csv with gaze, calib.csv,
    /// screen_labels.csv (a moving object per clip), frames/ (the clips' pictures).
    Screen,
}

impl PresetArg {
    /// The single-person scenario preset; `None` for a meeting (simulated by
    /// `attn_sim::meeting`) and a screen (`attn_sim::screen`).
    pub fn scene_preset(self) -> Option<attn_sim::Preset> {
        match self {
            PresetArg::Office => Some(attn_sim::Preset::Office),
            PresetArg::Search => Some(attn_sim::Preset::Search),
            PresetArg::Family => Some(attn_sim::Preset::Family),
            PresetArg::Meeting | PresetArg::Screen => None,
        }
    }
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum PoseFormat {
    Mcap,
    Openface,
    /// A pose table, poses.csv (`timestamp_ns,x,y,z,qx,qy,qz,qw`, optical head axes), as
    /// `attn live` reads it line by line.
    Csv,
}

#[derive(Debug, clap::Args)]
pub struct EvalArgs {
    /// The track (track.csv or track.jsonl from `attn run` / `attn track` / `attn meeting`).
    #[arg(long, value_name = "FILE", required_unless_present = "gaze", conflicts_with = "gaze")]
    pub track: Option<PathBuf>,
    /// Screen mode: the pixel track (gaze.csv from `attn screen`), scored against --labels
    /// `timestamp_ns,x_px,y_px[,section]` (RMSE, frame ratio and success rate at 60…1000 px
    /// per section).
    #[arg(long, value_name = "FILE")]
    pub gaze: Option<PathBuf>,
    /// Ground truth: `timestamp_ns,target,pose_valid` (from `attn simulate` or your
    /// annotation; with a `person` column for a meeting); with --gaze `timestamp_ns,x_px,y_px[,section]`.
    #[arg(long, value_name = "FILE")]
    pub labels: PathBuf,
    /// With --gaze: the screen's size in pixels, WxH (for the RMSE in % of the diagonal).
    #[arg(long, value_name = "WxH", value_parser = parse_size_px, requires = "gaze")]
    pub screen: Option<(u32, u32)>,
    /// With --gaze: the screen's size in millimetres, WxH (RMSE in mm).
    #[arg(long, value_name = "WxH", value_parser = parse_size_mm, requires = "screen")]
    pub screen_mm: Option<(f64, f64)>,
    /// With --gaze and --screen-mm: the eyes' distance from the screen, mm (RMSE in degrees).
    #[arg(long, value_name = "MM", value_parser = positive, requires = "screen_mm")]
    pub distance_mm: Option<f64>,
    /// With --gaze: a folder of ground-truth fixation maps, PNGs named by the time of their
    /// window's end in seconds from the first gaze frame (as attn screen names its heat maps);
    /// each is scored against the heat map of the same window (KLD, CC, NSS, SIM, AUC-Judd). A
    /// map's grey level is the fixation density; its fixated cells (for NSS and AUC-Judd) are
    /// those at half its peak or more, every lit cell of a binary map.
    #[arg(long, value_name = "DIR", requires = "screen")]
    pub fixation_maps: Option<PathBuf>,
    /// With --fixation-maps: the heat maps' window, seconds.
    #[arg(long, value_name = "SECONDS", default_value_t = 1.0, value_parser = positive)]
    pub window: f64,
    /// Leave out the first SECONDS (the training window, as the paper does).
    #[arg(long, default_value_t = 0.0, value_name = "SECONDS")]
    pub skip_seconds: f64,
    /// With the scene and the model: the distance of each target's GMM mean (its components' means averaged by weight) from its centroid.
    #[arg(long, value_name = "FILE", requires_all = ["model", "scene"])]
    pub targets: Option<PathBuf>,
    /// The model (model.json) for --targets.
    #[arg(long, value_name = "FILE")]
    pub model: Option<PathBuf>,
    /// The scene for --targets.
    #[arg(long, value_name = "FILE")]
    pub scene: Option<PathBuf>,
    /// Print JSON: frames, matched, accuracy, kappa, accuracy_valid, kappa_valid,
    /// head_tracker_failure_pct, tracker_failure_pct, framework_failure_pct, targets (per target:
    /// name, support, kappa, kappa_valid, precision, recall), confusion and confusion_valid; with
    /// --targets also gmm_mean_displacement (per target: name, components, nearest_m,
    /// combined_m — the weighted mean of its components).
    #[arg(long)]
    pub json: bool,
}
