"""Which beams of a recording went on past a point: free space, at a few centimetres.

The map's cells are 0.2 m and a ray meets an obstacle's return within 2-5 cm of it
(autolabel.FACE_WIDTH), a LiDAR's spread across the beam at 10 m. A rack's 8 cm uprights stand 2.7
m apart, and the rays that pass 2-5 cm beside one met its returns and ended there, while the truth
(and the robot) went on to the wall behind (the loading dock: 299 of its VLP-16's 742 trusted wrong
directions). The beams of other frames that passed through such a point and returned from beyond
it say the point is free. A ray that really meets the upright's face ends inside its shadow, where
no beam goes on.

Per frame the beams are kept sorted by azimuth around their sensor, so the beams near a point are a
binary search away.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

NEAREST = 0.5  # m from a sensor within which its beams are not indexed (its own body, the blind ring)
WRAP = 0.05  # radians of beams past -pi kept once more past +pi
# Beams that passed within PASS_WITHIN of a point, within PASS_HEIGHT of its height and in the
# vehicle's band, and returned PASS_BEYOND or more past it, PASSED_BEAMS of them at least, say the
# point is free. Its own height: a beam beneath a table's edge says nothing of the top.
PASS_WITHIN = 0.01  # m
PASS_HEIGHT = 0.03  # m
PASS_BEYOND = 0.3  # m
PASSED_BEAMS = 3


@dataclass(frozen=True)
class _FrameBeams:
    origin: np.ndarray  # (3,) the sensor, odom frame
    azimuth: np.ndarray  # (N,) float32 radians, sorted
    reach: np.ndarray  # (N,) float32 horizontal range of each beam's return
    rise: np.ndarray  # (N,) float32 the return's height over the sensor


class PassingBeams:
    """The beams of mapped frames (sensor origins and their returns, odom frame), indexed by azimuth."""

    def __init__(self, origins: list[np.ndarray], clouds: list[np.ndarray]):
        self._frames = []
        for origin, cloud in zip(origins, clouds, strict=True):
            d = cloud[:, :3] - origin
            reach = np.hypot(d[:, 0], d[:, 1])
            d, reach = d[reach > NEAREST], reach[reach > NEAREST]
            azimuth = np.arctan2(d[:, 1], d[:, 0])
            order = np.argsort(azimuth)
            azimuth, reach, rise = azimuth[order], reach[order], d[order, 2]
            # the beams just past -pi once more past +pi: a query's span never wraps (WRAP > within / NEAREST)
            wrap = azimuth < -np.pi + WRAP
            azimuth = np.concatenate([azimuth, azimuth[wrap] + 2 * np.pi])
            reach, rise = np.concatenate([reach, reach[wrap]]), np.concatenate([rise, rise[wrap]])
            self._frames.append(
                _FrameBeams(np.asarray(origin, np.float64), *(a.astype(np.float32) for a in (azimuth, reach, rise)))
            )

    def passed(self, x, y, z, floor, band: tuple[float, float]) -> np.ndarray:
        """Per point (odom x, y, z over a ground at `floor`), whether beams went on through it
        (PASSED_BEAMS or more); `band` is the vehicle's (step height, height) over that ground."""
        z, floor = np.atleast_1d(np.asarray(z, np.float64)), np.atleast_1d(np.asarray(floor, np.float64))
        low, high = np.maximum(z - PASS_HEIGHT, floor + band[0]), np.minimum(z + PASS_HEIGHT, floor + band[1])
        return self.counts(x, y, low, high, PASS_WITHIN, PASS_BEYOND) >= PASSED_BEAMS

    def counts(
        self, x: np.ndarray, y: np.ndarray, low: np.ndarray, high: np.ndarray, within: float, beyond: float
    ) -> np.ndarray:
        """Per point, how many beams passed within `within` m of the vertical line at (x, y), at a
        height in (low, high), and returned more than `beyond` m past it (none from a sensor within
        NEAREST of the point)."""
        if within / NEAREST >= WRAP:
            raise ValueError(f"within must stay below {WRAP * NEAREST} m")
        x, y, low, high = (np.atleast_1d(np.asarray(a, np.float64)) for a in (x, y, low, high))
        total = np.zeros(len(x), np.int64)
        for f in self._frames:
            vx, vy = x - f.origin[0], y - f.origin[1]
            distance = np.hypot(vx, vy)
            bearing, spread = np.arctan2(vy, vx), within / np.maximum(distance, NEAREST)
            shift = np.where(bearing - spread < -np.pi, 2 * np.pi, 0.0)
            lo = np.searchsorted(f.azimuth, bearing - spread + shift)
            hi = np.searchsorted(f.azimuth, bearing + spread + shift)
            n = np.where(distance >= NEAREST, np.maximum(hi - lo, 0), 0)
            if not n.any():
                continue
            query = np.repeat(np.arange(len(x)), n)
            beam = np.repeat(lo, n) + np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)
            reach, at = f.reach[beam], distance[query]
            z = f.origin[2] + f.rise[beam] * (at / reach)
            went_on = (reach > at + beyond) & (z > low[query]) & (z < high[query])
            total += np.bincount(query[went_on], minlength=len(x))
        return total
