//! Option groups shared by the commands, and their conversion to the core's parameters.
//!
//! Each group sets its part of the library's [`RunOptions`], whose defaults (chosen by
//! evaluation, docs/evaluation.md) are the flags' defaults; `--paper` is
//! [`RunOptions::paper`]. Values out of range are usage errors (exit 2) with clap's message.

use std::path::PathBuf;

use anyhow::{Context, Result};
use attn_core::gmm::WeightModel;
use attn_core::pipeline::{EnvelopeShape, KernelShape, RunOptions, defaults};
use attn_core::{Accumulation, Evidence, FovParams, GmmParams, HeadAxes, MapSight, OcclusionParams};
use attn_io::poses::{PoseOptions, TimeSource};
use clap::{Args, ValueEnum};

/// Where the head poses come from.
#[derive(Debug, Clone, Args)]
pub struct PoseArgs {
    /// The head-pose log: .mcap (ROS 2 or Foxglove), a rosbag2 bag (folder or .db3), OpenFace
    /// .csv, or a pose table .csv/.jsonl; `-` reads it from standard input (by its content).
    #[arg(long, value_name = "FILE")]
    pub poses: PathBuf,
    /// MCAP: the topic with the poses (default: the one pose-like topic in the file).
    #[arg(long, value_name = "TOPIC")]
    pub topic: Option<String>,
    /// MCAP: read a TF tree and use this frame as the head (for example `head` or `base_link`).
    #[arg(long, value_name = "FRAME")]
    pub frame: Option<String>,
    /// MCAP with --frame: the world frame (default: the root of the head frame's tree).
    #[arg(long, value_name = "FRAME", requires = "frame")]
    pub world_frame: Option<String>,
    /// MCAP: stamp frames with the message header (the measurement) or the log time.
    #[arg(long, value_enum, default_value_t = TimeArg::Header)]
    pub time: TimeArg,
    /// The axes of the source's head frame [default: rep103 for MCAP, openface for OpenFace, optical for pose tables].
    #[arg(long, value_enum)]
    pub head_axes: Option<AxesArg>,
    /// OpenFace: the camera's pose in the world, `x,y,z,qx,qy,qz,qw` (metres; camera in optical axes), or a JSON file.
    #[arg(long, value_name = "POSE")]
    pub camera_pose: Option<String>,
    /// OpenFace: frames with a lower confidence are "no pose".
    #[arg(long, default_value_t = 0.5, value_name = "C")]
    pub min_confidence: f64,
    /// OpenFace with several faces: the face to track (default: every face, each in its own folder).
    #[arg(long, value_name = "ID")]
    pub face_id: Option<u32>,
    /// Add this many seconds (may be negative) to every frame's time, to align the log with
    /// another clock: an OpenFace CSV's clock starts at 0, so `--time-offset 1700000000.5` puts
    /// it on labels or logs stamped since the epoch. The outputs carry the shifted times.
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true, value_parser = parse_offset)]
    pub time_offset: Option<i64>,
    /// The line of sight: the head's forward axis, or the eyes' gaze from the head's position
    /// (OpenFace: the mean of `gaze_0_*` and `gaze_1_*`). With the gaze, the head–eye model
    /// has nothing to correct: consider `--calibrate-head-eye false`.
    #[arg(long, value_enum, default_value_t = AxisArg::Head)]
    pub axis: AxisArg,
    /// A Pupil Labs gaze export (gaze_positions.csv) whose gaze, in the head-worn scene
    /// camera's frame, is each frame's line of sight from the head poses' position (on the
    /// poses' clock, after --time-offset; frames without a sample within 50 ms have no pose).
    #[arg(long, value_name = "FILE")]
    pub gaze: Option<PathBuf>,
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum AxisArg {
    /// The head's forward axis (every source).
    Head,
    /// The eyes' gaze (OpenFace CSV with gaze columns).
    Gaze,
}

