"""ROS 1 bags of a simulated sequence, written with rosbags (no ROS install needed).

Topics: PointCloud2 on the sensor frame, /tf odom -> base_footprint per frame, /tf_static
base_footprint -> sensor (the mount: height and tilt) and base_footprint -> base_link (latched),
and the ground truth as a LaserScan (one ray per CAD direction, ranges = accessible depth, R where
free; intensities = category codes).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from rosbags.rosbag1 import Writer

from cad_layer import GridSpec
from cad_train.data.bags import typestore

POINTS_TOPIC, GROUND_TRUTH_TOPIC = "/points", "/cad/ground_truth"
ODOM_FRAME, FOOTPRINT_FRAME, BASE_FRAME, SENSOR_FRAME = "odom", "base_footprint", "base_link", "lidar"


def quaternion(r: np.ndarray) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation matrix (Shepperd's method, stable for every rotation)."""
    trace = np.trace(r)
    if trace > 0:
        s = 2.0 * math.sqrt(trace + 1.0)
        q = ((r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, 0.25 * s)
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(1.0 + r[i, i] - r[j, j] - r[k, k])
        v = [0.0, 0.0, 0.0]
        v[i], v[j], v[k] = 0.25 * s, (r[j, i] + r[i, j]) / s, (r[k, i] + r[i, k]) / s
        q = (*v, (r[k, j] - r[j, k]) / s)
    return tuple(float(c) for c in q)


class BagWriter:
    def __init__(self, path: str | Path, mount: np.ndarray, grid: GridSpec):
        """`mount`: base_footprint -> sensor (height and tilt, cad_layer.ground.Mount.model_frame)."""
        self.store = typestore()
        self.t = self.store.types
        path = Path(path)
        if path.exists():
            path.unlink()
        self.writer = Writer(path)
        self.writer.open()
        self.points = self.writer.add_connection(POINTS_TOPIC, "sensor_msgs/msg/PointCloud2", typestore=self.store)
        self.tf = self.writer.add_connection("/tf", "tf2_msgs/msg/TFMessage", typestore=self.store)
        self.tf_static = self.writer.add_connection(
            "/tf_static", "tf2_msgs/msg/TFMessage", typestore=self.store, latching=1
        )
        self.truth = self.writer.add_connection(GROUND_TRUTH_TOPIC, "sensor_msgs/msg/LaserScan", typestore=self.store)
        self.num_directions, self.radius = grid.num_directions, grid.radius
        self.mount = np.asarray(mount, np.float64)
        self.seq = 0

    def _header(self, stamp_ns: int, frame: str):
        sec, nsec = divmod(stamp_ns, 1_000_000_000)
        return self.t["std_msgs/msg/Header"](
            seq=self.seq, stamp=self.t["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec), frame_id=frame
        )

    def _transform(self, stamp_ns: int, parent: str, child: str, matrix: np.ndarray):
        T = self.t
        x, y, z, w = quaternion(matrix[:3, :3])
        q = T["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=w)
        xyz = matrix[:3, 3]
        v = T["geometry_msgs/msg/Vector3"](x=float(xyz[0]), y=float(xyz[1]), z=float(xyz[2]))
        return T["geometry_msgs/msg/TransformStamped"](
            header=self._header(stamp_ns, parent),
            child_frame_id=child,
            transform=T["geometry_msgs/msg/Transform"](translation=v, rotation=q),
        )

    def _write(self, connection, stamp_ns: int, msg, typename: str) -> None:
        self.writer.write(connection, stamp_ns, self.store.serialize_ros1(msg, typename))

    def add(
        self, stamp_ns: int, sensor_pose: np.ndarray, points: np.ndarray, depths: np.ndarray, category: np.ndarray
    ) -> None:
        T = self.t
        if self.seq == 0:
            static = [
                self._transform(stamp_ns, FOOTPRINT_FRAME, SENSOR_FRAME, self.mount),
                self._transform(stamp_ns, FOOTPRINT_FRAME, BASE_FRAME, np.eye(4)),
            ]
            self._write(
                self.tf_static, stamp_ns, T["tf2_msgs/msg/TFMessage"](transforms=static), "tf2_msgs/msg/TFMessage"
            )
        base = sensor_pose @ np.linalg.inv(self.mount)  # the vehicle tilts with the sensor on it
        tf = T["tf2_msgs/msg/TFMessage"](transforms=[self._transform(stamp_ns, ODOM_FRAME, FOOTPRINT_FRAME, base)])
        self._write(self.tf, stamp_ns, tf, "tf2_msgs/msg/TFMessage")
        fields = [
            T["sensor_msgs/msg/PointField"](name=n, offset=4 * i, datatype=7, count=1)
            for i, n in enumerate(("x", "y", "z", "intensity"))
        ]
        cloud = T["sensor_msgs/msg/PointCloud2"](
            header=self._header(stamp_ns, SENSOR_FRAME),
            height=1,
            width=len(points),
            fields=fields,
            is_bigendian=False,
            point_step=16,
            row_step=16 * len(points),
            data=np.ascontiguousarray(points, "<f4").view(np.uint8).reshape(-1),
            is_dense=False,
        )
        self._write(self.points, stamp_ns, cloud, "sensor_msgs/msg/PointCloud2")
        step = 2 * math.pi / self.num_directions
        scan = T["sensor_msgs/msg/LaserScan"](
            header=self._header(stamp_ns, SENSOR_FRAME),
            angle_min=-math.pi + step / 2,
            angle_max=-math.pi + step / 2 + step * (self.num_directions - 1),
            angle_increment=step,
            time_increment=0.0,
            scan_time=0.0,
            range_min=0.0,
            range_max=float(self.radius),
            ranges=depths.astype(np.float32),
            intensities=category.astype(np.float32),
        )
        self._write(self.truth, stamp_ns, scan, "sensor_msgs/msg/LaserScan")
        self.seq += 1

    def close(self) -> None:
        self.writer.close()
