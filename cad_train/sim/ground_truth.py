"""Exact CAD ground truth from the world's geometry (not from the points).

For each direction from the sensor axis: the distance to the first place the vehicle cannot
drive, capped at R. That is the nearest of
- the entry into the footprint of a primitive whose vertical extent reaches into the band
  (ground + step_height, ground + vehicle_height) at that place;
- a step of the ground up or down larger than step_height (curbs, stair edges), or the edge of a
  void (water, a drop with no bottom in reach).
Ground steps are found on samples 1 cm apart along the ray (the field itself has 5 cm cells), so
their depth is exact to 5 mm; primitive entries are analytic.
"""

from __future__ import annotations

import numpy as np

from cad_train.common.profiles import VehicleProfile
from cad_train.data.labels import DYNAMIC, FREE, NEGATIVE, OTHER, THIN
from cad_train.sim.ground import Ground
from cad_train.sim.world import Primitives

SAMPLE_STEP = 0.01


def _circle_entry(ox, oy, dx, dy, cx, cy, r):
    """Distance along unit rays (N,) to circles (P,), inf where missed; 0 from inside."""
    wx, wy = cx[None, :] - ox, cy[None, :] - oy
    b = wx * dx[:, None] + wy * dy[:, None]
    c = wx**2 + wy**2 - r[None, :] ** 2
    disc = b * b - c
    t = np.where(disc >= 0, b - np.sqrt(np.maximum(disc, 0)), np.inf)
    t = np.where(c <= 0, 0.0, t)
    return np.where((t >= 0) | (c <= 0), t, np.inf)


def _box_entry(ox, oy, dx, dy, cx, cy, yaw, hx, hy):
    """Distance along unit rays (N,) to yawed rectangles (P,), inf where missed; 0 from inside."""
    c, s = np.cos(yaw)[None, :], np.sin(yaw)[None, :]
    px, py = ox - cx[None, :], oy - cy[None, :]
    lx, ly = c * px + s * py, -s * px + c * py
    ldx, ldy = c * dx[:, None] + s * dy[:, None], -s * dx[:, None] + c * dy[:, None]
    t_in, t_out = np.full(ldx.shape, -np.inf), np.full(ldx.shape, np.inf)
    for o, d, h in ((lx, ldx, hx[None, :]), (ly, ldy, hy[None, :])):
        with np.errstate(divide="ignore", invalid="ignore"):
            a, b = (-h - o) / d, (h - o) / d
        parallel = d == 0
        inside = np.abs(o) <= h
        lo = np.where(parallel, np.where(inside, -np.inf, np.inf), np.minimum(a, b))
        hi = np.where(parallel, np.where(inside, np.inf, -np.inf), np.maximum(a, b))
        t_in, t_out = np.maximum(t_in, lo), np.minimum(t_out, hi)
    hit = (t_in <= t_out) & (t_out >= 0)
    return np.where(hit, np.maximum(t_in, 0.0), np.inf)


def ground_block(ground: Ground, ox, oy, dx, dy, radius, base, vehicle):
    """First ground step or void edge along each ray: (distance, is_down). `ground` is anything with
    height_at(x, y) (NaN: a void): a cad-sim Ground, or an offline labeller's map."""
    r = np.arange(0, radius + SAMPLE_STEP, SAMPLE_STEP)
    h = ground.height_at(ox + dx[:, None] * r[None, :], oy + dy[:, None] * r[None, :])
    h[:, 0] = base
    prev, nxt = h[:, :-1], h[:, 1:]
    with np.errstate(invalid="ignore"):
        down = np.isnan(nxt) | (nxt < prev - vehicle.step_height)
        up = nxt > prev + vehicle.step_height
    blocked = down | up
    first = np.argmax(blocked, axis=1)
    any_block = blocked[np.arange(len(dx)), first]
    # The change happens between sample k and k + 1: report their midpoint.
    distance = np.where(any_block, r[first] + SAMPLE_STEP / 2, np.inf)
    return distance, down[np.arange(len(dx)), first] & any_block


def accessible_depth(
    ground: Ground, primitives: Primitives, pose: np.ndarray, angles: np.ndarray, vehicle: VehicleProfile, radius: float
) -> tuple[np.ndarray, np.ndarray]:
    """Depth (m, float64) and category (uint8, cad_train.data.labels) for `angles` (rad, sensor frame)."""
    ox, oy = pose[0, 3], pose[1, 3]
    yaw = np.arctan2(pose[1, 0], pose[0, 0])
    dx, dy = np.cos(yaw + angles), np.sin(yaw + angles)
    base = ground.height_at(np.array([ox]), np.array([oy]))[0]
    base = pose[2, 3] - vehicle.sensor_height if np.isnan(base) else base
    depth, down = ground_block(ground, ox, oy, dx, dy, radius, base, vehicle)
    category = np.where(np.isfinite(depth), np.where(down, NEGATIVE, OTHER), FREE).astype(np.uint8)

    b, c = primitives.boxes, primitives.cylinders
    entry = np.concatenate(
        [
            _box_entry(ox, oy, dx, dy, b[:, 0], b[:, 1], b[:, 2], b[:, 3], b[:, 4]),
            _circle_entry(ox, oy, dx, dy, c[:, 0], c[:, 1], c[:, 2]),
        ],
        axis=1,
    )
    if entry.shape[1]:
        z0, z1 = np.concatenate([b[:, 5], c[:, 3]]), np.concatenate([b[:, 6], c[:, 4]])
        finite = np.isfinite(entry)
        ex = ox + dx[:, None] * np.where(finite, entry, 0.0)
        ey = oy + dy[:, None] * np.where(finite, entry, 0.0)
        g = ground.height_at(ex, ey)
        g = np.where(np.isnan(g), base, g)
        in_band = (z1[None, :] > g + vehicle.step_height) & (z0[None, :] < g + vehicle.vehicle_height)
        entry = np.where(finite & in_band, entry, np.inf)
        nearest = np.argmin(entry, axis=1)
        t = entry[np.arange(len(angles)), nearest]
        closer = t < depth
        object_category = np.where(
            primitives.dynamic[nearest], DYNAMIC, np.where(primitives.thin[nearest], THIN, OTHER)
        )
        depth = np.where(closer, t, depth)
        category = np.where(closer, object_category, category).astype(np.uint8)
    free = ~(depth < radius)
    return np.where(free, radius, depth), np.where(free, FREE, category).astype(np.uint8)
