"""Arrays <-> ROS 1 messages for the node (rospy message classes; no logic beyond the conversion)."""

from __future__ import annotations

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, Pose, Quaternion
from nav_msgs.msg import OccupancyGrid
from sensor_msgs.msg import LaserScan
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker

from cad_layer.outputs import ray_angles


def laser_scan(header: Header, ranges: np.ndarray, confidence: np.ndarray, radius: float, period: float) -> LaserScan:
    n = len(ranges)
    angles = ray_angles(n)
    return LaserScan(
        header=header,
        angle_min=float(angles[0]),
        angle_max=float(angles[-1]),
        angle_increment=float(2 * np.pi / n),
        time_increment=0.0,
        scan_time=float(period),
        range_min=0.0,
        range_max=float(radius),
        ranges=ranges.astype(np.float32).tolist(),
        intensities=confidence.astype(np.float32).tolist(),
    )


def occupancy_grid(header: Header, cells: np.ndarray, resolution: float, corner: float, stamp_info) -> OccupancyGrid:
    grid = OccupancyGrid(header=header)
    grid.info.map_load_time = stamp_info
    grid.info.resolution = float(resolution)
    grid.info.height, grid.info.width = cells.shape
    grid.info.origin = Pose(position=Point(corner, corner, 0.0), orientation=Quaternion(0, 0, 0, 1))
    grid.data = cells.reshape(-1).tolist()
    return grid


def border_marker(header: Header, xy: np.ndarray) -> Marker:
    marker = Marker(header=header, ns="cad_border", id=0, type=Marker.POINTS, action=Marker.ADD)
    marker.pose.orientation.w = 1.0
    marker.scale.x = marker.scale.y = 0.08
    marker.color = ColorRGBA(1.0, 0.3, 0.1, 1.0)
    marker.points = [Point(float(x), float(y), 0.0) for x, y in xy]
    return marker


def diagnostics(header: Header, name: str, level: int, message: str, values: dict) -> DiagnosticArray:
    status = DiagnosticStatus(level=level, name=name, message=message, hardware_id="cad_layer")
    status.values = [KeyValue(str(k), f"{v:.3f}" if isinstance(v, float) else str(v)) for k, v in values.items()]
    return DiagnosticArray(header=header, status=[status])
