"""An independent implementation of Veronese et al.'s pipeline in numpy + scikit-learn, to compare
with `attn run --paper` on the same files (docs/evaluation.md, "The paper's configuration").

    python -m venv .venv && .venv/bin/pip install numpy scikit-learn target/wheels/attn-*.whl
    .venv/bin/python tests/reference/paper_reference.py SIM_DIR [SIM_DIR ...]

SIM_DIR is what `attn simulate` wrote (poses.mcap, scene.ply, targets.json, labels.csv). attn
is used only to read the pose log and the cloud (attn.read_poses, attn.read_cloud); the
attention kernel, the map, the mixture, the naming and the tracker are written here from the
paper, with the same parameters as `--paper`:
- field of view: a 60° × 60° pyramid, near 0.05 m, far 5 m; Gaussian kernel (eq. 1) with
  σ = z·tan(α / 2τ), τ = 8, normalised by 1 / (2π σx σy);
- the cumulative map over the first 60 s (eq. 3);
- the mixture: scikit-learn's GaussianMixture (full covariances, k-means init, seed 0) on
  20,000 points resampled with probability ∝ attention, K = 2..8 by BIC;
- naming: a component takes the name of the target holding the largest share of its
  responsibility-weighted attention mass, if that share is above 30 %; otherwise `none`;
- tracking: eq. 15 with raw evidence, s_j = Σ_i v_i log N(x_i | μ_j, Σ_j) + log π_j, argmax.
Prints, per directory, Cohen's κ on frames with a valid pose after the 60 s training window
(scikit-learn's cohen_kappa_score), as `attn eval --skip-seconds 60` scores.
"""
import csv
import json
import pathlib
import sys

import attn
import numpy as np
from scipy.special import logsumexp
from sklearn.metrics import cohen_kappa_score
from sklearn.mixture import GaussianMixture

TAU, APERTURE, NEAR, FAR, TRAIN_S = 8.0, np.radians(60.0), 0.05, 5.0, 60.0


def quat_to_matrix(q):
    x, y, z, w = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def attention(points, position, orientation):
    """Eq. 1 for every point (0 outside the pyramid): the head frame has +z forward, +y down."""
    q = (points - position) @ quat_to_matrix(orientation)  # world → head: Rᵀ (p − e)
    x, y, z = q[:, 0], q[:, 1], q[:, 2]
    half = np.tan(APERTURE / 2)
    inside = (z >= NEAR) & (z <= FAR) & (np.abs(x) <= z * half) & (np.abs(y) <= z * half)
    s = z * np.tan(APERTURE / (2 * TAU))
    with np.errstate(divide="ignore", invalid="ignore"):
        v = np.exp(-0.5 * ((x / s) ** 2 + (y / s) ** 2)) / (2 * np.pi * s * s)
    return np.where(inside, v, 0.0)


def inside(target, points):
    if "sphere" in target:
        c, r = np.array(target["sphere"]["center"]), target["sphere"]["radius"]
        return np.linalg.norm(points - c, axis=1) <= r
    b = target["box"]
    c, size = np.array(b["center"]), np.array(b["size"])
    rot = quat_to_matrix(b.get("rotation_xyzw", [0.0, 0.0, 0.0, 1.0]))
    local = (points - c) @ rot
    return np.all(np.abs(local) <= size / 2, axis=1)


def run(sim):
    sim = pathlib.Path(sim)
    poses = attn.read_poses(str(sim / "poses.mcap"))
    points = attn.read_cloud(str(sim / "scene.ply")).astype(np.float64)
    targets = json.loads((sim / "targets.json").read_text())["targets"]
    t = poses["timestamp_ns"]
    valid = poses["valid"]
    train = valid & (t < t[0] + int(TRAIN_S * 1e9))
    amap = np.zeros(len(points))
    for i in np.flatnonzero(train):
        amap += attention(points, poses["position"][i], poses["orientation"][i])
    rng = np.random.RandomState(0)
    attended = amap > 0
    sample = rng.choice(np.flatnonzero(attended), size=20000, p=amap[attended] / amap[attended].sum())
    x = points[sample]
    fits = [GaussianMixture(k, covariance_type="full", random_state=0).fit(x) for k in range(2, 9)]
    gmm = min(fits, key=lambda g: g.bic(x))
    # naming by the share of each component's attention mass inside each target
    resp = gmm.predict_proba(points[attended]) * amap[attended][:, None]
    masks = np.array([inside(tg, points[attended]) for tg in targets])  # targets × points
    share = (masks @ resp) / resp.sum(axis=0)  # targets × components
    names = [targets[share[:, j].argmax()]["name"] if share[:, j].max() > 0.3 else "none" for j in range(gmm.n_components)]
    # eq. 15, raw evidence: one log-density table ℓ_ij for the whole log
    ell = np.stack(
        [
            -0.5 * np.einsum("ni,ij,nj->n", points - m, np.linalg.inv(c), points - m)
            - 0.5 * np.log(np.linalg.det(2 * np.pi * c))
            for m, c in zip(gmm.means_, gmm.covariances_)
        ],
        axis=1,
    )
    predicted = {}
    for i in np.flatnonzero(valid):
        v = attention(points, poses["position"][i], poses["orientation"][i])
        if v.sum() <= 0:
            predicted[int(t[i])] = "none"
            continue
        s = v @ ell + np.log(gmm.weights_)
        predicted[int(t[i])] = names[int(np.argmax(s - logsumexp(s)))]
    truth, guess = [], []
    with open(sim / "labels.csv") as f:
        rows = list(csv.DictReader(f))
    start = int(rows[0]["timestamp_ns"]) + int(TRAIN_S * 1e9)
    for r in rows:
        ts = int(r["timestamp_ns"])
        if ts < start or r["pose_valid"] not in ("1", "true"):
            continue
        truth.append(r["target"])
        guess.append(predicted.get(ts, "none"))
    return cohen_kappa_score(truth, guess), gmm.n_components, names


if __name__ == "__main__":
    for d in sys.argv[1:]:
        kappa, k, names = run(d)
        print(f"{d}: κ {kappa:.3f} (K = {k}: {', '.join(names)})")