/// `--time-offset`: decimal seconds, read exactly to the nanosecond (`-12.5`, `1700000000.033333333`).
pub(crate) fn parse_offset(text: &str) -> std::result::Result<i64, String> {
    let bad = || format!("`{text}`: expected decimal seconds, such as 1700000000.5 or -2.25, at most 9 decimals");
    let (negative, digits) = match text.strip_prefix('-') {
        Some(rest) => (true, rest),
        None => (false, text.strip_prefix('+').unwrap_or(text)),
    };
    let (whole, fraction) = digits.split_once('.').unwrap_or((digits, ""));
    let all_digits = |s: &str| s.bytes().all(|b| b.is_ascii_digit());
    if (whole.is_empty() && fraction.is_empty()) || !all_digits(whole) || !all_digits(fraction) || fraction.len() > 9 {
        return Err(bad());
    }
    let whole: i64 = if whole.is_empty() { 0 } else { whole.parse().map_err(|_| bad())? };
    let fraction: i64 = format!("{fraction:0<9}").parse().map_err(|_| bad())?;
    let ns = whole
        .checked_mul(1_000_000_000)
        .and_then(|w| w.checked_add(fraction))
        .ok_or_else(|| format!("`{text}`: the offset must lie within ±9.2e9 s"))?;
    Ok(if negative { -ns } else { ns })
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum TimeArg {
    Header,
    Log,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum AxesArg {
    /// ROS REP 103 / Foxglove: x forward, y left, z up.
    Rep103,
    /// Camera-style: z forward, x right, y down.
    Optical,
    /// OpenFace: the pose's −z is the line of sight, y down.
    Openface,
}

impl From<AxesArg> for HeadAxes {
    fn from(a: AxesArg) -> Self {
        match a {
            AxesArg::Rep103 => HeadAxes::Rep103,
            AxesArg::Optical => HeadAxes::Optical,
            AxesArg::Openface => HeadAxes::OpenFace,
        }
    }
}

impl PoseArgs {
    pub fn options(&self) -> Result<PoseOptions> {
        let camera_pose = match &self.camera_pose {
            Some(text) => Some(attn_io::targets::parse_camera_pose(text).context("reading --camera-pose")?),
            None => None,
        };
        Ok(PoseOptions {
            topic: self.topic.clone(),
            frame: self.frame.clone(),
            world_frame: self.world_frame.clone(),
            time: match self.time {
                TimeArg::Header => TimeSource::Header,
                TimeArg::Log => TimeSource::Log,
            },
            head_axes: self.head_axes.map(HeadAxes::from),
            camera_pose,
            min_confidence: self.min_confidence,
            time_offset_ns: self.time_offset.unwrap_or(0),
            face_id: self.face_id,
            axis: match self.axis {
                AxisArg::Head => attn_io::poses::SightAxis::Head,
                AxisArg::Gaze => attn_io::poses::SightAxis::Gaze,
            },
            gaze_file: self.gaze.clone(),
            ..PoseOptions::default()
        })
    }
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum EnvelopeArg {
    Pyramid,
    Cone,
    Cylinder,
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum KernelArg {
    Gaussian,
    Uniform,
    Taper,
}

/// A value parser: a finite number in `range`, else clap's usage error (exit 2) with `what`.
pub fn number_in(
    range: std::ops::RangeInclusive<f64>,
    what: &'static str,
) -> impl Fn(&str) -> Result<f64, String> + Clone {
    move |text| match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && range.contains(&v) => Ok(v),
        _ => Err(format!("`{text}`: expected {what}")),
    }
}

/// The shortest refit period: a refit is an EM over the map, not a per-frame step.
pub const MIN_REFIT_SECONDS: f64 = 1.0;

/// `--refit-every`: 0 (fit once), or a finite period of at least [`MIN_REFIT_SECONDS`].
pub(crate) fn refit_period(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && (v == 0.0 || v >= MIN_REFIT_SECONDS) => Ok(v),
        _ => Err(format!("`{text}`: expected 0 (fit once) or a period of at least {MIN_REFIT_SECONDS} s")),
    }
}

/// `--k-range MIN-MAX`: two component counts, MIN ≤ MAX.
fn parse_k_range(text: &str) -> Result<(usize, usize), String> {
    let bad = || format!("`{text}`: expected MIN-MAX with 1 ≤ MIN ≤ MAX ≤ 32, for example 2-8");
    let (a, b) = text.split_once(['-', ':']).ok_or_else(bad)?;
    let (min, max) = (a.trim().parse::<usize>().map_err(|_| bad())?, b.trim().parse::<usize>().map_err(|_| bad())?);
    if min == 0 || min > max || max > 32 {
        return Err(bad());
    }
    Ok((min, max))
}

/// The field of view.
#[derive(Debug, Clone, Args)]
pub struct FovArgs {
    /// The envelope: a pyramid (α_h × α_v), a cone (α) or a cylinder (radius).
    #[arg(long, value_enum, default_value_t = EnvelopeArg::Pyramid)]
    pub envelope: EnvelopeArg,
    /// Full aperture in degrees (horizontal for the pyramid).
    #[arg(long, default_value_t = defaults::APERTURE_DEG, value_name = "DEG",
          value_parser = number_in(0.1..=179.0, "an aperture in degrees between 0.1 and 179"))]
    pub aperture_deg: f64,
    /// Pyramid: vertical aperture in degrees [default: --aperture-deg].
    #[arg(long, value_name = "DEG",
          value_parser = number_in(0.1..=179.0, "an aperture in degrees between 0.1 and 179"))]
    pub aperture_v_deg: Option<f64>,
    /// Cylinder radius, metres.
    #[arg(long, default_value_t = defaults::RADIUS, value_name = "M",
          value_parser = number_in(1e-4..=1e3, "a radius in metres between 0.0001 and 1000"))]
    pub radius: f64,
    /// How attention spreads over the envelope.
    #[arg(long, value_enum, default_value_t = KernelArg::Gaussian)]
    pub kernel: KernelArg,
    /// Gaussian kernel: τ, the envelope's aperture over the Gaussian's (Veronese's τ) [default: 3; 8 with --paper].
    #[arg(long, value_parser = number_in(0.1..=100.0, "a τ between 0.1 and 100"))]
    pub tau: Option<f64>,
    /// Near plane, metres.
    #[arg(long, default_value_t = FovParams::DEFAULT_NEAR, value_name = "M",
          value_parser = number_in(0.0..=1e4, "a distance in metres between 0 and 10 km"))]
    pub near: f64,
    /// Far plane, metres.
    #[arg(long, default_value_t = FovParams::DEFAULT_FAR, value_name = "M",
          value_parser = number_in(1e-3..=1e7, "a distance in metres between 1 mm and 10,000 km"))]
    pub far: f64,
    /// Points hidden behind a nearer surface get no attention (a depth buffer; about twice the cost).
    #[arg(long)]
    pub occlusion: bool,
    /// Occlusion: depth-buffer cells per side.
    #[arg(long, default_value_t = defaults::OCCLUSION_RESOLUTION, value_name = "N", requires = "occlusion")]
    pub occlusion_resolution: u32,
}

