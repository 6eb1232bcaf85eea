"""Frame cost of attn from Python, against the engine's own loop and a numpy implementation.

    ATTN_WHEEL_PROFILE=release ./scripts/test_python.sh     # or: maturin build --release + pip install
    target/pytest-venv/bin/python crates/attn-py/benches/bench_python.py

The scene is the one of `cargo bench -p attn-core --bench attention`: N points uniform in a
4 x 4 x 2 m box, the head 1 m in front of it looking in (+y), a 60 deg pyramid, Gaussian tau = 8,
far plane 5 m ("wide"), a cumulative map. Three ways to run F frames:

- `update` called from a Python loop, one call per frame;
- `update_many` over all F frames: one call, the loop runs in Rust with the GIL released, so
  its time per frame is the engine's own (the "Rust call");
- numpy: the same math over every point per frame (no culling), vectorised.
"""

import time

import numpy as np

import attn


def scene(n, seed=42):
    rng = np.random.default_rng(seed)
    return rng.uniform([-2, -2, 0], [2, 2, 2], (n, 3)).astype(np.float32)


def poses(f, seed=7):
    """F poses 1 m in front of the box looking along +y, with a few degrees of jitter (optical axes)."""
    rng = np.random.default_rng(seed)
    out = np.empty((f, 7))
    for k in range(f):
        roll = -np.pi / 2 + rng.uniform(-0.05, 0.05)  # optical z -> world +y
        yaw = rng.uniform(-0.05, 0.05)
        # q = Rz(yaw) * Rx(roll)
        qx = np.array([np.sin(roll / 2), 0, 0, np.cos(roll / 2)])
        qz = np.array([0, 0, np.sin(yaw / 2), np.cos(yaw / 2)])
        x1, y1, z1, w1 = qz
        x2, y2, z2, w2 = qx
        q = [w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2, w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
             w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2, w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2]
        eye = [rng.uniform(-0.05, 0.05), -3.0, 1.0 + rng.uniform(-0.05, 0.05)]
        out[k] = eye + q
    return out


def rotation(q):
    x, y, z, w = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def numpy_frame(points, values, pose, half=np.tan(np.radians(30)), s=np.tan(np.radians(30) / 8), near=0.05, far=5.0):
    """One cumulative frame in numpy: world -> head, pyramid test, Gaussian kernel (float32)."""
    r = rotation(pose[3:]).astype(np.float32)
    q = (points - pose[:3].astype(np.float32)) @ r  # rows: R^T (p - eye)
    x, y, z = q[:, 0], q[:, 1], q[:, 2]
    inside = (z >= near) & (z <= far) & (np.abs(x) <= z * half) & (np.abs(y) <= z * half)
    sig = z * np.float32(s)
    with np.errstate(divide="ignore", invalid="ignore"):
        v = np.exp(-0.5 * (x * x + y * y) / (sig * sig)) / (2 * np.pi * sig * sig)
    values += np.where(inside, v, 0).astype(np.float32)


def per_frame(seconds, frames):
    return 1e3 * seconds / frames


def bench(n, frames, numpy_frames, python_frames):
    pts = scene(n)
    cloud = attn.PointCloud(pts)
    p = poses(frames)
    t = (np.arange(frames) * 33_333_333).astype(np.int64)
    fov = attn.Pyramid(60)
    # warm-up (thread pool, caches)
    w = attn.AttentionMap(cloud, fov)
    w.update_many(p[:20], t[:20], head_axes="optical")

    amap = attn.AttentionMap(cloud, fov)
    start = time.perf_counter()
    amap.update_many(p, t, head_axes="optical")
    many = per_frame(time.perf_counter() - start, frames)

    amap2 = attn.AttentionMap(cloud, fov)
    start = time.perf_counter()
    for row, ts in zip(p[:python_frames], t[:python_frames]):
        amap2.update(row[:3], row[3:], int(ts), head_axes="optical")
    single = per_frame(time.perf_counter() - start, python_frames)

    values = np.zeros(n, np.float32)
    start = time.perf_counter()
    for row in p[:numpy_frames]:
        numpy_frame(pts, values, row)
    numpy_ms = per_frame(time.perf_counter() - start, numpy_frames)
    # the numpy loop computes the same map
    check = attn.AttentionMap(cloud, fov)
    check.update_many(p[:numpy_frames], t[:numpy_frames], head_axes="optical")
    # (a point within float rounding of the envelope's faces may be in for one and out for the other)
    differ = ~np.isclose(check.values(), values, rtol=2e-3, atol=1e-3)
    assert differ.mean() < 1e-5, f"{differ.sum()} of {n} points differ"

    print(f"| {n:,} | {frames:,} | {single:.3f} ms | {many:.3f} ms | {100 * (single / many - 1):+.0f} % "
          f"| {numpy_ms:.2f} ms | {numpy_ms / many:.0f}x |")


if __name__ == "__main__":
    print(f"attn {attn.__version__}, {attn.num_threads()} threads, numpy {np.__version__}\n")
    print("| points | frames | `update` from Python | `update_many` (batched in Rust) | Python overhead | numpy | numpy / attn |")
    print("|---|---|---|---|---|---|---|")
    bench(100_000, 10_000, numpy_frames=50, python_frames=10_000)
    bench(1_000_000, 10_000, numpy_frames=10, python_frames=2_000)
