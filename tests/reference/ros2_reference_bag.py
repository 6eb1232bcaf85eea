"""A ROS 2 bag written by the reference Python encoder, for attn-io's decoding tests.

    python -m venv .venv && .venv/bin/pip install mcap==1.6.0 mcap-ros2-support==0.6.0
    .venv/bin/python tests/reference/ros2_reference_bag.py

Writes ros2_reference.mcap (PoseStamped on /head/pose, a TF chain map → odom → base_link →
head on /tf and /tf_static) and ros2_reference.json (the values given to the encoder), next to
this file. crates/attn-io/tests/reference.rs decodes the bag and compares.
"""
import json
import math
import pathlib

from mcap_ros2.writer import Writer

from ros2_msgdefs import POSE_STAMPED, TF_MESSAGE

here = pathlib.Path(__file__).parent
poses, tfs = [], []
with open(here / "ros2_reference.mcap", "wb") as f:
    w = Writer(f)
    ps = w.register_msgdef("geometry_msgs/msg/PoseStamped", POSE_STAMPED)
    tf = w.register_msgdef("tf2_msgs/msg/TFMessage", TF_MESSAGE)

    def tr(parent, child, t, xyz, yaw):
        q = [0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)]
        return {
            "header": {"stamp": {"sec": t // 10**9, "nanosec": t % 10**9}, "frame_id": parent},
            "child_frame_id": child,
            "transform": {"translation": dict(zip("xyz", xyz)), "rotation": dict(zip("xyzw", q))},
        }

    static = [tr("map", "odom", 10**9, [1.0, 2.0, 0.0], 0.5), tr("base_link", "head", 10**9, [0.1, 0.0, 1.2], 0.0)]
    w.write_message("/tf_static", tf, {"transforms": static}, log_time=10**9, publish_time=10**9)
    for k in range(50):
        t = 10**9 + k * 50_000_000  # 20 Hz
        yaw = 0.02 * k
        pos = [0.3 * math.cos(0.1 * k), 0.3 * math.sin(0.1 * k), 1.25 + 0.01 * k]
        q = [0.05 * math.sin(0.2 * k), 0.0, math.sin(yaw / 2), math.cos(yaw / 2)]
        n = math.sqrt(sum(c * c for c in q))
        q = [c / n for c in q]
        msg = {
            "header": {"stamp": {"sec": t // 10**9, "nanosec": t % 10**9}, "frame_id": "world"},
            "pose": {"position": dict(zip("xyz", pos)), "orientation": dict(zip("xyzw", q))},
        }
        w.write_message("/head/pose", ps, msg, log_time=t + 3_000_000, publish_time=t)
        poses.append({"t_ns": t, "position": pos, "xyzw": q})
        odom_xyz = [0.05 * k, 0.0, 0.0]
        w.write_message("/tf", tf, {"transforms": [tr("odom", "base_link", t, odom_xyz, yaw)]}, log_time=t, publish_time=t)
        tfs.append({"t_ns": t, "odom_base_link_xyz": odom_xyz, "yaw": yaw})
    w.finish()

(here / "ros2_reference.json").write_text(
    json.dumps({"generator": "tests/reference/ros2_reference_bag.py", "mcap": "1.6.0", "mcap-ros2-support": "0.6.0",
                "poses": poses, "tf": tfs,
                "static": {"map_odom_xyz": [1.0, 2.0, 0.0], "map_odom_yaw": 0.5, "base_link_head_xyz": [0.1, 0.0, 1.2]}}) + "\n")
print("wrote ros2_reference.mcap and ros2_reference.json")
