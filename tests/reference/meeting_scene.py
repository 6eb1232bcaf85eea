"""An independent meeting with a robot, written from issue 13's description of real data without
attn's simulator (numpy only), to check `attn meeting` on a generator whose assumptions are not
attn-sim's (docs/evaluation.md, "An independent meeting").

    python3 tests/reference/meeting_scene.py SEED OUT_DIR [--minutes M] [--path] [--facing-robot] [--exhibits]
    attn meeting --poses OUT/poses.csv --targets OUT/targets.json --out OUT/run
    attn eval --track OUT/run/track.csv --labels OUT/labels.csv

The scene: three or four people seated unevenly round a table (world z up, heads 1.1–1.3 m
above the floor, swaying by a few cm) and a robot, a sphere of 12–20 cm on or beside the table
at a free place, which speaks in four turns of ten.

What differs from attn-sim (crates/attn-sim/src/meeting.rs):
- each person's torso faces the table's centre give or take 20°, and the head takes its share
  of a gaze shift from the torso's direction; with `--path`, from where the head was (the head
  takes its share of each shift from its previous direction), a path-dependent undershoot;
  with `--facing-robot`, two people stand side by side 0.7–1.2 m apart, the robot 1.3–2 m in
  front of them, and their torsos face the robot (as in a human–robot interaction study);
  with `--exhibits`, two or three objects that targets.json does not list (paintings on the
  walls, 2.5–4 m from the table's centre) are what the robot talks about: in half its turns
  the robot explains one, and the listeners look at it for 2–8 s at a time (labelled `none`,
  clustered in one direction per exhibit, unlike the looks away, which scatter);
- one person turns the head only about half-way (share 0.45–0.5), the others 0.6–0.95, and
  the tilt's share is 0.2–0.6;
- a listener looks at the speaker, at another person, down at the table or away from the
  group (beyond every target, to the side); looks at the robot while it speaks last 3–15 s
  (long stretches on one target); the speaker looks round at the others;
- the eyes land before the head: the label switches 20–40 % of the way through a head turn of
  0.25–0.5 s;
- noisy pan (white 2–4° and a drift of 3°) and a tilt that is nearly useless (white 6° and a
  drift of 6°);
- each person on a clock of their own at 20–25 Hz with every interval drawn afresh, and one or
  two dropouts a minute of 0.3–2 s with no row at all.

Writes conditions.json (the draw), poses.csv (`timestamp_ns,person,x,y,z,qx,qy,qz,qw`, optical head axes: x right, y down,
z forward), targets.json (the robot as a sphere) and labels.csv
(`timestamp_ns,person,target,pose_valid`, a row per pose and per frame of a dropout).
"""
import argparse
import json
from pathlib import Path

import numpy as np

from rotations import look_quaternion

NAMES = ["ana", "ben", "chloe", "dev"]


def direction(pan, tilt):
    return np.array([np.cos(tilt) * np.cos(pan), np.cos(tilt) * np.sin(pan), np.sin(tilt)])


def angles(v):
    return np.arctan2(v[1], v[0]), np.arctan2(v[2], np.hypot(v[0], v[1]))


def wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("seed", type=int)
    ap.add_argument("out", type=Path)
    ap.add_argument("--minutes", type=float, default=4.0)
    ap.add_argument("--path", action="store_true", help="the head takes its share of each shift from where it was")
    ap.add_argument("--facing-robot", action="store_true",
                    help="two people standing side by side, facing the robot in front of them")
    ap.add_argument("--exhibits", action="store_true",
                    help="unlisted objects (paintings) the robot talks about and people look at")
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    args.out.mkdir(parents=True, exist_ok=True)
    duration = args.minutes * 60.0

    # seats: uneven places round the table, and the robot at the widest free place
    n = 2 if args.facing_robot else int(rng.integers(3, 5))
    names = NAMES[:n]
    if args.facing_robot:
        # two people standing side by side, 0.7-1.2 m apart, the robot 1.3-2 m in front of them
        robot_radius = rng.uniform(0.12, 0.2)
        apart, ahead = rng.uniform(0.7, 1.2), rng.uniform(1.3, 2.0)
        heads = [np.array([0.0, side * apart / 2, rng.uniform(1.5, 1.8)]) for side in (1.0, -1.0)]
        robot = np.array([ahead, rng.uniform(-0.2, 0.2), rng.uniform(0.5, 1.2)])
    else:
        radius = rng.uniform(0.9, 1.3)
        places = np.sort(rng.uniform(0, 2 * np.pi, n))
        while np.min(np.diff(np.r_[places, places[0] + 2 * np.pi])) < np.radians(45):
            places = np.sort(rng.uniform(0, 2 * np.pi, n))
        gaps = np.diff(np.r_[places, places[0] + 2 * np.pi])
        widest = int(np.argmax(gaps))
        robot_at_angle = places[widest] + gaps[widest] / 2
        robot_radius = rng.uniform(0.12, 0.2)
        robot = np.array([radius * np.cos(robot_at_angle), radius * np.sin(robot_at_angle), rng.uniform(0.9, 1.3)])
        heads = [np.array([radius * np.cos(a), radius * np.sin(a), rng.uniform(1.1, 1.3)]) for a in places]
    exhibits = []
    if args.exhibits:
        centre = np.mean(heads, axis=0)
        for _ in range(int(rng.integers(2, 4))):
            at, distance, height = rng.uniform(0, 2 * np.pi), rng.uniform(2.5, 4.0), rng.uniform(1.3, 2.0)
            exhibits.append(np.array([centre[0] + distance * np.cos(at), centre[1] + distance * np.sin(at), height]))
    (args.out / "targets.json").write_text(json.dumps({
        "frame_id": "world",
        "targets": [{"name": "robot", "sphere": {"center": robot.round(4).tolist(), "radius": round(robot_radius, 4)}}],
    }, indent=1))

    # each person's head
    share = rng.uniform(0.6, 0.95, n)
    share[0] = rng.uniform(0.45, 0.5)
    tilt_share = rng.uniform(0.2, 0.6, n)
    # each torso faces the table's centre, or the robot (--facing-robot), give or take 20°
    faces = [robot - h if args.facing_robot else -h for h in heads]
    torso = [angles(f)[0] + np.radians(rng.uniform(-20, 20)) for f in faces]
    pan_noise = rng.uniform(2.0, 4.0)

    (args.out / "conditions.json").write_text(json.dumps({
        "seed": args.seed, "path": args.path, "facing_robot": args.facing_robot, "people": names, "heads": [h.round(4).tolist() for h in heads],
        "robot": robot.round(4).tolist(), "pan_share": share.round(4).tolist(),
        "tilt_share": tilt_share.round(4).tolist(), "torso_pan_deg": np.degrees(torso).round(2).tolist(),
        "pan_noise_deg": round(pan_noise, 3),
        **({"exhibits": [e.round(4).tolist() for e in exhibits]} if args.exhibits else {}),
    }, indent=1))

    # the conversation: who speaks (a person or the robot), turn by turn
    turns, t = [], 0.0
    while t < duration:
        speaker = "robot" if rng.random() < 0.4 else names[int(rng.integers(n))]
        length = rng.uniform(2.0, 12.0)
        # with --exhibits, the robot explains one in half its turns
        topic = int(rng.integers(len(exhibits))) if exhibits and speaker == "robot" and rng.random() < 0.5 else None
        turns.append((t, t + length, speaker, topic))
        t += length

    def turn_at(time):
        for a, b, s, topic in turns:
            if a <= time < b:
                return s, topic
        return turns[-1][2], turns[-1][3]

    def speaker_at(time):
        return turn_at(time)[0]

    def sway(p, time):
        return heads[p] + 0.02 * np.array([np.sin(0.7 * time + p), np.cos(0.5 * time + 2 * p), 0.5 * np.sin(0.3 * time)])

    def aim(p, focus, time):
        """Where person p's eyes go: (pan, tilt) of the focus, or of a look at nobody."""
        here = sway(p, time)
        if focus == "robot":
            return angles(robot - here)
        if focus in names:
            return angles(sway(names.index(focus), time) - here)
        kind = focus[1]
        if kind == "exhibit":  # an object targets.json does not list
            return angles(exhibits[focus[2]] - here)
        if kind == "table":  # down at the table in front
            return torso[p] + np.radians(rng.uniform(-25, 25)), np.radians(rng.uniform(-45, -25))
        # away from the group: beyond every target, to one side
        pans = [wrap(angles(robot - here)[0] - torso[p])] + [
            wrap(angles(heads[q] - here)[0] - torso[p]) for q in range(n) if q != p]
        side = 1.0 if rng.random() < 0.5 else -1.0
        edge = max(pans) if side > 0 else min(pans)
        return torso[p] + edge + side * np.radians(rng.uniform(25, 50)), np.radians(rng.uniform(-10, 10))

    def next_focus(p, time):
        speaker = speaker_at(time)
        me = names[p]
        others = [q for q in names if q != me] + ["robot"]
        if speaker == me:
            u = rng.random()
            focus = others[int(rng.integers(len(others)))] if u < 0.7 else ("none", "table" if u < 0.9 else "away")
            return focus, rng.uniform(0.8, 4.0)
        topic = turn_at(time)[1]
        if topic is not None and rng.random() < 0.5:
            return ("none", "exhibit", topic), rng.uniform(2.0, 8.0)
        u = rng.random()
        if u < 0.6:
            focus = speaker
        elif u < 0.75:
            focus = others[int(rng.integers(len(others)))]
        elif u < 0.9:
            focus = ("none", "table")
        else:
            focus = ("none", "away")
        hold = rng.uniform(3.0, 15.0) if focus == "robot" and speaker == "robot" else rng.uniform(0.5, 4.0)
        return focus, hold

    start_ns = 1_700_000_000_000_000_000
    with open(args.out / "poses.csv", "w") as poses, open(args.out / "labels.csv", "w") as labels:
        poses.write("timestamp_ns,person,x,y,z,qx,qy,qz,qw\n")
        labels.write("timestamp_ns,person,target,pose_valid\n")
        rows = []
        for p, me in enumerate(names):
            dropouts = []
            for _ in range(int(rng.integers(1, 3) * args.minutes)):
                a = rng.uniform(0, duration)
                dropouts.append((a, a + rng.uniform(0.3, 2.0)))
            t = rng.uniform(0.0, 0.05)
            focus, hold = next_focus(p, t)
            gaze = aim(p, focus, t)
            head_from = head_to = (torso[p] + share[p] * wrap(gaze[0] - torso[p]), tilt_share[p] * gaze[1])
            turn_start, turn_length, switch = t, 0.3, t
            label, previous = focus, focus
            until = t + hold
            drift = np.zeros(2)
            while t < duration:
                if t >= until:
                    previous = focus
                    focus, hold = next_focus(p, t)
                    gaze = aim(p, focus, t)
                    head_from = head_now
                    base = head_from[0] if args.path else torso[p]
                    head_to = (base + share[p] * wrap(gaze[0] - base), tilt_share[p] * gaze[1])
                    turn_start, turn_length = t, rng.uniform(0.25, 0.5)
                    switch = t + rng.uniform(0.2, 0.4) * turn_length
                    until = t + hold
                s = min(max((t - turn_start) / turn_length, 0.0), 1.0)
                blend = 10 * s**3 - 15 * s**4 + 6 * s**5
                head_now = (head_from[0] + blend * wrap(head_to[0] - head_from[0]),
                            head_from[1] + blend * (head_to[1] - head_from[1]))
                label = focus if t >= switch else previous
                truth = label if isinstance(label, str) else "none"
                drift = 0.98 * drift + 0.2 * np.array([rng.normal(0, 3.0), rng.normal(0, 6.0)])
                pan = head_now[0] + np.radians(rng.normal(0, pan_noise) + drift[0])
                tilt = head_now[1] + np.radians(rng.normal(0, 6.0) + drift[1])
                ts = start_ns + int(round(t * 1e9))
                if any(a <= t < b for a, b in dropouts):
                    rows.append((ts, None, f"{ts},{me},{truth},0\n"))
                else:
                    at = sway(p, t)
                    q = look_quaternion(direction(pan, tilt))
                    pose = f"{ts},{me},{at[0]:.4f},{at[1]:.4f},{at[2]:.4f},{q[0]:.6f},{q[1]:.6f},{q[2]:.6f},{q[3]:.6f}\n"
                    rows.append((ts, pose, f"{ts},{me},{truth},1\n"))
                t += rng.uniform(0.040, 0.050)
        rows.sort(key=lambda r: r[0])
        for _, pose, label in rows:
            if pose is not None:
                poses.write(pose)
            labels.write(label)


if __name__ == "__main__":
    main()
