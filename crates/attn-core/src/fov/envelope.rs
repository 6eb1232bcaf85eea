//! The shape of the field of view (DESIGN §3).

/// The volume a person can see, in the head frame H (+z forward), between the near and far
/// planes of [`FovParams`](crate::FovParams). Angles are radians; use the `*_deg` constructors
/// for degrees.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "shape", rename_all = "lowercase")]
pub enum Envelope {
    /// Rectangular pyramid (Veronese et al.): `|x| ≤ z·tan(α_h/2)`, `|y| ≤ z·tan(α_v/2)`.
    Pyramid {
        /// Full horizontal aperture α_h, radians.
        aperture_h: f64,
        /// Full vertical aperture α_v, radians.
        aperture_v: f64,
    },
    /// Circular cone: `x² + y² ≤ (z·tan(α/2))²`.
    Cone {
        /// Full aperture α, radians.
        aperture: f64,
    },
    /// Cylinder along the line of sight (STAM's gaze envelope): `x² + y² ≤ r²`.
    Cylinder {
        /// Radius r, metres.
        radius: f64,
    },
}

impl Envelope {
    /// The default envelope: a 60° × 60° pyramid.
    pub const DEFAULT_APERTURE_DEG: f64 = 60.0;
    /// The default cylinder radius (metres).
    pub const DEFAULT_RADIUS: f64 = 0.15;

    /// A pyramid with apertures in degrees.
    pub fn pyramid_deg(aperture_h_deg: f64, aperture_v_deg: f64) -> Self {
        Envelope::Pyramid { aperture_h: aperture_h_deg.to_radians(), aperture_v: aperture_v_deg.to_radians() }
    }

    /// A cone with its full aperture in degrees.
    pub fn cone_deg(aperture_deg: f64) -> Self {
        Envelope::Cone { aperture: aperture_deg.to_radians() }
    }

    /// A cylinder of the given radius in metres.
    pub fn cylinder(radius: f64) -> Self {
        Envelope::Cylinder { radius }
    }

    /// The envelope's name: `pyramid`, `cone` or `cylinder`.
    pub fn name(&self) -> &'static str {
        match self {
            Envelope::Pyramid { .. } => "pyramid",
            Envelope::Cone { .. } => "cone",
            Envelope::Cylinder { .. } => "cylinder",
        }
    }
}

impl Default for Envelope {
    fn default() -> Self {
        Envelope::pyramid_deg(Self::DEFAULT_APERTURE_DEG, Self::DEFAULT_APERTURE_DEG)
    }
}
