"""attn.batch against `attn batch`: here and on a Dask LocalCluster of two workers, the same
outputs byte for byte, the same sessions.csv but for the run times."""

import csv
import subprocess
from pathlib import Path

import pytest

import attn

OPTIONS = ["--no-viz", "--no-pictures", "--train-seconds", "20"]
# the files a session writes whose bytes depend on the inputs alone (summary.json holds run times)
OUTPUTS = ["track.csv", "visits.csv", "model.json", "attention_map.ply"]


@pytest.fixture(scope="module")
def manifest(tmp_path_factory: pytest.TempPathFactory, attn_bin: Path) -> Path:
    root = tmp_path_factory.mktemp("batch")
    for seed in ("1", "2", "3"):
        subprocess.run(
            [str(attn_bin), "-q", "simulate", "--preset", "office", "--seed", seed, "--minutes", "0.6",
             "--out", str(root / f"s{seed}")],
            check=True,
            stdout=subprocess.DEVNULL,
        )
    lines = ["id,poses,scene,targets,labels,options"]
    lines.append("s1,s1/poses.mcap,s1/scene.ply,s1/targets.json,s1/labels.csv,")
    lines.append("s2,s2/poses.mcap,s2/scene.ply,s2/targets.json,s2/labels.csv,--no-gmm")
    lines.append("gone,s9/poses.mcap,s1/scene.ply,,,")
    lines.append("s3,s3/poses.mcap,s3/scene.ply,s3/targets.json,,--refit-every 0")
    (root / "sessions.csv").write_text("\n".join(lines) + "\n")
    return root / "sessions.csv"


def _table(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        r.pop("run_s")
        r.pop("out")
    return rows


@pytest.fixture(scope="module")
def cli(manifest: Path, attn_bin: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("cli")
    done = subprocess.run(
        [str(attn_bin), "-q", "batch", str(manifest), "--out", str(out), "--", *OPTIONS],
        stdout=subprocess.DEVNULL,
    )
    assert done.returncode == 1  # the session `gone` fails
    return out


def _same_outputs(a: Path, b: Path) -> None:
    for session in ("s1", "s2", "s3"):
        for f in OUTPUTS:
            if (a / session / f).exists() or (b / session / f).exists():
                assert (a / session / f).read_bytes() == (b / session / f).read_bytes(), f"{session}/{f}"
    assert _table(a / "sessions.csv") == _table(b / "sessions.csv")


def test_a_local_batch_equals_attn_batch(manifest: Path, cli: Path, tmp_path: Path):
    rows = attn.batch(manifest, tmp_path, options=OPTIONS, jobs=2)
    assert [(r["id"], r["status"]) for r in rows] == [
        ("s1", "done"), ("s2", "done"), ("gone", "failed"), ("s3", "done")]
    assert "s9/poses.mcap" in rows[2]["error"]
    # with labels, κ after the training window; without, no score
    assert rows[0]["skip_s"] == 20 and -1 <= rows[0]["kappa_valid"] <= 1
    assert rows[1]["skip_s"] == 0  # no mixture, no training window
    assert rows[3]["kappa_valid"] is None and rows[3]["frames"] > 0
    _same_outputs(cli, tmp_path)
    # again: nothing to run
    again = attn.batch(manifest, tmp_path, options=OPTIONS)
    assert [r["status"] for r in again] == ["up_to_date", "up_to_date", "failed", "up_to_date"]
    assert [r["kappa_valid"] for r in again] == [r["kappa_valid"] for r in rows]


def test_a_dask_batch_equals_attn_batch(manifest: Path, cli: Path, tmp_path: Path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        rows = attn.batch(manifest, tmp_path, options=OPTIONS, client=client)
    assert [(r["id"], r["status"]) for r in rows] == [
        ("s1", "done"), ("s2", "done"), ("gone", "failed"), ("s3", "done")]
    _same_outputs(cli, tmp_path)


def test_bad_options_are_refused_before_any_session_runs(manifest: Path, tmp_path: Path):
    with pytest.raises(ValueError, match="--bogus"):
        attn.batch(manifest, tmp_path, options=["--bogus"])
    with pytest.raises(ValueError, match="column of the manifest"):
        attn.batch(manifest, tmp_path, options=["--scene", "x.ply"], client=object())
    with pytest.raises(TypeError, match="list of words"):
        attn.batch(manifest, tmp_path, options="--no-viz")
    assert not (tmp_path / "sessions.csv").exists()
    with pytest.raises(attn.FormatError, match="unknown column"):
        (tmp_path / "m.csv").write_text("id,poses,scene,colour\na,b,c,red\n")
        attn.batch(tmp_path / "m.csv", tmp_path / "out")
