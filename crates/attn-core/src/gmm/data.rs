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
    /// Points with weight > 0 given (more than `x.len()` when subsampled): the `n` of BIC.
    pub(crate) n: usize,
}

impl WeightedPoints {
    /// The points with weight > 0; when there are more than `max_points`, a weighted
    /// subsample of at most `max_points` distinct points ([`systematic_subsample`]).
    pub(crate) fn new(points: &[[f32; 3]], weights: &[f32], max_points: Option<usize>) -> Result<Self> {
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
        if let Some(m) = max_points.filter(|&m| m > 0 && m < n) {
            let (x, w) = systematic_subsample(&x, &w, m);
            return Ok(WeightedPoints { x, w, origin, total_weight: total, n });
        }
        Ok(WeightedPoints { x, w, origin, total_weight: total, n })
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

/// A weighted subsample of at most `m` distinct points that keeps Σ w: systematic resampling
/// (`m` draws at the evenly spaced positions `(j + ½) Σw / m` of the cumulative weight, in the
/// points' order), each point kept once with weight `draws × Σw / m`. Deterministic; in the
/// cloud's leaf order (spatially coherent) it is stratified in space, and the weighted sums
/// of EM (and so the likelihood and BIC, with `n` kept) are unbiased estimates of the full ones.
fn systematic_subsample(x: &[[f64; 3]], w: &[f64], m: usize) -> (Vec<[f64; 3]>, Vec<f64>) {
    let total: f64 = w.iter().sum();
    let step = total / m as f64;
    let (mut xs, mut ws) = (Vec::with_capacity(m), Vec::with_capacity(m));
    let (mut cumulative, mut next) = (0.0, 0.5 * step);
    let mut drawn = 0usize;
    for (p, &wi) in x.iter().zip(w) {
        cumulative += wi;
        let mut draws = 0usize;
        while next < cumulative && drawn < m {
            draws += 1;
            drawn += 1;
            next += step;
        }
        if draws > 0 {
            xs.push(*p);
            ws.push(draws as f64 * step);
        }
    }
    (xs, ws)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_subsample_keeps_the_total_weight_and_the_weighted_moments() {
        // 10,000 points on a line, weights rising linearly: mean and variance by hand
        let n = 10_000;
        let points: Vec<[f32; 3]> = (0..n).map(|i| [i as f32 / n as f32, 0.0, 0.0]).collect();
        let weights: Vec<f32> = (0..n).map(|i| (i + 1) as f32).collect();
        let full = WeightedPoints::new(&points, &weights, None).unwrap();
        let sub = WeightedPoints::new(&points, &weights, Some(500)).unwrap();
        assert_eq!((full.len(), full.n, sub.n), (n, n, n));
        assert!(sub.len() <= 500 && sub.len() > 400, "{}", sub.len());
        let moments = |d: &WeightedPoints| {
            let t: f64 = d.w.iter().sum();
            let m: f64 = d.x.iter().zip(&d.w).map(|(p, w)| w * p[0]).sum::<f64>() / t;
            let v: f64 = d.x.iter().zip(&d.w).map(|(p, w)| w * (p[0] - m).powi(2)).sum::<f64>() / t;
            (t, m, v)
        };
        let (t0, m0, v0) = moments(&full);
        let (t1, m1, v1) = moments(&sub);
        assert!((t1 / t0 - 1.0).abs() < 1e-9, "{t0} {t1}");
        // for w ∝ x on [0, 1] (shifted by the weighted mean 2/3): variance 1/18
        assert!((v0 - 1.0 / 18.0).abs() < 1e-3, "{v0}");
        assert!(m1.abs() < 1e-3 && (v1 / v0 - 1.0).abs() < 0.01, "{m0} {m1} {v0} {v1}");
        // fewer points than the cap: all of them
        assert_eq!(WeightedPoints::new(&points, &weights, Some(n)).unwrap().len(), n);
    }
}
