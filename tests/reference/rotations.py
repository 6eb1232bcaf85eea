"""Rotations for meeting_scene.py and poses_to_tf_mcap.py (numpy only): a rotation matrix's
quaternion and back, and the optical head axes looking along a direction. Quaternions are
(x, y, z, w). workbench_scene.py keeps its own trace-only quaternion (always w > 0), so that the
scenes measured in docs/evaluation.md regenerate to the byte; this one may return either sign
where the trace is not positive, the same rotation."""
import numpy as np


def quaternion(m):
    """The quaternion of a rotation matrix (Shepperd's method: from the trace when it is
    positive, else from the largest diagonal element)."""
    t = np.trace(m)
    if t > 0:
        s = 2.0 * np.sqrt(1.0 + t)
        return np.array([(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, s / 4])
    i = int(np.argmax(np.diag(m)))
    j, k = (i + 1) % 3, (i + 2) % 3
    s = 2.0 * np.sqrt(1.0 + m[i, i] - m[j, j] - m[k, k])
    q = np.zeros(4)
    q[i], q[j], q[k], q[3] = s / 4, (m[j, i] + m[i, j]) / s, (m[k, i] + m[i, k]) / s, (m[k, j] - m[j, k]) / s
    return q


def matrix(q):
    """The rotation matrix of a quaternion (normalised first)."""
    x, y, z, w = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def look_quaternion(direction):
    """Optical head axes (x right, y down, z forward) looking along `direction`, upright in a
    world whose z is up (no roll)."""
    z = direction / np.linalg.norm(direction)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    return quaternion(np.column_stack([x, np.cross(z, x), z]))
