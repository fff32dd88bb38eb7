"""Poses for a recording that carries none (a bag without tf, a folder without poses.txt): KISS-ICP
LiDAR odometry (`kiss-icp`), scan to local map, as `cad-train autolabel --poses kiss-icp` uses it.

KISS-ICP gives every scan's pose in the first scan's sensor frame. The labeller wants sensor ->
odom with z up (cad_train.data.kitti), so the odom frame here is the first scan's levelled ground
frame: pose_k = M T_k, with M the mount's sensor -> ground transform (cad_layer.ground.Mount).
The scans carry no per-point times, so KISS-ICP runs without de-skewing.

Odometry that fails says so instead of handing on a wrong map: a scan with too few points in
range, a pose that is not finite, or a step between scans no ground robot makes.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from cad_layer.ground import Mount
from cad_layer.transforms import motion_between
from cad_train.common.progress import progress

MIN_POINTS = 200  # in range, per scan: fewer gives KISS-ICP nothing to align
MAX_STEP = 3.0  # m between consecutive scans (30 m/s at 10 Hz)
MAX_TURN = np.deg2rad(45.0)  # between consecutive scans


class OdometryError(ValueError):
    """KISS-ICP could not place a recording's scans; the message says where and why."""


def check_step(previous: np.ndarray, pose: np.ndarray, k: int) -> None:
    """Refuses a step from one scan's pose to the next that no ground robot makes."""
    shift, turn = motion_between(previous, pose)
    if shift > MAX_STEP or turn > MAX_TURN:
        raise OdometryError(
            f"scan {k}: KISS-ICP moved the sensor {shift:.2f} m and {np.rad2deg(turn):.0f} deg from the scan "
            f"before (at most {MAX_STEP:g} m and {np.rad2deg(MAX_TURN):.0f} deg): it lost track"
        )


def lidar_odometry(
    scans: Iterable[np.ndarray], count: int, mount: Mount, max_range: float = 60.0, min_range: float = 1.0,
    voxel_size: float | None = None,
) -> np.ndarray:  # fmt: skip
    """(count, 4, 4) sensor -> odom poses of `scans` ((n, 4) x y z intensity each, in the sensor
    frame; read one at a time) from KISS-ICP. `min_range` drops the robot's own returns;
    `max_range` far, sparse ones; `voxel_size` defaults to KISS-ICP's max_range / 100."""
    from kiss_icp.config import KISSConfig
    from kiss_icp.kiss_icp import KissICP

    if count < 2:
        raise OdometryError(f"odometry needs at least 2 scans, got {count}")
    config = KISSConfig()
    config.data.deskew = False
    config.data.max_range, config.data.min_range = float(max_range), float(min_range)
    config.mapping.voxel_size = voxel_size or float(max_range) / 100.0  # KISS-ICP's own default rule
    config.registration.max_num_threads = 1  # beside a training run on 2 cores
    odometry = KissICP(config)
    levelled = mount.model_frame()
    poses = []
    for k, scan in enumerate(progress(scans, "KISS-ICP odometry", total=count)):
        points = np.asarray(scan, dtype=np.float64)[:, :3]
        points = points[np.isfinite(points).all(axis=1)]
        reach = np.linalg.norm(points, axis=1)
        in_range = int(((reach > min_range) & (reach < max_range)).sum())
        if in_range < MIN_POINTS:
            raise OdometryError(
                f"scan {k}: {in_range} points between {min_range:g} and {max_range:g} m, KISS-ICP needs at "
                f"least {MIN_POINTS}"
            )
        odometry.register_frame(points, np.zeros(len(points)))
        pose = levelled @ odometry.last_pose
        if not np.isfinite(pose).all():
            raise OdometryError(f"scan {k}: KISS-ICP gave a pose that is not finite")
        if poses:
            check_step(poses[-1], pose, k)
        poses.append(pose)
    if len(poses) != count:
        raise OdometryError(f"{len(poses)} scans for {count} expected")
    return np.stack(poses)