impl FovArgs {
    /// Sets the field-of-view options.
    pub fn apply(&self, o: &mut RunOptions) {
        o.envelope = match self.envelope {
            EnvelopeArg::Pyramid => EnvelopeShape::Pyramid,
            EnvelopeArg::Cone => EnvelopeShape::Cone,
            EnvelopeArg::Cylinder => EnvelopeShape::Cylinder,
        };
        o.aperture_deg = self.aperture_deg;
        o.aperture_v_deg = self.aperture_v_deg;
        o.radius = self.radius;
        o.kernel = match self.kernel {
            KernelArg::Gaussian => KernelShape::Gaussian,
            KernelArg::Uniform => KernelShape::Uniform,
            KernelArg::Taper => KernelShape::Taper,
        };
        o.tau = self.tau;
        o.near = self.near;
        o.far = self.far;
        o.occlusion = self.occlusion;
        o.occlusion_resolution = self.occlusion_resolution;
    }

    /// The field of view with attn's defaults for what is not given.
    pub fn params(&self) -> Result<FovParams> {
        let mut o = RunOptions::default();
        self.apply(&mut o);
        o.fov().context("checking the field of view")
    }

    pub fn occlusion(&self) -> Option<OcclusionParams> {
        self.occlusion.then(|| OcclusionParams { resolution: self.occlusion_resolution, ..OcclusionParams::default() })
    }
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum ModeArg {
    Cumulative,
    Immediate,
    Decay,
    Window,
}

/// The longest half-life or window (10⁷ s, four months): beyond it a map is cumulative.
const MAX_MAP_SECONDS: f64 = 1e7;

/// How the attention map accumulates.
#[derive(Debug, Clone, Args)]
pub struct MapArgs {
    /// Temporal accumulation of the map.
    #[arg(long, value_enum, default_value_t = ModeArg::Cumulative)]
    pub mode: ModeArg,
    /// Decay mode: half-life, seconds.
    #[arg(long, default_value_t = 2.0, value_name = "S",
          value_parser = number_in(1e-3..=MAX_MAP_SECONDS, "a half-life in seconds between 0.001 and 10⁷"))]
    pub half_life: f64,
    /// Window mode: width, seconds.
    #[arg(long, default_value_t = 1.0, value_name = "S",
          value_parser = number_in(1e-3..=MAX_MAP_SECONDS, "a window in seconds between 0.001 and 10⁷"))]
    pub window: f64,
}

