"""The independent workbench scene that issue 10 measured attn on, written again from the issue's
description without attn's simulator (numpy only), to check attn on it (docs/evaluation.md,
"An independent workbench").

    python3 tests/reference/workbench_scene.py SEED OUT_DIR [--rate HZ] [--minutes M] [--share S]
    attn run --poses OUT/poses.csv --scene OUT/scene.ply --targets OUT/targets.json \\
        --train-seconds 60 --out OUT/run
    attn eval --track OUT/run/track.csv --labels OUT/labels.csv --skip-seconds 60

The scene: a person seated at a workbench (eye 1.2 m above the floor, world z up) with a monitor
(55 × 33 cm) at the back of the desk, a notebook (30 × 22 cm) lying on the desk, a 12 cm gadget
box and an 8 cm lamp sphere; the desk and the wall behind it are sampled at the same density as
the objects (about 70,000 points in all), with 2 mm of scan noise. Each seed moves the objects
about their places.

The person: fixations of 0.6–4 s, one in eight at a random point of the wall or the desk
(`none`); the head turns fully onto what the eyes look at (no undershoot), each turn taking
0.45 s with a minimum-jerk profile, and the label switches halfway through the turn. While
reading the notebook the head aims 10 cm beyond the page (further along the desk), the eyes
on it. Pose noise of 1° (white), dropouts (2 a minute, 0.3–1.5 s without a message) and 1 %
glitches (an orientation up to 40° off, labelled `pose_valid = false`).

Writes poses.csv (`timestamp_ns,x,y,z,qx,qy,qz,qw`, optical head axes: x right, y down, z
forward), scene.ply (ASCII), targets.json and labels.csv (`timestamp_ns,target,pose_valid`).
With `--openface`, openface.csv in OpenFace's columns (a webcam below the monitor, its clock
from 0 s, a row with `success` 0 for each frame of a dropout) and camera.json in place of
poses.csv: `attn run --poses OUT/openface.csv --camera-pose OUT/camera.json ...`.
"""
import argparse
import json
from pathlib import Path

import numpy as np

EYE = np.array([0.0, 0.0, 1.2])
DESK_Z = 0.75
SPACING = 0.0085  # one point per 8.5 mm on every surface: ~14,000 points per m²


def grid(u0, u1, v0, v1, spacing):
    u = np.arange(u0, u1 + 1e-9, spacing)
    v = np.arange(v0, v1 + 1e-9, spacing)
    return np.stack(np.meshgrid(u, v, indexing="ij"), axis=-1).reshape(-1, 2)


def box_surface(center, size, spacing):
    """Points on the six faces of an axis-aligned box."""
    c, h = np.asarray(center), np.asarray(size) / 2
    faces = []
    for axis in range(3):
        a, b = [k for k in range(3) if k != axis]
        uv = grid(-h[a], h[a], -h[b], h[b], spacing)
        for sign in (-1, 1):
            p = np.zeros((len(uv), 3))
            p[:, axis] = sign * h[axis]
            p[:, a], p[:, b] = uv[:, 0], uv[:, 1]
            faces.append(c + p)
    return np.concatenate(faces)


def sphere_surface(center, radius, spacing, rng):
    n = max(int(4 * np.pi * radius**2 / spacing**2), 30)
    d = rng.normal(size=(n, 3))
    return np.asarray(center) + radius * d / np.linalg.norm(d, axis=1, keepdims=True)


def scene(rng):
    """The targets (name, shape, centre, size) and the cloud."""
    jitter = lambda s: rng.uniform(-s, s)
    monitor = ("monitor", "box", [0.95 + jitter(0.05), jitter(0.15), DESK_Z + 0.30], [0.04, 0.55, 0.33])
    notebook = ("notebook", "box", [0.50 + jitter(0.05), -0.30 + jitter(0.08), DESK_Z + 0.006], [0.22, 0.30, 0.012])
    gadget = ("gadget", "box", [0.65 + jitter(0.08), 0.45 + jitter(0.08), DESK_Z + 0.06], [0.12, 0.12, 0.12])
    lamp = ("lamp", "sphere", [0.80 + jitter(0.08), -0.62 + jitter(0.06), DESK_Z + 0.25], 0.04)
    targets = [monitor, notebook, gadget, lamp]
    desk = grid(0.25, 1.10, -0.90, 0.90, SPACING)
    desk = np.column_stack([desk, np.full(len(desk), DESK_Z)])
    wall = grid(-0.90, 0.90, DESK_Z, 2.2, SPACING)
    wall = np.column_stack([np.full(len(wall), 1.15), wall])
    parts = [desk, wall]
    for _, shape, c, s in targets:
        parts.append(box_surface(c, s, SPACING) if shape == "box" else sphere_surface(c, s, SPACING, rng))
    cloud = np.concatenate(parts)
    cloud += rng.normal(scale=0.002, size=cloud.shape)
    return targets, cloud


