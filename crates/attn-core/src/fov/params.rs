//! Field-of-view parameters, checked once into a [`FieldOfView`].

use std::f64::consts::PI;

use crate::error::{Error, Result, check_positive};
use crate::fov::pointwise::{
    ConeTest, CylinderTest, GaussAngular, GaussFixed, KernelFn, PyramidTest, ShapeTest, TaperAngular, TaperFixed,
    Uniform,
};
use crate::fov::{Envelope, Kernel};
use crate::math::{GVec3, Real};

/// Parameters of the field of view: envelope, kernel, near and far planes (metres).
///
/// Start from [`FovParams::new`] (DESIGN defaults: 60° pyramid, Gaussian τ = 8, near 0.05 m,
/// far 5 m), change what you need, then [`check`](FovParams::check) it into a [`FieldOfView`].
///
/// # Example
/// ```
/// use attn_core::{Envelope, FovParams, Kernel};
/// let fov = FovParams::new(Envelope::cone_deg(40.0)).kernel(Kernel::Uniform).far(3.0).check()?;
/// assert!(fov.attention([0.0, 0.0, 1.0].into()) == 1.0);
/// # Ok::<(), attn_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FovParams {
    /// The envelope (pyramid, cone or cylinder).
    pub envelope: Envelope,
    /// The kernel spreading attention over the envelope.
    pub kernel: Kernel,
    /// Near plane, metres (> 0).
    pub near: f64,
    /// Far plane, metres (> near).
    pub far: f64,
}

impl FovParams {
    /// Default near plane, metres.
    pub const DEFAULT_NEAR: f64 = 0.05;
    /// Default far plane, metres.
    pub const DEFAULT_FAR: f64 = 5.0;

    /// The given envelope with the default kernel, near and far planes.
    pub fn new(envelope: Envelope) -> Self {
        FovParams { envelope, kernel: Kernel::default(), near: Self::DEFAULT_NEAR, far: Self::DEFAULT_FAR }
    }

    /// Sets the kernel.
    pub fn kernel(mut self, kernel: Kernel) -> Self {
        self.kernel = kernel;
        self
    }

    /// Sets the near plane (metres).
    pub fn near(mut self, near: f64) -> Self {
        self.near = near;
        self
    }

    /// Sets the far plane (metres).
    pub fn far(mut self, far: f64) -> Self {
        self.far = far;
        self
    }

    /// Validates the parameters and precomputes the per-point constants.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for an aperture outside (0°, 180°), a radius or τ that is not
    /// positive, or planes that do not satisfy `0 < near < far`.
    pub fn check(&self) -> Result<FieldOfView> {
        check_positive("near", self.near)?;
        check_positive("far", self.far)?;
        if self.near >= self.far {
            return Err(Error::InvalidParameter { name: "far", value: self.far, expected: "greater than near" });
        }
        let aperture = |name, a: f64| {
            if a.is_finite() && a > 0.0 && a < PI {
                Ok(a)
            } else {
                Err(Error::InvalidParameter { name, value: a.to_degrees(), expected: "an aperture in (0°, 180°)" })
            }
        };
        let (shape, half_widths) = match self.envelope {
            Envelope::Pyramid { aperture_h, aperture_v } => {
                let (ah, av) = (aperture("aperture_h", aperture_h)?, aperture("aperture_v", aperture_v)?);
                let (tx, ty) = ((ah / 2.0).tan(), (av / 2.0).tan());
                (Shape::Pyramid { tx: tx as Real, ty: ty as Real }, (ah, av))
            }
            Envelope::Cone { aperture: a } => {
                let a = aperture("aperture", a)?;
                let t = (a / 2.0).tan() as Real;
                (Shape::Cone { t, t2: t * t }, (a, a))
            }
            Envelope::Cylinder { radius } => {
                check_positive("radius", radius)?;
                let r = radius as Real;
                (Shape::Cylinder { r, r2: r * r }, (0.0, 0.0))
            }
        };
        let (near, far) = (self.near as Real, self.far as Real);
        let kernel = match self.kernel {
            Kernel::Gaussian { tau } => {
                check_positive("tau", tau)?;
                match shape {
                    Shape::Cylinder { r, .. } => {
                        let sigma = f64::from(r) / tau;
                        KernelKind::GaussFixed(GaussFixed {
                            a: (0.5 / (sigma * sigma)) as Real,
                            c: (1.0 / (2.0 * PI * sigma * sigma)) as Real,
                        })
                    }
                    _ => {
                        let (ah, av) = half_widths;
                        let (gx, gy) = ((ah / (2.0 * tau)).tan(), (av / (2.0 * tau)).tan());
                        KernelKind::GaussAngular(GaussAngular {
                            a: (0.5 / (gx * gx)) as Real,
                            b: (0.5 / (gy * gy)) as Real,
                            c: (1.0 / (2.0 * PI * gx * gy)) as Real,
                        })
                    }
                }
            }
            Kernel::Uniform => KernelKind::Uniform(Uniform),
            Kernel::Taper => match shape {
                Shape::Pyramid { tx, ty } => {
                    KernelKind::TaperAngular(TaperAngular { ix: 1.0 / (tx * tx), iy: 1.0 / (ty * ty) })
                }
                Shape::Cone { t2, .. } => KernelKind::TaperAngular(TaperAngular { ix: 1.0 / t2, iy: 1.0 / t2 }),
                Shape::Cylinder { r2, .. } => KernelKind::TaperFixed(TaperFixed { i: 1.0 / r2 }),
            },
        };
        let test = match shape {
            Shape::Pyramid { tx, ty } => ShapeKind::Pyramid(PyramidTest { near, far, tx, ty }),
            Shape::Cone { t2, .. } => ShapeKind::Cone(ConeTest { near, far, t2 }),
            Shape::Cylinder { r2, .. } => ShapeKind::Cylinder(CylinderTest { near, far, r2 }),
        };
        Ok(FieldOfView { params: *self, shape, test, kernel, near, far })
    }
}

