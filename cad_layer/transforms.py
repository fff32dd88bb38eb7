"""geometry_msgs/Transform (rospy or rosbags message, duck-typed) -> 4x4 matrix: one conversion for
the node's tf2 lookups and the bag reader's /tf replay; and how far one pose lies from another."""

from __future__ import annotations

import numpy as np


def transform_to_matrix(transform) -> np.ndarray:
    q, t = transform.rotation, transform.translation
    x, y, z, w = q.x, q.y, q.z, q.w
    m = np.eye(4)
    m[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    m[:3, 3] = [t.x, t.y, t.z]
    return m


def motion_between(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """(m, rad) from rigid pose `a` to `b`: the distance between their origins and the angle of the
    rotation that turns one into the other (the runtime's and the odometry's sanity checks)."""
    turn = float(np.arccos(np.clip((np.trace(a[:3, :3].T @ b[:3, :3]) - 1) / 2, -1.0, 1.0)))
    return float(np.linalg.norm(b[:3, 3] - a[:3, 3])), turn
