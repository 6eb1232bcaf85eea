"""Compare attn's weighted GMM fit with scikit-learn's on the same data.

    cargo run --release -p attn-core --example gmm_vs_sklearn -- target/gmm_vs_sklearn
    python scripts/gmm_vs_sklearn.py target/gmm_vs_sklearn

scikit-learn cannot weight samples, so (as a user would) it fits n points resampled with
probability ∝ w. Both models are then scored on the weighted data: the weighted mean
log-likelihood Σ w log p(x) / Σ w (higher is better).
"""
import json
import pathlib
import sys
import time

import numpy as np
import sklearn
from sklearn.mixture import GaussianMixture
from sklearn.mixture._gaussian_mixture import _compute_precision_cholesky

d = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "target/gmm_vs_sklearn")
print(f"sklearn {sklearn.__version__}, numpy {np.__version__}")
print("| K | n | attn n_init | attn s | attn iter | attn LL | sklearn s | sklearn iter | sklearn LL | speed-up |")
print("|---|---|---|---|---|---|---|---|---|---|")
for size in ["100k", "1m"]:
    for k in [3, 8]:
        raw = np.fromfile(d / f"data_k{k}_{size}.f32", dtype="<f4").reshape(-1, 4).astype(np.float64)
        x, w = raw[:, :3], raw[:, 3]
        rng = np.random.default_rng(0)
        sample = x[rng.choice(len(x), size=len(x), replace=True, p=w / w.sum())]
        t = time.perf_counter()
        gm = GaussianMixture(n_components=k, covariance_type="full", tol=1e-3, max_iter=100, random_state=0).fit(sample)
        sk_s = time.perf_counter() - t
        for n_init in [1, 3]:
          ours = json.loads((d / f"attn_k{k}_{size}_init{n_init}.json").read_text())
          a = GaussianMixture(n_components=k, covariance_type="full")
          comps = ours["model"]["components"]
          a.weights_ = np.array([c["weight"] for c in comps])
          a.weights_ /= a.weights_.sum()
          a.means_ = np.array([c["mean"] for c in comps])
          a.covariances_ = np.array([c["covariance"] for c in comps])
          a.precisions_cholesky_ = _compute_precision_cholesky(a.covariances_, "full")
          ll = lambda m: float(np.sum(w * m.score_samples(x)) / w.sum())
          print(
              f"| {k} | {size} | {n_init} | {ours['seconds']:.2f} | {ours['model']['report']['iterations']} | {ll(a):.4f} "
              f"| {sk_s:.2f} | {gm.n_iter_} | {ll(gm):.4f} | {sk_s / ours['seconds']:.0f}× |"
          )