impl Default for FovParams {
    fn default() -> Self {
        FovParams::new(Envelope::default())
    }
}

/// The envelope's shape constants (tangents of half apertures, radius).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Shape {
    Pyramid { tx: Real, ty: Real },
    Cone { t: Real, t2: Real },
    Cylinder { r: Real, r2: Real },
}

/// The exact envelope test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum ShapeKind {
    Pyramid(PyramidTest),
    Cone(ConeTest),
    Cylinder(CylinderTest),
}

/// The kernel, with its constants, so that a point costs a few multiplications and one `exp`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum KernelKind {
    GaussAngular(GaussAngular),
    GaussFixed(GaussFixed),
    Uniform(Uniform),
    TaperAngular(TaperAngular),
    TaperFixed(TaperFixed),
}

/// Calls `$body` with `$s` bound to the envelope test and `$k` to the kernel, each as its
/// concrete type, so that the body is compiled once per combination.
macro_rules! with_shape_and_kernel {
    ($fov:expr, |$s:ident, $k:ident| $body:expr) => {{
        use $crate::fov::params::{KernelKind, ShapeKind};
        macro_rules! with_kernel {
            ($shape:expr) => {{
                let $s = $shape;
                match $fov.kernel {
                    KernelKind::GaussAngular($k) => $body,
                    KernelKind::GaussFixed($k) => $body,
                    KernelKind::Uniform($k) => $body,
                    KernelKind::TaperAngular($k) => $body,
                    KernelKind::TaperFixed($k) => $body,
                }
            }};
        }
        match $fov.test {
            ShapeKind::Pyramid(s) => with_kernel!(s),
            ShapeKind::Cone(s) => with_kernel!(s),
            ShapeKind::Cylinder(s) => with_kernel!(s),
        }
    }};
}
pub(crate) use with_shape_and_kernel;

/// A checked field of view: envelope + kernel + planes, with precomputed constants.
///
/// Evaluates, for a point `q` in the head frame H, whether it is in view
/// ([`contains`](Self::contains)) and how much attention it receives
/// ([`attention`](Self::attention)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldOfView {
    params: FovParams,
    pub(crate) shape: Shape,
    pub(crate) test: ShapeKind,
    pub(crate) kernel: KernelKind,
    pub(crate) near: Real,
    pub(crate) far: Real,
}

impl FieldOfView {
    /// The parameters this field of view was built from.
    pub fn params(&self) -> &FovParams {
        &self.params
    }

    /// Whether the head-frame point `q` lies inside the envelope (boundaries included).
    #[inline]
    pub fn contains(&self, q: GVec3) -> bool {
        match self.test {
            ShapeKind::Pyramid(s) => s.inside(q.x, q.y, q.z),
            ShapeKind::Cone(s) => s.inside(q.x, q.y, q.z),
            ShapeKind::Cylinder(s) => s.inside(q.x, q.y, q.z),
        }
    }

    /// Whether `q` lies inside the envelope by at least `margin` metres (a shrunk envelope).
    pub(crate) fn contains_with_margin(&self, q: GVec3, margin: Real) -> bool {
        if !(q.z >= self.near + margin && q.z <= self.far - margin) {
            return false;
        }
        let d = (q.x * q.x + q.y * q.y).sqrt();
        match self.shape {
            Shape::Pyramid { tx, ty } => q.x.abs() + margin <= q.z * tx && q.y.abs() + margin <= q.z * ty,
            Shape::Cone { t, .. } => d + margin <= q.z * t,
            Shape::Cylinder { r, .. } => d + margin <= r,
        }
    }

