//! Parameters of the per-frame trackers.

use crate::error::{Result, check_positive};

/// How a frame's attention enters the posterior over targets (Veronese eq. 15).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Evidence {
    /// `s_j = Σ_i v_i ℓ_ij` as in eq. 15: the posterior is nearly always 0 or 1, since the
    /// evidence grows with the attention scale.
    #[default]
    Raw,
    /// `s_j = Σ_i v̂_i ℓ_ij` with `Σ v̂ = 1`: the average log-density under this frame's
    /// attention, independent of the kernel's scale (needed for a meaningful HMM).
    Normalized,
    /// Each point votes for its most probable component (within the component's 99 %
    /// ellipsoid; outside every ellipsoid it votes `none`), weighted by its attention:
    /// `p(j | A) = Σ_{i ∈ j} v_i / Σ_i v_i`. Robust where eq. 15 is not: one far point in view
    /// cannot veto a component, and attention on walls and desk goes to `none`.
    Vote,
    /// Where the line of sight passes each region (a component, and each named target when
    /// the tracker has them), in the head's image plane: the region's Gaussian (a component's,
    /// or a target volume's own covariance) projected into the plane of tangents of the head's
    /// view, widened by the spread of the eyes about the head's axis
    /// ([`TrackerParams::gaze_sd_deg`]); its score is `exp(−½ d²)`, `d` the Mahalanobis
    /// distance of the line of sight from the projected mean (1 when looked at straight). A
    /// target scores its best region; `none` scores `exp(−½ none_sd²)`
    /// ([`TrackerParams::none_sd`]) or a region named `none`, if higher; the posterior is the
    /// scores normalised. Independent of the density of the points and of the background, and
    /// aware of a region's size and distance; the attention map and the GMM still find and
    /// shape the regions.
    Sight,
}

/// A sticky HMM forward filter over targets (not in the paper): suppresses brief glances, at the
/// cost of following real shifts a few frames late.
///
/// The target stays with probability `exp(−Δt / dwell)` between frames and otherwise moves to
/// any target uniformly; a frame's log-evidence for each target (relative to the best) is
/// clipped at `−max_evidence`, so one frame can shift the log-odds by at most `max_evidence`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HmmParams {
    /// Dwell time constant, seconds.
    pub dwell: f64,
    /// Largest log-likelihood ratio one frame can contribute, nats.
    pub max_evidence: f64,
}

impl Default for HmmParams {
    fn default() -> Self {
        HmmParams { dwell: 0.5, max_evidence: 1.0 }
    }
}

/// Parameters of a [`Tracker`](crate::tracker::Tracker).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrackerParams {
    /// Raw (eq. 15) or normalised evidence.
    pub evidence: Evidence,
    /// Use the model's background component (attention on nothing in particular) as a state.
    pub background: bool,
    /// The HMM filter, if any.
    pub hmm: Option<HmmParams>,
    /// Spread each frame over rayon's threads.
    pub parallel: bool,
    /// [`Evidence::Sight`]: the standard deviation of the eyes about the head's line of sight,
    /// degrees (default [`TrackerParams::DEFAULT_GAZE_SD_DEG`]); a calibrated head–eye model
    /// may narrow it ([`HeadEyeModel::gaze_sd_axes_deg`](crate::HeadEyeModel::gaze_sd_axes_deg)).
    #[serde(default = "default_gaze_sd_deg")]
    pub gaze_sd_deg: f64,
    /// [`Evidence::Sight`]: a region is tracked when the line of sight passes within about this
    /// many standard deviations of it; `none` scores `exp(−½ none_sd²)` (default
    /// [`TrackerParams::DEFAULT_NONE_SD`]).
    #[serde(default = "default_none_sd")]
    pub none_sd: f64,
    /// [`Evidence::Sight`] in [`run_protocol`](crate::run_protocol): fit a
    /// [`HeadEyeModel`](crate::HeadEyeModel) to the training window (and again at each refit)
    /// rather than take the eyes to look where the head points (default true).
    #[serde(default = "default_calibrate")]
    pub calibrate_head_eye: bool,
}

fn default_calibrate() -> bool {
    true
}

fn default_gaze_sd_deg() -> f64 {
    TrackerParams::DEFAULT_GAZE_SD_DEG
}

fn default_none_sd() -> f64 {
    TrackerParams::DEFAULT_NONE_SD
}

impl TrackerParams {
    /// The default [`gaze_sd_deg`](Self::gaze_sd_deg) (docs/evaluation.md).
    pub const DEFAULT_GAZE_SD_DEG: f64 = 6.0;
    /// The default [`none_sd`](Self::none_sd) (docs/evaluation.md).
    pub const DEFAULT_NONE_SD: f64 = 2.0;

    /// Veronese et al.'s exact eq. 15: raw evidence, no background state, no filter.
    pub fn paper() -> Self {
        TrackerParams {
            evidence: Evidence::Raw,
            background: false,
            hmm: None,
            parallel: true,
            gaze_sd_deg: Self::DEFAULT_GAZE_SD_DEG,
            none_sd: Self::DEFAULT_NONE_SD,
            calibrate_head_eye: true,
        }
    }

    /// Sets the [`gaze_sd_deg`](Self::gaze_sd_deg).
    pub fn gaze_sd_deg(mut self, deg: f64) -> Self {
        self.gaze_sd_deg = deg;
        self
    }

    /// Sets [`calibrate_head_eye`](Self::calibrate_head_eye).
    pub fn calibrate_head_eye(mut self, on: bool) -> Self {
        self.calibrate_head_eye = on;
        self
    }

    /// Sets the [`none_sd`](Self::none_sd).
    pub fn none_sd(mut self, sd: f64) -> Self {
        self.none_sd = sd;
        self
    }

    /// Sets the evidence.
    pub fn evidence(mut self, e: Evidence) -> Self {
        self.evidence = e;
        self
    }

    /// Turns the background state on or off.
    pub fn background(mut self, on: bool) -> Self {
        self.background = on;
        self
    }

    /// Sets the HMM filter.
    pub fn hmm(mut self, hmm: Option<HmmParams>) -> Self {
        self.hmm = hmm;
        self
    }

    /// Serial or parallel frames.
    pub fn parallel(mut self, p: bool) -> Self {
        self.parallel = p;
        self
    }

    /// Checks the parameters (the tracker does when it is built).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`](crate::Error::InvalidParameter) naming the parameter.
    pub fn validate(&self) -> Result<()> {
        if let Some(h) = &self.hmm {
            check_positive("hmm.dwell", h.dwell)?;
            check_positive("hmm.max_evidence", h.max_evidence)?;
        }
        if !(self.gaze_sd_deg > 0.0 && self.gaze_sd_deg < 60.0) {
            return Err(crate::error::Error::InvalidParameter {
                name: "gaze_sd_deg",
                value: self.gaze_sd_deg,
                expected: "between 0 and 60 degrees",
            });
        }
        check_positive("none_sd", self.none_sd)?;

        Ok(())
    }
}

/// attn's evaluated tracker, the one `attn run` uses ([`RunOptions::default`](crate::RunOptions)):
/// sight evidence and the HMM; [`TrackerParams::paper`] is Veronese et al.'s.
impl Default for TrackerParams {
    fn default() -> Self {
        crate::pipeline::RunOptions::default().tracker()
    }
}
