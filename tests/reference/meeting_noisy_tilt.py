"""Does meeting mode's tilt (`--tilt true`, the default) hurt where the head's tilt is nearly
useless, as issue 13 warns real data's is? For each seed: `attn simulate --preset meeting`, then
a copy of its pose table whose every head is pitched about its own x axis (optical axes: x
right) by a drift (AR(1) at 0.98 per frame, stationary standard deviation SD degrees) plus white
noise of SD/2; `attn meeting` with `--tilt true` and `--tilt false` on both tables, each scored by
`attn eval` (κ and accuracy on the frames with a pose). Prints a markdown table
(docs/evaluation.md, "Tilt that is nearly useless").

    python3 tests/reference/meeting_noisy_tilt.py --attn target/release/attn --seeds 2001-2008 --sd 15 \\
        --work /tmp/noisy_tilt    # needs numpy, pandas, scipy
"""
import argparse
import json
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.spatial.transform import Rotation


def pitch_noise(src: Path, dst: Path, sd: float, seed: int) -> None:
    rng = np.random.default_rng(seed)
    poses = pd.read_csv(src, dtype={"timestamp_ns": np.int64})
    q = poses[["qx", "qy", "qz", "qw"]].to_numpy()
    valid = np.isfinite(q).all(axis=1) & ((q**2).sum(axis=1) > 0.5)
    out = poses.copy()
    for _, rows in poses[valid].groupby("person").groups.items():
        rows = np.array(sorted(rows, key=lambda i: poses.timestamp_ns[i]))
        n, a = len(rows), 0.98
        drift = np.zeros(n)
        for k in range(1, n):
            drift[k] = a * drift[k - 1] + rng.normal(0.0, sd * np.sqrt(1.0 - a * a))
        pitch = np.radians(drift + rng.normal(0.0, sd / 2.0, n))
        # right-multiplied: a rotation about the head's own x axis
        turned = Rotation.from_quat(q[rows]) * Rotation.from_rotvec(np.c_[pitch, np.zeros(n), np.zeros(n)])
        out.loc[rows, ["qx", "qy", "qz", "qw"]] = turned.as_quat()
    out.to_csv(dst, index=False, float_format="%.9g")


def score(attn: str, draw: Path, poses: str, tilt: str) -> tuple[float, float]:
    out = draw / f"{poses}_tilt_{tilt}"
    subprocess.run(
        [attn, "meeting", "--poses", str(draw / f"{poses}.csv"), "--targets", str(draw / "targets.json"),
         "--tilt", tilt, "--no-viz", "--no-pictures", "--out", str(out)],
        check=True, capture_output=True)
    report = subprocess.run(
        [attn, "eval", "--track", str(out / "track.csv"), "--labels", str(draw / "labels.csv"), "--json"],
        check=True, capture_output=True, text=True)
    result = json.loads(report.stdout)
    return result["kappa_valid"], result["accuracy_valid"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--attn", default="target/release/attn")
    parser.add_argument("--seeds", default="2001-2008", help="FIRST-LAST")
    parser.add_argument("--sd", type=float, default=15.0, help="the tilt drift's standard deviation, degrees")
    parser.add_argument("--minutes", default="4")
    parser.add_argument("--work", type=Path, default=Path("noisy_tilt"))
    args = parser.parse_args()
    first, last = (int(s) for s in args.seeds.split("-"))
    columns = [("poses", "true"), ("poses", "false"), ("noisy", "true"), ("noisy", "false")]
    print("| seed | tilt true | tilt false | noisy tilt, tilt true | noisy tilt, tilt false |")
    print("|---|---|---|---|---|")
    totals = np.zeros((len(columns), 2))
    for seed in range(first, last + 1):
        draw = args.work / f"meeting_{seed}"
        subprocess.run(
            [args.attn, "simulate", "--preset", "meeting", "--seed", str(seed), "--minutes", args.minutes,
             "--out", str(draw)],
            check=True, capture_output=True)
        pitch_noise(draw / "poses.csv", draw / "noisy.csv", args.sd, seed)
        scores = [score(args.attn, draw, poses, tilt) for poses, tilt in columns]
        totals += np.array(scores)
        print(f"| {seed} | " + " | ".join(f"{k:.3f} / {a:.3f}" for k, a in scores) + " |")
    mean = totals / (last - first + 1)
    print("| mean | " + " | ".join(f"{k:.3f} / {a:.3f}" for k, a in mean) + " |")


if __name__ == "__main__":
    main()
