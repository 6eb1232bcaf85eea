"""attn on a scene from an independent generator (tests/reference/workbench_scene.py: issue 10's
workbench, written without attn's simulator), run as a user would run it: `attn run` on the
files, `attn eval` against the generator's labels. The floor is far below what the defaults
score (0.96 on both, docs/evaluation.md, "An independent workbench") and far above what the
first defaults scored on such scenes (0.24–0.38): it fails if the method stops generalising
to a head that turns fully onto small objects on a densely scanned desk, if the OpenFace
conventions drift from OpenFace's, or if attn stops reading a TF chain (world → torso → head,
REP 103 head axes) as another encoder, `mcap-ros2-support`, writes it
(tests/reference/poses_to_tf_mcap.py)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import REPO

GENERATOR = REPO / "tests" / "reference" / "workbench_scene.py"
TF_WRITER = REPO / "tests" / "reference" / "poses_to_tf_mcap.py"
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


@pytest.mark.parametrize("form", ["pose table", "OpenFace CSV", "TF chain"])
def test_the_defaults_track_an_independent_workbench(tmp_path: Path, attn_bin: Path, form: str) -> None:
    out = tmp_path / "workbench"
    openface = form == "OpenFace CSV"
    subprocess.run(
        [sys.executable, str(GENERATOR), "2", str(out), "--minutes", "2.5", *(["--openface"] if openface else [])],
        check=True,
    )
    if openface:
        poses = ["--poses", str(out / "openface.csv"), "--camera-pose", str(out / "camera.json")]
    elif form == "TF chain":
        pytest.importorskip("mcap_ros2", reason="the TF chain is written with mcap-ros2-support")
        subprocess.run([sys.executable, str(TF_WRITER), str(out / "poses.csv"), str(out / "poses_tf.mcap")], check=True)
        poses = ["--poses", str(out / "poses_tf.mcap"), "--frame", "head"]
    else:
        poses = ["--poses", str(out / "poses.csv")]
    kappa = kappa_of(attn_bin, out, poses)
    print(f"workbench seed 2 ({form}): κ {kappa:.3f} on valid poses after 60 s")
    assert kappa >= KAPPA_FLOOR


MEETING_GENERATOR = REPO / "tests" / "reference" / "meeting_scene.py"
MEETING_KAPPA_FLOOR = 0.7


def test_meeting_mode_tracks_an_independent_meeting(tmp_path: Path, attn_bin: Path) -> None:
    """`attn meeting` on tests/reference/meeting_scene.py's seed 7: four people and a robot that
    speaks, each torso turned up to 20° off the table's centre, one head turning about half-way,
    long looks at the robot, looks away from the group, a nearly useless tilt, a clock of 20–25 Hz
    per person and dropouts without rows. The defaults score κ 0.87 there (docs/evaluation.md,
    "An independent meeting"); the head model fitted from starts about the mean pan alone (the
    defaults before 2026-12-22) scored 0.35: two of the four people (κ 0.84 and 0.97 now) had
    their maps shifted by one target and scored κ 0."""
    out = tmp_path / "meeting"
    subprocess.run([sys.executable, str(MEETING_GENERATOR), "7", str(out)], check=True)
    subprocess.run(
        [str(attn_bin), "-q", "meeting", "--poses", str(out / "poses.csv"), "--targets", str(out / "targets.json"),
         "--no-viz", "--no-pictures", "--out", str(out / "run")],
        check=True, stdout=subprocess.DEVNULL,
    )
    report = subprocess.run(
        [str(attn_bin), "eval", "--track", str(out / "run" / "track.csv"), "--labels", str(out / "labels.csv"),
         "--json"],
        check=True, capture_output=True, text=True,
    )
    kappa = json.loads(report.stdout)["kappa_valid"]
    print(f"independent meeting seed 7: κ {kappa:.3f} on frames with a pose")
    assert kappa >= MEETING_KAPPA_FLOOR
