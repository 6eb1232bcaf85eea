"""How much of the VR café's labels can a head-pose rule recover, given the eyes' offsets from
the labels themselves? An optimistic ceiling for any unsupervised head–eye calibration
(docs/evaluation.md, "Real people: the VR café").

    .venv/bin/python tests/reference/vr_ceiling.py ../shared/data/vr_cafe

Per session, with the labels (which no attn run sees):
- the eyes' yaw and pitch are fitted as linear in the head's (least squares over the frames
  labelled with a target, towards the target box's centre): the head–eye model that best
  explains where the eyes went, one per session, as attn's calibration has;
- each frame's eye ray picks the target box whose outline (the box's half-diagonal, shrunk by
  0.7 towards its centre) passes nearest in angle; `none` beyond a gap chosen per session
  from 0°–6° to maximise κ;
- a 0.3 s median filter over the labels' codes, like attn's HMM suppressing glances.
Prints Cohen's κ per session after the first 60 s (scikit-learn), as `attn eval
--skip-seconds 60` scores, and the mean.
"""
import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.ndimage import median_filter
from scipy.spatial.transform import Rotation
from sklearn.metrics import cohen_kappa_score


def angles(v):
    v = v / np.linalg.norm(v, axis=-1, keepdims=True)
    return np.arctan2(v[..., 1], v[..., 0]), np.arcsin(np.clip(v[..., 2], -1, 1))


def wrap(a):
    return np.angle(np.exp(1j * a))


def session(root: Path, sid: str, names, centres, half):
    poses = pd.read_csv(root / "sessions" / sid / "poses.csv")
    labels = pd.read_csv(root / "sessions" / sid / "labels.csv")
    d = poses.merge(labels, on="timestamp_ns").dropna()
    d = d[d.pose_valid == 1].reset_index(drop=True)
    late = (d.timestamp_ns > d.timestamp_ns.min() + 60e9).to_numpy()
    # the pose tables are in optical axes: the head's line of sight is R·ẑ
    sight = Rotation.from_quat(d[["qx", "qy", "qz", "qw"]].to_numpy()).apply([0, 0, 1])
    head_yaw, head_pitch = angles(sight)
    eye = d[["x", "y", "z"]].to_numpy()
    looked = (d.target != "none").to_numpy()
    index = np.array([names.index(n) if n != "none" else 0 for n in d.target])
    target_yaw, target_pitch = angles(centres[index] - eye)
    rest = np.angle(np.mean(np.exp(1j * head_yaw)))
    a = np.column_stack([np.ones(looked.sum()), wrap(head_yaw[looked] - rest)])
    cy = np.linalg.lstsq(a, wrap(target_yaw[looked] - rest), rcond=None)[0]
    a = np.column_stack([np.ones(looked.sum()), head_pitch[looked]])
    cp = np.linalg.lstsq(a, target_pitch[looked], rcond=None)[0]
    ey = rest + cy[0] + cy[1] * wrap(head_yaw - rest)
    ep = cp[0] + cp[1] * head_pitch
    ray = np.stack([np.cos(ep) * np.cos(ey), np.cos(ep) * np.sin(ey), np.sin(ep)], axis=1)
    to = centres[None] - eye[:, None]
    dist = np.linalg.norm(to, axis=2)
    cos = np.einsum("nkc,nc->nk", to / dist[..., None], ray)
    radius = np.arcsin(np.clip(np.linalg.norm(half, axis=1)[None] / np.maximum(dist, 1e-6), 0, 1)) * 0.7
    gap = np.maximum(np.arccos(np.clip(cos, -1, 1)) - radius, 0)
    best, nearest = gap.argmin(axis=1), gap.min(axis=1)
    truth = d.target.to_numpy()
    scores = []
    for threshold in [0.0, 0.5, 1, 2, 3, 4, 6]:
        predicted = np.where(nearest <= np.radians(threshold), np.array(names)[best], "none")
        codes, vocabulary = pd.factorize(np.concatenate([predicted, truth]))
        smoothed = vocabulary[median_filter(codes[: len(predicted)], size=21, mode="nearest")]
        scores.append((cohen_kappa_score(truth[late], smoothed[late]), threshold))
    kappa, threshold = max(scores)
    print(f"{sid}: κ {kappa:.3f} (none beyond {threshold}°; yaw share {1 / cy[1]:.2f}, "
          f"pitch share {1 / cp[1]:.2f}, eyes {np.degrees(cp[0]):+.1f}° in pitch)")
    return kappa


def main():
    root = Path(sys.argv[1] if len(sys.argv) > 1 else "../shared/data/vr_cafe")
    targets = json.loads((root / "targets.json").read_text())["targets"]
    names = [t["name"] for t in targets]
    centres = np.array([t["box"]["center"] for t in targets])
    half = np.array([np.array(t["box"]["size"]) / 2 for t in targets])
    sessions = sorted(p.name for p in (root / "sessions").iterdir())
    kappas = [session(root, s, names, centres, half) for s in sessions]
    print(f"mean κ {np.mean(kappas):.3f} over {len(kappas)} sessions")


if __name__ == "__main__":
    main()
