"""Offline CAD labels for a robot's own recording, with no hand work (`cad-train autolabel`).

The labeller sees what the online model never can: the future and the past of the recording. A
static map of a window of frames around each frame (label/static_map.py) gives the ground inside
the blind ring, seen on the way in, and a drop seen from metres before the robot reached it. Each
frame's label follows cad-sim's ground-truth rules (cad_train.sim.ground_truth) on that map: the
first obstacle in the vehicle's band, step up or down beyond its step height, or void edge. Each
direction gets a confidence from how often, and how near, what ends it was seen.

Output: the project's KITTI layout (velodyne/, poses.txt, sensor.yaml) with cad/<frame>.data,
.category and the sidecar .confidence (float32 per direction), and cad/meta.json saying how the
labels were made. Nothing is written half: the folder appears whole or not at all.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np
import yaml

from cad_layer import GridSpec, __version__
from cad_layer.ground import Mount, crop_ego_body
from cad_train.common.profiles import VehicleProfile
from cad_train.common.progress import progress
from cad_train.data.kitti import SENSOR_FILE, Sequence
from cad_train.data.labels import (
    CATEGORY_NAMES,
    CONFIDENCE_SUFFIX,
    FREE,
    NEGATIVE,
    OTHER,
    write_atomic,
    write_categories,
    write_confidence,
    write_depths,
)
from cad_train.label.static_map import MapSettings, StaticMap, build_static_map

log = logging.getLogger(__name__)
FORMAT = "cad-autolabel/1"
# m; a recording that moves less sees one viewpoint: nothing to learn offline (the real OS1-128
# frames, 0.50 m in 3 frames, label well: docs/autolabel.md)
MIN_TRAVEL = 0.4
MARCH_STEP = 0.05  # m between samples along each ray
# An obstacle ends a ray where the ray meets one of its returns, not where it enters the return's
# 0.2 m cell: wall returns whose noise straddles a cell edge put the wall in the nearer cell, 0.2 m
# laterally early, and a ray at 10 degrees to the wall 1.1 m early (the corridor's grazing rays,
# docs/autolabel.md). A return within FACE_WIDTH of the ray is met; rays are followed through the
# obstacle cells of the next FACE_REACH m; where no return is met the cell's edge stays the border.
# Within FACE_SHARE of the range, FACE_TIGHT to FACE_WIDTH: a LiDAR's returns lie that far apart
# and off across the beam (a VLP-16's 0.2 degree steps and 3 mrad beam: about 0.5% of the range).
# A flat 5 cm closed the rays passing 2-4 cm beside a rack's 8 cm upright 3 m away (the loading
# dock: one direction more each side of every upright); 2 cm at every range let the rays through
# a real street's poles 10-12 m out (the hand-labelled OS1-128 frames).
FACE_WIDTH = 0.05  # m
FACE_SHARE = 0.005
FACE_REACH = 2.0  # m
# A ray at angle a to a face meets its returns FACE_WIDTH / tan(a) before it crosses it (0.28 m at 10
# degrees): the border is the nearest return within FACE_TIGHT of the ray, where there is one. The
# nearest, not the one nearest the ray: a car's overhang 0.15 m before its side is what blocks.
FACE_TIGHT = 0.02  # m
SEEN_ENOUGH = 3  # frames that saw what ends a direction before it is trusted fully
# The most a direction is trusted whose way crosses ground filled in farther from seen ground than
# fill_cells reaches (StaticMap.guessed): the loading dock's edge lay in the VLP-16's ring gap, and
# the ground filled in over it made 16 trusted labels run on, free, over a 1 m drop.
GUESSED_CONFIDENCE = 0.25


@dataclass(frozen=True)
class AutolabelSettings:
    grid: GridSpec = field(default_factory=lambda: GridSpec(radius=15.0, num_directions=384))
    window: int = 100  # frames labelled from one map
    margin: int = 60  # frames before and after a window that its map also holds
    map: MapSettings = MapSettings()
    ego_box: tuple[float, float, float, float] | None = None  # the vehicle's own returns, cropped
    self_share: float = 0.2  # of a window's frames: a voxel filled this often moves with the sensor


@dataclass
class FrameLabel:
    depths: np.ndarray  # m per direction
    categories: np.ndarray  # uint8, cad_train.data.labels
    confidence: np.ndarray  # float32 in [0, 1]


def autolabel(
    sequence: Sequence,
    out: Path,
    vehicle: VehicleProfile,
    settings: AutolabelSettings,
    overwrite: bool = False,
    poses: np.ndarray | None = None,
    pose_source: str = "poses.txt",
) -> Path:
    """Labels every frame of `sequence` into out/ (a sequence folder). The frames are placed by
    `poses` (sensor -> odom with z up; KISS-ICP's, cad_train.label.odometry) or, without, by the
    sequence's own; `pose_source` says which, in cad/meta.json."""
    out = Path(out)
    if out.exists() and not overwrite:
        raise FileExistsError(f"{out} exists: choose another --out or pass --overwrite")
    if (out.resolve() == sequence.path.resolve()) or sequence.path.resolve() in out.resolve().parents:
        raise ValueError(f"{out}: write the labels beside the recording, not into it ({sequence.path})")
    poses = sequence.poses if poses is None else np.asarray(poses, dtype=np.float64)
    if len(poses) != len(sequence):
        raise ValueError(f"{sequence.path}: {len(sequence)} scans but {len(poses)} poses")
    travel = float(np.linalg.norm(np.diff(poses[:, :3, 3], axis=0), axis=1).sum()) if len(poses) > 1 else 0.0
    if travel < MIN_TRAVEL:
        raise ValueError(
            f"{sequence.path}: the recording moves {travel:.2f} m in all: an offline labeller needs the robot "
            f"to move (at least {MIN_TRAVEL} m) to see more than one viewpoint"
        )
    mount = sequence.mount
    vehicle = vehicle.with_sensor_height(mount.height)
    partial = out.with_name(f".{out.name}.partial")
    shutil.rmtree(partial, ignore_errors=True)
    (partial / "cad").mkdir(parents=True)
    try:
        stats = _label_all(sequence, poses, partial, vehicle, mount, settings)
        _copy_recording(sequence, poses, partial, mount)
        meta = {
            "format": FORMAT,
            "generator_version": __version__,
            "source": str(sequence.path),
            "poses": "poses.txt",
            "pose_source": pose_source,
            "vehicle": vehicle.model_dump(),
            "mount": mount.as_mapping(),
            "grid": {"num_directions": settings.grid.num_directions, "radius": settings.grid.radius},
            "categories": list(CATEGORY_NAMES),
            "settings": {
                "window": settings.window,
                "margin": settings.margin,
                "map": asdict(settings.map),
                "ego_box": settings.ego_box,
            },  # fmt: skip
            "summary": stats,
        }
        write_atomic(partial / "cad" / "meta.json", (json.dumps(meta, indent=1) + "\n").encode())
        if out.exists():
            shutil.rmtree(out)
        os.replace(partial, out)
    except BaseException:
        shutil.rmtree(partial, ignore_errors=True)
        raise
    return out


def _label_all(sequence: Sequence, poses: np.ndarray, folder: Path, vehicle, mount: Mount, s) -> dict:
    n = len(sequence)
    confident, dynamic = [], 0
    bar = progress(range(n), "autolabel", total=n)
    for start in range(0, n, s.window):
        span = range(max(0, start - s.margin), min(n, start + s.window + s.margin))
        scans = [crop_ego_body(sequence.scan(k), s.ego_box) for k in span]
        attached = _moving_with_the_sensor(scans, s.map.self_reach, s.self_share, -mount.height + SELF_FLOOR)
        clouds = [_placed(scan[~own], poses[k]) for scan, own, k in zip(scans, attached, span, strict=True)]
        static = build_static_map([poses[k] for k in span], clouds, vehicle, s.grid.radius, s.map)
        dynamic += static.dynamic_points
        for k in range(start, min(n, start + s.window)):
            label = label_frame(static, poses[k], s.grid, vehicle, mount, k - span.start)
            name = sequence.scans[k].stem
            write_depths(folder / "cad" / f"{name}.data", label.depths)
            write_categories(folder / "cad" / f"{name}.category", label.categories)
            write_confidence(folder / "cad" / f"{name}{CONFIDENCE_SUFFIX}", label.confidence)
            confident.append(float((label.confidence >= 0.5).mean()))
            next(bar, None)
    return {"frames": n, "confident_share": float(np.mean(confident)), "dynamic_points_carved": int(dynamic)}


SELF_VOXEL = 0.1  # m
SELF_FLOOR = 0.15  # m above the ground below the sensor: flat ground also keeps its place in the sensor's frame


def _voxel_keys(points: np.ndarray) -> np.ndarray:
    """One integer per SELF_VOXEL voxel of sensor-frame points (|x|, |y|, |z| < 100 m)."""
    cell = np.floor(points[:, :3] / SELF_VOXEL).astype(np.int64) + 1024
    return (cell[:, 0] * 2048 + cell[:, 1]) * 2048 + cell[:, 2]


def _moving_with_the_sensor(scans: list[np.ndarray], reach: float, share: float, floor: float) -> list[np.ndarray]:
    """Per scan, which points above `floor` (sensor frame z) lie in a sensor-frame voxel within
    `reach` that many frames fill: the robot's own body, its mounts, the mixed returns between its
    edge and the ground. The world moves through the sensor's frame as the robot drives, these stay
    (the labeller refuses recordings that do not move). An --ego-box that misses part of the robot
    leaves such points; carved out as moving, each would be an obstacle at the robot in its frame."""
    near = [(np.hypot(scan[:, 0], scan[:, 1]) < reach) & (scan[:, 2] > floor) for scan in scans]
    keys = [_voxel_keys(scan[n]) for scan, n in zip(scans, near, strict=True)]
    voxels, frames = np.unique(np.concatenate([np.unique(k) for k in keys]), return_counts=True)
    attached = voxels[frames >= share * len(scans)]
    masks = []
    for scan, n, k in zip(scans, near, keys, strict=True):
        mask = np.zeros(len(scan), bool)
        mask[np.flatnonzero(n)] = np.isin(k, attached)
        masks.append(mask)
    return masks


def _placed(scan: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """A frame's points (the vehicle's own returns already cropped) in the odom frame."""
    points = scan[np.isfinite(scan[:, :3]).all(axis=1)]
    return points[:, :3].astype(np.float64) @ pose[:3, :3].T + pose[:3, 3]


def label_frame(
    static: StaticMap, pose: np.ndarray, grid: GridSpec, vehicle: VehicleProfile, mount: Mount, index: int = -1
):
    """One frame's label on the map, by cad-sim's rules, with a confidence per direction; `index`
    (the frame's place among the mapped ones) adds what moved in that frame as its obstacles."""
    radius = grid.radius
    angles = grid.direction_angles()
    ox, oy = pose[0, 3], pose[1, 3]
    yaw = np.arctan2(pose[1, 0], pose[0, 0])
    dx, dy = np.cos(yaw + angles), np.sin(yaw + angles)
    base = static.height_at(np.array([ox]), np.array([oy]))[0]
    base = pose[2, 3] - mount.height if np.isnan(base) else base
    r = np.arange(0.0, radius + MARCH_STEP, MARCH_STEP)
    xs, ys = ox + dx[:, None] * r[None, :], oy + dy[:, None] * r[None, :]
    seen = static.value_at(static.ground_frames > 0, xs, ys, False)
    step = vehicle.step_height
    if static.grass is not None and static.grass_step_margin > 0:  # blades leave the ground's height uncertain
        step = step + static.grass_step_margin * static.value_at(static.grass, xs, ys, False)
    edge = None if static.edge_void is None else static.value_at(static.edge_void, xs, ys, False)
    heights = static.height_at(xs, ys)
    ground_depth, down = _ground_steps(heights, base, r, step, static.cell, seen, static.gap_slope, edge)
    obstacles = static.obstacle | static.moving_cells(index) if index >= 0 else static.obstacle
    blocked = static.value_at(obstacles, xs, ys, False)
    first = np.argmax(blocked, axis=1)
    obstacle_depth = np.where(blocked[np.arange(len(angles)), first], r[first], np.inf)
    ends = np.flatnonzero((obstacle_depth <= ground_depth) & (obstacle_depth < radius))
    movers = static.moving[index] if 0 <= index < len(static.moving) else np.zeros((0, 2))
    rays = _Rays(ox, oy, dx, dy, r)
    band = (vehicle.step_height, vehicle.vehicle_height)
    obstacle_depth[ends], beside_mover, met_mover = _face_hits(static, rays, blocked, first, ends, movers, band)
    depth = np.minimum(np.minimum(ground_depth, obstacle_depth), radius)
    free = ~(depth < radius)
    is_obstacle = obstacle_depth <= ground_depth
    category = np.where(free, FREE, np.where(is_obstacle, OTHER, np.where(down, NEGATIVE, OTHER))).astype(np.uint8)
    depth = np.where(free, radius, depth)
    kind = np.where(free, "free", np.where(is_obstacle, "obstacle", np.where(down, "down", "up")))
    mover = np.zeros(len(angles), bool)
    mover[ends[met_mover]] = True
    kind = np.where(mover & is_obstacle, "mover", kind)  # its border is a return of this frame's movers
    beside = np.zeros(len(angles), bool)
    beside[ends[beside_mover]] = True
    confidence = _confidence(static, rays, depth, kind, beside)
    return FrameLabel(depth, category, confidence.astype(np.float32))


def _face_hits(
    static: StaticMap,
    rays: _Rays,
    blocked: np.ndarray,
    first: np.ndarray,
    ends: np.ndarray,
    movers: np.ndarray,
    band: tuple[float, float],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For the rays `ends` (indices) that an obstacle cell ends at sample first[i] (`blocked`: the
    samples in the frame's obstacle cells), the range where each meets a return (within FACE_SHARE
    of its range, FACE_TIGHT to FACE_WIDTH)
    of the static obstacles or of this frame's `movers` (xy) in the cells it crosses within
    FACE_REACH. A ray that meets none there passed beside the mover or the static obstacle whose
    cells it clips (`_beside`): its border is the next obstacle cell beyond (inf: none); else it
    keeps the first cell's edge. A static return is not met where other beams went on through the
    ray's point beside it (`_drop_passed_through`). Also returns which of them went on beside a
    mover, and which met a mover's return."""
    ox, oy, dx, dy, r = rays
    reach = int(round(FACE_REACH / (r[1] - r[0])))
    out = r[first[ends]].astype(np.float64)
    beside_mover, met_mover = np.zeros(len(ends), bool), np.zeros(len(ends), bool)
    nx = static.obstacle.shape[1]
    mover_row, mover_col, _ = static.cells(movers[:, 0], movers[:, 1])
    mover_flat = mover_row * nx + mover_col
    rays_met = []
    for i in ends:
        j = np.arange(first[i], min(first[i] + reach, len(r)))
        j = j[blocked[i, j]]
        row, col, _ = static.cells(ox + dx[i] * r[j], oy + dy[i] * r[j])
        cells = np.unique(row * nx + col)
        fixed = static.obstacle_points_in(cells, with_height=True)
        along, side = _along_side(rays, i, np.concatenate([fixed[:, :2], movers[np.isin(mover_flat, cells)]]))
        across = np.abs(side)
        width = np.clip(FACE_SHARE * along, FACE_TIGHT, FACE_WIDTH)
        met = (across <= width) & (along >= r[first[i]] - static.cell)
        rays_met.append(_Met(i, cells, along, side, met, fixed[:, 2]))
    _drop_passed_through(static, rays, rays_met, band)
    for k, m in enumerate(rays_met):
        i = m.ray
        if m.met.any():
            nearest = m.pick()
            out[k] = max(float(m.along[nearest]), 0.0)
            met_mover[k] = nearest >= len(m.heights)
        elif not static.obstacle.reshape(-1)[m.cells].any() or _beside(static, rays, i, m.cells, r[first[i]]):
            beyond = np.flatnonzero(blocked[i, first[i] + reach :])
            out[k] = r[first[i] + reach + beyond[0]] if len(beyond) else np.inf
            beside_mover[k] = np.isin(mover_flat, m.cells).any()
    return out, beside_mover, met_mover


INSIDE_BY = 0.01  # m
INSIDE_REACH = 0.1  # m along and across the ray around a return


@dataclass
class _Met:
    """The returns one ray crosses in the obstacle cells where it ends: the static map's first
    (`heights`: theirs), then this frame's movers."""

    ray: int
    cells: np.ndarray  # the flat cells it crosses within FACE_REACH
    along: np.ndarray  # each return's range along the ray
    side: np.ndarray  # and its offset from it, left positive
    met: np.ndarray  # bool: within the ray's width
    heights: np.ndarray  # z of the static returns

    @property
    def across(self) -> np.ndarray:
        return np.abs(self.side)

    def inside(self, p: int) -> bool:
        """Whether static returns lie INSIDE_BY or more to both sides of the ray around return p:
        the ray crosses a face there (a wall), and no beam can have gone on through it."""
        static = slice(0, len(self.heights))
        near = (np.abs(self.along[static] - self.along[p]) <= INSIDE_REACH) & (self.across[static] <= INSIDE_REACH)
        side = self.side[static][near]
        return bool((side > INSIDE_BY).any() and (side < -INSIDE_BY).any())

    def order(self) -> np.ndarray:
        """The met returns in the order `pick` takes them as each is unmet: those within FACE_TIGHT
        by range, then the rest by range."""
        met = np.flatnonzero(self.met)
        return met[np.lexsort((self.along[met], self.across[met] > FACE_TIGHT))]

    def pick(self) -> int:
        """The nearest return the ray passes within FACE_TIGHT of, else within its width."""
        return int(self.order()[0])


PASS_PICKS = 64  # a ray's picks searched for, at most


def _drop_passed_through(static: StaticMap, rays: _Rays, rays_met: list[_Met], band: tuple[float, float]) -> None:
    """Unmeets each ray's pick while other beams of the recording went on through the ray's point
    beside it, at its height (PassingBeams.passed): a ray 1-5 cm beside a rack's upright passes it
    as the truth does. A mover's return stays met (other frames' beams say nothing of this frame's),
    and so does one where the ray lies inside a face (`_Met.inside`: a wall, whose returns are not
    searched for). The picks of all rays are searched for at once."""
    if static.beams is None:
        return
    ox, oy, dx, dy, _ = rays
    asked = []  # (a ray's _Met, its static picks in the order taken)
    for m in rays_met:
        if m.met.any():
            order = m.order()[:PASS_PICKS]
            movers = np.flatnonzero(order >= len(m.heights))  # picks from the first mover on stay met
            order = order[: movers[0]] if len(movers) else order
            if len(order) and not m.inside(order[0]):
                asked.append((m, order))
    if not asked:
        return
    i = np.concatenate([np.full(len(order), m.ray) for m, order in asked])
    distance = np.concatenate([m.along[order] for m, order in asked])
    z = np.concatenate([m.heights[order] for m, order in asked])
    x, y = ox + dx[i] * distance, oy + dy[i] * distance
    ground = static.height_at(x, y)
    known = np.isfinite(ground)
    went_on = np.zeros(len(i), bool)
    went_on[known] = static.beams.passed(x[known], y[known], z[known], ground[known], band)
    start = 0
    for m, order in asked:
        passed = went_on[start : start + len(order)]
        start += len(order)
        for p, through in zip(order, passed, strict=True):
            if not through or m.inside(p):
                break
            m.met[p] = False


def _beside(static: StaticMap, rays: _Rays, i: int, cells: np.ndarray, start: float) -> bool:
    """Ray i met no return in the static obstacle `cells` it crosses from `start`: it passes beside
    what they hold (a column whose cell it clips) when every return there and in the cells around
    them lies on one side of it. Returns on both sides are a face it crosses between two of them
    (a wall seen sparsely), and the first cell's edge stays the border."""
    nx = static.obstacle.shape[1]
    around = (cells[:, None] + np.array([dy * nx + dx for dy in (-1, 0, 1) for dx in (-1, 0, 1)])).ravel()
    around = np.unique(around[(around >= 0) & (around < static.obstacle.size)])
    along, side = _along_side(rays, i, static.obstacle_points_in(around))
    side = side[(along >= start - static.cell) & (along <= start + FACE_REACH + static.cell)]
    return bool(len(side)) and bool((side > 0).all() or (side < 0).all())


def _along_side(rays: _Rays, i: int, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each point's (P, 2) range along ray i and its signed distance across it (left positive)."""
    px, py = points[:, 0] - rays.ox, points[:, 1] - rays.oy
    return px * rays.dx[i] + py * rays.dy[i], py * rays.dx[i] - px * rays.dy[i]


def _ground_steps(
    h: np.ndarray,
    base: float,
    r: np.ndarray,
    step_height: float,
    cell: float,
    seen=None,
    gap_slope: float = 0.0,
    edge_void=None,
):
    """cad-sim's ground rule on a map of `cell` m: the first void (NaN) or change of height beyond
    `step_height` along each ray (rows of h, sampled at ranges r). A curb inside a cell leaves that
    cell half way up (two, where the ray crosses the curb's line at a slant), so heights are compared
    across three cells, not sample to sample; the step is
    placed half a cell before where the difference first shows. With `seen` (rows like h: ground
    that some frame saw), ground filled in from its neighbours carries the last seen height along
    the ray, so only seen ground makes a step, and a step down seen past a filled stretch begins
    where the seen ground ended (a robot must stop there). With `gap_slope`, a rise across such a
    stretch may be that slope over its length besides a step: a hill seen ring by ring rises a step
    between two far rings of a VLP-16. A drop across it stays a drop. A void of the edge rule
    (`edge_void`, rows like h) past such a stretch begins where the seen ground ended too, as the
    step down it replaced did (the trail VLP-16's ditch: 0.5 m late without); any other void begins
    where it is met (past a gap between rings: the park VLP-16's free directions 98 -> 92% with
    every void so). Returns (distance, is_down)."""
    h = h.copy()
    h[:, 0] = base
    gap_from = None
    if seen is not None:  # filled-in ground carries the last seen height: no step of its own
        keep = seen | np.isnan(h)
        keep[:, 0] = True
        last = np.maximum.accumulate(np.where(keep, np.arange(h.shape[1]), 0), axis=1)
        h = np.take_along_axis(h, last, axis=1)
        gap_from = np.concatenate([np.zeros((len(h), 1), np.int64), last[:, :-1] + 1], axis=1)
    lag = max(1, int(round(2 * cell / (r[1] - r[0]))))
    behind = np.concatenate([np.repeat(h[:, :1], lag, axis=1), h[:, :-lag]], axis=1)
    allowed = np.full(h.shape, step_height)
    if seen is not None and gap_slope > 0:  # a rise across unseen ground may be a slope, not a step
        source = np.concatenate([np.zeros((len(h), lag), np.int64), last[:, :-lag]], axis=1)
        allowed = allowed + gap_slope * np.maximum(r[None, :] - r[source] - lag * (r[1] - r[0]), 0.0)
    with np.errstate(invalid="ignore"):
        void = np.isnan(h)
        rise = h - behind
        down = void | (rise < -step_height)
        blocked = down | (rise > allowed)
    first = np.argmax(blocked, axis=1)
    rows = np.arange(len(h))
    hit = blocked[rows, first]
    distance = np.where(void[rows, first], r[first], r[first] - cell / 2)
    if gap_from is not None:  # a drop seen past filled-in ground begins where the seen ground ended
        start = gap_from[rows, first]
        edge = np.zeros(len(h), bool) if edge_void is None else edge_void[rows, first]
        step_down = down[rows, first] & (~void[rows, first] | edge)
        distance = np.where(step_down & (start < first), np.minimum(distance, r[start]), distance)
    return np.where(hit, np.maximum(distance, 0.0), np.inf), down[rows, first] & hit


class _Rays(NamedTuple):
    ox: float  # the sensor's position in the map
    oy: float
    dx: np.ndarray  # unit direction of each ray (N,)
    dy: np.ndarray
    r: np.ndarray  # the ranges sampled along them


def _confidence(
    static: StaticMap, rays: _Rays, depth: np.ndarray, ends: np.ndarray, beside_mover: np.ndarray
) -> np.ndarray:
    """How often what ends each direction (`ends`: free, obstacle, mover, down, up) was seen
    (obstacles, both sides of a step), looked at and found empty (voids), or, for free directions,
    how much of the way was seen rather than filled in. A mover is seen once, in its own frame: a
    ray that met its return is as sure as this frame, except in grass, where what carving finds
    moving is mostly blades (trail OS1-64: other 99 -> 92%). A ray that went on `beside_mover`
    (clipping its cells between its returns) is not trusted: a walker moves while the sweep
    passes it, and may have stood in the ray's way at the frame's stamp (stair hall: 25 of 75
    walker directions labelled free)."""
    ox, oy, dx, dy, r = rays
    ex, ey = ox + dx * depth, oy + dy * depth
    just_before = depth - 2 * static.cell
    bx, by = ox + dx * just_before, oy + dy * just_before
    ahead = depth + static.cell
    ax, ay = ox + dx * ahead, oy + dy * ahead
    obstacle_seen = _near_max(static, static.obstacle_frames, ex, ey)
    ground_seen = np.minimum(
        static.value_at(static.ground_frames, bx, by), _near_max(static, static.ground_frames, ax, ay)
    )
    void = np.isnan(static.height_at(ax, ay))
    void_seen = static.value_at(static.looked, ax, ay)
    mover = ends == "mover"
    if static.grass is not None:
        mover &= ~static.value_at(static.grass, ex, ey, False)
    obstacle_seen = np.where(mover, SEEN_ENOUGH, obstacle_seen)
    seen = np.where(
        (ends == "obstacle") | (ends == "mover"),
        obstacle_seen,
        np.where((ends == "down") & void, void_seen, ground_seen),
    )
    confidence = np.minimum(seen / SEEN_ENOUGH, 1.0)
    px, py = ox + dx[:, None] * r[None, ::10], oy + dy[:, None] * r[None, ::10]
    observed = (static.value_at(static.ground_frames, px, py) > 0).mean(axis=1)
    confidence = np.where(ends == "free", observed, confidence)
    if static.guessed is not None:
        guessed = static.value_at(static.guessed, px, py, False) & (r[None, ::10] < depth[:, None])
        confidence = np.where(guessed.any(axis=1), np.minimum(confidence, GUESSED_CONFIDENCE), confidence)
    return np.where(beside_mover, 0.0, confidence)


def _near_max(static: StaticMap, grid: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The largest value of `grid` in the 3 x 3 cells around positions (a border sits on a cell edge)."""
    c = static.cell
    return np.max([static.value_at(grid, x + i * c, y + j * c) for i in (-1, 0, 1) for j in (-1, 0, 1)], axis=0)


def _copy_recording(sequence: Sequence, poses: np.ndarray, folder: Path, mount: Mount) -> None:
    """The scans (hard links where the file system allows), poses and mount beside the labels."""
    (folder / "velodyne").mkdir()
    for scan in sequence.scans:
        target = folder / "velodyne" / scan.name
        try:
            os.link(scan, target)
        except OSError:
            shutil.copyfile(scan, target)
    lines = [" ".join(f"{v:.9e}" for v in pose[:3].reshape(-1)) for pose in poses]
    (folder / "poses.txt").write_text("\n".join(lines) + "\n")
    (folder / SENSOR_FILE).write_text(yaml.safe_dump(mount.as_mapping(), sort_keys=False))