impl MapArgs {
    pub fn accumulation(&self) -> Accumulation {
        match self.mode {
            ModeArg::Cumulative => Accumulation::Cumulative,
            ModeArg::Immediate => Accumulation::Immediate,
            ModeArg::Decay => Accumulation::Decay { half_life: self.half_life },
            ModeArg::Window => Accumulation::Window { width: self.window },
        }
    }
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum WeightModelArg {
    /// A point of weight w counts as w points (a proper EM).
    Repeated,
    /// Veronese eq. 10 literally.
    Grouped,
}

/// The weighted GMM.
#[derive(Debug, Clone, Args)]
pub struct GmmArgs {
    /// Exactly K components (default: choose K by BIC over --k-range).
    #[arg(long, value_name = "K", conflicts_with = "k_range", value_parser = clap::value_parser!(u32).range(1..=32))]
    pub k: Option<u32>,
    /// The range of K tried by BIC, `MIN-MAX` [default: 2-12; 2-8 with --paper].
    #[arg(long, value_name = "MIN-MAX", value_parser = parse_k_range)]
    pub k_range: Option<(usize, usize)>,
    /// How attention weights enter the mixture.
    #[arg(long, value_enum, default_value_t = WeightModelArg::Repeated)]
    pub weight_model: WeightModelArg,
    /// Seed of the k-means++ initialisation.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Initialisations per K; the best fit is kept.
    #[arg(long, default_value_t = 1, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub n_init: u32,
    /// Add a uniform background component over the scene's bounding box.
    #[arg(long)]
    pub background: bool,
    /// Fit the mixture on a weighted subsample of at most N attended points (systematic
    /// resampling by attention; 0: every point). Fits and refits then cost the same on any
    /// cloud; the components move by millimetres (docs/performance.md).
    #[arg(long, value_name = "N", default_value_t = attn_core::GmmParams::DEFAULT_MAX_POINTS)]
    pub fit_points: usize,
    /// Start the GMM with a component on every named target that the map has attended (1 % of
    /// its attention, or a mean per point 5 times the map's mean per attended point), shaped like
    /// the target's volume, and try K by BIC from their count up (the other components start
    /// by k-means++). A refit adds the targets attended since without a component. false:
    /// k-means++ alone, as the paper. Ignored without targets and with --paper.
    #[arg(long, default_value_t = defaults::SEED_AT_TARGETS,
          action = clap::ArgAction::Set, value_name = "BOOL")]
    pub seed_at_targets: bool,
}

