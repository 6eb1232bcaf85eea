//! Parameters of an attention map.

use crate::attention::occlusion::OcclusionParams;
use crate::error::{Result, check_positive};

/// How per-frame attention `v_i` accumulates into the map `V_i` (DESIGN §3).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "mode", rename_all = "lowercase")]
pub enum Accumulation {
    /// `V ← V + v` (Veronese eq. 3, STAM-Basic).
    Cumulative,
    /// `V ← v`: the current frame only (tracking phase, STAM-Tmin).
    Immediate,
    /// `V ← V·2^(−Δt/h) + v` (STAM-Heat), applied lazily per point.
    Decay {
        /// Half-life h, seconds.
        half_life: f64,
    },
    /// `V = Σ v` over the frames in `(t − w, t]` (Araluce et al.).
    Window {
        /// Width w, seconds.
        width: f64,
    },
}

impl Accumulation {
    /// The mode's name: `cumulative`, `immediate`, `decay` or `window`.
    pub fn name(&self) -> &'static str {
        match self {
            Accumulation::Cumulative => "cumulative",
            Accumulation::Immediate => "immediate",
            Accumulation::Decay { .. } => "decay",
            Accumulation::Window { .. } => "window",
        }
    }
}

/// Parameters of an [`AttentionMap`](crate::AttentionMap).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MapParams {
    /// The temporal accumulation.
    pub accumulation: Accumulation,
    /// Occlusion by nearer surfaces; `None` (the default) turns it off.
    pub occlusion: Option<OcclusionParams>,
    /// Spread each frame over rayon's threads (ignored without the `rayon` feature).
    pub parallel: bool,
}

impl MapParams {
    /// A map with the given accumulation, no occlusion, parallel.
    pub fn new(accumulation: Accumulation) -> Self {
        MapParams { accumulation, occlusion: None, parallel: true }
    }

    /// Turns occlusion on with the given parameters.
    pub fn occlusion(mut self, occlusion: OcclusionParams) -> Self {
        self.occlusion = Some(occlusion);
        self
    }

    /// Chooses serial (`false`) or parallel (`true`) frames.
    pub fn parallel(mut self, parallel: bool) -> Self {
        self.parallel = parallel;
        self
    }

    pub(crate) fn validate(&self) -> Result<()> {
        match self.accumulation {
            Accumulation::Decay { half_life } => check_positive("half_life", half_life)?,
            Accumulation::Window { width } => check_positive("width", width)?,
            Accumulation::Cumulative | Accumulation::Immediate => {}
        }
        if let Some(o) = &self.occlusion {
            o.validate()?;
        }
        Ok(())
    }
}

impl Default for MapParams {
    fn default() -> Self {
        MapParams::new(Accumulation::Cumulative)
    }
}