def aim_point(target, rng, reading):
    """Where the head aims for a target: at the point the eyes look at on it, or, reading, 10 cm
    beyond it."""
    name, shape, c, s = target
    c = np.asarray(c)
    if shape == "sphere":
        eyes = c + rng.normal(scale=s / 3, size=3)
    else:
        eyes = c + rng.uniform(-0.35, 0.35, size=3) * np.asarray(s)
    head = eyes.copy()  # the labels follow the eyes; the poses only need the head
    if reading:
        head[0] += 0.10  # beyond the page, along the desk away from the reader
    return head


def look_quaternion(direction):
    """Optical head axes (x right, y down, z forward) looking along `direction`, world z up."""
    z = direction / np.linalg.norm(direction)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    return quaternion(np.column_stack([x, np.cross(z, x), z]))


# --openface: a webcam at the back of the desk, below the monitor, looking at the person's face
CAMERA = np.array([0.90, 0.0, 1.02])


def camera_axes():
    """The camera's optical axes (x right, y down, z forward) as columns, in the world."""
    z = (EYE - CAMERA) / np.linalg.norm(EYE - CAMERA)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def quaternion(m):
    """The quaternion (x, y, z, w) of a rotation matrix whose trace is above -1."""
    w = np.sqrt(max(1e-12, 1 + np.trace(m))) / 2
    return np.array([(m[2, 1] - m[1, 2]) / (4 * w), (m[0, 2] - m[2, 0]) / (4 * w), (m[1, 0] - m[0, 1]) / (4 * w), w])


def openface_pose(direction):
    """OpenFace's pose_Tx..Tz (mm) and pose_Rx..Rz (radians) of a head at EYE looking along
    `direction` (world), upright: the head's axes in camera coordinates, as OpenFace's face
    model has them (x right and y down in the image, z away from the camera, so that a face
    looking straight into the camera has R = I and its line of sight along -z), as Euler angles
    with R = Rx · Ry · Rz (OpenFace's Euler2RotationMatrix)."""
    sight = direction / np.linalg.norm(direction)
    up = np.array([0.0, 0.0, 1.0]) - sight * sight[2]
    up /= np.linalg.norm(up)
    hz, hy = -sight, -up
    head = np.column_stack([np.cross(hy, hz), hy, hz])
    c = camera_axes()
    r = c.T @ head
    ry = np.arcsin(np.clip(r[0, 2], -1, 1))
    rx = np.arctan2(-r[1, 2], r[2, 2])
    rz = np.arctan2(-r[0, 1], r[0, 0])
    t = c.T @ (EYE - CAMERA) * 1000
    return t, np.array([rx, ry, rz])