impl GmmArgs {
    /// Sets the mixture's options.
    pub fn apply(&self, o: &mut RunOptions) {
        o.k = self.k.map(|k| k as usize);
        if let Some(range) = self.k_range {
            o.k_range = range;
        }
        o.weight_model = match self.weight_model {
            WeightModelArg::Repeated => WeightModel::Repeated,
            WeightModelArg::Grouped => WeightModel::Grouped,
        };
        o.seed = self.seed;
        o.n_init = self.n_init as usize;
        o.background = self.background;
        o.fit_points = self.fit_points;
        o.seed_at_targets = self.seed_at_targets;
    }

    /// The mixture's parameters over a scene with these bounds.
    pub fn params(&self, bounds: ([f32; 3], [f32; 3])) -> Result<GmmParams> {
        let mut o = RunOptions::default();
        self.apply(&mut o);
        o.gmm(bounds).context("checking the GMM options")
    }
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum EvidenceArg {
    /// Veronese eq. 15: Σ v log N.
    Raw,
    /// Eq. 15 with the frame's attention normalised to sum 1.
    Normalized,
    /// Each attended point votes for its most probable component.
    Vote,
    /// Where the line of sight passes each region, in angle, with the spread of the eyes about
    /// the head (--gaze-sd-deg): whatever the regions' sizes, distances and point densities.
    Sight,
}

impl From<Evidence> for EvidenceArg {
    fn from(e: Evidence) -> Self {
        match e {
            Evidence::Raw => EvidenceArg::Raw,
            Evidence::Normalized => EvidenceArg::Normalized,
            Evidence::Vote => EvidenceArg::Vote,
            Evidence::Sight => EvidenceArg::Sight,
        }
    }
}

/// `--map-sight`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MapSightArg {
    /// The eyes' line of sight from the head–eye calibration.
    Eyes,
    /// The head's axis.
    Head,
}

impl From<MapSight> for MapSightArg {
    fn from(m: MapSight) -> Self {
        match m {
            MapSight::Eyes => MapSightArg::Eyes,
            MapSight::Head => MapSightArg::Head,
        }
    }
}

