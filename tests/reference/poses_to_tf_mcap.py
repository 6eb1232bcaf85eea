"""A pose table written again as a ROS 2 TF chain, by an encoder that is not attn's (the
`mcap-ros2-support` package): the form issue 10's "TF-chain variant" used. The chain is
`world → torso → head`: `/tf_static` holds `torso` (latched, once: 0.5 m below and 5 cm behind
the first pose's head, turned 30° in yaw), and `/tf` holds `head` relative to `torso` at each
pose, in REP 103 axes (x forward, y left, z up), as ROS heads are. Header stamps are the
poses'; log times are 4–12 ms later (a transport's latency). Rows of the table without a pose
have no message.

    python3 tests/reference/workbench_scene.py 2 wb2
    python3 tests/reference/poses_to_tf_mcap.py wb2/poses.csv wb2/poses_tf.mcap    # needs numpy, mcap-ros2-support
    attn run --poses wb2/poses_tf.mcap --frame head --scene wb2/scene.ply --targets wb2/targets.json \\
        --train-seconds 60 --out wb2/run_tf

The pose table is in optical head axes (x right, y down, z forward), as workbench_scene.py
and `attn simulate` write it.
"""
import csv
import sys

import numpy as np
from mcap_ros2.writer import Writer

from ros2_msgdefs import TF_MESSAGE
from rotations import matrix, quaternion

# the REP 103 head axes in the optical head's coordinates: forward = z, left = −x, up = −y
OPTICAL_FROM_REP103 = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])


def transform(stamp_ns, parent, child, translation, rotation):
    return {
        "header": {"stamp": {"sec": stamp_ns // 1_000_000_000, "nanosec": stamp_ns % 1_000_000_000}, "frame_id": parent},
        "child_frame_id": child,
        "transform": {
            "translation": dict(zip("xyz", map(float, translation))),
            "rotation": dict(zip("xyzw", map(float, quaternion(rotation)))),
        },
    }


def main():
    src, dst = sys.argv[1], sys.argv[2]
    rng = np.random.default_rng(0)
    with open(src) as f:
        rows = [r for r in csv.DictReader(f) if r["qw"] not in ("", "nan", "NaN")]
    with open(dst, "wb") as out:
        writer = Writer(out)
        schema = writer.register_msgdef("tf2_msgs/msg/TFMessage", TF_MESSAGE)
        first = rows[0]
        t0 = int(first["timestamp_ns"])
        head0 = np.array([float(first[k]) for k in "xyz"])
        yaw = np.radians(30.0)
        torso_rotation = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
        torso_at = head0 + torso_rotation @ np.array([-0.05, 0.0, -0.5])
        writer.write_message(
            "/tf_static", schema, {"transforms": [transform(t0, "world", "torso", torso_at, torso_rotation)]},
            log_time=t0, publish_time=t0)
        for r in rows:
            stamp = int(r["timestamp_ns"])
            at = np.array([float(r[k]) for k in "xyz"])
            world_head = matrix(np.array([float(r[k]) for k in ("qx", "qy", "qz", "qw")])) @ OPTICAL_FROM_REP103
            local_at = torso_rotation.T @ (at - torso_at)
            local = torso_rotation.T @ world_head
            logged = stamp + int(rng.uniform(4e6, 12e6))
            writer.write_message(
                "/tf", schema, {"transforms": [transform(stamp, "torso", "head", local_at, local)]},
                log_time=logged, publish_time=logged)
        writer.finish()


if __name__ == "__main__":
    main()
