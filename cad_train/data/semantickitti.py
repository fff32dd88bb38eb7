"""CAD labels for real SemanticKITTI data, from its semantic labels and poses (`cad-train label semantickitti`).

For frame i the static points of frames i-W .. i+W are moved into frame i (moving classes only from
frame i itself: history would leave ghosts). A point blocks when its class is an obstacle and it
lies in the vehicle's height band above the local ground, or when its class is ground the vehicle
must not drive on. Each direction's depth is the nearest blocking point within its angular bin,
capped at R. The local ground is the median height of drivable points within 1 m (the sensor
height below the sensor where there are none).

Class mapping (SemanticKITTI ids), for the car profile:
- drivable: 40 road, 44 parking, 60 lane-marking, 49 other-ground;
- border (not drivable, blocks at its edge, the curb): 48 sidewalk, 72 terrain;
- ignored: 0 unlabeled, 1 outlier;
- thin obstacles: 71 trunk, 80 pole, 81 traffic-sign, 30 person, 31 bicyclist, 32 motorcyclist,
  11 bicycle, 15 motorcycle; dynamic: the moving classes 252-259;
- every other class is an obstacle (cars, buildings, fences, vegetation, other-structure, ...).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cad_layer import GridSpec
from cad_layer.outputs import polar
from cad_train.common.profiles import VehicleProfile
from cad_train.data.labels import DYNAMIC, FREE, OTHER, THIN, write_categories, write_depths

DRIVABLE = (40, 44, 49, 60)
BORDER = (48, 72)
IGNORED = (0, 1)
THIN_CLASSES = (11, 15, 30, 31, 32, 71, 80, 81)
GROUND_RADIUS = 1.0


def frame_labels(
    points: np.ndarray, classes: np.ndarray, moving: np.ndarray, grid: GridSpec, vehicle: VehicleProfile
) -> tuple[np.ndarray, np.ndarray]:
    """Depths and categories for one (possibly accumulated) cloud in the current sensor frame."""
    r = np.hypot(points[:, 0], points[:, 1])
    keep = (r < grid.radius) & ~np.isin(classes, IGNORED)
    points, classes, moving, r = points[keep], classes[keep], moving[keep], r[keep]
    drivable = np.isin(classes, DRIVABLE)
    ground_z = local_ground(points, drivable, -vehicle.sensor_height)
    height = points[:, 2] - ground_z
    obstacle = ~drivable & ~np.isin(classes, BORDER)
    in_band = (height > vehicle.step_height) & (height < vehicle.vehicle_height)
    blocking = (obstacle & in_band) | np.isin(classes, BORDER)
    j, _ = polar(points, grid.num_directions)
    depths = np.full(grid.num_directions, grid.radius)
    np.minimum.at(depths, j[blocking], r[blocking])
    categories = np.full(grid.num_directions, FREE, np.uint8)
    nearest = {}
    for k in np.flatnonzero(blocking):
        if r[k] == depths[j[k]]:
            nearest[j[k]] = k
    for direction, k in nearest.items():
        categories[direction] = DYNAMIC if moving[k] else THIN if classes[k] in THIN_CLASSES else OTHER
    return depths, categories


def local_ground(points: np.ndarray, drivable: np.ndarray, default: float) -> np.ndarray:
    """Median z of drivable points within GROUND_RADIUS of each point (xy), on a 1 m grid."""
    cells = np.floor(points[:, :2] / GROUND_RADIUS).astype(np.int64)
    ground = {}
    if drivable.any():
        keys = cells[drivable]
        order = np.lexsort((keys[:, 1], keys[:, 0]))
        keys, zs = keys[order], points[drivable, 2][order]
        splits = np.flatnonzero((np.diff(keys, axis=0) != 0).any(axis=1)) + 1
        for key, z in zip(np.split(keys, splits), np.split(zs, splits), strict=True):
            ground[(int(key[0, 0]), int(key[0, 1]))] = float(np.median(z))
    out = np.full(len(points), default)
    for i, (cx, cy) in enumerate(cells):
        near = [ground[(cx + dx, cy + dy)] for dx in (-1, 0, 1) for dy in (-1, 0, 1) if (cx + dx, cy + dy) in ground]
        if near:
            out[i] = float(np.median(near))
    return out


def label_sequence(sequence: Path, grid: GridSpec, vehicle: VehicleProfile, window: int = 5) -> int:
    """Writes cad/<frame>.data and .category for every scan that has a .label; returns the count."""
    from cad_train.data.kitti import Sequence

    seq = Sequence(sequence)
    have_poses = (sequence / "poses.txt").exists()
    poses = seq.poses if have_poses else None
    (sequence / "cad").mkdir(exist_ok=True)
    written = 0
    for i, scan_path in enumerate(seq.scans):
        label_path = sequence / "labels" / f"{scan_path.stem}.label"
        if not label_path.exists():
            continue
        clouds, classes, moving = [], [], []
        neighbours = range(max(0, i - window), min(len(seq), i + window + 1)) if have_poses else [i]
        for k in neighbours:
            points = seq.scan(k)
            labels = np.fromfile(sequence / "labels" / f"{seq.scans[k].stem}.label", dtype=np.uint32)
            if len(labels) != len(points):
                raise ValueError(f"{seq.scans[k]}: {len(points)} points but {len(labels)} labels")
            cls = (labels & 0xFFFF).astype(np.int64)
            is_moving = cls >= 252
            keep = ~is_moving if k != i else np.ones(len(points), bool)
            xyz = points[keep, :3].astype(np.float64)
            if k != i:
                t = np.linalg.inv(poses[i]) @ poses[k]
                xyz = xyz @ t[:3, :3].T + t[:3, 3]
            clouds.append(xyz)
            classes.append(cls[keep])
            moving.append(is_moving[keep])
        depths, categories = frame_labels(
            np.concatenate(clouds), np.concatenate(classes), np.concatenate(moving), grid, vehicle
        )
        write_depths(sequence / "cad" / f"{scan_path.stem}.data", depths)
        write_categories(sequence / "cad" / f"{scan_path.stem}.category", categories)
        written += 1
    return written


# Physical things a robot hits: vehicles, people, buildings, fences, other structures, vegetation,
# trunks, poles, signs, other objects, and every moving class (252+).
PHYSICAL = (10, 11, 13, 15, 16, 18, 20, 30, 31, 32, 50, 51, 52, 70, 71, 80, 81, 99)
ROAD = (40, 44, 60)  # road, parking, lane marking


def first_objects(
    points: np.ndarray, classes: np.ndarray, grid: GridSpec, vehicle: VehicleProfile
) -> tuple[np.ndarray, np.ndarray]:
    """Per direction: the range of the first physical object in the vehicle's band (R where none is
    within R), and whether the way to it is all road (road, parking or lane marking points only, and
    at least one). The geometric reading of a labelled scan: it asks nothing of curbs or sidewalks."""
    r = np.hypot(points[:, 0], points[:, 1])
    keep = (r < grid.radius) & ~np.isin(classes, IGNORED)
    points, classes, r = points[keep], classes[keep], r[keep]
    drivable = np.isin(classes, DRIVABLE)
    height = points[:, 2] - local_ground(points, drivable, -vehicle.sensor_height)
    physical = (np.isin(classes, PHYSICAL) | (classes >= 252)) & (height > vehicle.step_height)
    physical &= height < vehicle.vehicle_height
    j, _ = polar(points, grid.num_directions)
    first = np.full(grid.num_directions, grid.radius)
    np.minimum.at(first, j[physical], r[physical])
    before = (r < first[j]) & (height < vehicle.vehicle_height)  # the way, without what hangs over it
    road = np.isin(classes, ROAD)
    off_road = np.zeros(grid.num_directions, bool)
    off_road[j[before & ~road]] = True
    on_road = np.zeros(grid.num_directions, bool)
    on_road[j[before & road]] = True
    return first, on_road & ~off_road & (first < grid.radius)
