"""Reference values for attn's weighted GMM, from scikit-learn's GaussianMixture.

Writes gmm_sklearn.json next to this file; crates/attn-core/tests/gmm.rs reads it.

    python -m venv .venv && .venv/bin/pip install scikit-learn numpy
    .venv/bin/python tests/reference/gmm_sklearn.py

Two cases, both started from the same explicit parameters (weights_init, means_init,
precisions_init) so that the two EMs iterate from one point to one fixed point:
- "unit": 300 points from three 3-D blobs, every weight 1;
- "repeated": 150 points with integer weights 1..3; sklearn fits the data with each point
  repeated w times, attn fits the weighted points.
"""
import json
import pathlib

import numpy as np
import sklearn
from sklearn.mixture import GaussianMixture

rng = np.random.RandomState(0)


def blobs(n):
    centers = np.array([[0.0, 0.0, 0.0], [1.0, 0.2, 0.1], [0.3, 1.1, -0.2]])
    scales = np.array([[0.10, 0.20, 0.05], [0.15, 0.08, 0.12], [0.07, 0.07, 0.20]])
    x = np.concatenate([c + s * rng.randn(n // 3, 3) for c, s in zip(centers, scales)])
    return x


def start():
    weights = np.array([0.3, 0.3, 0.4])
    means = np.array([[0.1, 0.1, 0.0], [0.8, 0.1, 0.0], [0.2, 0.9, 0.0]])
    covs = np.array([np.eye(3) * 0.05, np.eye(3) * 0.04, np.eye(3) * 0.06])
    return weights, means, covs


def fit(x):
    weights, means, covs = start()
    gm = GaussianMixture(
        n_components=3,
        covariance_type="full",
        tol=1e-12,
        max_iter=2000,
        reg_covar=1e-6,
        weights_init=weights,
        means_init=means,
        precisions_init=np.linalg.inv(covs),
    ).fit(x)
    assert gm.converged_
    return {
        "weights": gm.weights_.tolist(),
        "means": gm.means_.tolist(),
        "covariances": gm.covariances_.tolist(),
        "mean_log_likelihood": float(gm.score(x)),
        "n_iter": int(gm.n_iter_),
    }


x_unit = blobs(300)
x_w = blobs(150)
w = rng.randint(1, 4, size=len(x_w))
weights, means, covs = start()
out = {
    "generator": "tests/reference/gmm_sklearn.py",
    "sklearn": sklearn.__version__,
    "numpy": np.__version__,
    "start": {"weights": weights.tolist(), "means": means.tolist(), "covariances": covs.tolist()},
    "unit": {"points": x_unit.tolist(), "weights": [1.0] * len(x_unit), "fit": fit(x_unit)},
    "repeated": {"points": x_w.tolist(), "weights": w.astype(float).tolist(), "fit": fit(np.repeat(x_w, w, axis=0))},
}
path = pathlib.Path(__file__).with_name("gmm_sklearn.json")
path.write_text(json.dumps(out) + "\n")
print(f"wrote {path} (sklearn {sklearn.__version__})")