    /// The kernel at `q`, for a point already known to be inside the envelope.
    #[inline]
    pub(crate) fn kernel_inside(&self, q: GVec3) -> Real {
        match self.kernel {
            KernelKind::GaussAngular(k) => k.eval(q.x, q.y, q.z),
            KernelKind::GaussFixed(k) => k.eval(q.x, q.y, q.z),
            KernelKind::Uniform(k) => k.eval(q.x, q.y, q.z),
            KernelKind::TaperAngular(k) => k.eval(q.x, q.y, q.z),
            KernelKind::TaperFixed(k) => k.eval(q.x, q.y, q.z),
        }
    }

    /// The attention `v(q)` that the head-frame point `q` receives: the kernel inside the
    /// envelope, 0 outside.
    #[inline]
    pub fn attention(&self, q: GVec3) -> Real {
        if self.contains(q) { self.kernel_inside(q) } else { 0.0 }
    }

    /// Image-plane coordinates of `q`, scaled so that the envelope spans `[-1, 1]²`
    /// (perspective `x/z` for pyramid and cone, orthographic for the cylinder).
    #[inline]
    pub(crate) fn image_coords(&self, q: GVec3) -> (Real, Real) {
        match self.shape {
            Shape::Pyramid { tx, ty } => (q.x / (q.z * tx), q.y / (q.z * ty)),
            Shape::Cone { t, .. } => (q.x / (q.z * t), q.y / (q.z * t)),
            Shape::Cylinder { r, .. } => (q.x / r, q.y / r),
        }
    }

    /// The bounding planes in H, as `(inward normal, d)` with `n·q + d ≥ 0` inside.
    ///
    /// For the pyramid their intersection *is* the envelope; for the cone it is the circumscribed
    /// square pyramid, for the cylinder the circumscribed square prism.
    pub(crate) fn head_planes(&self) -> [(GVec3, Real); 6] {
        let side = |nx: Real, ny: Real, nz: Real, d: Real| {
            let n = GVec3::new(nx, ny, nz);
            let len = n.length();
            (n / len, d / len)
        };
        let near = (GVec3::Z, -self.near);
        let far = (GVec3::NEG_Z, self.far);
        match self.shape {
            Shape::Pyramid { tx, ty } => [
                side(-1.0, 0.0, tx, 0.0),
                side(1.0, 0.0, tx, 0.0),
                side(0.0, -1.0, ty, 0.0),
                side(0.0, 1.0, ty, 0.0),
                near,
                far,
            ],
            Shape::Cone { t, .. } => [
                side(-1.0, 0.0, t, 0.0),
                side(1.0, 0.0, t, 0.0),
                side(0.0, -1.0, t, 0.0),
                side(0.0, 1.0, t, 0.0),
                near,
                far,
            ],
            Shape::Cylinder { r, .. } => {
                [(GVec3::NEG_X, r), (GVec3::X, r), (GVec3::NEG_Y, r), (GVec3::Y, r), near, far]
            }
        }
    }

