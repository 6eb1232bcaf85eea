//! attn's pipeline as one set of options.
//!
//! [`RunOptions`] holds every choice `attn run` makes: the field of view, the mixture, the
//! tracker and the protocol. Its [`Default`] is attn's recommended configuration, chosen by
//! evaluation on held-out scenario draws (docs/evaluation.md); [`RunOptions::paper`] is
//! Veronese et al.'s. The command line, the Rust API and Python's `attn.run` all build their
//! parameters here, so the three give the same answer for the same inputs.
//!
//! ```
//! use attn_core::pipeline::RunOptions;
//! let bounds = ([0.0f32; 3], [4.0f32; 3]); // the scene's bounding box
//! let ours = RunOptions::default().build(bounds)?;
//! let paper = RunOptions::paper().build(bounds)?;
//! assert!(ours.protocol.tracker.hmm.is_some() && paper.protocol.tracker.hmm.is_none());
//! # Ok::<(), attn_core::Error>(())
//! ```

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::gmm::WeightModel;
use crate::{
    Accumulation, Components, Envelope, Evidence, FovParams, GmmParams, HmmParams, Kernel, MapParams, OcclusionParams,
    ProtocolParams, Refit, TrackerParams,
};

/// The defaults that evaluation chose (docs/evaluation.md), one place for every front end.
pub mod defaults {
    use crate::Evidence;
    /// The K range tried by BIC, `(min, max)`.
    pub const K_RANGE: (usize, usize) = (2, 12);
    /// The evidence.
    pub const EVIDENCE: Evidence = Evidence::Sight;
    /// The HMM filter.
    pub const HMM: bool = true;
    /// The HMM's dwell time constant, seconds.
    pub const DWELL: f64 = 0.25;
    /// The largest log-likelihood ratio one frame may give the HMM, nats.
    pub const MAX_EVIDENCE: f64 = 1.0;
    /// The Gaussian kernel's τ (the paper's is 8).
    pub const TAU: f64 = 3.0;
    /// The training window, seconds.
    pub const TRAIN_SECONDS: f64 = 60.0;
    /// Refit period, seconds (0 = fit once).
    pub const REFIT_EVERY: f64 = 30.0;
    /// How far the eyes lead the head, seconds (the paper: 0).
    pub const EYE_LEAD: f64 = 0.1;
    /// The largest eye lead accepted, seconds.
    pub const MAX_EYE_LEAD: f64 = 10.0;
    /// Head turns faster than this (degrees per second) are tracked from where they end (0: off).
    pub const SETTLE_SPEED: f64 = 60.0;
    /// Sight evidence: the spread of the eyes about the head, degrees.
    pub const GAZE_SD_DEG: f64 = crate::TrackerParams::DEFAULT_GAZE_SD_DEG;
    /// Sight evidence: the distance, in standard deviations, beyond which a frame is `none`.
    pub const NONE_SD: f64 = crate::TrackerParams::DEFAULT_NONE_SD;
    /// Sight evidence: calibrate the head–eye model.
    pub const CALIBRATE_HEAD_EYE: bool = true;
    /// The map grows along the eyes' line of sight once the head–eye model is calibrated.
    pub const MAP_SIGHT: crate::MapSight = crate::MapSight::Eyes;
    /// The mixture starts at the named targets that hold attention.
    pub const SEED_AT_TARGETS: bool = true;
    /// The field of view's full aperture, degrees.
    pub const APERTURE_DEG: f64 = 60.0;
    /// The cylinder envelope's radius, metres.
    pub const RADIUS: f64 = 0.15;
    /// Occlusion: depth-buffer cells per side.
    pub const OCCLUSION_RESOLUTION: u32 = 128;
    /// The mixture's background component is padded this far beyond the scene's box, metres.
    pub const BACKGROUND_PAD: f64 = 0.01;
}

/// The envelope of the field of view.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EnvelopeShape {
    /// A pyramid, `aperture_deg` × `aperture_v_deg`.
    #[default]
    Pyramid,
    /// A cone of full aperture `aperture_deg`.
    Cone,
    /// A cylinder of `radius`.
    Cylinder,
}

/// How attention spreads over the envelope.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum KernelShape {
    /// Gaussian of aperture / τ (Veronese eq. 1).
    #[default]
    Gaussian,
    /// 1 everywhere inside.
    Uniform,
    /// Falls to 0 at the envelope's edge.
    Taper,
}