def rotate_small(direction, sd_rad, rng):
    """`direction` turned by a random rotation of about `sd_rad` per axis."""
    axis = rng.normal(scale=sd_rad, size=3)
    angle = np.linalg.norm(axis)
    if angle < 1e-12:
        return direction
    k = axis / angle
    return direction * np.cos(angle) + np.cross(k, direction) * np.sin(angle) + k * k.dot(direction) * (1 - np.cos(angle))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("seed", type=int)
    ap.add_argument("out", type=Path)
    ap.add_argument("--rate", type=float, default=30.0)
    ap.add_argument("--minutes", type=float, default=5.0)
    ap.add_argument("--share", type=float, default=1.0, help="the head's share of each gaze shift")
    ap.add_argument("--openface", action="store_true", help="write openface.csv and camera.json instead of poses.csv")
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    args.out.mkdir(parents=True, exist_ok=True)

    targets, cloud = scene(rng)
    with open(args.out / "scene.ply", "w") as f:
        f.write(f"ply\nformat ascii 1.0\nelement vertex {len(cloud)}\n")
        f.write("property float x\nproperty float y\nproperty float z\nend_header\n")
        np.savetxt(f, cloud, fmt="%.4f")
    spec = []
    for name, shape, c, s in targets:
        if shape == "box":
            spec.append({"name": name, "box": {"center": list(c), "size": list(s)}})
        else:
            spec.append({"name": name, "sphere": {"center": list(c), "radius": s}})
    (args.out / "targets.json").write_text(json.dumps({"frame_id": "world", "targets": spec}, indent=1))

    # the fixations: (start, label, the head's aim)
    duration = args.minutes * 60
    fixations, t = [], 0.0
    while t < duration:
        length = rng.uniform(0.6, 4.0)
        if rng.random() < 0.125:
            # nothing: a point of the wall or the desk away from the targets
            if rng.random() < 0.5:
                point = np.array([1.15, rng.uniform(-0.9, 0.9), rng.uniform(1.5, 2.2)])
            else:
                point = np.array([rng.uniform(0.3, 1.0), rng.uniform(-0.1, 0.25), DESK_Z])
            fixations.append((t, "none", point))
        else:
            target = targets[rng.integers(len(targets))]
            reading = target[0] == "notebook"
            fixations.append((t, target[0], aim_point(target, rng, reading)))
        t += length

    # where the head ends each fixation: `share` of the way from the previous one to its aim
    unit = lambda p: (p - EYE) / np.linalg.norm(p - EYE)
    ends, last = [], unit(EYE + np.array([1.0, 0.0, -0.2]))
    for fixation in fixations:
        last = last + args.share * (unit(fixation[2]) - last)
        last /= np.linalg.norm(last)
        ends.append(last)

    turn = 0.45
    frames = int(duration * args.rate)
    # OpenFace's clock starts at 0 s; the labels share it
    t0 = 0 if args.openface else 1_700_000_000_000_000_000
    dropouts = []
    for _ in range(int(2 * args.minutes)):
        start = rng.uniform(0, duration)
        dropouts.append((start, start + rng.uniform(0.3, 1.5)))
    if args.openface:
        camera = {"position": list(CAMERA), "orientation_xyzw": list(quaternion(camera_axes()))}
        (args.out / "camera.json").write_text(json.dumps(camera, indent=1))
    with open(args.out / ("openface.csv" if args.openface else "poses.csv"), "w") as poses, open(
        args.out / "labels.csv", "w"
    ) as labels:
        if args.openface:
            poses.write("frame, face_id, timestamp, confidence, success, pose_Tx, pose_Ty, pose_Tz, pose_Rx, pose_Ry, pose_Rz\n")
        else:
            poses.write("timestamp_ns,x,y,z,qx,qy,qz,qw\n")
        labels.write("timestamp_ns,target,pose_valid\n")
        index = 0
        for i in range(frames):
            t = max(0.0, i / args.rate + rng.uniform(-0.002, 0.002))
            if args.openface:
                t = i / args.rate  # a video's frames are evenly spaced
                t = float(f"{t:.6f}")
            while index + 1 < len(fixations) and fixations[index + 1][0] <= t:
                index += 1
            start, label = fixations[index][0], fixations[index][1]
            # the head's direction: a minimum-jerk turn from where it was over `turn` s
            s = min(max((t - start) / turn, 0.0), 1.0)
            blend = 10 * s**3 - 15 * s**4 + 6 * s**5
            d_from = ends[index - 1] if index > 0 else ends[0]
            direction = d_from + blend * (ends[index] - d_from)
            direction /= np.linalg.norm(direction)
            # the label switches halfway through the turn
            truth = label if s >= 0.5 or index == 0 else fixations[index - 1][1]
            ts = t0 + int(round(t * 1e9))
            if any(a <= t < b for a, b in dropouts):
                labels.write(f"{ts},{truth},false\n")
                if args.openface:  # OpenFace writes every frame; a lost face has success 0
                    poses.write(f"{i + 1}, 0, {t:.6f}, 0.03, 0, 0, 0, 0, 0, 0, 0\n")
                continue
            valid = "true"
            if rng.random() < 0.01:
                direction = rotate_small(direction, np.radians(40) / np.sqrt(3), rng)
                valid = "false"
            else:
                direction = rotate_small(direction, np.radians(1.0), rng)
            if args.openface:
                (tx, ty, tz), (rx, ry, rz) = openface_pose(direction)
                poses.write(f"{i + 1}, 0, {t:.6f}, 0.98, 1, {tx:.3f}, {ty:.3f}, {tz:.3f}, {rx:.6f}, {ry:.6f}, {rz:.6f}\n")
                labels.write(f"{ts},{truth},{valid}\n")
                continue
            q = look_quaternion(direction)
            poses.write(f"{ts},{EYE[0]:.4f},{EYE[1]:.4f},{EYE[2]:.4f},{q[0]:.6f},{q[1]:.6f},{q[2]:.6f},{q[3]:.6f}\n")
            labels.write(f"{ts},{truth},{valid}\n")


if __name__ == "__main__":
    main()
