"""The world's static geometry as a raster around the route: where the robot cannot be.

Used to check that a run's goal can be reached at all (exact geometry, no sensor), and as the
background of the trajectory plots. Steps larger than the vehicle's step height block on both
sides of the edge (the footprint cannot straddle them); voids block; static primitives whose
vertical extent reaches into the band (step height, vehicle height) above the local ground block.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from cad_train.common.profiles import VehicleProfile
from cad_train.sim.world import World

FREE, OBJECT, STEP, VOID = 0, 1, 2, 3
MARGIN = 16.0  # m of world kept around the route


@dataclass
class Terrain:
    x0: float
    y0: float
    resolution: float
    kind: np.ndarray  # (ny, nx) uint8: FREE, OBJECT, STEP, VOID
    clearance: np.ndarray  # (ny, nx) m to the nearest blocked cell
    clearance_needed: float  # m; the robot's half width and a margin

    @classmethod
    def of(
        cls,
        world: World,
        vehicle: VehicleProfile,
        around: np.ndarray | None = None,
        half_width: float = 0.35,
        t: float = 0.0,
    ) -> Terrain:
        g = world.ground
        rows, cols = slice(None), slice(None)
        if around is not None:
            lo, hi = around.min(axis=0) - MARGIN, around.max(axis=0) + MARGIN
            rows, cols = g._cells(lo[0], lo[1], hi[0], hi[1])
        h = g.surface[rows, cols].astype(np.float64)
        x0 = g.x0 + (cols.start or 0) * g.resolution
        y0 = g.y0 + (rows.start or 0) * g.resolution
        kind = np.zeros(h.shape, np.uint8)
        void = np.isnan(h)
        step = np.zeros(h.shape, bool)
        for axis in (0, 1):
            d = np.abs(np.diff(h, axis=axis))
            edge = np.nan_to_num(d, nan=0.0) > vehicle.step_height
            lead = [slice(None)] * 2
            lead[axis] = slice(None, -1)
            trail = [slice(None)] * 2
            trail[axis] = slice(1, None)
            step[tuple(lead)] |= edge
            step[tuple(trail)] |= edge
        kind[step] = STEP
        kind[void] = VOID
        objects = _static_objects(world, h, x0, y0, g.resolution, vehicle, t)
        kind[objects & (kind == FREE)] = OBJECT
        clearance = ndimage.distance_transform_edt(kind == FREE) * g.resolution
        return cls(x0, y0, g.resolution, kind, clearance, half_width + 0.05)

    def cell(self, xy: np.ndarray) -> tuple[int, int]:
        col = int(np.floor((xy[0] - self.x0) / self.resolution))
        row = int(np.floor((xy[1] - self.y0) / self.resolution))
        if not (0 <= row < self.kind.shape[0] and 0 <= col < self.kind.shape[1]):
            raise ValueError(f"({xy[0]:.1f}, {xy[1]:.1f}) lies outside the terrain raster")
        return row, col

    def reachable(self, start: np.ndarray, goal: np.ndarray, passage: float | None = None, ends: float = 1.0) -> bool:
        """Whether the footprint's centre can move from start to goal keeping its clearance, and
        `passage` (m, centre to the nearest blocked cell) where it is more than `ends` from both:
        a planner needs more room in a gap than the footprint itself, but a start or goal beside an
        obstacle is still a fair run."""
        room = self.clearance >= self.clearance_needed
        if passage is not None:
            ny, nx = self.clearance.shape
            ys, xs = np.mgrid[0:ny, 0:nx]
            centres = np.stack([self.x0 + (xs + 0.5) * self.resolution, self.y0 + (ys + 0.5) * self.resolution], -1)
            near_end = np.zeros(room.shape, bool)
            for end in (start, goal):
                near_end |= np.linalg.norm(centres - end, axis=-1) <= ends
            room &= near_end | (self.clearance >= passage)
        a, b = self.cell(start), self.cell(goal)
        if not (room[a] and room[b]):
            return False
        labels, _ = ndimage.label(room)
        return bool(labels[a] == labels[b])

    @property
    def extent(self) -> tuple[float, float, float, float]:
        ny, nx = self.kind.shape
        return self.x0, self.x0 + nx * self.resolution, self.y0, self.y0 + ny * self.resolution


def _static_objects(world: World, h: np.ndarray, x0: float, y0: float, res: float, vehicle, t: float) -> np.ndarray:
    """Cells covered by a static primitive in the vehicle's band."""
    mask = np.zeros(h.shape, bool)
    prims = world.primitives_at(t)
    ny, nx = h.shape
    ground = np.nan_to_num(h, nan=0.0)
    shapes = [(row, "box") for row in prims.boxes] + [(row, "cylinder") for row in prims.cylinders]
    for row, shape in shapes:
        pid = int(row[-1]) - 1
        if prims.dynamic[pid]:
            continue
        if shape == "box":
            cx, cy, yaw, hx, hy, z0, z1 = row[:7]
            reach = np.hypot(hx, hy)
        else:
            cx, cy, radius, z0, z1 = row[:5]
            reach = radius
        c0, c1 = int((cx - reach - x0) / res), int(np.ceil((cx + reach - x0) / res)) + 1
        r0, r1 = int((cy - reach - y0) / res), int(np.ceil((cy + reach - y0) / res)) + 1
        c0, r0, c1, r1 = max(c0, 0), max(r0, 0), min(c1, nx), min(r1, ny)
        if c0 >= c1 or r0 >= r1:
            continue
        xs = x0 + (np.arange(c0, c1) + 0.5) * res
        ys = y0 + (np.arange(r0, r1) + 0.5) * res
        px, py = np.meshgrid(xs - cx, ys - cy)
        if shape == "box":
            c, s = np.cos(yaw), np.sin(yaw)
            # The cell centres inside, grown by half a cell so thin bars still mark their row.
            grow = res / 2
            inside = (np.abs(c * px + s * py) <= hx + grow) & (np.abs(-s * px + c * py) <= hy + grow)
        else:
            inside = np.hypot(px, py) <= radius + res / 2
        local = ground[r0:r1, c0:c1]
        in_band = (z1 > local + vehicle.step_height) & (z0 < local + vehicle.vehicle_height)
        mask[r0:r1, c0:c1] |= inside & in_band
    return mask
