//! Option groups shared by the commands, and their conversion to the core's parameters.
//!
//! The defaults here are attn's defaults (chosen by evaluation, docs/evaluation.md); `--paper`
//! switches to Veronese et al.'s configuration.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use attn_core::gmm::WeightModel;
use attn_core::{
    Accumulation, Components, Envelope, Evidence, FovParams, GmmParams, HeadAxes, HmmParams, Kernel, MapParams,
    OcclusionParams, ProtocolParams, Refit, TrackerParams,
};
use attn_io::poses::{PoseOptions, TimeSource};
use clap::{Args, ValueEnum};

/// Where the head poses come from.
#[derive(Debug, Clone, Args)]
pub struct PoseArgs {
    /// The head-pose log: .mcap (ROS 2 or Foxglove), OpenFace .csv, or a pose table .csv/.jsonl.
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
}

/// `--time-offset`: decimal seconds, read exactly to the nanosecond (`-12.5`, `1700000000.033333333`).
fn parse_offset(text: &str) -> std::result::Result<i64, String> {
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

/// The field of view.
#[derive(Debug, Clone, Args)]
pub struct FovArgs {
    /// The envelope: a pyramid (α_h × α_v), a cone (α) or a cylinder (radius).
    #[arg(long, value_enum, default_value_t = EnvelopeArg::Pyramid)]
    pub envelope: EnvelopeArg,
    /// Full aperture in degrees (horizontal for the pyramid).
    #[arg(long, default_value_t = 60.0, value_name = "DEG")]
    pub aperture_deg: f64,
    /// Pyramid: vertical aperture in degrees [default: --aperture-deg].
    #[arg(long, value_name = "DEG")]
    pub aperture_v_deg: Option<f64>,
    /// Cylinder radius, metres.
    #[arg(long, default_value_t = 0.15, value_name = "M")]
    pub radius: f64,
    /// How attention spreads over the envelope.
    #[arg(long, value_enum, default_value_t = KernelArg::Gaussian)]
    pub kernel: KernelArg,
    /// Gaussian kernel: τ, the envelope's aperture over the Gaussian's (Veronese's τ) [default: 3; 8 with --paper].
    #[arg(long)]
    pub tau: Option<f64>,
    /// Near plane, metres.
    #[arg(long, default_value_t = 0.05, value_name = "M")]
    pub near: f64,
    /// Far plane, metres.
    #[arg(long, default_value_t = 5.0, value_name = "M")]
    pub far: f64,
    /// Points hidden behind a nearer surface get no attention (a depth buffer; about twice the cost).
    #[arg(long)]
    pub occlusion: bool,
    /// Occlusion: depth-buffer cells per side.
    #[arg(long, default_value_t = 128, value_name = "N", requires = "occlusion")]
    pub occlusion_resolution: u32,
}

impl FovArgs {
    /// The field of view with attn's defaults.
    pub fn params(&self) -> Result<FovParams> {
        self.params_for(false)
    }

    /// The field of view; `paper` makes the paper's τ the default.
    pub fn params_for(&self, paper: bool) -> Result<FovParams> {
        let tau = self.tau.unwrap_or(if paper { Kernel::DEFAULT_TAU } else { defaults::TAU });
        let envelope = match self.envelope {
            EnvelopeArg::Pyramid => {
                Envelope::pyramid_deg(self.aperture_deg, self.aperture_v_deg.unwrap_or(self.aperture_deg))
            }
            EnvelopeArg::Cone => Envelope::cone_deg(self.aperture_deg),
            EnvelopeArg::Cylinder => Envelope::cylinder(self.radius),
        };
        let kernel = match self.kernel {
            KernelArg::Gaussian => Kernel::Gaussian { tau },
            KernelArg::Uniform => Kernel::Uniform,
            KernelArg::Taper => Kernel::Taper,
        };
        let p = FovParams::new(envelope).kernel(kernel).near(self.near).far(self.far);
        p.check().context("checking the field of view")?;
        Ok(p)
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

/// How the attention map accumulates.
#[derive(Debug, Clone, Args)]
pub struct MapArgs {
    /// Temporal accumulation of the map.
    #[arg(long, value_enum, default_value_t = ModeArg::Cumulative)]
    pub mode: ModeArg,
    /// Decay mode: half-life, seconds.
    #[arg(long, default_value_t = 2.0, value_name = "S")]
    pub half_life: f64,
    /// Window mode: width, seconds.
    #[arg(long, default_value_t = 1.0, value_name = "S")]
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
    #[arg(long, value_name = "K", conflicts_with = "k_range")]
    pub k: Option<usize>,
    /// The range of K tried by BIC, `MIN-MAX`.
    #[arg(long, value_name = "MIN-MAX", default_value = defaults::K_RANGE)]
    pub k_range: String,
    /// How attention weights enter the mixture.
    #[arg(long, value_enum, default_value_t = WeightModelArg::Repeated)]
    pub weight_model: WeightModelArg,
    /// Seed of the k-means++ initialisation.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Initialisations per K; the best fit is kept.
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub n_init: usize,
    /// Add a uniform background component over the scene's bounding box.
    #[arg(long)]
    pub background: bool,
}

impl GmmArgs {
    pub fn params(&self, bounds: ([f32; 3], [f32; 3])) -> Result<GmmParams> {
        let components = match self.k {
            Some(k) => Components::Fixed(k),
            None => {
                let (a, b) = self
                    .k_range
                    .split_once(['-', ':'])
                    .with_context(|| format!("--k-range `{}`: expected MIN-MAX, for example 2-8", self.k_range))?;
                let (min, max) = (a.trim().parse::<usize>(), b.trim().parse::<usize>());
                let (Ok(min), Ok(max)) = (min, max) else {
                    bail!("--k-range `{}`: expected MIN-MAX, for example 2-8", self.k_range)
                };
                Components::Bic { min, max }
            }
        };
        let mut p = GmmParams::new(components)
            .weight_model(match self.weight_model {
                WeightModelArg::Repeated => WeightModel::Repeated,
                WeightModelArg::Grouped => WeightModel::Grouped,
            })
            .seed(self.seed)
            .n_init(self.n_init);
        if self.background {
            let pad = 0.01;
            let (lo, hi) = bounds;
            p = p.background(lo.map(|v| f64::from(v) - pad), hi.map(|v| f64::from(v) + pad));
        }
        p.check().context("checking the GMM options")?;
        Ok(p)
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

/// The per-frame tracker and the protocol.
#[derive(Debug, Clone, Args)]
pub struct TrackArgs {
    /// How a frame's attention becomes evidence for each target.
    #[arg(long, value_enum, default_value_t = defaults::EVIDENCE)]
    pub evidence: EvidenceArg,
    /// Smooth the target over time with a sticky HMM (suppresses brief glances).
    #[arg(long, default_value_t = defaults::HMM, action = clap::ArgAction::Set, value_name = "BOOL")]
    pub hmm: bool,
    /// HMM: dwell time constant, seconds.
    #[arg(long, default_value_t = defaults::DWELL, value_name = "S")]
    pub dwell: f64,
    /// HMM: the largest log-likelihood ratio one frame may contribute, nats.
    #[arg(long, default_value_t = 1.0, value_name = "NATS")]
    pub max_evidence: f64,
    /// Sight evidence: the standard deviation of the eyes about the head's line of sight, degrees.
    #[arg(long, default_value_t = defaults::GAZE_SD_DEG, value_name = "DEG")]
    pub gaze_sd_deg: f64,
    /// Sight evidence: a target is tracked when the line of sight passes within about SD
    /// standard deviations of it (otherwise `none`).
    #[arg(long, default_value_t = defaults::NONE_SD, value_name = "SD")]
    pub none_sd: f64,
    /// Sight evidence: fit the head's share of gaze shifts and the eyes' offsets from the head's
    /// axis to the training window (again whenever the frames so far span twice as long; with
    /// --refit-every 0 only once), from where the named targets are, without labels; false:
    /// the eyes look where the head points. The fit is in summary.json (`head_eye`).
    #[arg(long, default_value_t = defaults::CALIBRATE_HEAD_EYE, action = clap::ArgAction::Set, value_name = "BOOL")]
    pub calibrate_head_eye: bool,
    /// Use the GMM's background component as a "none" state (needs --background).
    #[arg(long)]
    pub background_state: bool,
    /// How far the eyes lead the head: each frame is tracked from the head pose SECONDS later
    /// (interpolated), because the eyes reach a new target while the head is still turning
    /// (0: the frame's own pose, as the paper). Needs the poses that far ahead, so a live
    /// tracker using it reports each frame SECONDS late.
    #[arg(long, default_value_t = defaults::EYE_LEAD, value_name = "SECONDS")]
    pub eye_lead: f64,
    /// The eyes arrive at the end of a head turn: frames taken while the head turns faster than
    /// DEG degrees per second are tracked from the pose where the turn ends (within 0.6 s;
    /// 0: off). Batch only, like --eye-lead.
    #[arg(long, default_value_t = defaults::SETTLE_SPEED, value_name = "DEG")]
    pub settle_speed_deg_s: f64,
}

impl TrackArgs {
    pub fn params(&self) -> TrackerParams {
        TrackerParams::paper()
            .evidence(match self.evidence {
                EvidenceArg::Raw => Evidence::Raw,
                EvidenceArg::Normalized => Evidence::Normalized,
                EvidenceArg::Vote => Evidence::Vote,
                EvidenceArg::Sight => Evidence::Sight,
            })
            .gaze_sd_deg(self.gaze_sd_deg)
            .none_sd(self.none_sd)
            .calibrate_head_eye(self.calibrate_head_eye)
            .background(self.background_state)
            .hmm(self.hmm.then_some(HmmParams { dwell: self.dwell, max_evidence: self.max_evidence }))
    }

    /// `--eye-lead`, checked.
    pub fn eye_lead(&self) -> Result<f64> {
        if !(self.eye_lead.is_finite() && (0.0..=10.0).contains(&self.eye_lead)) {
            bail!("--eye-lead must be between 0 and 10 seconds, got {}", self.eye_lead);
        }
        Ok(self.eye_lead)
    }
}

/// The protocol: training window and refits.
#[derive(Debug, Clone, Args)]
pub struct ProtocolArgs {
    /// Length of the training window: the GMM is fitted on the first SECONDS of the log.
    #[arg(long, default_value_t = 60.0, value_name = "SECONDS")]
    pub train_seconds: f64,
    /// Refit every SECONDS after the training window, warm-started (0: fit once, as the paper).
    #[arg(long, default_value_t = defaults::REFIT_EVERY, value_name = "SECONDS")]
    pub refit_every: f64,
}

impl ProtocolArgs {
    pub fn refit(&self) -> Refit {
        if self.refit_every > 0.0 { Refit::Every { seconds: self.refit_every } } else { Refit::Once }
    }
}

/// The defaults that evaluation chose (docs/evaluation.md).
pub mod defaults {
    use super::EvidenceArg;
    /// The K range tried by BIC.
    pub const K_RANGE: &str = "2-12";
    /// The evidence.
    pub const EVIDENCE: EvidenceArg = EvidenceArg::Sight;
    /// The HMM filter.
    pub const HMM: bool = true;
    /// The HMM's dwell time constant, seconds.
    pub const DWELL: f64 = 0.25;
    /// The Gaussian kernel's τ (the paper's is 8).
    pub const TAU: f64 = 3.0;
    /// Refit period, seconds (0 = fit once).
    pub const REFIT_EVERY: f64 = 30.0;
    /// How far the eyes lead the head, seconds (the paper: 0).
    pub const EYE_LEAD: f64 = 0.1;
    /// Head turns faster than this (degrees per second) are tracked from where they end (0: off).
    pub const SETTLE_SPEED: f64 = 60.0;
    /// Sight evidence: the spread of the eyes about the head, degrees.
    pub const GAZE_SD_DEG: f64 = attn_core::TrackerParams::DEFAULT_GAZE_SD_DEG;
    /// Sight evidence: the distance, in standard deviations, beyond which a frame is `none`.
    pub const NONE_SD: f64 = attn_core::TrackerParams::DEFAULT_NONE_SD;
    /// Sight evidence: calibrate the head–eye model.
    pub const CALIBRATE_HEAD_EYE: bool = true;
}

/// Everything `run` needs, as core parameters.
#[derive(Debug)]
pub struct Pipeline {
    pub fov: FovParams,
    pub protocol: ProtocolParams,
}

/// Builds the pipeline's parameters; `--paper` overrides the tracker and protocol choices with
/// the paper's: eq. 15 with raw evidence, no HMM, fit once, K by BIC over 2–8, no eye lead.
pub fn pipeline(
    fov: &FovArgs,
    gmm: &GmmArgs,
    track: &TrackArgs,
    protocol: &ProtocolArgs,
    paper: bool,
    bounds: ([f32; 3], [f32; 3]),
) -> Result<Pipeline> {
    let fov_params = fov.params_for(paper)?;
    let mut map = MapParams::new(Accumulation::Cumulative);
    map.occlusion = fov.occlusion();
    let mut p = ProtocolParams::paper();
    p.train_seconds = protocol.train_seconds;
    p.map = map;
    if paper {
        p.gmm = GmmParams { components: Components::Bic { min: 2, max: 8 }, ..gmm.params(bounds)? };
    } else {
        p.gmm = gmm.params(bounds)?;
        p.tracker = track.params();
        p.refit = protocol.refit();
        p.eye_lead_s = track.eye_lead()?;
        if !(track.settle_speed_deg_s.is_finite() && track.settle_speed_deg_s >= 0.0) {
            bail!(
                "--settle-speed-deg-s must be 0 (off) or a speed in degrees per second, got {}",
                track.settle_speed_deg_s
            );
        }
        p.settle_speed_deg_s = track.settle_speed_deg_s;
    }
    Ok(Pipeline { fov: fov_params, protocol: p })
}

/// The pipeline with every default (what `attn run` does without options).
pub fn default_pipeline(bounds: ([f32; 3], [f32; 3])) -> Result<Pipeline> {
    pipeline_from_args(&[], false, bounds)
}

/// The pipeline `attn run` builds from these options (any of `attn run --help`'s field-of-view,
/// mixture, tracker and protocol options, for example `["--tau", "6"]`), with or without `--paper`.
pub fn pipeline_from_args(args: &[&str], paper: bool, bounds: ([f32; 3], [f32; 3])) -> Result<Pipeline> {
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
    pipeline(&d.fov, &d.gmm, &d.track, &d.protocol, paper, bounds)
}

#[cfg(test)]
mod tests {
    use super::*;

    const BOUNDS: ([f32; 3], [f32; 3]) = ([0.0; 3], [1.0; 3]);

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
    fn the_eye_lead_defaults_to_the_evaluated_value_and_the_paper_has_none() {
        assert_eq!(default_pipeline(BOUNDS).unwrap().protocol.eye_lead_s, defaults::EYE_LEAD);
        assert_eq!(pipeline_from_args(&[], true, BOUNDS).unwrap().protocol.eye_lead_s, 0.0);
        let p = pipeline_from_args(&["--eye-lead", "0.25"], false, BOUNDS).unwrap();
        assert_eq!(p.protocol.eye_lead_s, 0.25);
        for bad in ["--eye-lead=-0.1", "--eye-lead=NaN", "--eye-lead=11"] {
            let e = pipeline_from_args(&[bad], false, BOUNDS).unwrap_err().to_string();
            assert!(e.contains("--eye-lead must be between 0 and 10 seconds"), "{bad}: {e}");
        }
    }
}
