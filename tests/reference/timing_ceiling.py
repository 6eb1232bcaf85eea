"""How much of attn's error on a draw is the timing of the label switches? For each directory
(labels.csv beside a track, RUN/track.csv), the track is shifted by a whole number of frames,
from -10 to +10, and the shift that fits the labels best is kept: what a tracker that knew
this person's eye–head latency (when the eyes land on the next target, against when the head
starts to turn) could gain by that knowledge alone (docs/evaluation.md, "What the failures
are"). Frames are scored as `attn eval --skip-seconds 60` does: valid poses after 60 s, a
frame without a track row counted as `none`.

    attn simulate --preset family --seed 3 --minutes 4 --out f3
    attn run --no-gmm --poses f3/poses.mcap --scene f3/scene.ply --targets f3/targets.json --out f3/run
    python3 tests/reference/timing_ceiling.py f3 [more directories...]    # needs numpy, pandas, scikit-learn

Also splits each draw's wrong frames by where they lie: within 0.5 s of a label change, or not.
"""
import sys
from pathlib import Path

import numpy as np
import pandas as pd
from sklearn.metrics import cohen_kappa_score

MAX_SHIFT = 10  # frames either way


def draw(directory: Path, run: str = "run"):
    labels = pd.read_csv(directory / "labels.csv")
    track = pd.read_csv(directory / run / "track.csv", usecols=["timestamp_ns", "target"])
    m = labels.merge(track, on="timestamp_ns", how="left", suffixes=("", "_track"))
    tracked = m.target_track.fillna("none").to_numpy()
    truth = m.target.to_numpy()
    t = (m.timestamp_ns.to_numpy() - m.timestamp_ns.iloc[0]) / 1e9
    valid = m.pose_valid.astype(str).str.lower().isin(["1", "true"]).to_numpy()
    scored = np.flatnonzero((t >= 60) & valid)
    scored = scored[(scored >= MAX_SHIFT) & (scored < len(truth) - MAX_SHIFT)]
    changes = t[np.flatnonzero(truth[1:] != truth[:-1]) + 1]
    wrong = truth[scored] != tracked[scored]
    near = np.array([np.abs(changes - x).min() < 0.5 if len(changes) else False for x in t[scored]])
    failure = lambda shift: (truth[scored] != tracked[scored + shift]).mean()
    best = min(range(-MAX_SHIFT, MAX_SHIFT + 1), key=failure)
    return {
        "failure": failure(0),
        "near_change": (wrong & near).mean(),
        "best_shift": best,
        "best_failure": failure(best),
        "kappa": cohen_kappa_score(truth[scored], tracked[scored]),
        "best_kappa": cohen_kappa_score(truth[scored], tracked[scored + best]),
    }


def main():
    rows = []
    for d in sys.argv[1:]:
        r = draw(Path(d))
        rows.append(r)
        print(
            f"{d}: failure {100 * r['failure']:.1f} % ({100 * r['near_change']:.1f} % within 0.5 s of a label change), "
            f"{100 * r['best_failure']:.1f} % shifted by {r['best_shift']:+d} frames; κ {r['kappa']:.3f} → {r['best_kappa']:.3f}"
        )
    mean = lambda k: np.mean([r[k] for r in rows])
    print(
        f"mean over {len(rows)}: failure {100 * mean('failure'):.2f} % ({100 * mean('near_change'):.2f} % near a change), "
        f"{100 * mean('best_failure'):.2f} % at each draw's best shift; κ {mean('kappa'):.3f} → {mean('best_kappa'):.3f}"
    )


if __name__ == "__main__":
    main()