/// The per-frame tracker and the protocol.
#[derive(Debug, Clone, Args)]
pub struct TrackArgs {
    /// How a frame's attention becomes evidence for each target.
    #[arg(long, value_enum, default_value_t = EvidenceArg::from(defaults::EVIDENCE))]
    pub evidence: EvidenceArg,
    /// Smooth the target over time with a sticky HMM (suppresses brief glances).
    #[arg(long, default_value_t = defaults::HMM, action = clap::ArgAction::Set, value_name = "BOOL")]
    pub hmm: bool,
    /// HMM: dwell time constant, seconds.
    #[arg(long, default_value_t = defaults::DWELL, value_name = "S",
          value_parser = number_in(1e-6..=1e6, "a dwell time constant in seconds, > 0"))]
    pub dwell: f64,
    /// HMM: the largest log-likelihood ratio one frame may contribute, nats.
    #[arg(long, default_value_t = defaults::MAX_EVIDENCE, value_name = "NATS",
          value_parser = number_in(1e-9..=1e9, "a positive number of nats"))]
    pub max_evidence: f64,
    /// Sight evidence: the standard deviation of the eyes about the head's line of sight, degrees;
    /// with the head–eye calibration, 2 σ_h / gain on each axis instead (σ_h the head's fitted
    /// scatter, summary.json: head_eye.head_sd_deg), between 3° and twice DEG.
    #[arg(long, default_value_t = defaults::GAZE_SD_DEG, value_name = "DEG",
          value_parser = number_in(0.01..=59.99, "degrees between 0 and 60"))]
    pub gaze_sd_deg: f64,
    /// Sight evidence: a target is tracked when the line of sight passes within about SD
    /// standard deviations of it (otherwise `none`).
    #[arg(long, default_value_t = defaults::NONE_SD, value_name = "SD",
          value_parser = number_in(1e-6..=1e6, "a positive number of standard deviations"))]
    pub none_sd: f64,
    /// Sight evidence: fit the head's share of gaze shifts and the eyes' offsets from the head's
    /// axis to the training window (again whenever the frames so far span twice as long; with
    /// --refit-every 0 only once), from where the named targets are, without labels; false:
    /// the eyes look where the head points. The fit is in summary.json (`head_eye`).
    #[arg(long, default_value_t = defaults::CALIBRATE_HEAD_EYE, action = clap::ArgAction::Set, value_name = "BOOL")]
    pub calibrate_head_eye: bool,
    /// The line of sight the attention map, and the GMM fitted to it, follow: `eyes`, the eyes'
    /// line from the head–eye calibration (where the eyes went: a head that turns only part of
    /// the way puts its attention beside the objects), or `head`, the head's axis (the paper's
    /// field of view). Without a calibration the map follows the head either way; summary.json
    /// says which it followed (`map_sight`).
    #[arg(long, value_enum, default_value_t = MapSightArg::from(defaults::MAP_SIGHT))]
    pub map_sight: MapSightArg,
    /// Use the GMM's background component as a "none" state (needs --background).
    #[arg(long)]
    pub background_state: bool,
    /// How far the eyes lead the head: each frame is tracked from the head pose SECONDS later
    /// (interpolated), because the eyes reach a new target while the head is still turning
    /// (0: the frame's own pose, as the paper). Needs the poses that far ahead, so a live
    /// tracker using it reports each frame SECONDS late.
    #[arg(long, default_value_t = defaults::EYE_LEAD, value_name = "SECONDS",
          value_parser = number_in(0.0..=defaults::MAX_EYE_LEAD, "seconds between 0 and 10"))]
    pub eye_lead: f64,
    /// The eyes arrive at the end of a head turn: frames taken while the head turns faster than
    /// DEG degrees per second are tracked from the pose where the turn ends (within 0.6 s;
    /// 0: off). Needs the poses up to 0.7 s ahead, so `attn live` answers each frame that late.
    #[arg(long, default_value_t = defaults::SETTLE_SPEED, value_name = "DEG",
          value_parser = number_in(0.0..=f64::MAX, "0 (off) or a speed in degrees per second"))]
    pub settle_speed_deg_s: f64,
}

impl TrackArgs {
    /// Sets the tracker's options.
    pub fn apply(&self, o: &mut RunOptions) {
        o.evidence = match self.evidence {
            EvidenceArg::Raw => Evidence::Raw,
            EvidenceArg::Normalized => Evidence::Normalized,
            EvidenceArg::Vote => Evidence::Vote,
            EvidenceArg::Sight => Evidence::Sight,
        };
        o.hmm = self.hmm;
        o.dwell = self.dwell;
        o.max_evidence = self.max_evidence;
        o.gaze_sd_deg = self.gaze_sd_deg;
        o.none_sd = self.none_sd;
        o.calibrate_head_eye = self.calibrate_head_eye;
        o.map_sight = match self.map_sight {
            MapSightArg::Eyes => MapSight::Eyes,
            MapSightArg::Head => MapSight::Head,
        };
        o.background_state = self.background_state;
        o.eye_lead = self.eye_lead;
        o.settle_speed_deg_s = self.settle_speed_deg_s;
    }
}

