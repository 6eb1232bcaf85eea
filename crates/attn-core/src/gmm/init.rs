//! Weighted k-means initialisation: k-means++ seeding ∝ w·D², then Lloyd iterations.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

use crate::gmm::chunks::map_chunks;
use crate::gmm::data::WeightedPoints;

fn dist2(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)
}

/// Draws an index with probability ∝ `mass[i]` (or the largest one when every mass is 0).
fn draw(mass: &[f64], rng: &mut Pcg64) -> usize {
    let total: f64 = mass.iter().sum();
    if !(total > 0.0 && total.is_finite()) {
        return mass.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).map_or(0, |(i, _)| i);
    }
    let mut u = rng.random::<f64>() * total;
    for (i, &m) in mass.iter().enumerate() {
        if u < m {
            return i;
        }
        u -= m;
    }
    mass.iter().rposition(|&m| m > 0.0).unwrap_or(0)
}

/// The result of the weighted k-means: centres and each point's cluster.
pub(crate) struct KMeans {
    pub(crate) centers: Vec<[f64; 3]>,
    pub(crate) labels: Vec<u32>,
}

/// k-means++ seeding (first centre ∝ w, each next ∝ w·D²) and weighted Lloyd iterations,
/// deterministic for a seed. `starts` (world coordinates, at most `k` used) are the first
/// centres, in place of the first draws, and the Lloyd iterations leave them where they are.
pub(crate) fn weighted_kmeans(
    data: &WeightedPoints,
    k: usize,
    starts: &[[f64; 3]],
    max_iter: usize,
    seed: u64,
    parallel: bool,
) -> KMeans {
    let (x, w) = (&data.x[..], &data.w[..]);
    let starts: Vec<[f64; 3]> = starts.iter().take(k).map(|s| data.to_local(*s)).collect();
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut centers = Vec::with_capacity(k);
    if starts.is_empty() {
        centers.push(x[draw(w, &mut rng)]);
    } else {
        centers.extend_from_slice(&starts);
    }
    let mut d2: Vec<f64> =
        x.iter().map(|p| centers.iter().map(|c| dist2(p, c)).fold(f64::INFINITY, f64::min)).collect();
    let mut mass = vec![0.0; x.len()];
    let mut trial = vec![0.0; x.len()];
    // Greedy k-means++ (as scikit-learn): draw 2 + ⌊ln k⌋ candidates ∝ w·D², keep the one that
    // lowers Σ w·D² most.
    let trials = 2 + (k as f64).ln().floor() as usize;
    while centers.len() < k {
        for ((m, d), wi) in mass.iter_mut().zip(&d2).zip(w) {
            *m = wi * d;
        }
        let mut best: Option<(f64, [f64; 3])> = None;
        for _ in 0..trials {
            let c = x[draw(&mass, &mut rng)];
            let cost = reduce_min_dist(x, w, &d2, &c, &mut trial, parallel);
            if best.is_none_or(|(b, _)| cost < b) {
                best = Some((cost, c));
            }
        }
        let Some((_, c)) = best else { break };
        for (d, p) in d2.iter_mut().zip(x) {
            *d = d.min(dist2(p, &c));
        }
        centers.push(c);
    }
    // Lloyd stops when the centres move less than 1e-4 of the data's variance (scikit-learn's
    // criterion), not when no label changes (boundary points may flip for many iterations).
    let total_w: f64 = w.iter().sum();
    let variance =
        x.iter().zip(w).map(|(p, wi)| wi * (p[0] * p[0] + p[1] * p[1] + p[2] * p[2])).sum::<f64>() / (3.0 * total_w);
    let shift_tol = 1e-4 * variance;
    let mut labels = vec![u32::MAX; x.len()];
    for _ in 0..max_iter {
        assign(x, &centers, &mut labels, &mut d2, parallel);
        let before = centers.clone();
        let sum = weighted_sums(x, w, &labels, k, parallel);
        for (j, s) in sum.iter().enumerate().skip(starts.len()) {
            if s[3] > 0.0 {
                centers[j] = [s[0] / s[3], s[1] / s[3], s[2] / s[3]];
            } else {
                // An empty cluster moves to the point worst served by its centre.
                let far = (0..x.len()).max_by(|&a, &b| (w[a] * d2[a]).total_cmp(&(w[b] * d2[b]))).unwrap_or(0);
                centers[j] = x[far];
                d2[far] = 0.0;
            }
        }
        let shift: f64 = before.iter().zip(&centers).map(|(a, b)| dist2(a, b)).sum();
        if shift <= shift_tol {
            break;
        }
    }
    assign(x, &centers, &mut labels, &mut d2, parallel);
    KMeans { centers, labels }
}

/// Σ w·min(D², |x − c|²): the k-means cost if `c` were added (`scratch` holds the new D²).
fn reduce_min_dist(x: &[[f64; 3]], w: &[f64], d2: &[f64], c: &[f64; 3], scratch: &mut [f64], parallel: bool) -> f64 {
    let one = |((p, wi), (d, s)): ((&[f64; 3], &f64), (&f64, &mut f64))| {
        *s = d.min(dist2(p, c));
        wi * *s
    };
    #[cfg(feature = "rayon")]
    if parallel {
        use rayon::prelude::*;
        return x.par_iter().zip(w.par_iter()).zip(d2.par_iter().zip(scratch.par_iter_mut())).map(one).sum();
    }
    let _ = parallel;
    x.iter().zip(w).zip(d2.iter().zip(scratch.iter_mut())).map(one).sum()
}

/// Assigns each point to its nearest centre; returns how many labels changed.
fn assign(x: &[[f64; 3]], centers: &[[f64; 3]], labels: &mut [u32], d2: &mut [f64], parallel: bool) -> usize {
    let nearest = |p: &[f64; 3]| {
        let mut best = (0u32, f64::INFINITY);
        for (j, c) in centers.iter().enumerate() {
            let d = dist2(p, c);
            if d < best.1 {
                best = (j as u32, d);
            }
        }
        best
    };
    let step = |((p, l), d): ((&[f64; 3], &mut u32), &mut f64)| {
        let (j, dj) = nearest(p);
        *d = dj;
        let changed = usize::from(*l != j);
        *l = j;
        changed
    };
    #[cfg(feature = "rayon")]
    if parallel {
        use rayon::prelude::*;
        return x.par_iter().zip(labels.par_iter_mut()).zip(d2.par_iter_mut()).map(step).sum();
    }
    let _ = parallel;
    x.iter().zip(labels.iter_mut()).zip(d2.iter_mut()).map(step).sum()
}

/// Σ w·x and Σ w per cluster (in fixed chunks, reduced in order: deterministic).
fn weighted_sums(x: &[[f64; 3]], w: &[f64], labels: &[u32], k: usize, parallel: bool) -> Vec<[f64; 4]> {
    let parts = map_chunks(x.len(), parallel, |r| {
        let mut sum = vec![[0.0f64; 4]; k];
        for ((p, &wi), &l) in x[r.clone()].iter().zip(&w[r.clone()]).zip(&labels[r]) {
            let s = &mut sum[l as usize];
            s[0] += wi * p[0];
            s[1] += wi * p[1];
            s[2] += wi * p[2];
            s[3] += wi;
        }
        sum
    });
    let mut total = vec![[0.0f64; 4]; k];
    for part in parts {
        for (t, p) in total.iter_mut().zip(part) {
            for a in 0..4 {
                t[a] += p[a];
            }
        }
    }
    total
}