    /// Whether [`head_planes`](Self::head_planes) bound the envelope exactly.
    pub(crate) fn planes_are_exact(&self) -> bool {
        matches!(self.shape, Shape::Pyramid { .. })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn default_fov() -> FieldOfView {
        FovParams::default().check().unwrap()
    }

    #[test]
    fn gaussian_on_axis_at_one_metre_is_hand_worked_value() {
        // α = 60°, τ = 8: σ = 1 m · tan(60°/16) = tan(3.75°); v = 1/(2πσ²)
        let sigma = 3.75f64.to_radians().tan();
        let expected = 1.0 / (2.0 * PI * sigma * sigma);
        let v = default_fov().attention(GVec3::new(0.0, 0.0, 1.0));
        assert_relative_eq!(f64::from(v), expected, max_relative = 1e-6);
        // one σ off axis in x: factor exp(−½)
        let v1 = default_fov().attention(GVec3::new(sigma as f32, 0.0, 1.0));
        assert_relative_eq!(f64::from(v1), expected * (-0.5f64).exp(), max_relative = 1e-5);
        // at 2 m the same angle gets 1/4 (σ doubles in x and y)
        let v2 = default_fov().attention(GVec3::new(0.0, 0.0, 2.0));
        assert_relative_eq!(f64::from(v2), expected / 4.0, max_relative = 1e-6);
    }

    #[test]
    fn pyramid_edge_is_in_and_just_beyond_is_out() {
        let fov = default_fov();
        let edge = 30.0f32.to_radians().tan(); // half aperture 30°
        assert!(fov.contains(GVec3::new(edge * 0.999_999, 0.0, 1.0)));
        assert!(fov.contains(GVec3::new(0.0, -edge * 0.999_999, 1.0)));
        assert!(!fov.contains(GVec3::new(edge * 1.0001, 0.0, 1.0)));
        assert!(!fov.contains(GVec3::new(0.0, edge * 1.0001, 1.0)));
        // near and far planes
        assert!(fov.contains(GVec3::new(0.0, 0.0, 0.05)));
        assert!(!fov.contains(GVec3::new(0.0, 0.0, 0.049)));
        assert!(fov.contains(GVec3::new(0.0, 0.0, 5.0)));
        assert!(!fov.contains(GVec3::new(0.0, 0.0, 5.001)));
        // behind the head
        assert!(!fov.contains(GVec3::new(0.0, 0.0, -1.0)));
        // a corner of the pyramid is inside the pyramid but outside the cone
        let corner = GVec3::new(edge * 0.99, edge * 0.99, 1.0);
        assert!(fov.contains(corner));
        let cone = FovParams::new(Envelope::cone_deg(60.0)).check().unwrap();
        assert!(!cone.contains(corner));
        assert!(cone.contains(GVec3::new(edge * 0.99, 0.0, 1.0)));
    }

    #[test]
    fn cylinder_gaussian_uses_fixed_sigma() {
        let fov = FovParams::new(Envelope::cylinder(0.16)).check().unwrap();
        let sigma = 0.16 / 8.0;
        let expected = 1.0 / (2.0 * PI * sigma * sigma);
        for z in [0.5f32, 1.0, 4.0] {
            assert_relative_eq!(f64::from(fov.attention(GVec3::new(0.0, 0.0, z))), expected, max_relative = 1e-5);
        }
        assert!(fov.contains(GVec3::new(0.159, 0.0, 3.0)));
        assert!(!fov.contains(GVec3::new(0.12, 0.12, 3.0)));
    }

    #[test]
    fn taper_falls_linearly_to_the_edge() {
        let fov = FovParams::new(Envelope::cone_deg(90.0)).kernel(Kernel::Taper).check().unwrap();
        // half aperture 45°: half-width at z = 2 is 2
        assert_relative_eq!(fov.attention(GVec3::new(0.0, 0.0, 2.0)), 1.0);
        assert_relative_eq!(fov.attention(GVec3::new(1.0, 0.0, 2.0)), 0.5, max_relative = 1e-6);
        assert_relative_eq!(fov.attention(GVec3::new(0.0, 1.5, 2.0)), 0.25, max_relative = 1e-6);
        let u = FovParams::new(Envelope::cone_deg(90.0)).kernel(Kernel::Uniform).check().unwrap();
        assert_eq!(u.attention(GVec3::new(1.9, 0.0, 2.0)), 1.0);
        assert_eq!(u.attention(GVec3::new(2.1, 0.0, 2.0)), 0.0);
    }

    #[test]
    fn invalid_parameters_are_rejected() {
        let bad = [
            FovParams::new(Envelope::pyramid_deg(0.0, 60.0)),
            FovParams::new(Envelope::pyramid_deg(60.0, 180.0)),
            FovParams::new(Envelope::cone_deg(-5.0)),
            FovParams::new(Envelope::cone_deg(f64::NAN)),
            FovParams::new(Envelope::cylinder(0.0)),
            FovParams::default().kernel(Kernel::Gaussian { tau: 0.0 }),
            FovParams::default().near(1.0).far(1.0),
            FovParams::default().near(0.0),
            FovParams::default().far(f64::INFINITY),
        ];
        for p in bad {
            assert!(matches!(p.check(), Err(Error::InvalidParameter { .. })), "{p:?}");
        }
    }

    #[test]
    fn planes_bound_every_envelope_and_are_exact_for_the_pyramid() {
        let envelopes = [Envelope::default(), Envelope::cone_deg(50.0), Envelope::cylinder(0.3)];
        for envelope in envelopes {
            let fov = FovParams::new(envelope).check().unwrap();
            let planes = fov.head_planes();
            for ix in -20..=20 {
                for iz in -2..=60 {
                    let q = GVec3::new(ix as f32 * 0.137, 0.21, iz as f32 * 0.1 + 0.013);
                    let by_planes = planes.iter().all(|(n, d)| n.dot(q) + d >= 0.0);
                    if fov.planes_are_exact() {
                        assert_eq!(by_planes, fov.contains(q), "{q:?}");
                    } else {
                        assert!(by_planes || !fov.contains(q), "{envelope:?} {q:?}");
                    }
                }
            }
        }
    }
}
