"""Files and the pipeline from Python: read_poses, read_cloud, run, against the CLI itself."""

import ast
import json
import subprocess
from pathlib import Path

import numpy as np
import pytest
from conftest import read_track_csv

import attn


def test_run_equals_the_cli(office: Path, attn_bin: Path, tmp_path: Path):
    out = tmp_path / "cli"
    subprocess.run(
        [str(attn_bin), "-q", "run", "--poses", str(office / "poses.mcap"), "--scene", str(office / "scene.ply"),
         "--targets", str(office / "targets.json"), "--train-seconds", "40", "--out", str(out)],
        check=True,
    )
    rows = read_track_csv(out / "track.csv")
    r = attn.run(office / "poses.mcap", office / "scene.ply", targets=office / "targets.json", train_seconds=40,
                 out=tmp_path / "py")
    # one pipeline: the same file, byte for byte
    assert (tmp_path / "py" / "track.csv").read_bytes() == (out / "track.csv").read_bytes()
    assert (tmp_path / "py" / "model.json").read_bytes() == (out / "model.json").read_bytes()
    track = r.track
    assert len(rows) == len(track["timestamp_ns"]) == r.frames[0]
    assert [int(x["timestamp_ns"]) for x in rows] == track["timestamp_ns"].tolist()
    assert [x["target"] for x in rows] == track["target"]
    assert [x["state"] for x in rows] == track["state"]
    np.testing.assert_array_equal([float(x["confidence"]) for x in rows], track["confidence"])
    for name in r.names:
        np.testing.assert_array_equal([float(x[f"p_{name}"]) for x in rows], track[f"p_{name}"])
    cli_model = attn.GaussianMixture.from_json((out / "model.json").read_text())
    assert r.model is not None
    np.testing.assert_array_equal(cli_model.means, r.model.means)
    assert set(r.names) - {"none"} <= {"screen", "sheet", "blocks", "keyboard", "mouse"}
    # ten outputs and manifest.json, written last, listing them with their sizes and hashes
    assert len(r.written) == 11 and not r.lost_data
    manifest = json.loads((tmp_path / "py" / "manifest.json").read_text())
    assert Path(r.written[-1]).name == "manifest.json"
    assert sorted(f["file"] for f in manifest["files"]) == sorted(Path(p).name for p in r.written[:-1])
    assert all(f["bytes"] == (tmp_path / "py" / f["file"]).stat().st_size for f in manifest["files"])
    np.testing.assert_allclose(track["time_s"], [float(x["time_s"]) for x in rows], atol=1e-9)
    visits = r.visits
    assert visits and {"target", "start_s", "end_s", "duration_s", "frames", "mean_confidence"} == set(visits[0])
    for t in r.targets:
        mine = [v for v in visits if v["target"] == t["name"]]
        assert len(mine) == t["visits"]
        assert sum(v["duration_s"] for v in mine) == pytest.approx(t["dwell_s"])
    # a result crosses process boundaries whole
    import pickle

    back = pickle.loads(pickle.dumps(r))
    assert back.names == r.names and back.frames == r.frames and back.written == r.written
    np.testing.assert_array_equal(back.attention_map, r.attention_map)
    for k, v in r.track.items():
        np.testing.assert_array_equal(back.track[k], v)


def test_run_writes_the_cli_outputs_and_passes_options(office: Path, tmp_path: Path):
    r = attn.run(office / "poses.mcap", office / "scene.ply", targets=office / "targets.json",
                 out=tmp_path / "o", viz=False, pictures=False, no_gmm=True)
    names = sorted(Path(p).name for p in r.written)
    assert names == ["attention_map.ply", "manifest.json", "summary.json", "track.csv", "visits.csv"]
    assert r.model is None
    dwell = {t["name"]: t["dwell_s"] for t in r.targets}
    assert set(dwell) == {"screen", "sheet", "blocks", "keyboard", "mouse"}
    assert attn.run(office / "poses.mcap", office / "scene.ply", targets=office / "targets.json").written == []


def test_run_errors_name_the_keyword_argument(office: Path):
    args = (office / "poses.mcap", office / "scene.ply")
    with pytest.raises(TypeError, match="unexpected keyword argument 'frobnicate'"):
        attn.run(*args, frobnicate=1)
    with pytest.raises(ValueError, match="eye_lead.*between 0 and 10"):
        attn.run(*args, eye_lead=11)
    with pytest.raises(ValueError, match="envelope.*unknown variant `cones`"):
        attn.run(*args, envelope="cones")
    with pytest.raises(ValueError, match="k_range.*min ≤ max"):
        attn.run(*args, k_range=(8, 2))
    with pytest.raises(ValueError, match="aperture_deg"):
        attn.run(*args, aperture_deg="wide")
    with pytest.raises(ValueError, match="no_gmm=True tracks the targets"):
        attn.run(*args, no_gmm=True)


