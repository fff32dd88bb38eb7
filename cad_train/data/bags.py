"""Unlabelled training frames from ROS 1 bags, read with rosbags (no ROS install needed).

A bag is converted once into a KITTI-style sequence (velodyne/*.bin, poses.txt), so that training
reads bags and folders through one code path. Sensor poses come from /tf and /tf_static: the chain
from the cloud's frame up to the odom frame, at the cloud's stamp.
"""

from __future__ import annotations

import logging
from bisect import bisect_right
from pathlib import Path

import numpy as np
from rosbags.rosbag1 import Reader

from cad_layer import pointcloud2_to_array
from cad_train.sim.bag import typestore

log = logging.getLogger(__name__)


def _matrix(transform) -> np.ndarray:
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


class TransformTree:
    """parent <- child transforms over time; lookups take the latest at or before a stamp."""

    def __init__(self):
        self.links: dict[str, tuple[str, list[int], list[np.ndarray]]] = {}
        self.static: dict[str, tuple[str, np.ndarray]] = {}

    def add(self, msg, static: bool) -> None:
        for tf in msg.transforms:
            child, parent = tf.child_frame_id.lstrip("/"), tf.header.frame_id.lstrip("/")
            if static:
                self.static[child] = (parent, _matrix(tf.transform))
                continue
            stamp = tf.header.stamp.sec * 1_000_000_000 + tf.header.stamp.nanosec
            _, stamps, mats = self.links.setdefault(child, (parent, [], []))
            k = bisect_right(stamps, stamp)
            stamps.insert(k, stamp)
            mats.insert(k, _matrix(tf.transform))

    def lookup(self, target: str, source: str, stamp: int, tolerance_ns: int) -> np.ndarray | None:
        """target <- source at stamp, or None when the chain is broken or too old."""
        pose, frame = np.eye(4), source.lstrip("/")
        for _ in range(64):
            if frame == target:
                return pose
            if frame in self.static:
                parent, m = self.static[frame]
            elif frame in self.links:
                parent, stamps, mats = self.links[frame]
                k = bisect_right(stamps, stamp) - 1
                if k < 0 or stamp - stamps[k] > tolerance_ns:
                    return None
                m = mats[k]
            else:
                return None
            pose, frame = m @ pose, parent
        return None


def bag_to_sequence(
    bag: str | Path,
    out: str | Path,
    points_topic: str | None = None,
    odom_frame: str = "odom",
    tolerance_s: float = 0.2,
) -> Path:
    """Writes out/velodyne/*.bin and out/poses.txt; returns out. Frames without a pose are skipped."""
    bag, out = Path(bag), Path(out)
    store = typestore()
    tree = TransformTree()
    with Reader(bag) as reader:
        clouds = [c for c in reader.connections if c.msgtype == "sensor_msgs/msg/PointCloud2"]
        if points_topic:
            clouds = [c for c in clouds if c.topic == points_topic]
        if not clouds:
            raise ValueError(f"{bag}: no PointCloud2 topic" + (f" named {points_topic}" if points_topic else ""))
        if len({c.topic for c in clouds}) > 1:
            raise ValueError(f"{bag}: several PointCloud2 topics {sorted({c.topic for c in clouds})}; pick one")
        tfs = [c for c in reader.connections if c.topic in ("/tf", "/tf_static")]
        for connection, _, raw in reader.messages(connections=tfs):
            tree.add(store.deserialize_ros1(raw, connection.msgtype), connection.topic == "/tf_static")
        (out / "velodyne").mkdir(parents=True, exist_ok=True)
        poses, skipped = [], 0
        for connection, _, raw in reader.messages(connections=clouds):
            msg = store.deserialize_ros1(raw, connection.msgtype)
            stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            pose = tree.lookup(odom_frame, msg.header.frame_id, stamp, int(tolerance_s * 1e9))
            if pose is None:
                skipped += 1
                continue
            points = pointcloud2_to_array(msg)
            points.astype("<f4").tofile(out / "velodyne" / f"{len(poses):06d}.bin")
            poses.append(pose)
    if skipped:
        log.warning("%s: %d clouds had no transform to %s and were skipped", bag, skipped, odom_frame)
    if not poses:
        raise ValueError(f"{bag}: no cloud could be placed in frame {odom_frame!r} (missing /tf?)")
    np.savetxt(out / "poses.txt", np.array([p[:3].reshape(-1) for p in poses]), fmt="%.9e")
    return out
