//! The weighted points a fit works on: positive weights only, rescaled, centred, in f64.

use crate::error::{Error, Result};

/// Points with weight > 0, centred on their weighted mean (for numerically safe second
/// moments), with weights rescaled so that Σ w = n (DESIGN §4: likelihoods and BIC independent
/// of the attention scale).
#[derive(Debug, Clone)]
pub(crate) struct WeightedPoints {
    pub(crate) x: Vec<[f64; 3]>,
    pub(crate) w: Vec<f64>,
    /// The centre that was subtracted (world coordinates).
    pub(crate) origin: [f64; 3],
    /// Σ of the weights as given.
    pub(crate) total_weight: f64,
}

impl WeightedPoints {
    pub(crate) fn new(points: &[[f32; 3]], weights: &[f32]) -> Result<Self> {
        if points.len() != weights.len() {
            return Err(Error::LengthMismatch { what: "weights", expected: points.len(), found: weights.len() });
        }
        let keep = |(p, w): (&[f32; 3], &f32)| *w > 0.0 && w.is_finite() && p.iter().all(|c| c.is_finite());
        let mut total = 0.0f64;
        let mut sum = [0.0f64; 3];
        let mut n = 0usize;
        for (p, &w) in points.iter().zip(weights).filter(|pw| keep(*pw)) {
            let w = f64::from(w);
            total += w;
            for a in 0..3 {
                sum[a] += w * f64::from(p[a]);
            }
            n += 1;
        }
        if n == 0 {
            return Err(Error::ZeroWeights);
        }
        let origin = sum.map(|s| s / total);
        let scale = n as f64 / total;
        let (mut x, mut w) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for (p, &wi) in points.iter().zip(weights).filter(|pw| keep(*pw)) {
            x.push([0, 1, 2].map(|a| f64::from(p[a]) - origin[a]));
            w.push(f64::from(wi) * scale);
        }
        Ok(WeightedPoints { x, w, origin, total_weight: total })
    }

    pub(crate) fn len(&self) -> usize {
        self.x.len()
    }

    pub(crate) fn to_local(&self, p: [f64; 3]) -> [f64; 3] {
        [p[0] - self.origin[0], p[1] - self.origin[1], p[2] - self.origin[2]]
    }

    pub(crate) fn to_world(&self, p: [f64; 3]) -> [f64; 3] {
        [p[0] + self.origin[0], p[1] + self.origin[1], p[2] + self.origin[2]]
    }
}