/// Every option of a run, named as `attn run`'s flags (`eye_lead` is `--eye-lead`).
///
/// With `paper = true` the tracker options (evidence, HMM, sight, eye lead, settling) and the
/// refit period are ignored and the paper's are used: eq. 15 with raw evidence, no filter, fit
/// once, K by BIC over 2–8 unless `k` is set, τ = 8 unless `tau` is set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RunOptions {
    /// The envelope.
    pub envelope: EnvelopeShape,
    /// Full aperture, degrees (horizontal for the pyramid).
    pub aperture_deg: f64,
    /// Pyramid: vertical aperture, degrees (`None`: `aperture_deg`).
    pub aperture_v_deg: Option<f64>,
    /// Cylinder radius, metres.
    pub radius: f64,
    /// The kernel.
    pub kernel: KernelShape,
    /// Gaussian kernel's τ (`None`: 3, or 8 with `paper`).
    pub tau: Option<f64>,
    /// Near plane, metres.
    pub near: f64,
    /// Far plane, metres.
    pub far: f64,
    /// Points hidden behind a nearer surface get no attention.
    pub occlusion: bool,
    /// Occlusion: depth-buffer cells per side.
    pub occlusion_resolution: u32,
    /// Exactly K components (`None`: K by BIC over `k_range`).
    pub k: Option<usize>,
    /// The K range tried by BIC, `(min, max)`.
    pub k_range: (usize, usize),
    /// How attention weights enter the mixture.
    pub weight_model: WeightModel,
    /// Seed of the k-means++ initialisation.
    pub seed: u64,
    /// Initialisations per K.
    pub n_init: usize,
    /// A uniform background component over the scene's bounding box.
    pub background: bool,
    /// Fit the mixture on a weighted subsample of at most this many attended points (0: all
    /// of them); see [`GmmParams::max_points`].
    pub fit_points: usize,
    /// Start the mixture at the named targets that hold attention
    /// ([`ProtocolParams::seed_at_targets`](crate::ProtocolParams::seed_at_targets)).
    pub seed_at_targets: bool,
    /// How a frame's attention becomes evidence.
    pub evidence: Evidence,
    /// The sticky HMM filter.
    pub hmm: bool,
    /// HMM: dwell time constant, seconds.
    pub dwell: f64,
    /// HMM: the largest log-likelihood ratio one frame may contribute, nats.
    pub max_evidence: f64,
    /// Sight evidence: the spread of the eyes about the head's line of sight, degrees.
    pub gaze_sd_deg: f64,
    /// Sight evidence: `none` beyond this many standard deviations.
    pub none_sd: f64,
    /// Sight evidence: fit the head–eye model on the training window.
    pub calibrate_head_eye: bool,
    /// The line of sight the map and the mixture follow (the eyes' needs the head–eye model).
    pub map_sight: crate::MapSight,
    /// The GMM's background component as a `none` state.
    pub background_state: bool,
    /// How far the eyes lead the head, seconds.
    pub eye_lead: f64,
    /// Frames in head turns faster than this (°/s) are tracked from where the turn ends (0: off).
    pub settle_speed_deg_s: f64,
    /// The training window, seconds.
    pub train_seconds: f64,
    /// Every this many seconds after the training window, refit when the map has changed
    /// ([`crate::gmm::MapChange`]; 0: fit once).
    pub refit_every: f64,
    /// Veronese et al.'s configuration.
    pub paper: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        use defaults as d;
        RunOptions {
            envelope: EnvelopeShape::Pyramid,
            aperture_deg: d::APERTURE_DEG,
            aperture_v_deg: None,
            radius: d::RADIUS,
            kernel: KernelShape::Gaussian,
            tau: None,
            near: FovParams::DEFAULT_NEAR,
            far: FovParams::DEFAULT_FAR,
            occlusion: false,
            occlusion_resolution: d::OCCLUSION_RESOLUTION,
            k: None,
            k_range: d::K_RANGE,
            weight_model: WeightModel::Repeated,
            seed: 0,
            n_init: 1,
            background: false,
            fit_points: GmmParams::DEFAULT_MAX_POINTS,
            seed_at_targets: d::SEED_AT_TARGETS,
            evidence: d::EVIDENCE,
            hmm: d::HMM,
            dwell: d::DWELL,
            max_evidence: d::MAX_EVIDENCE,
            gaze_sd_deg: d::GAZE_SD_DEG,
            none_sd: d::NONE_SD,
            calibrate_head_eye: d::CALIBRATE_HEAD_EYE,
            map_sight: d::MAP_SIGHT,
            background_state: false,
            eye_lead: d::EYE_LEAD,
            settle_speed_deg_s: d::SETTLE_SPEED,
            train_seconds: d::TRAIN_SECONDS,
            refit_every: d::REFIT_EVERY,
            paper: false,
        }
    }
}

