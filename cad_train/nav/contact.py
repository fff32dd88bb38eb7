"""Collisions from the world's exact geometry: the footprint against the primitives, the wheels
against the ground.

- A primitive whose vertical extent reaches into the band (step height, vehicle height) above the
  ground under the robot, overlapping the footprint: a collision with a pedestrian (its class) or
  with anything else. Walkers here do not dodge; contact counts only while the robot moves, so a
  pedestrian walking into a stopped robot is not the robot's collision.
- A wheel that moves over a drop or down a step larger than the step height, or off the ground
  into a void: a negative-obstacle collision; up a step larger than the step height: anything else
  (a curb hit from below, as the paper's Driveway counts them).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cad_train.common.profiles import VehicleProfile
from cad_train.sim.ground import Ground
from cad_train.sim.objects import MOVING_CLASS, PERSON
from cad_train.sim.world import Primitives

PEDESTRIAN, NEGATIVE, OTHER = "pedestrian", "negative", "other"
KINDS = (PEDESTRIAN, NEGATIVE, OTHER)
MOVING = 0.05  # m/s; below, the robot stands still
SAMPLE = 0.01  # m between ground samples along a wheel's motion
_PERSON_CLASSES = {PERSON, MOVING_CLASS[PERSON]}


@dataclass(frozen=True)
class Contact:
    kind: str
    x: float
    y: float
    what: str  # the object's class or the step, for the log


def _rect_axes(corners: np.ndarray) -> np.ndarray:
    edges = np.roll(corners, -1, axis=0) - corners
    return np.stack([-edges[:2, 1], edges[:2, 0]], axis=1) / np.linalg.norm(edges[:2], axis=1, keepdims=True)


def boxes_overlap(footprint: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """(Nb,) whether yawed boxes (cx cy yaw hx hy ...) overlap the footprint polygon (4, 2): the
    separating axis test over both rectangles' edge normals."""
    if len(boxes) == 0:
        return np.zeros(0, bool)
    cx, cy, yaw, hx, hy = (boxes[:, k] for k in range(5))
    c, s = np.cos(yaw), np.sin(yaw)
    ux, uy = np.stack([c, s], 1), np.stack([-s, c], 1)  # each box's axes
    centre = np.stack([cx, cy], 1)
    separated = np.zeros(len(boxes), bool)
    foot_axes = _rect_axes(footprint)
    for axis in foot_axes:  # the footprint's axes
        proj = footprint @ axis
        mid = centre @ axis
        extent = hx * np.abs(ux @ axis) + hy * np.abs(uy @ axis)
        separated |= (mid + extent < proj.min()) | (mid - extent > proj.max())
    for axes, half in ((ux, hx), (uy, hy)):  # each box's axes
        proj = np.einsum("kd,nd->nk", footprint, axes)
        mid = np.einsum("nd,nd->n", centre, axes)
        separated |= (mid + half < proj.min(axis=1)) | (mid - half > proj.max(axis=1))
    return ~separated


def circles_overlap(footprint: np.ndarray, circles: np.ndarray) -> np.ndarray:
    """(Nc,) whether circles (cx cy r ...) overlap the footprint rectangle (4, 2)."""
    if len(circles) == 0:
        return np.zeros(0, bool)
    origin = footprint[2]  # rear right corner
    ex, ey = footprint[3] - origin, footprint[1] - origin  # along the length, along the width
    lx, ly = np.linalg.norm(ex), np.linalg.norm(ey)
    rel = circles[:, :2] - origin
    u = np.clip(rel @ (ex / lx), 0, lx)
    v = np.clip(rel @ (ey / ly), 0, ly)
    nearest = origin + np.outer(u, ex / lx) + np.outer(v, ey / ly)
    return np.linalg.norm(circles[:, :2] - nearest, axis=1) <= circles[:, 2]


def object_contact(
    footprint: np.ndarray, primitives: Primitives, ground_height: float, vehicle: VehicleProfile
) -> Contact | None:
    b, c = primitives.boxes, primitives.cylinders
    hit_boxes = boxes_overlap(footprint, b)
    hit_circles = circles_overlap(footprint, c)
    z0 = np.concatenate([b[:, 5], c[:, 3]])
    z1 = np.concatenate([b[:, 6], c[:, 4]])
    ids = np.concatenate([b[:, 7], c[:, 5]]).astype(np.int64) - 1
    in_band = (z1 > ground_height + vehicle.step_height) & (z0 < ground_height + vehicle.vehicle_height)
    hit = np.concatenate([hit_boxes, hit_circles]) & in_band
    if not hit.any():
        return None
    rows = ids[hit]
    person = np.isin(primitives.semantic[rows], list(_PERSON_CLASSES))
    row = rows[np.argmax(person)] if person.any() else rows[0]
    centre = footprint.mean(axis=0)
    kind = PEDESTRIAN if person.any() else OTHER
    return Contact(kind, float(centre[0]), float(centre[1]), f"class {int(primitives.semantic[row])}")


def wheel_contact(ground: Ground, before: np.ndarray, after: np.ndarray, vehicle: VehicleProfile) -> Contact | None:
    """Wheels (4, 2) moving from `before` to `after`: a step or drop crossed on the way."""
    distance = float(np.linalg.norm(after - before, axis=1).max())
    samples = max(2, int(np.ceil(distance / SAMPLE)) + 1)
    u = np.linspace(0.0, 1.0, samples)
    path = before[:, None, :] + u[None, :, None] * (after - before)[:, None, :]
    h = ground.height_at(path[..., 0], path[..., 1])  # (4, samples)
    start = h[:, :1]
    if np.isnan(start).any():
        return None  # already off the ground: the contact was counted when it happened
    with np.errstate(invalid="ignore"):
        change = np.diff(h, axis=1)
        drop = np.isnan(h[:, 1:]) | (change < -vehicle.step_height)
        rise = change > vehicle.step_height
    for mask, kind, what in ((drop, NEGATIVE, "drop"), (rise, OTHER, "step up")):
        if mask.any():
            wheel, k = np.argwhere(mask)[0]
            x, y = path[wheel, k + 1]
            return Contact(kind, float(x), float(y), what)
    return None
