"""Do a recording's poses hold its scans together? Drifting tf (wheel odometry that slips, an IMU
heading that wanders) smears the static map the labeller builds: a wall seen from two places lands
twice, and every label near it moves. `cad-train autolabel --poses auto` compares the recording's
poses with KISS-ICP's on the same scans by this measure and takes the ones that hold together.

The measure: each scan's structure (points more than GROUND_CUT above the mount's ground plane,
within ALIGN_RANGE, thinned to one per ALIGN_VOXEL) placed by its pose, against the scan BASELINE
frames before it placed by its own; the median distance to the nearest point there, each distance
capped at ALIGN_CAP (what only one of the two scans saw). Frame to frame, drift hardly shows (a
heading that drifts 0.1 degrees a frame moves a wall 10 m away by 2 cm); over a second of frames it
does. The figure depends on the sensor and the scene (a VLP-16's rings land on a wall at other
heights from every place), so it is only ever compared between two sets of poses of one recording.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from cad_layer.ground import Mount
from cad_train.label.odometry import GROUND_CUT

ALIGN_RANGE = 30.0  # m from the sensor
ALIGN_VOXEL = 0.1  # m
ALIGN_CAP = 1.0  # m: a nearest point farther than this is something the other scan did not see
BASELINE = 10  # frames between the two scans compared (1 s at 10 Hz)
MAX_PAIRS = 60  # scan pairs measured, spread over the recording
MIN_POINTS = 50  # structure points in a scan before it counts


def _structure(scan: np.ndarray, mount: Mount) -> np.ndarray:
    """A scan's points above its ground and in range (sensor frame), one per ALIGN_VOXEL."""
    points = np.asarray(scan, dtype=np.float64)[:, :3]
    points = points[np.isfinite(points).all(axis=1)]
    above = mount.model_frame()[2]
    keep = (points @ above[:3] + above[3] > GROUND_CUT) & (np.linalg.norm(points[:, :2], axis=1) < ALIGN_RANGE)
    points = points[keep]
    _, first = np.unique(np.floor(points / ALIGN_VOXEL).astype(np.int64), axis=0, return_index=True)
    return points[np.sort(first)]


def _placed(points: np.ndarray, pose: np.ndarray) -> np.ndarray:
    return points @ pose[:3, :3].T + pose[:3, 3]


def alignment_errors(
    scan: Callable[[int], np.ndarray], pose_sets: Sequence[np.ndarray], mount: Mount
) -> list[float | None]:
    """For each set of poses (sensor -> odom, one per scan), the median distance (m) from a scan's
    structure to the structure of the scan BASELINE frames earlier, both placed by those poses; None
    where the recording is too short or has no structure to compare. Each scan's structure is read
    and thinned once, whatever the number of sets."""
    count = len(pose_sets[0]) if pose_sets else 0
    if any(len(poses) != count for poses in pose_sets):
        raise ValueError(f"every set of poses needs one pose per scan ({[len(p) for p in pose_sets]})")
    gap = min(BASELINE, count - 1)
    if gap < 1:
        return [None] * len(pose_sets)
    later = np.unique(np.linspace(gap, count - 1, min(MAX_PAIRS, count - gap)).round().astype(int))
    structure = {k: _structure(scan(k), mount) for k in sorted({*later, *(later - gap)})}
    pairs = [k for k in later if len(structure[k]) >= MIN_POINTS and len(structure[k - gap]) >= MIN_POINTS]
    if not pairs:
        return [None] * len(pose_sets)
    out = []
    for poses in pose_sets:
        distances = []
        for k in pairs:
            tree = cKDTree(_placed(structure[k - gap], poses[k - gap]))
            d, _ = tree.query(_placed(structure[k], poses[k]), distance_upper_bound=ALIGN_CAP)
            distances.append(np.minimum(d, ALIGN_CAP))
        out.append(float(np.median(np.concatenate(distances))))
    return out


def holds_better(recorded: float | None, other: float | None) -> bool:
    """Whether the other poses hold the scans clearly better than the recorded ones (by a fifth and
    by 2 cm): a small difference between two good tracks is noise, and the recording's own win."""
    if recorded is None or other is None:
        return False
    return other < 0.8 * recorded and recorded - other > 0.02


def drifted(poses: np.ndarray, deg_per_frame: float, scale: float) -> np.ndarray:
    """`poses` as slipping wheel odometry reports them, for checking the check: a heading that drifts
    by `deg_per_frame` about the first pose and a travel `scale` times too long."""
    out = poses.copy()
    for k in range(len(poses)):
        rel = np.linalg.inv(poses[0]) @ poses[k]
        rel[:3, 3] *= scale
        turn = np.eye(4)
        turn[:3, :3] = Rotation.from_euler("z", deg_per_frame * k, degrees=True).as_matrix()
        out[k] = poses[0] @ turn @ rel
    return out