/// The parameters a run needs: the field of view and the protocol.
#[derive(Debug, Clone, PartialEq)]
pub struct Pipeline {
    /// The field of view.
    pub fov: FovParams,
    /// The protocol (its `start` is [`Start::Train`](crate::Start::Train); set it to start
    /// from a model or from the named targets).
    pub protocol: ProtocolParams,
}

impl RunOptions {
    /// Veronese et al.'s configuration (the other options at attn's defaults).
    pub fn paper() -> Self {
        RunOptions { paper: true, ..RunOptions::default() }
    }

    /// The Gaussian kernel's τ in effect.
    pub fn tau(&self) -> f64 {
        self.tau.unwrap_or(if self.paper { Kernel::DEFAULT_TAU } else { defaults::TAU })
    }

    /// The field of view, checked.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for an aperture, τ, near or far plane out of range.
    pub fn fov(&self) -> Result<FovParams> {
        let envelope = match self.envelope {
            EnvelopeShape::Pyramid => {
                Envelope::pyramid_deg(self.aperture_deg, self.aperture_v_deg.unwrap_or(self.aperture_deg))
            }
            EnvelopeShape::Cone => Envelope::cone_deg(self.aperture_deg),
            EnvelopeShape::Cylinder => Envelope::cylinder(self.radius),
        };
        let kernel = match self.kernel {
            KernelShape::Gaussian => Kernel::Gaussian { tau: self.tau() },
            KernelShape::Uniform => Kernel::Uniform,
            KernelShape::Taper => Kernel::Taper,
        };
        let p = FovParams::new(envelope).kernel(kernel).near(self.near).far(self.far);
        p.check()?;
        Ok(p)
    }

    /// The mixture's parameters over a scene with these bounds (for the background component).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for K, the K range or `n_init` out of range.
    pub fn gmm(&self, bounds: ([f32; 3], [f32; 3])) -> Result<GmmParams> {
        let components = match (self.k, self.paper) {
            (Some(k), _) => Components::Fixed(k),
            (None, true) => Components::Bic { min: 2, max: 8 },
            (None, false) => Components::Bic { min: self.k_range.0, max: self.k_range.1 },
        };
        let mut p = GmmParams::new(components).weight_model(self.weight_model).seed(self.seed).n_init(self.n_init);
        p.max_points = (self.fit_points > 0).then_some(self.fit_points);
        if self.background {
            let (lo, hi) = bounds;
            let pad = defaults::BACKGROUND_PAD;
            p = p.background(lo.map(|v| f64::from(v) - pad), hi.map(|v| f64::from(v) + pad));
        }
        p.check()?;
        Ok(p)
    }

    /// The tracker's parameters (the paper's with `paper`).
    pub fn tracker(&self) -> TrackerParams {
        if self.paper {
            return TrackerParams::paper();
        }
        TrackerParams::paper()
            .evidence(self.evidence)
            .gaze_sd_deg(self.gaze_sd_deg)
            .none_sd(self.none_sd)
            .calibrate_head_eye(self.calibrate_head_eye)
            .background(self.background_state)
            .hmm(self.hmm.then_some(HmmParams { dwell: self.dwell, max_evidence: self.max_evidence }))
    }

