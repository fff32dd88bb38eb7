"""Poses for a recording that carries none (a bag without tf, a folder without poses.txt): KISS-ICP
LiDAR odometry (`kiss-icp`), scan to local map, as `cad-train autolabel --poses kiss-icp` uses it.

KISS-ICP gives every scan's pose in the first scan's sensor frame. The labeller wants sensor ->
odom with z up (cad_train.data.kitti), so the odom frame here is the first scan's levelled ground
frame: pose_k = M T_k, with M the mount's sensor -> ground transform (cad_layer.ground.Mount).
The scans carry no per-point times, so KISS-ICP runs without de-skewing.

`recording_odometry` runs it twice and takes from each pass what it measures well
(docs/autolabel.md, "KISS-ICP poses"). On the full scans the ground's rings, which move with the
sensor, hold the travel back (3.8 of 4.7 m on a parking lot), but fix the height. Without the
points near the mount's ground plane the travel and heading come right (0.05 m), the height does
not. Neither gets the sway right to the 0.1 degree a ground map of 8 cm steps needs (KISS-ICP's
pitch drifted 0.4 degrees on a street), so each scan's roll and pitch come from the plane of its own
ground (cad_layer.mount_check.fit_ground), shifted by the recording's median difference to
KISS-ICP's: a slope or a mount error that holds over the recording stays as KISS-ICP measured it.

Odometry that fails says so instead of handing on a wrong map: a scan with too few points in
range, a pose that is not finite, or a step between scans no ground robot makes.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from cad_layer.ground import Mount
from cad_layer.mount_check import fit_ground
from cad_layer.transforms import motion_between
from cad_train.common.progress import progress

MIN_POINTS = 200  # in range, per scan: fewer gives KISS-ICP nothing to align
MAX_STEP = 3.0  # m between consecutive scans (30 m/s at 10 Hz)
MAX_TURN = np.deg2rad(45.0)  # between consecutive scans
GROUND_CUT = 0.25  # m above the mount's ground plane: the travel pass sees no ground rings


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


@dataclass(frozen=True)
class Odometry:
    poses: np.ndarray  # (count, 4, 4) sensor -> odom
    how: str  # what was measured how, for the command to say


def recording_odometry(scan: Callable[[int], np.ndarray], count: int, mount: Mount) -> Odometry:
    """Poses of a recording's `count` scans (`scan(k)`: (n, 4), sensor frame) from two KISS-ICP
    passes and each scan's ground plane (module docstring)."""
    full = lidar_odometry((scan(k) for k in range(count)), count, mount)
    above = mount.model_frame()[2]  # a sensor-frame point's height over the mount's ground plane
    try:
        travel = lidar_odometry(
            (s[s[:, :3] @ above[:3] + above[3] > GROUND_CUT] for s in (scan(k) for k in range(count))), count, mount
        )
    except OdometryError as error:  # an open field: nothing but ground to align on
        return Odometry(full, f"KISS-ICP on the full scans (without the ground it failed: {error})")
    kiss = pitch_roll(full)
    fits = [fit_ground(scan(k), mount) for k in range(count)]
    ground = np.array([pitch_roll(f.levelled(mount).model_frame()[None])[0] if f else a
                       for f, a in zip(fits, kiss, strict=True)])  # fmt: skip
    attitude = ground - np.median(ground - kiss, axis=0)
    poses = full.copy()
    yaw = Rotation.from_matrix(travel[:, :3, :3]).as_euler("ZYX")[:, 0]
    poses[:, :3, :3] = Rotation.from_euler("ZYX", np.column_stack([yaw, attitude])).as_matrix()
    poses[:, :2, 3] = travel[:, :2, 3]
    fitted = sum(f is not None for f in fits)
    return Odometry(poses, f"KISS-ICP: travel and heading without the ground, height with it; roll and pitch "
                           f"from the ground plane of {fitted} of {count} scans")  # fmt: skip


def pitch_roll(poses: np.ndarray) -> np.ndarray:
    """(n, 2) pitch and roll (rad, ZYX Euler angles) of sensor -> odom poses."""
    return Rotation.from_matrix(poses[:, :3, :3]).as_euler("ZYX")[:, 1:]
