"""The attention engine from Python: numpy reference values, update_many, inputs and errors."""

import threading
import time
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import attn


def gaussian_pyramid_reference(points, aperture_deg, tau, near, far):
    """Veronese eq. 1 for a head at the origin looking along +z (x right, y down), in numpy."""
    x, y, z = points[:, 0].astype(np.float64), points[:, 1].astype(np.float64), points[:, 2].astype(np.float64)
    half = np.tan(np.radians(aperture_deg) / 2)
    inside = (z >= near) & (z <= far) & (np.abs(x) <= z * half) & (np.abs(y) <= z * half)
    sigma = z * np.tan(np.radians(aperture_deg) / (2 * tau))
    with np.errstate(divide="ignore", invalid="ignore"):
        v = np.exp(-0.5 * (x**2 + y**2) / sigma**2) / (2 * np.pi * sigma**2)
    return np.where(inside, v, 0.0)


def scene(n=20000, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform([-2, -2, 0.0], [2, 2, 6.0], (n, 3)).astype(np.float32)


IDENTITY = [0.0, 0.0, 0.0, 1.0]


def test_gaussian_kernel_matches_numpy():
    pts = scene()
    cloud = attn.PointCloud(pts)
    amap = attn.AttentionMap(cloud, attn.Pyramid(aperture_deg=60), kernel=attn.Gaussian(tau=8), mode="immediate")
    stats = amap.update([0, 0, 0], IDENTITY, 0, head_axes="optical")
    ref = gaussian_pyramid_reference(pts, 60, 8, 0.05, 5.0)
    v = amap.values()
    assert v.dtype == np.float32 and v.shape == (len(pts),)
    # points within float rounding of the envelope's faces may fall either way
    edge = np.abs(np.abs(pts[:, :2]).max(axis=1) - pts[:, 2] * np.tan(np.radians(30))) < 1e-5
    np.testing.assert_allclose(v[~edge], ref[~edge], rtol=1e-4, atol=1e-6)
    assert stats.points_in_view == pytest.approx(np.count_nonzero(ref > 0), abs=int(edge.sum()) + 1)
    assert stats.status == "ok"


def test_hand_worked_axis_value():
    # a point on the axis at z = 1 m with α = 60°, τ = 8: v = 1/(2π σ²), σ = tan(3.75°)
    cloud = attn.PointCloud(np.array([[0.0, 0.0, 1.0], [5.0, 5.0, 1.0]]))
    amap = attn.AttentionMap(cloud, attn.Pyramid(60), mode="immediate")
    amap.update([0, 0, 0], IDENTITY, 0, head_axes="optical")
    sigma = np.tan(np.radians(3.75))
    np.testing.assert_allclose(amap.values(), [1 / (2 * np.pi * sigma**2), 0.0], rtol=1e-5)


def test_rep103_looks_along_x():
    cloud = attn.PointCloud(np.array([[2.0, 0.0, 0.0], [0.0, 0.0, 2.0], [-2.0, 0.0, 0.0]]))
    amap = attn.AttentionMap(cloud, attn.Cone(30), mode="immediate")
    amap.update([0, 0, 0], IDENTITY, 0)  # rep103 is the default: x forward
    v = amap.values()
    assert v[0] > 0 and v[1] == 0 and v[2] == 0


def random_poses(t, seed=1):
    rng = np.random.default_rng(seed)
    pos = rng.normal([0, 0, -1.0], 0.1, (t, 3))
    # small random rotations about the optical axis's neighbourhood
    axis = rng.normal(0, 1, (t, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    angle = rng.uniform(0, 0.4, t)
    q = np.hstack([axis * np.sin(angle / 2)[:, None], np.cos(angle / 2)[:, None]])
    poses = np.hstack([pos, q])
    poses[5] = np.nan  # a frame without a pose
    ts = (np.arange(t) * 33_333_333).astype(np.int64)
    return poses, ts


@pytest.mark.parametrize("mode,extra", [("cumulative", {}), ("decay", {"half_life": 0.5}), ("window", {"window": 0.3})])
def test_update_many_equals_repeated_update(mode, extra):
    pts = scene(5000)
    poses, ts = random_poses(40)
    a = attn.AttentionMap(attn.PointCloud(pts), attn.Pyramid(50), mode=mode, **extra)
    b = attn.AttentionMap(attn.PointCloud(pts), attn.Pyramid(50), mode=mode, **extra)
    out = a.update_many(poses, ts, head_axes="optical")
    stats = [b.update(p[:3], p[3:], int(t), head_axes="optical") for p, t in zip(poses, ts)]
    np.testing.assert_array_equal(out["points_in_view"], [s.points_in_view for s in stats])
    np.testing.assert_allclose(out["attention_mass"], [s.attention_mass for s in stats], rtol=1e-5)
    assert not out["ok"][5]
    np.testing.assert_allclose(a.values(), b.values(), rtol=1e-6)
    assert a.frames == b.frames == (40, 1, 0)
    # timestamps that go backwards: an error, and no frame of the call added
    before = a.values()
    late = ts[-1] + np.array([10, 5, 20])
    with pytest.raises(ValueError):
        a.update_many(poses[:3], late, head_axes="optical")
    np.testing.assert_array_equal(a.values(), before)
    assert a.frames == (40, 1, 0)


def test_float64_and_non_contiguous_inputs_are_accepted():
    pts64 = scene(3000).astype(np.float64)
    wide = np.zeros((3000, 6))
    wide[:, ::2] = pts64  # a strided (non-contiguous) view
    view = wide[:, ::2]
    assert not view.flags["C_CONTIGUOUS"]
    a = attn.AttentionMap(attn.PointCloud(pts64), attn.Pyramid())
    b = attn.AttentionMap(attn.PointCloud(view), attn.Pyramid())
    poses, ts = random_poses(10)
    a.update_many(poses, ts, head_axes="optical")
    b.update_many(np.asfortranarray(poses), ts.astype(np.uint64), head_axes="optical")
    np.testing.assert_array_equal(a.values(), b.values())


def test_values_into_fills_the_callers_array():
    cloud = attn.PointCloud(scene(2000))
    amap = attn.AttentionMap(cloud, attn.Pyramid())
    amap.update([0, 0, 0], IDENTITY, 0, head_axes="optical")
    out = np.empty(2000, dtype=np.float32)
    amap.values_into(out)
    np.testing.assert_array_equal(out, amap.values())
    with pytest.raises(TypeError):
        amap.values_into(np.empty(2000, dtype=np.float64))
    with pytest.raises(ValueError, match="length"):
        amap.values_into(np.empty(10, dtype=np.float32))
    with pytest.raises(ValueError, match="contiguous"):
        amap.values_into(np.empty(4000, dtype=np.float32)[::2])


def test_bad_arguments_raise_clear_errors():
    with pytest.raises(ValueError, match=r"shape \(N, 3\)"):
        attn.PointCloud(np.zeros((10, 2)))
    with pytest.raises(ValueError, match="no finite points"):
        attn.PointCloud(np.full((4, 3), np.nan))
    cloud = attn.PointCloud(scene(100))
    with pytest.raises(ValueError, match="aperture"):
        attn.Pyramid(aperture_deg=200)
    with pytest.raises(ValueError, match="tau"):
        attn.Gaussian(tau=0)
    with pytest.raises(ValueError, match="mode"):
        attn.AttentionMap(cloud, attn.Pyramid(), mode="forever")
    with pytest.raises(ValueError, match="half_life"):
        attn.AttentionMap(cloud, attn.Pyramid(), mode="decay")
    with pytest.raises(TypeError, match="fov must be"):
        attn.AttentionMap(cloud, "pyramid")
    with pytest.raises(TypeError, match="kernel must be"):
        attn.AttentionMap(cloud, attn.Pyramid(), kernel=8)
    amap = attn.AttentionMap(cloud, attn.Pyramid())
    with pytest.raises(ValueError, match=r"\(T, 7\)"):
        amap.update_many(np.zeros((3, 6)), np.arange(3))
    with pytest.raises(ValueError, match="timestamps_ns has 2"):
        amap.update_many(np.tile([0, 0, 0, 0, 0, 0, 1.0], (3, 1)), np.arange(2))
    with pytest.raises(ValueError, match="head_axes"):
        amap.update([0, 0, 0], IDENTITY, 0, head_axes="zforward")
    with pytest.raises(ValueError, match="quaternion"):
        amap.update([0, 0, 0], [0, 0, 0, 0], 0)
    amap.update([0, 0, 0], IDENTITY, 10)
    with pytest.raises(ValueError, match="older"):
        amap.update([0, 0, 0], IDENTITY, 5)
    with pytest.raises(ValueError, match="≥ 0"):
        amap.update([0, 0, 0], IDENTITY, -1)


def test_non_finite_points_read_zero_in_caller_order():
    pts = np.array([[0, 0, 1.0], [np.nan, 0, 1], [0.01, 0, 1]])
    cloud = attn.PointCloud(pts)
    assert len(cloud) == 3 and cloud.n_finite == 2 and cloud.n_dropped == 1
    amap = attn.AttentionMap(cloud, attn.Pyramid())
    amap.update([0, 0, 0], IDENTITY, 0, head_axes="optical")
    v = amap.values()
    assert v[1] == 0 and v[0] > v[2] > 0


@settings(max_examples=25, deadline=None)
@given(arrays(np.float32, st.tuples(st.integers(1, 300), st.just(3)), elements=st.floats(-100, 100, width=32)))
def test_points_round_trip_in_caller_order(pts):
    np.testing.assert_array_equal(attn.PointCloud(pts).points(), pts)


def test_gil_is_released_during_update_many():
    cloud = attn.PointCloud(scene(300_000))
    amap = attn.AttentionMap(cloud, attn.Pyramid(90))
    t = 400
    poses = np.tile([0, 0, 0, 0, 0, 0, 1.0], (t, 1))
    ts = np.arange(t, dtype=np.int64) * 1000
    ticks = 0
    done = threading.Event()

    def count():
        nonlocal ticks
        while not done.is_set():
            ticks += 1
            time.sleep(0)

    worker = threading.Thread(target=count)
    worker.start()
    start = time.perf_counter()
    amap.update_many(poses, ts, head_axes="optical")
    elapsed = time.perf_counter() - start
    done.set()
    worker.join()
    # with the GIL held for the whole call the counter could not move at all while it ran
    assert elapsed > 0.01
    assert ticks > 100, f"the other thread ran only {ticks} times in {elapsed:.3f} s"


def test_fork_child_runs_the_engine(tmp_path):
    import multiprocessing as mp

    cloud = attn.PointCloud(scene(20000))
    amap = attn.AttentionMap(cloud, attn.Pyramid())
    amap.update([0, 0, 0], IDENTITY, 0, head_axes="optical")  # the parent's pool is running
    ctx = mp.get_context("fork")
    q = ctx.Queue()

    def child():
        m = attn.AttentionMap(cloud, attn.Pyramid())
        q.put(m.update([0, 0, 0], IDENTITY, 0, head_axes="optical").points_in_view)

    p = ctx.Process(target=child)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # Python ≥ 3.12 warns about fork with threads
        p.start()
    p.join(30)
    assert p.exitcode == 0, "the child hung or failed (rayon after fork)"
    assert q.get(timeout=5) == amap.update([0, 0, 0], IDENTITY, 1, head_axes="optical").points_in_view


def test_python_defaults_are_the_designs_and_the_engines():
    # the signatures spell the defaults as literals (so that stubs and help() show them): they
    # must be DESIGN's values (60° apertures, near 0.05 m, far 5 m, cylinder 0.15 m, τ = 8) ...
    p, c, y = attn.Pyramid(), attn.Cone(), attn.Cylinder()
    assert (p.aperture_deg, p.vertical_deg, p.near, p.far) == (60.0, 60.0, 0.05, 5.0)
    assert (c.aperture_deg, y.radius, attn.Gaussian().tau) == (60.0, 0.15, 8.0)
    # ... and Gaussian()'s τ must be the engine's own default kernel (kernel=None)
    cloud = attn.PointCloud(scene(3000))
    a = attn.AttentionMap(cloud, attn.Pyramid(), mode="immediate")
    b = attn.AttentionMap(cloud, attn.Pyramid(), kernel=attn.Gaussian(), mode="immediate")
    for m in (a, b):
        m.update([0, 0, 0], IDENTITY, 0, head_axes="optical")
    np.testing.assert_array_equal(a.values(), b.values())
    assert a.values().max() > 0
