"""Are real heads path-dependent? On the VR café sessions (real head and eye tracking), per
fixation: least squares of the head's yaw on the eyes' yaw (the torso-relative undershoot,
`c + g·e`), then with the previous fixation's head yaw, then with its eye yaw as well (the
eye-in-head offset carried over). Prints each fit's coefficients and residual scatter per
session (docs/evaluation.md, "An independent meeting").

    .venv/bin/python tests/reference/vr_path_dependence.py ../shared/data/vr_cafe   # numpy, pandas, scipy

A fixation: a run of eye-tracker frames (not the head's own ray) whose eye yaw stays within 3°
of the run's first for at least 0.3 s; its head and eye yaw are the circular means over its
second half, after the head settles. Yaw is about the world's z, about the session's mean.
"""
import sys
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.spatial.transform import Rotation


def wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def fixations(poses: pd.DataFrame, hits: pd.DataFrame) -> np.ndarray:
    """(start s, head yaw, eye yaw) per fixation."""
    q = poses[["qx", "qy", "qz", "qw"]].to_numpy()
    ok = np.isfinite(q).all(axis=1) & (hits.head_ray.to_numpy() == 0) & hits.hx.notna().to_numpy()
    t = poses.timestamp_ns.to_numpy()[ok] * 1e-9
    forward = Rotation.from_quat(q[ok]).apply([0.0, 0.0, 1.0])  # optical head axes: +z the line of sight
    head = np.arctan2(forward[:, 1], forward[:, 0])
    to_hit = hits[["hx", "hy", "hz"]].to_numpy()[ok] - poses[["x", "y", "z"]].to_numpy()[ok]
    eyes = np.arctan2(to_hit[:, 1], to_hit[:, 0])
    out, i = [], 0
    while i < len(t):
        j = i
        while j + 1 < len(t) and abs(wrap(eyes[j + 1] - eyes[i])) < np.radians(3) and t[j + 1] - t[j] < 0.1:
            j += 1
        if t[j] - t[i] >= 0.3:
            late = slice(i + (j - i) // 2, j + 1)
            out.append((t[i], np.angle(np.exp(1j * head[late]).mean()), np.angle(np.exp(1j * eyes[late]).mean())))
        i = j + 1
    return np.array(out)


def main():
    root = Path(sys.argv[1] if len(sys.argv) > 1 else "../shared/data/vr_cafe")
    sessions = sorted(p for p in (root / "sessions").iterdir() if p.is_dir()) if (root / "sessions").is_dir() else []
    if not sessions:
        print(f"skipped: no VR sessions under {root}")
        return
    print("| session | fixations | `c + g·e`: g, sd | + previous head: g, β, sd | + previous head and eyes: g, β_h, β_e, sd |")
    print("|---|---|---|---|---|")
    for s in sessions:
        f = fixations(pd.read_csv(s / "poses.csv"), pd.read_csv(s / "eyehits.csv"))
        mean = np.angle(np.exp(1j * f[:, 1]).mean())
        head, eyes = wrap(f[1:, 1] - mean), wrap(f[1:, 2] - mean)
        head_before, eyes_before = wrap(f[:-1, 1] - mean), wrap(f[:-1, 2] - mean)

        def fit(*regressors):
            x = np.column_stack([np.ones(len(head)), *regressors])
            b, *_ = np.linalg.lstsq(x, head, rcond=None)
            return b[1:], np.degrees((head - x @ b).std())

        (g0,), sd0 = fit(eyes)
        (g1, b1), sd1 = fit(eyes, head_before)
        (g2, bh, be), sd2 = fit(eyes, head_before, eyes_before)
        print(f"| {s.name} | {len(head)} | {g0:.2f}, {sd0:.1f}° | {g1:.2f}, {b1:.2f}, {sd1:.1f}° "
              f"| {g2:.2f}, {bh:.2f}, {be:.2f}, {sd2:.1f}° |")


if __name__ == "__main__":
    main()
