"""An independent implementation of Veronese et al.'s pipeline in numpy + scikit-learn, to compare
with `attn run --paper` on the same files (docs/evaluation.md, "The paper's configuration").

    python -m venv .venv && .venv/bin/pip install numpy scipy scikit-learn target/wheels/attn-*.whl
    .venv/bin/python tests/reference/paper_reference.py [--seeds N] SIM_DIR [SIM_DIR ...]

SIM_DIR is what `attn simulate` wrote (poses.mcap, scene.ply, targets.json, labels.csv), or a
directory with poses.csv in its place (tests/reference/workbench_scene.py). attn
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
(scikit-learn's cohen_kappa_score), as `attn eval --skip-seconds 60` scores. `--seeds N` (first)
fits N random states (0..N-1: the resampling and the mixture's initialisation) and tracks them
in one pass, to show how far the method's own randomness moves κ.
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
    """Eq. 1 for every point (0 outside the pyramid), in the paper's camera axes (+z forward, +x
    right, +y down). `orientation` is in REP 103 head axes, as attn.read_poses returns it (+x
    forward, +y left, +z up)."""
    q = (points - position) @ quat_to_matrix(orientation)  # world → head: Rᵀ (p − e)
    x, y, z = -q[:, 1], -q[:, 2], q[:, 0]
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


def fit(points, amap, attended, targets, seed):
    """The mixture of one random state (the resampling and scikit-learn's initialisation), its
    components' names, and its log-density table ℓ_ij over the whole cloud."""
    rng = np.random.RandomState(seed)
    sample = rng.choice(np.flatnonzero(attended), size=20000, p=amap[attended] / amap[attended].sum())
    x = points[sample]
    fits = [GaussianMixture(k, covariance_type="full", random_state=seed).fit(x) for k in range(2, 9)]
    gmm = min(fits, key=lambda g: g.bic(x))
    # naming by the share of each component's attention mass inside each target
    resp = gmm.predict_proba(points[attended]) * amap[attended][:, None]
    masks = np.array([inside(tg, points[attended]) for tg in targets])  # targets × points
    share = (masks @ resp) / resp.sum(axis=0)  # targets × components
    names = [targets[share[:, j].argmax()]["name"] if share[:, j].max() > 0.3 else "none" for j in range(gmm.n_components)]
    ell = np.stack(
        [
            -0.5 * np.einsum("ni,ij,nj->n", points - m, np.linalg.inv(c), points - m)
            - 0.5 * np.log(np.linalg.det(2 * np.pi * c))
            for m, c in zip(gmm.means_, gmm.covariances_)
        ],
        axis=1,
    )
    return gmm, names, ell


def run(sim, seeds):
    """κ of the pipeline on one directory, for each random state in `seeds`."""
    sim = pathlib.Path(sim)
    log = sim / "poses.mcap"
    poses = attn.read_poses(str(log if log.exists() else sim / "poses.csv"))
    points = attn.read_cloud(str(sim / "scene.ply")).astype(np.float64)
    targets = json.loads((sim / "targets.json").read_text())["targets"]
    assert poses["head_axes"] == "rep103", poses["head_axes"]
    t = poses["timestamp_ns"]
    valid = poses["valid"]
    train = valid & (t < t[0] + int(TRAIN_S * 1e9))
    amap = np.zeros(len(points))
    for i in np.flatnonzero(train):
        amap += attention(points, poses["position"][i], poses["orientation"][i])
    attended = amap > 0
    models = [fit(points, amap, attended, targets, seed) for seed in seeds]
    # eq. 15, raw evidence, for every model in one pass over the frames
    ell = np.concatenate([m[2] for m in models], axis=1)
    bounds = np.cumsum([0] + [m[0].n_components for m in models])
    predicted = [{} for _ in models]
    for i in np.flatnonzero(valid):
        v = attention(points, poses["position"][i], poses["orientation"][i])
        if v.sum() <= 0:
            for p in predicted:
                p[int(t[i])] = "none"
            continue
        scores = v @ ell
        for (gmm, names, _), p, a, b in zip(models, predicted, bounds[:-1], bounds[1:]):
            s = scores[a:b] + np.log(gmm.weights_)
            p[int(t[i])] = names[int(np.argmax(s - logsumexp(s)))]
    with open(sim / "labels.csv") as f:
        rows = list(csv.DictReader(f))
    start = int(rows[0]["timestamp_ns"]) + int(TRAIN_S * 1e9)
    scored = [r for r in rows if int(r["timestamp_ns"]) >= start and r["pose_valid"] in ("1", "true")]
    truth = [r["target"] for r in scored]
    results = []
    for (gmm, names, _), p in zip(models, predicted):
        guess = [p.get(int(r["timestamp_ns"]), "none") for r in scored]
        results.append((cohen_kappa_score(truth, guess), gmm.n_components, names))
    return results


if __name__ == "__main__":
    # --seeds N: the random states 0..N-1 (the resampling and the mixture's initialisation)
    args = sys.argv[1:]
    seeds = [0]
    if args[:1] == ["--seeds"]:
        seeds, args = list(range(int(args[1]))), args[2:]
    for d in args:
        results = run(d, seeds)
        for seed, (kappa, k, names) in zip(seeds, results):
            label = d if len(seeds) == 1 else f"{d} (random state {seed})"
            print(f"{label}: κ {kappa:.3f} (K = {k}: {', '.join(names)})")
        if len(seeds) > 1:
            kappas = [r[0] for r in results]
            print(f"{d}: κ mean {np.mean(kappas):.3f}, min {min(kappas):.3f}, max {max(kappas):.3f} over {len(seeds)} random states")
