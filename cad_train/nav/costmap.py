"""The planner's costmap, kept in the odom frame, and the two ways a depth per direction enters it.

- `cad_grid`: what the node's cad/grid says (cad_layer.outputs.occupancy): each output replaces
  the layer; free before the border, lethal from the border out to R, unknown (not lethal) beyond.
- `obstacle_layer`: costmap_2d's ObstacleLayer with a LaserScan source: the border point of each
  direction is marked (when nearer than R), the cells before it are cleared by ray tracing, and
  marks elsewhere persist, as they do when move_base consumes pointcloud_to_laserscan.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cad_layer import outputs

RESOLUTION = 0.1  # m per cell, costmap_2d's usual local costmap


@dataclass
class OdomRaster:
    """A lethal-cell raster over a fixed odom-frame area; row = y, column = x."""

    x0: float
    y0: float
    lethal: np.ndarray  # (ny, nx) bool
    resolution: float = RESOLUTION

    @classmethod
    def around(cls, points: np.ndarray, margin: float, resolution: float = RESOLUTION) -> OdomRaster:
        lo, hi = points.min(axis=0) - margin, points.max(axis=0) + margin
        shape = tuple(int(np.ceil(v)) for v in (hi - lo)[::-1] / resolution)
        return cls(float(lo[0]), float(lo[1]), np.zeros(shape, bool), resolution)

    def copy(self) -> OdomRaster:
        return OdomRaster(self.x0, self.y0, self.lethal.copy(), self.resolution)

    def index(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(rows, cols, inside) of points (..., 2)."""
        col = np.floor((xy[..., 0] - self.x0) / self.resolution).astype(np.int64)
        row = np.floor((xy[..., 1] - self.y0) / self.resolution).astype(np.int64)
        inside = (row >= 0) & (row < self.lethal.shape[0]) & (col >= 0) & (col < self.lethal.shape[1])
        return row, col, inside

    def window(self, cx: float, cy: float, half: float) -> tuple[slice, slice]:
        """Rows and columns of the square of half side `half` around (cx, cy), clipped."""
        ny, nx = self.lethal.shape
        c0 = int(np.clip(np.floor((cx - half - self.x0) / self.resolution), 0, nx))
        c1 = int(np.clip(np.ceil((cx + half - self.x0) / self.resolution), 0, nx))
        r0 = int(np.clip(np.floor((cy - half - self.y0) / self.resolution), 0, ny))
        r1 = int(np.clip(np.ceil((cy + half - self.y0) / self.resolution), 0, ny))
        return slice(r0, r1), slice(c0, c1)

    def centres(self, rows: slice, cols: slice) -> np.ndarray:
        xs = self.x0 + (np.arange(cols.start, cols.stop) + 0.5) * self.resolution
        ys = self.y0 + (np.arange(rows.start, rows.stop) + 0.5) * self.resolution
        xx, yy = np.meshgrid(xs, ys)
        return np.stack([xx, yy], axis=-1)


def _to_sensor(xy: np.ndarray, pose: tuple[float, float, float]) -> np.ndarray:
    x, y, yaw = pose
    c, s = np.cos(yaw), np.sin(yaw)
    dx, dy = xy[..., 0] - x, xy[..., 1] - y
    return np.stack([c * dx + s * dy, -s * dx + c * dy], axis=-1)


def cad_grid(raster: OdomRaster, depths: np.ndarray, pose: tuple[float, float, float], radius: float) -> OdomRaster:
    """A new raster holding only this output, with the node's cad/grid semantics."""
    out = OdomRaster(raster.x0, raster.y0, np.zeros_like(raster.lethal), raster.resolution)
    rows, cols = raster.window(pose[0], pose[1], radius)
    cells = _to_sensor(raster.centres(rows, cols), pose)
    known = np.ones(len(depths), bool)
    out.lethal[rows, cols] = outputs.occupancy(depths, known, radius, cells) == outputs.OCCUPIED
    return out


def obstacle_layer(
    raster: OdomRaster, depths: np.ndarray, pose: tuple[float, float, float], radius: float
) -> OdomRaster:
    """The raster after one LaserScan-like output: cleared along each ray, marked at its end."""
    out = raster.copy()
    x, y, yaw = pose
    angles = yaw + outputs.ray_angles(len(depths))
    ends = np.minimum(depths, radius)
    step = raster.resolution / 2
    along = np.arange(0.0, radius, step)
    # Clearing stops a cell short of the border, as costmap_2d's raytrace does.
    reach = along[None, :] < (ends[:, None] - raster.resolution)
    px = x + np.cos(angles)[:, None] * along[None, :]
    py = y + np.sin(angles)[:, None] * along[None, :]
    rows, cols, inside = raster.index(np.stack([px, py], axis=-1))
    clear = reach & inside
    out.lethal[rows[clear], cols[clear]] = False
    hit = depths < radius - 1e-6
    mark = np.stack([x + np.cos(angles[hit]) * ends[hit], y + np.sin(angles[hit]) * ends[hit]], axis=-1)
    rows, cols, inside = raster.index(mark)
    out.lethal[rows[inside], cols[inside]] = True
    return out


LAYERS = {"cad_grid": cad_grid, "obstacle_layer": obstacle_layer}
