"""attn.Live: poses pushed one at a time give the answers of attn.run on the same poses."""

import csv
import math
import subprocess
from pathlib import Path

import pytest

import attn


@pytest.fixture(scope="module")
def table(tmp_path_factory: pytest.TempPathFactory, attn_bin: Path) -> Path:
    """`attn simulate --preset office --seed 2 --minutes 1.5 --format csv`: poses.csv, scene.ply, targets.json."""
    out = tmp_path_factory.mktemp("live")
    subprocess.run(
        [str(attn_bin), "-q", "simulate", "--preset", "office", "--seed", "2", "--minutes", "1.5", "--format", "csv",
         "--out", str(out)],
        check=True,
    )
    return out


def rows(path: Path):
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            yield ([float(r[k]) for k in "xyz"], [float(r[k]) for k in ("qx", "qy", "qz", "qw")], int(r["timestamp_ns"]))


def test_live_answers_as_the_batch_run(table: Path):
    batch = attn.run(table / "poses.csv", table / "scene.ply", targets=table / "targets.json", no_gmm=True,
                     refit_every=0).track
    live = attn.Live(table / "scene.ply", table / "targets.json")
    assert live.names == [*(n[2:] for n in batch if n.startswith("p_"))]
    assert live.lag_s == pytest.approx(0.7)
    frames = []
    for position, orientation, t in rows(table / "poses.csv"):
        frames += live.push(position, orientation, t)
    # the training window (60 s) and the lag: the first answers come after them, all at once
    assert len(frames) < len(batch["timestamp_ns"])
    frames += live.finish()
    assert len(frames) == len(batch["timestamp_ns"])
    for i, f in enumerate(frames):
        assert f["timestamp_ns"] == batch["timestamp_ns"][i]
        assert f["state"] == batch["state"][i]
        assert (f["target"] or "") == batch["target"][i]
        assert f["confidence"] == batch["confidence"][i]
        for name, p in f["posterior"].items():
            assert p == batch[f"p_{name}"][i]
    assert sum(1 for f in frames if f["target"] not in (None, "none")) > len(frames) / 2


def test_live_without_lag_or_window_answers_each_pose_at_once(table: Path):
    live = attn.Live(table / "scene.ply", table / "targets.json", calibrate_head_eye=False, eye_lead=0.0,
                     settle_speed_deg_s=0.0)
    assert live.lag_s == 0.0
    for position, orientation, t in list(rows(table / "poses.csv"))[:50]:
        (frame,) = live.push(position, orientation, t)
        assert frame["timestamp_ns"] == t
        assert math.isclose(sum(frame["posterior"].values()), 1.0) or frame["state"] != "ok"
    assert live.finish() == []
    # a pose older than the one before is refused, and the stream goes on
    with pytest.raises(ValueError, match="timestamp_ns"):
        live.push([0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 1.0], 5)
    with pytest.raises(TypeError, match="unexpected keyword"):
        attn.Live(table / "scene.ply", table / "targets.json", no_such_option=1)


def test_stream_yields_the_frames_of_push_and_finish(table: Path):
    live = attn.Live(table / "scene.ply", table / "targets.json")
    expected = []
    for position, orientation, t in rows(table / "poses.csv"):
        expected += live.push(position, orientation, t)
    expected += live.finish()
    # from a generator, lazily: the first frames come before the poses run out
    read = 0

    def poses():
        nonlocal read
        for pose in rows(table / "poses.csv"):
            read += 1
            yield pose

    stream = attn.Live(table / "scene.ply", table / "targets.json").stream(poses())
    first = next(stream)
    total = sum(1 for _ in rows(table / "poses.csv"))
    assert read < total
    assert [first, *stream] == expected
    with pytest.raises(TypeError):
        next(attn.Live(table / "scene.ply", table / "targets.json").stream([("not", "a", "pose")]))


def test_live_tracks_a_model_as_the_batch_run(table: Path, tmp_path: Path):
    run = attn.run(table / "poses.csv", table / "scene.ply", targets=table / "targets.json", out=tmp_path / "run")
    model = tmp_path / "run" / "model.json"
    batch = attn.run(table / "poses.csv", table / "scene.ply", targets=table / "targets.json", model=model,
                     refit_every=0).track
    live = attn.Live(table / "scene.ply", table / "targets.json", model=model)
    frames = list(live.stream(rows(table / "poses.csv")))
    assert live.names == [*(n[2:] for n in batch if n.startswith("p_"))]
    assert [f["timestamp_ns"] for f in frames] == list(batch["timestamp_ns"])
    assert [f["target"] or "" for f in frames] == list(batch["target"])
    assert [f["confidence"] for f in frames] == list(batch["confidence"])
    assert run.model is not None
    with pytest.raises(ValueError, match="learns the model"):
        attn.Live(table / "scene.ply", model=model, learn=True)


def test_live_learns_its_model_as_the_batch_run(table: Path):
    # fitted once on a 30 s window: the answers of attn.run, frame for frame
    batch = attn.run(table / "poses.csv", table / "scene.ply", targets=table / "targets.json", train_seconds=30,
                     refit_every=0)
    live = attn.Live(table / "scene.ply", table / "targets.json", learn=True, train_seconds=30, refit_every=0)
    frames = list(live.stream(rows(table / "poses.csv")))
    track = batch.track
    assert live.names == [*(n[2:] for n in track if n.startswith("p_"))]
    assert [f["target"] or "" for f in frames] == list(track["target"])
    assert [f["confidence"] for f in frames] == list(track["confidence"])
    assert live.refits == []
    # without targets or a model the model is learned: its components' own names
    alone = attn.Live(table / "scene.ply", train_seconds=30, refit_every=0)
    assert alone.names == ["none"]
    frames = list(alone.stream(rows(table / "poses.csv")))
    assert len(frames) == len(track["target"])
    assert any(n.startswith("target_") for n in alone.names)
