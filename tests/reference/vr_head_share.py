"""How much of a gaze shift do real heads take, in pitch and in yaw? On the VR café sessions
(real head and eye tracking): per half second, the median head pitch (yaw) and the median
pitch (yaw) of the direction from the head to the eye-hit point; least squares of the head's
on the eyes' gives the head's share (the slope of `c + g·e`). Prints it per session
(docs/evaluation.md, "A least tilt share"; meeting mode's fit bounds the tilt share below by it).

    .venv/bin/python tests/reference/vr_head_share.py ../shared/data/vr_cafe   # numpy, pandas, scipy

Frames whose ray was the head's own (`head_ray` 1) and frames without a pose or a hit are left
out. Yaw is about the world's z, measured about the session's mean eye yaw (the walking
session's turns round the room lower its yaw share).
"""
import sys
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.spatial.transform import Rotation


def wrap_deg(a):
    return (a + 180.0) % 360.0 - 180.0


def shares(session: Path) -> tuple[int, float, float]:
    """(half-second bins, tilt share, yaw share) of one session."""
    m = pd.read_csv(session / "poses.csv").merge(pd.read_csv(session / "eyehits.csv"), on="timestamp_ns")
    m = m.dropna(subset=["x", "qx", "hx"])
    m = m[m.head_ray == 0]
    sight = Rotation.from_quat(m[["qx", "qy", "qz", "qw"]].to_numpy()).apply([0.0, 0.0, 1.0])  # optical: +z
    eye = m[["hx", "hy", "hz"]].to_numpy() - m[["x", "y", "z"]].to_numpy()
    eye /= np.linalg.norm(eye, axis=1)[:, None]
    angles = pd.DataFrame(
        {
            "bin": m.timestamp_ns.to_numpy() // 500_000_000,
            "head_pitch": np.degrees(np.arcsin(np.clip(sight[:, 2], -1, 1))),
            "eye_pitch": np.degrees(np.arcsin(np.clip(eye[:, 2], -1, 1))),
            "head_yaw": np.degrees(np.arctan2(sight[:, 1], sight[:, 0])),
            "eye_yaw": np.degrees(np.arctan2(eye[:, 1], eye[:, 0])),
        }
    )
    b = angles.groupby("bin").median()
    tilt = np.polyfit(b.eye_pitch, b.head_pitch, 1)[0]
    mean = b.eye_yaw.mean()
    yaw = np.polyfit(wrap_deg(b.eye_yaw - mean), wrap_deg(b.head_yaw - mean), 1)[0]
    return len(b), tilt, yaw


def main() -> None:
    root = Path(sys.argv[1] if len(sys.argv) > 1 else "../shared/data/vr_cafe")
    if not root.is_dir():
        print(f"skipped: {root} is absent")
        return
    print("| session | half-second bins | tilt share | yaw share |\n|---|---|---|---|")
    for session in sorted((root / "sessions").iterdir()):
        n, tilt, yaw = shares(session)
        print(f"| {session.name} | {n} | {tilt:.2f} | {yaw:.2f} |")


if __name__ == "__main__":
    main()