def test_the_stub_shows_the_defaults_run_uses():
    """The keyword defaults in _attn.pyi are attn's defaults, as the library holds them."""
    stub = ast.parse((Path(attn.__file__).parent / "_attn.pyi").read_text())
    run = next(f for f in stub.body if isinstance(f, ast.FunctionDef) and f.name == "run")
    shown = {a.arg: ast.literal_eval(d) for a, d in zip(run.args.kwonlyargs, run.args.kw_defaults)}
    defaults = attn.default_options()
    assert set(defaults) <= set(shown)
    for name, value in defaults.items():
        assert shown[name] == value, name


def test_read_poses_then_update_many_equals_the_runs_map(office: Path):
    poses = attn.read_poses(office / "poses.mcap")
    assert poses["head_axes"] == poses["source_head_axes"] == "rep103" and "PoseStamped" in poses["source"]
    t = poses["timestamp_ns"]
    assert t.dtype == np.uint64 and (np.diff(t.astype(np.int64)) >= 0).all()
    valid = poses["valid"]
    assert np.isnan(poses["position"][~valid]).all() and np.isfinite(poses["position"][valid]).all()
    np.testing.assert_allclose(np.linalg.norm(poses["orientation"][valid], axis=1), 1.0, rtol=1e-6)
    points = attn.read_cloud(office / "scene.ply")
    assert points.dtype == np.float32 and points.shape[1] == 3
    amap = attn.AttentionMap(attn.PointCloud(points), attn.Pyramid(60), kernel=attn.Gaussian(tau=6))
    # read_poses' axes are update_many's default: the poses go straight on
    amap.update_many(np.hstack([poses["position"], poses["orientation"]]), t)
    # the run without the eye lead and the head-turn rule: it then maps each frame's own pose,
    # as update_many does
    r = attn.run(office / "poses.mcap", office / "scene.ply", k=3, tau=6, aperture_deg=60, eye_lead=0,
                 settle_speed_deg_s=0)
    np.testing.assert_allclose(amap.values(), r.attention_map, rtol=2e-5, atol=1e-6)


def test_read_poses_gives_rep103_axes_whatever_the_source(attn_bin: Path, tmp_path: Path):
    """An OpenFace CSV (head axes: −z forward, y down) and a ROS PoseStamped log of the same
    session come back with the same orientations, in REP 103 axes."""
    for fmt in ("mcap", "openface"):
        subprocess.run([str(attn_bin), "-q", "simulate", "--preset", "office", "--seed", "5", "--minutes", "0.2",
                        "--format", fmt, "--out", str(tmp_path / fmt)], check=True)
    ros = attn.read_poses(tmp_path / "mcap" / "poses.mcap")
    face = attn.read_poses(tmp_path / "openface" / "poses.csv", camera_pose=str(tmp_path / "openface" / "camera.json"))
    assert face["source_head_axes"] == "openface" and face["head_axes"] == "rep103"
    both = ros["valid"] & face["valid"]
    assert both.sum() > 100

    def forward(q: np.ndarray) -> np.ndarray:  # R·x̂ for [x, y, z, w]
        x, y, z, w = q.T
        return np.stack([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)], axis=1)

    np.testing.assert_allclose(forward(face["orientation"][both]), forward(ros["orientation"][both]), atol=2e-3)
    np.testing.assert_allclose(face["position"][both], ros["position"][both], atol=2e-3)


def test_time_offset_shifts_every_frame_exactly(office: Path):
    base = attn.read_poses(office / "poses.mcap")["timestamp_ns"]
    later = attn.read_poses(office / "poses.mcap", time_offset=2.5)["timestamp_ns"]
    earlier = attn.read_poses(office / "poses.mcap", time_offset=-0.000001)["timestamp_ns"]
    assert (later - base == 2_500_000_000).all()
    assert (base - earlier == 1_000).all()
    with pytest.raises(attn.AttnError, match="outside the clock"):
        attn.read_poses(office / "poses.mcap", time_offset=-2e9)
    with pytest.raises(ValueError, match="within"):
        attn.read_poses(office / "poses.mcap", time_offset=-1e10)


def test_file_errors(tmp_path: Path):
    with pytest.raises(FileNotFoundError):
        attn.read_poses(tmp_path / "missing.mcap")
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"this is not an mcap file at all")
    with pytest.raises(attn.FormatError, match="MCAP"):
        attn.read_poses(bad)
    csv = tmp_path / "x.csv"
    csv.write_text("a,b,c\n1,2,3\n")
    with pytest.raises(attn.AttnError):
        attn.read_poses(csv)
    ply = tmp_path / "x.ply"
    ply.write_text("ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nend_header\n1\n")
    with pytest.raises(attn.FormatError):
        attn.read_cloud(ply)
    assert issubclass(attn.FormatError, attn.AttnError)
