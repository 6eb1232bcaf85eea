//! The per-point arithmetic of a frame, written so that the compiler vectorises it.
//!
//! Each envelope test and each kernel is a small `Copy` struct with an `#[inline(always)]`
//! method; [`score_points`] is generic over them, so a frame's inner loop has no branch on the
//! envelope or kernel kind, selects rather than branches on "inside", and calls [`fast_exp`]
//! (a branch-free polynomial) instead of libm's `expf`. [`FieldOfView`](crate::FieldOfView)'s
//! scalar methods use the same structs, so both paths give bit-identical values.

use crate::math::Real;

/// `e^x` to within 4e-7 relative for `x ∈ [−87, 88]` (clamped outside), branch-free.
///
/// Range reduction `x = n ln 2 + r`, `|r| ≤ ln 2 / 2`, a degree-6 Taylor polynomial for `e^r`,
/// and `2^n` assembled from its exponent bits (Cephes' `expf` scheme).
#[inline(always)]
pub fn fast_exp(x: Real) -> Real {
    const LOG2E: Real = std::f32::consts::LOG2_E;
    const LN2_HI: Real = 0.693_359_4;
    const LN2_LO: Real = -2.121_944_4e-4;
    // 1.5 · 2^23: adding it rounds to an integer held in the low mantissa bits.
    const MAGIC: Real = 12_582_912.0;
    let x = x.clamp(-87.0, 88.0);
    let shifted = x * LOG2E + MAGIC;
    let n = shifted - MAGIC;
    let ni = shifted.to_bits() as i32 - 0x4B40_0000;
    let r = x - n * LN2_HI - n * LN2_LO;
    let p = 1.0 + r * (1.0 + r * (0.5 + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0 + r * (1.0 / 720.0))))));
    p * Real::from_bits(((ni + 127) << 23) as u32)
}

/// A rigid transform `q = R p + t` as plain scalars (row-major `R`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct HeadTransform {
    pub(crate) r: [Real; 9],
    pub(crate) t: [Real; 3],
}

impl HeadTransform {
    #[inline(always)]
    pub(crate) fn apply(&self, x: Real, y: Real, z: Real) -> (Real, Real, Real) {
        let r = &self.r;
        (
            r[0] * x + r[1] * y + r[2] * z + self.t[0],
            r[3] * x + r[4] * y + r[5] * z + self.t[1],
            r[6] * x + r[7] * y + r[8] * z + self.t[2],
        )
    }
}

/// An exact, branch-free envelope test in the head frame.
pub(crate) trait ShapeTest: Copy + Send + Sync {
    fn inside(&self, x: Real, y: Real, z: Real) -> bool;
}

