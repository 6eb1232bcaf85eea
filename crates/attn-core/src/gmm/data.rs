//! The weighted points a fit works on: positive weights only, rescaled, centred, in f64.

use crate::error::{Error, Result};
use crate::gmm::chunks::map_chunks;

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
        let keep = |p: &[f32; 3], w: f32| w > 0.0 && w.is_finite() && p.iter().all(|c| c.is_finite());
        // Σ w and Σ w·x in f64, over fixed chunks reduced in order (deterministic)
        let parts = map_chunks(points.len(), true, |r| {
            let mut acc = [0.0f64; 5];
            for (p, &w) in points[r.clone()].iter().zip(&weights[r]) {
                if keep(p, w) {
                    let w64 = f64::from(w);
                    acc[0] += w64;
                    for a in 0..3 {
                        acc[1 + a] += w64 * f64::from(p[a]);
                    }
                    acc[4] += 1.0;
                }
            }
            acc
        });
        let mut acc = [0.0f64; 5];
        for p in parts {
            for a in 0..5 {
                acc[a] += p[a];
            }
        }
        let (total, n) = (acc[0], acc[4] as usize);
        if n == 0 {
            return Err(Error::ZeroWeights);
        }
        let origin = [acc[1] / total, acc[2] / total, acc[3] / total];
        let scale = n as f64 / total;
        let (mut x, mut w) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for (p, &wi) in points.iter().zip(weights) {
            if keep(p, wi) {
                x.push([0, 1, 2].map(|a| f64::from(p[a]) - origin[a]));
                w.push(f64::from(wi) * scale);
            }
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
