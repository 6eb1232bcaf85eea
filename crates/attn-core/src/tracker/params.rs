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
}

impl TrackerParams {
    /// Veronese et al.'s exact eq. 15: raw evidence, no background state, no filter.
    pub fn paper() -> Self {
        TrackerParams { evidence: Evidence::Raw, background: false, hmm: None, parallel: true }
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

    pub(crate) fn validate(&self) -> Result<()> {
        if let Some(h) = &self.hmm {
            check_positive("hmm.dwell", h.dwell)?;
            check_positive("hmm.max_evidence", h.max_evidence)?;
        }
        Ok(())
    }
}

impl Default for TrackerParams {
    fn default() -> Self {
        TrackerParams::paper()
    }
}
