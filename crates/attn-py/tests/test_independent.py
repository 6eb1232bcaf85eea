"""attn on a scene from an independent generator (tests/reference/workbench_scene.py: issue 10's
workbench, written without attn's simulator), run as a user would run it: `attn run` on the
files, `attn eval` against the generator's labels. The floor is far below what the defaults
score (0.96 on both, docs/evaluation.md, "An independent workbench") and far above what the
first defaults scored on such scenes (0.24–0.38): it fails if the method stops generalising
to a head that turns fully onto small objects on a densely scanned desk, or if the OpenFace
conventions drift from OpenFace's."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import REPO

GENERATOR = REPO / "tests" / "reference" / "workbench_scene.py"
KAPPA_FLOOR = 0.85


def kappa_of(attn_bin: Path, out: Path, poses: list[str]) -> float:
    subprocess.run(
        [str(attn_bin), "-q", "run", *poses, "--scene", str(out / "scene.ply"), "--targets", str(out / "targets.json"),
         "--train-seconds", "60", "--no-viz", "--no-pictures", "--out", str(out / "run")],
        check=True, stdout=subprocess.DEVNULL,
    )
    report = subprocess.run(
        [str(attn_bin), "eval", "--track", str(out / "run" / "track.csv"), "--labels", str(out / "labels.csv"),
         "--skip-seconds", "60", "--json"],
        check=True, capture_output=True, text=True,
    )
    return json.loads(report.stdout)["kappa_valid"]


@pytest.mark.parametrize("openface", [False, True], ids=["pose table", "OpenFace CSV"])
def test_the_defaults_track_an_independent_workbench(tmp_path: Path, attn_bin: Path, openface: bool) -> None:
    out = tmp_path / "workbench"
    subprocess.run(
        [sys.executable, str(GENERATOR), "2", str(out), "--minutes", "2.5", *(["--openface"] if openface else [])],
        check=True,
    )
    if openface:
        poses = ["--poses", str(out / "openface.csv"), "--camera-pose", str(out / "camera.json")]
    else:
        poses = ["--poses", str(out / "poses.csv")]
    kappa = kappa_of(attn_bin, out, poses)
    print(f"workbench seed 2 ({'OpenFace' if openface else 'pose table'}): κ {kappa:.3f} on valid poses after 60 s")
    assert kappa >= KAPPA_FLOOR
