"""Is the mount right? The plane of a cloud's ground in the frame its mount gives.

The model reads heights in the ground frame that the mount (tf, ~sensor_height, sensor.yaml) sets
up: a mount that is off by a few degrees or a tenth of a metre lifts the ground on one side and
sinks it on the other by as much as a curb at 10 m. Every real scan this project holds is off by
0.5-2.5 degrees or up to 0.2 m (docs/training.md). `fit_ground` measures it from one cloud;
`MountWatch` checks every so often and warns once per sensor frame when it stays off.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np

from cad_layer.ground import Mount

log = logging.getLogger(__name__)
NEAR, FAR = 3.0, 15.0  # m: ground seen well, beyond the robot's own body and most blind rings
MAX_POINTS = 20_000  # every k-th point of a larger cloud
TILT_WARN_DEG, HEIGHT_WARN_M = 1.5, 0.1


def ground_plane(xy: np.ndarray, height: np.ndarray) -> np.ndarray:
    """(c, gx, gy) of the plane c + gx x + gy y through the ground returns: least squares repeated
    on the points ever nearer the last plane (0.5, 0.25, 0.12, 0.06 m); the mount's plane (zeros)
    when too few are left."""
    terms = np.column_stack([np.ones(len(xy)), xy])
    coefficients = np.zeros(3)
    for band in (0.5, 0.25, 0.12, 0.06):
        keep = np.abs(height - terms @ coefficients) < band
        if keep.sum() < 50:
            return np.zeros(3)
        coefficients = np.linalg.lstsq(terms[keep], height[keep], rcond=None)[0]
    return coefficients


@dataclass(frozen=True)
class GroundFit:
    """The ground's plane in a mount's model frame: its rise along x and y (degrees) and its height
    at the LiDAR's axis (m). A right mount gives zeros."""

    slope_x_deg: float
    slope_y_deg: float
    height_m: float

    @property
    def tilt_deg(self) -> float:
        return math.hypot(self.slope_x_deg, self.slope_y_deg)

    def is_off(self, tilt_deg: float = TILT_WARN_DEG, height_m: float = HEIGHT_WARN_M) -> bool:
        return self.tilt_deg > tilt_deg or abs(self.height_m) > height_m

    def correction(self) -> tuple[float, float, float]:
        """(roll deg, pitch deg, height m) that, added to the mount, lay this ground level at 0 m
        (small angles): a ground rising along +x reads as pitch, one rising along +y as negative
        roll (R = Ry(pitch) Rx(roll))."""
        return -self.slope_y_deg, self.slope_x_deg, -self.height_m

    def levelled(self, mount: Mount) -> Mount:
        """The mount under which this ground lies level at 0 m."""
        return mount.moved(*self.correction(), source=f"{mount.source}, levelled by its ground")

    def __str__(self) -> str:
        return (f"the ground rises {self.slope_x_deg:+.1f} deg ahead and {self.slope_y_deg:+.1f} deg to the left "
                f"and lies {self.height_m:+.2f} m off the mount's ground")  # fmt: skip


def fit_ground(points: np.ndarray, mount: Mount) -> GroundFit | None:
    """The ground's plane 3-15 m out in `mount`'s model frame, or None where too little ground is seen
    around the robot (an empty cloud, a wall in front, a mount off by more than 0.5 m or 10 degrees)."""
    points = np.asarray(points)
    xyz = points[:: max(1, len(points) // MAX_POINTS), :3].astype(np.float64)  # a plane needs no more
    xyz = xyz[np.isfinite(xyz).all(axis=1)]
    frame = mount.model_frame()
    q = xyz @ frame[:3, :3].T + frame[:3, 3]
    r = np.hypot(q[:, 0], q[:, 1])
    q = q[(r > NEAR) & (r < FAR)]
    if len(q) < 50:
        return None
    c, gx, gy = ground_plane(q[:, :2], q[:, 2])
    on_plane = np.abs(q[:, 2] - (c + gx * q[:, 0] + gy * q[:, 1])) < 0.06
    sectors = np.floor((np.arctan2(q[on_plane, 1], q[on_plane, 0]) + math.pi) / (2 * math.pi) * 8).astype(int)
    # ground around the robot, not a wall or a ramp ahead: inliers in 3 of 8 sectors, a plausible slope
    if (np.bincount(sectors % 8, minlength=8) >= 20).sum() < 3 or math.degrees(math.atan(math.hypot(gx, gy))) > 10:
        return None
    return GroundFit(math.degrees(math.atan(gx)), math.degrees(math.atan(gy)), float(c))


class MountWatch:
    """Fits the ground of one cloud in `every` per sensor frame and warns once for a frame whose
    median fit over the last `window` checks is off (GroundFit.is_off): a mount that is wrong stays
    wrong, while a ramp or a kerb under one cloud passes."""

    def __init__(self, every: int = 50, window: int = 5):
        if every < 1 or window < 1:
            raise ValueError(f"every and window must be >= 1, got {every} and {window}")
        self.every, self.window = every, window
        self.seen: dict[str, int] = {}
        self.fits: dict[str, list[GroundFit]] = {}
        self.warned: set[str] = set()

    def check(self, frame: str, points: np.ndarray, mount: Mount) -> GroundFit | None:
        """The median fit of `frame` once it has `window` of them and this cloud was checked, else None."""
        count = self.seen[frame] = self.seen.get(frame, 0) + 1
        if (count - 1) % self.every:
            return None
        fit = fit_ground(points, mount)
        if fit is None:
            return None
        fits = self.fits.setdefault(frame, [])
        fits[:] = [*fits, fit][-self.window :]
        if len(fits) < self.window:
            return None
        median = GroundFit(*np.median([[f.slope_x_deg, f.slope_y_deg, f.height_m] for f in fits], axis=0).tolist())
        if median.is_off() and frame not in self.warned:
            self.warned.add(frame)
            log.warning(
                "mount of %s looks off: over %d clouds %s (%s). The model reads heights in this mount's "
                "frame; if the robot stood on level ground, correct the mount (tf or ~sensor_height); "
                "levelled it would be %s", frame, len(fits), median, mount, median.levelled(mount),
            )  # fmt: skip
        return median