/// A kernel, evaluated without checking the envelope (values outside are discarded).
pub(crate) trait KernelFn: Copy + Send + Sync {
    fn eval(&self, x: Real, y: Real, z: Real) -> Real;
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PyramidTest {
    pub(crate) near: Real,
    pub(crate) far: Real,
    pub(crate) tx: Real,
    pub(crate) ty: Real,
}

impl ShapeTest for PyramidTest {
    #[inline(always)]
    fn inside(&self, x: Real, y: Real, z: Real) -> bool {
        (z >= self.near) & (z <= self.far) & (x.abs() <= z * self.tx) & (y.abs() <= z * self.ty)
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ConeTest {
    pub(crate) near: Real,
    pub(crate) far: Real,
    pub(crate) t2: Real,
}

impl ShapeTest for ConeTest {
    #[inline(always)]
    fn inside(&self, x: Real, y: Real, z: Real) -> bool {
        (z >= self.near) & (z <= self.far) & (x * x + y * y <= z * z * self.t2)
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct CylinderTest {
    pub(crate) near: Real,
    pub(crate) far: Real,
    pub(crate) r2: Real,
}

impl ShapeTest for CylinderTest {
    #[inline(always)]
    fn inside(&self, x: Real, y: Real, z: Real) -> bool {
        (z >= self.near) & (z <= self.far) & (x * x + y * y <= self.r2)
    }
}

/// `c/z² · exp(−(a(x/z)² + b(y/z)²))`: Veronese eq. 1 with σ proportional to depth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct GaussAngular {
    pub(crate) a: Real,
    pub(crate) b: Real,
    pub(crate) c: Real,
}

impl KernelFn for GaussAngular {
    #[inline(always)]
    fn eval(&self, x: Real, y: Real, z: Real) -> Real {
        let iz = 1.0 / z;
        let iz2 = iz * iz;
        self.c * iz2 * fast_exp(-((self.a * (x * x) + self.b * (y * y)) * iz2))
    }
}

/// `c · exp(−a(x² + y²))`: the cylinder's Gaussian with constant σ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct GaussFixed {
    pub(crate) a: Real,
    pub(crate) c: Real,
}

impl KernelFn for GaussFixed {
    #[inline(always)]
    fn eval(&self, x: Real, y: Real, _z: Real) -> Real {
        self.c * fast_exp(-(self.a * (x * x + y * y)))
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Uniform;

impl KernelFn for Uniform {
    #[inline(always)]
    fn eval(&self, _x: Real, _y: Real, _z: Real) -> Real {
        1.0
    }
}

/// `max(0, 1 − √(ix(x/z)² + iy(y/z)²))`
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct TaperAngular {
    pub(crate) ix: Real,
    pub(crate) iy: Real,
}

impl KernelFn for TaperAngular {
    #[inline(always)]
    fn eval(&self, x: Real, y: Real, z: Real) -> Real {
        let iz = 1.0 / z;
        let (u, v) = (x * iz, y * iz);
        (1.0 - (self.ix * u * u + self.iy * v * v).sqrt()).max(0.0)
    }
}

/// `max(0, 1 − √(i(x² + y²)))`
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct TaperFixed {
    pub(crate) i: Real,
}

impl KernelFn for TaperFixed {
    #[inline(always)]
    fn eval(&self, x: Real, y: Real, _z: Real) -> Real {
        (1.0 - (self.i * (x * x + y * y)).sqrt()).max(0.0)
    }
}

/// Scores points given as coordinate slices: `out[i] = v(T p_i)` (0 outside the envelope when
/// `TEST`; with `TEST = false` every point is known to be inside). Returns how many are inside.
#[inline(always)]
pub(crate) fn score_points<S: ShapeTest, K: KernelFn, const TEST: bool>(
    m: &HeadTransform,
    shape: S,
    kernel: K,
    xs: &[Real],
    ys: &[Real],
    zs: &[Real],
    out: &mut [Real],
) -> u32 {
    let n = out.len();
    let (xs, ys, zs) = (&xs[..n], &ys[..n], &zs[..n]);
    let mut count = 0u32;
    for i in 0..n {
        let (x, y, z) = m.apply(xs[i], ys[i], zs[i]);
        let v = kernel.eval(x, y, z);
        if TEST {
            let inside = shape.inside(x, y, z);
            out[i] = if inside { v } else { 0.0 };
            count += u32::from(inside);
        } else {
            out[i] = v;
        }
    }
    if TEST { count } else { n as u32 }
}

/// Σ v in eight independent lanes (so that it vectorises without reassociating floats).
#[inline]
pub(crate) fn lane_sum(v: &[Real]) -> Real {
    let mut acc = [0.0 as Real; 8];
    let chunks = v.chunks_exact(8);
    let rest: Real = chunks.remainder().iter().sum();
    for c in chunks {
        for j in 0..8 {
            acc[j] += c[j];
        }
    }
    acc.iter().sum::<Real>() + rest
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_exp_is_accurate_over_its_range() {
        let mut worst = 0.0f64;
        for k in 0..=200_000 {
            let x = -87.0 + 87.0 * k as f32 / 200_000.0;
            let exact = f64::from(x).exp();
            let rel = ((f64::from(fast_exp(x)) - exact) / exact).abs();
            worst = worst.max(rel);
        }
        assert!(worst < 4e-7, "worst relative error {worst:e}");
        assert_eq!(fast_exp(0.0), 1.0);
        assert!(fast_exp(-1000.0) < 1e-37 && fast_exp(-1000.0) >= 0.0);
        assert!((f64::from(fast_exp(10.0)) - 10f64.exp()).abs() / 10f64.exp() < 4e-7);
    }

    #[test]
    fn lane_sum_matches_a_plain_sum() {
        let v: Vec<f32> = (0..61).map(|i| i as f32 * 0.5).collect();
        assert_eq!(lane_sum(&v), (0..61).map(|i| i as f32 * 0.5).sum::<f32>());
    }
}
