//! A 3-D Gaussian prepared for fast log-density evaluation.

use nalgebra::{Matrix3, Vector3};

use crate::error::{Error, Result};

/// `½ · 3 · ln(2π)`
pub(crate) const HALF_LOG_2PI_3: f64 = 1.5 * 1.837_877_066_409_345_5;

/// `log N(x | μ, Σ)` in the form `−½‖M x − b‖² + c`, with `M = L⁻¹` (L the Cholesky factor of
/// Σ, lower triangular, stored row by row), `b = M μ` and `c = −½·3 ln 2π − Σ ln L_ii`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Gauss3 {
    m: [f64; 6],
    b: [f64; 3],
    c: f64,
}

impl Gauss3 {
    /// Prepares `N(μ, Σ)`; `component` names it in the error.
    pub(crate) fn new(mean: &Vector3<f64>, cov: &Matrix3<f64>, component: usize) -> Result<Self> {
        let chol = cov.cholesky().ok_or(Error::NotPositiveDefinite { component })?;
        let l = chol.l();
        let inv = l.try_inverse().ok_or(Error::NotPositiveDefinite { component })?;
        let m = [inv[(0, 0)], inv[(1, 0)], inv[(1, 1)], inv[(2, 0)], inv[(2, 1)], inv[(2, 2)]];
        let b = inv * mean;
        let log_det_half = l[(0, 0)].ln() + l[(1, 1)].ln() + l[(2, 2)].ln();
        if !log_det_half.is_finite() || m.iter().any(|v| !v.is_finite()) {
            return Err(Error::NotPositiveDefinite { component });
        }
        Ok(Gauss3 { m, b: [b.x, b.y, b.z], c: -HALF_LOG_2PI_3 - log_det_half })
    }

    /// The log-density at the mean: `−½·3 ln 2π − ½ ln |Σ|`.
    pub(crate) fn log_peak(&self) -> f64 {
        self.c
    }

    /// `log N(x | μ, Σ)`.
    #[inline(always)]
    pub(crate) fn log_pdf(&self, x: &[f64; 3]) -> f64 {
        let m = &self.m;
        let y0 = m[0] * x[0] - self.b[0];
        let y1 = m[1] * x[0] + m[2] * x[1] - self.b[1];
        let y2 = m[3] * x[0] + m[4] * x[1] + m[5] * x[2] - self.b[2];
        -0.5 * (y0 * y0 + y1 * y1 + y2 * y2) + self.c
    }
}

/// `log Σ exp(v)` of a slice, stable for large magnitudes; `−∞` for an empty or all-`−∞` slice.
#[inline]
pub(crate) fn logsumexp(v: &[f64]) -> f64 {
    let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if max == f64::NEG_INFINITY {
        return max;
    }
    max + v.iter().map(|x| (x - max).exp()).sum::<f64>().ln()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_pdf_matches_the_closed_form() {
        // independent check: the density written out with the explicit inverse and determinant
        let cov = Matrix3::new(2.0, 0.3, 0.1, 0.3, 1.0, -0.2, 0.1, -0.2, 0.5);
        let mean = Vector3::new(1.0, -2.0, 0.5);
        let g = Gauss3::new(&mean, &cov, 0).unwrap();
        let x = [0.3, -1.1, 1.4];
        let d = Vector3::from(x) - mean;
        let inv = cov.try_inverse().unwrap();
        let expected =
            -0.5 * (d.transpose() * inv * d)[0] - 0.5 * (cov.determinant() * (2.0 * std::f64::consts::PI).powi(3)).ln();
        assert!((g.log_pdf(&x) - expected).abs() < 1e-12, "{} vs {expected}", g.log_pdf(&x));
    }

    #[test]
    fn singular_covariance_is_an_error() {
        let cov = Matrix3::new(1.0, 1.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        assert!(matches!(Gauss3::new(&Vector3::zeros(), &cov, 4), Err(Error::NotPositiveDefinite { component: 4 })));
    }

    #[test]
    fn logsumexp_is_stable() {
        assert!((logsumexp(&[1000.0, 1000.0]) - (1000.0 + 2f64.ln())).abs() < 1e-12);
        assert!((logsumexp(&[-1000.0, -1001.0]) - (-1000.0 + (1.0 + (-1f64).exp()).ln())).abs() < 1e-12);
        assert_eq!(logsumexp(&[]), f64::NEG_INFINITY);
    }
}
