//! How attention is spread over the field of view (DESIGN §3).

/// The attention kernel `v(q)` for points q inside the envelope (0 outside).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kernel", rename_all = "lowercase")]
pub enum Kernel {
    /// Veronese et al. eq. 1: `v = exp(−½(x²/σx² + y²/σy²)) / (2π σx σy)` with
    /// `σx = z·tan(α_h/(2τ))`, `σy = z·tan(α_v/(2τ))`; for the cylinder `σ = r/τ`.
    ///
    /// The paper's eq. 2 (σ as a function of depth) is missing from its text; this reading follows
    /// its statement that the central aperture α/τ receives the same attention at every distance.
    Gaussian {
        /// τ > 0, how much narrower the Gaussian is than the envelope (default 8).
        tau: f64,
    },
    /// `v = 1` everywhere inside (STAM-Basic, STAM-Tmin).
    Uniform,
    /// `v = max(0, 1 − ρ)` (STAM-Heat), with ρ the distance from the axis over the envelope's
    /// half-width at that depth. For the pyramid, whose half-widths differ in x and y,
    /// `ρ = √((x/w_x)² + (y/w_y)²)`, so the corners of the pyramid get no attention.
    Taper,
}

impl Kernel {
    /// Veronese's τ.
    pub const DEFAULT_TAU: f64 = 8.0;

    /// The kernel's name: `gaussian`, `uniform` or `taper`.
    pub fn name(&self) -> &'static str {
        match self {
            Kernel::Gaussian { .. } => "gaussian",
            Kernel::Uniform => "uniform",
            Kernel::Taper => "taper",
        }
    }
}

impl Default for Kernel {
    fn default() -> Self {
        Kernel::Gaussian { tau: Self::DEFAULT_TAU }
    }
}