/// The protocol: training window and refits.
#[derive(Debug, Clone, Args)]
pub struct ProtocolArgs {
    /// Length of the training window: the GMM is fitted on the first SECONDS of the log.
    #[arg(long, default_value_t = defaults::TRAIN_SECONDS, value_name = "SECONDS",
          value_parser = number_in(0.0..=f64::MAX, "a training window in seconds, ≥ 0"))]
    pub train_seconds: f64,
    /// Every SECONDS after the training window, refit the GMM, warm-started, if the normalised
    /// map has moved by 5 % since the last fit or 5 % more of the new attention lies outside
    /// every component (0: fit once, as the paper; otherwise at least 1 s).
    #[arg(long, default_value_t = defaults::REFIT_EVERY, value_name = "SECONDS", value_parser = refit_period)]
    pub refit_every: f64,
}

impl ProtocolArgs {
    /// Sets the protocol's options.
    pub fn apply(&self, o: &mut RunOptions) {
        o.train_seconds = self.train_seconds;
        o.refit_every = self.refit_every;
    }
}

/// The options of `attn run` as the library's [`RunOptions`].
pub fn run_options(
    fov: &FovArgs,
    gmm: &GmmArgs,
    track: &TrackArgs,
    protocol: &ProtocolArgs,
    paper: bool,
) -> RunOptions {
    let mut o = RunOptions { paper, ..RunOptions::default() };
    fov.apply(&mut o);
    gmm.apply(&mut o);
    track.apply(&mut o);
    protocol.apply(&mut o);
    o
}

/// The options `attn run` takes from these flags (any of `attn run --help`'s field-of-view,
/// mixture, tracker and protocol options, for example `["--tau", "6"]`), with or without
/// `--paper`; for the evaluation bench, which names configurations by their flags.
pub fn run_options_from_args(args: &[&str], paper: bool) -> Result<RunOptions> {
    use clap::Parser;
    #[derive(Parser)]
    struct Options {
        #[command(flatten)]
        fov: FovArgs,
        #[command(flatten)]
        gmm: GmmArgs,
        #[command(flatten)]
        track: TrackArgs,
        #[command(flatten)]
        protocol: ProtocolArgs,
    }
    let d = Options::try_parse_from(std::iter::once("attn").chain(args.iter().copied()))
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok(run_options(&d.fov, &d.gmm, &d.track, &d.protocol, paper))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_offsets_are_read_exactly_to_the_nanosecond() {
        assert_eq!(parse_offset("1700000000.033333333"), Ok(1_700_000_000_033_333_333));
        assert_eq!(parse_offset("-2.25"), Ok(-2_250_000_000));
        assert_eq!(parse_offset("+3"), Ok(3_000_000_000));
        assert_eq!(parse_offset(".5"), Ok(500_000_000));
        for bad in ["", "-", ".", "1e9", "1.0000000001", "nan", "1,5", "99999999999999999999"] {
            assert!(parse_offset(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn no_flags_are_the_library_defaults_and_paper_is_its_paper() {
        assert_eq!(run_options_from_args(&[], false).unwrap(), RunOptions::default());
        assert_eq!(run_options_from_args(&[], true).unwrap(), RunOptions::paper());
        let o = run_options_from_args(&["--eye-lead", "0.25", "--k-range", "3-5"], false).unwrap();
        assert_eq!((o.eye_lead, o.k_range), (0.25, (3, 5)));
    }

    #[test]
    fn values_out_of_range_are_usage_errors() {
        for bad in [
            "--eye-lead=-0.1",
            "--eye-lead=NaN",
            "--eye-lead=11",
            "--k-range=8-2",
            "--k-range=0-3",
            "--k=0",
            "--gaze-sd-deg=0",
            "--settle-speed-deg-s=-1",
            "--refit-every=inf",
            "--refit-every=0.001",
            "--refit-every=-5",
            "--tau=1e308",
            "--aperture-deg=1e-6",
            "--far=-1",
        ] {
            let e = run_options_from_args(&[bad], false).unwrap_err().to_string();
            assert!(e.contains("invalid value"), "{bad}: {e}");
        }
    }
}