    /// Everything a run needs, checked, over a scene with these bounds.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the option out of range.
    pub fn build(&self, bounds: ([f32; 3], [f32; 3])) -> Result<Pipeline> {
        let bad = |name, value, expected| Err(Error::InvalidParameter { name, value, expected });
        let fov = self.fov()?;
        if !(self.train_seconds.is_finite() && self.train_seconds >= 0.0) {
            return bad("train_seconds", self.train_seconds, "finite and ≥ 0 seconds");
        }
        let mut map = MapParams::new(Accumulation::Cumulative);
        map.occlusion = self
            .occlusion
            .then(|| OcclusionParams { resolution: self.occlusion_resolution, ..OcclusionParams::default() });
        let mut protocol = ProtocolParams::paper();
        protocol.train_seconds = self.train_seconds;
        protocol.map = map;
        protocol.gmm = self.gmm(bounds)?;
        if !self.paper {
            if !(self.eye_lead.is_finite() && (0.0..=defaults::MAX_EYE_LEAD).contains(&self.eye_lead)) {
                return bad("eye_lead", self.eye_lead, "between 0 and 10 seconds");
            }
            if !(self.settle_speed_deg_s.is_finite() && self.settle_speed_deg_s >= 0.0) {
                return bad("settle_speed_deg_s", self.settle_speed_deg_s, "0 (off) or a speed in degrees per second");
            }
            if !(self.refit_every.is_finite() && self.refit_every >= 0.0) {
                return bad("refit_every", self.refit_every, "0 (fit once) or a period in seconds");
            }
            protocol.tracker = self.tracker();
            protocol.tracker.validate()?;
            protocol.refit =
                if self.refit_every > 0.0 { Refit::Every { seconds: self.refit_every } } else { Refit::Once };
            protocol.eye_lead_s = self.eye_lead;
            protocol.settle_speed_deg_s = self.settle_speed_deg_s;
            protocol.map_sight = self.map_sight;
            protocol.seed_at_targets = self.seed_at_targets;
        }
        Ok(Pipeline { fov, protocol })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BOUNDS: ([f32; 3], [f32; 3]) = ([0.0; 3], [1.0; 3]);

    #[test]
    fn the_paper_is_eq_15_with_raw_evidence_fit_once_over_k_2_to_8_without_lead() {
        let p = RunOptions::paper().build(BOUNDS).unwrap();
        assert_eq!(p.protocol.tracker, TrackerParams::paper());
        assert_eq!(p.protocol.tracker.evidence, Evidence::Raw);
        assert_eq!(p.protocol.refit, Refit::Once);
        assert_eq!(p.protocol.gmm.components, Components::Bic { min: 2, max: 8 });
        assert_eq!((p.protocol.eye_lead_s, p.protocol.settle_speed_deg_s), (0.0, 0.0));
        assert_eq!(p.fov.kernel, Kernel::Gaussian { tau: 8.0 });
        // an explicit τ is kept under the paper
        let p = RunOptions { tau: Some(5.0), ..RunOptions::paper() }.build(BOUNDS).unwrap();
        assert_eq!(p.fov.kernel, Kernel::Gaussian { tau: 5.0 });
    }

    #[test]
    fn the_defaults_are_the_evaluated_ones() {
        let p = RunOptions::default().build(BOUNDS).unwrap();
        assert_eq!(p.protocol.tracker.evidence, Evidence::Sight);
        assert_eq!(p.protocol.tracker.hmm, Some(HmmParams { dwell: 0.25, max_evidence: 1.0 }));
        assert_eq!(p.protocol.refit, Refit::Every { seconds: 30.0 });
        assert_eq!(p.protocol.gmm.components, Components::Bic { min: 2, max: 12 });
        assert_eq!((p.protocol.eye_lead_s, p.protocol.settle_speed_deg_s), (0.1, 60.0));
        assert_eq!(p.fov.kernel, Kernel::Gaussian { tau: 3.0 });
        // the building block's default is the same tracker
        assert_eq!(TrackerParams::default(), p.protocol.tracker);
    }

    #[test]
    fn options_out_of_range_are_errors_that_name_them() {
        let cases = [
            (RunOptions { eye_lead: 11.0, ..RunOptions::default() }, "eye_lead"),
            (RunOptions { eye_lead: f64::NAN, ..RunOptions::default() }, "eye_lead"),
            (RunOptions { settle_speed_deg_s: -1.0, ..RunOptions::default() }, "settle_speed_deg_s"),
            (RunOptions { refit_every: -5.0, ..RunOptions::default() }, "refit_every"),
            (RunOptions { train_seconds: f64::INFINITY, ..RunOptions::default() }, "train_seconds"),
            (RunOptions { k_range: (8, 2), ..RunOptions::default() }, "k_range"),
            (RunOptions { k: Some(0), ..RunOptions::default() }, "k"),
        ];
        for (options, name) in cases {
            match options.build(BOUNDS) {
                Err(Error::InvalidParameter { name: n, .. }) => assert_eq!(n, name),
                other => panic!("{name}: {other:?}"),
            }
        }
    }

    #[test]
    fn options_round_trip_through_json_and_missing_fields_take_the_defaults() {
        let o = RunOptions { eye_lead: 0.2, k: Some(4), evidence: Evidence::Vote, ..RunOptions::default() };
        let text = serde_json::to_string(&o).unwrap();
        assert_eq!(serde_json::from_str::<RunOptions>(&text).unwrap(), o);
        let partial: RunOptions = serde_json::from_str(r#"{"paper": true}"#).unwrap();
        assert_eq!(partial, RunOptions::paper());
    }
}
