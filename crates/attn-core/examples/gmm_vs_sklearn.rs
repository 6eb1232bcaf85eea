//! Fits the weighted GMM on the benchmark's weighted-blob datasets and writes the data and the
//! models for `scripts/gmm_vs_sklearn.py`, which fits scikit-learn on the same data (resampled
//! ∝ w) and compares time and weighted log-likelihood.
//!
//! `cargo run --release -p attn-core --example gmm_vs_sklearn -- DIR`
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::io::Write;
use std::time::Instant;

use attn_core::{Components, GmmParams, fit_gmm};
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64;

/// The same generator as `benches/tracker.rs`.
fn weighted_blobs(n: usize, k_true: usize, seed: u64) -> (Vec<[f32; 3]>, Vec<f32>) {
    let mut rng = Pcg64::seed_from_u64(seed);
    let unit = Normal::new(0.0f32, 1.0).unwrap();
    let centers: Vec<[f32; 3]> = (0..k_true)
        .map(|_| [rng.random_range(-1.5..1.5), rng.random_range(-1.5..1.5), rng.random_range(0.3..1.7)])
        .collect();
    let scales: Vec<[f32; 3]> = (0..k_true)
        .map(|_| [rng.random_range(0.03..0.2), rng.random_range(0.03..0.2), rng.random_range(0.03..0.2)])
        .collect();
    let mut pts = Vec::with_capacity(n);
    let mut w = Vec::with_capacity(n);
    for i in 0..n {
        let j = i % k_true;
        let p = [0, 1, 2].map(|a| centers[j][a] + scales[j][a] * unit.sample(&mut rng));
        let d2: f32 = (0..3).map(|a| ((p[a] - centers[j][a]) / scales[j][a]).powi(2)).sum();
        pts.push(p);
        w.push((-0.25 * d2).exp() * (1.0 + j as f32));
    }
    (pts, w)
}

fn main() {
    let dir = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "target/gmm_vs_sklearn".into()));
    std::fs::create_dir_all(&dir).unwrap();
    for (n, size) in [(100_000usize, "100k"), (1_000_000, "1m")] {
        for k in [3usize, 8] {
            let (pts, w) = weighted_blobs(n, k, 1);
            let mut f =
                std::io::BufWriter::new(std::fs::File::create(dir.join(format!("data_k{k}_{size}.f32"))).unwrap());
            for (p, wi) in pts.iter().zip(&w) {
                for v in [p[0], p[1], p[2], *wi] {
                    f.write_all(&v.to_le_bytes()).unwrap();
                }
            }
            for n_init in [1usize, 3] {
                let params = GmmParams::new(Components::Fixed(k)).tolerance(1e-3).max_iterations(100).n_init(n_init);
                let start = Instant::now();
                let model = fit_gmm(&pts, &w, &params).unwrap();
                let seconds = start.elapsed().as_secs_f64();
                let mean_ll = model.report.log_likelihood / model.report.n_points as f64;
                println!(
                    "attn k={k} n={size} n_init={n_init}: {seconds:.3} s, {} iterations, weighted mean LL {mean_ll:.5}",
                    model.report.iterations
                );
                let out = serde_json::json!({ "seconds": seconds, "model": model });
                std::fs::write(
                    dir.join(format!("attn_k{k}_{size}_init{n_init}.json")),
                    serde_json::to_string(&out).unwrap(),
                )
                .unwrap();
            }
        }
    }
}
