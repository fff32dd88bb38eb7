"""The static world of a recording, as an offline labeller sees it: every frame's points placed by
their poses, moving things carved out, the ground fitted per cell, and what blocks a vehicle.

The map is 2.5-D on cells of `cell` m in the odom frame (z up):
- `ground`: the ground height (m) per cell, NaN where no ground was ever seen (a void, or unknown);
- `obstacle`: cells with static points in the vehicle's band above the local ground;
- `ground_frames` / `obstacle_frames`: how many frames saw that ground or that obstacle;
- `looked`: how many frames had the cell where the sensor's beams reach the ground reliably (so a
  cell seen by many and returning nothing is a void, not a gap between rings).

Moving things: a voxel in the band that rays of other frames passed through more often than points
landed in it is dynamic (free-space carving), and its points leave the map. Grass: returns that
rays passed beneath (label/porous.py) are neither ground nor obstacle.
"""

from __future__ import annotations

import contextlib
import warnings
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from scipy.ndimage import binary_dilation, binary_opening, convolve, maximum_filter, minimum_filter

from cad_train.common.profiles import VehicleProfile
from cad_train.label.beams import (
    ELEVATION_MAX,
    ELEVATION_MIN,
    FINE_BIN,
    beam_bins,
    elevation_deg,
    missing_rays,
    sensor_axes,
)
from cad_train.label.passing_beams import PassingBeams
from cad_train.label.porous import PorousSettings, RayPasses, porous_points

VOID_LOOKS = 3  # frames whose rings crossed a cell without a return before it is a void


@dataclass(frozen=True)
class MapSettings:
    cell: float = 0.2  # m, the 2-D cells and the carving voxels
    ground_percentile: float = 10.0  # of a cell's heights: the ground under grass blades and noise
    min_band_points: int = 2  # points in a cell's band before it blocks (single returns are noise)
    noise_sigmas: float = 2.5  # the band starts this many of a cell's ground noise above the step height
    reliable_range: float = 12.0  # m; beyond, a missing ground return says little
    void_depression: float = 4.0  # degrees below the sensor, at least, for a missing return to mean a void
    carve_rays: int = 20_000  # rays per frame used to carve moving things (subsampled)
    carve_missing: bool = True  # upward beams that returned nothing carve too (beams.missing_rays)
    margin: float = 2.0  # m of map beyond the labelled circle
    fill_cells: int = 20  # how far unseen ground is filled in from seen ground (cells)
    # how far ground that no beam went on past is filled in (cells): where the ground falls away past
    # a low sensor's last ring, its next ring lands metres further out (_fill_unseen); 0: fill_cells
    unpassed_fill_cells: int = 35
    # m beyond the map whose ground returns enclose that ground too (_far_ground): the park VLP-16's
    # -3 degree ring met the falling grass 19 m out, beyond the map's 17 m; only the fill reads them
    far_ground: float = 5.0
    porous: PorousSettings = PorousSettings()  # returns that rays passed beneath (grass) leave the map
    lasting_share: float = 0.5  # an obstacle shows in this share of the frames that see its cell
    opening_cells: int = 3  # the ground map's opening in grass (cells): bumps narrower than this are blades
    meadow_share: float = 0.1  # grass: this share of the points around a cell (5 x 5 cells) are porous
    footprint: float = 0.25  # m around each pose's sensor: ground the vehicle stood on (_path_ground); 0: off
    grass_step_margin: float = 0.04  # m: in grass a step must clear the step height by this much (blades' noise)
    overhead_above: float | None = 0.3  # m: a return this far above a ray that passed beneath it is no ground
    self_reach: float = 1.5  # m around the sensor where returns that move with it are the robot's own
    underside_reach: float = 1.0  # m: a surface seen from below, over ground this near, is none (_undersides); 0: off
    grass_edge: int = 1  # cells beyond the grass whose ground is opened too: grass edge cells hold its blades
    meadow_noise: bool = True  # in grass a cell's ground noise is at least its grass neighbours' (_meadow_noise)
    gap_slope: float = 0.1  # a change of ground height across unseen ground may be this slope, beside a step
    void_edges: bool = True  # a cell beams went on past, beside a patch no frame saw, is a void too (_edge_voids)
    # keep the beams, so that a ray that meets a return only within a few cm goes on where other beams
    # went on through the same point (autolabel._drop_passed_through: a rack's uprights)
    passing_beams: bool = True


@dataclass
class StaticMap:
    x0: float
    y0: float
    cell: float
    ground: np.ndarray  # (ny, nx) float64, NaN: no ground seen
    obstacle: np.ndarray  # (ny, nx) bool
    ground_frames: np.ndarray  # (ny, nx) int32
    obstacle_frames: np.ndarray  # (ny, nx) int32
    looked: np.ndarray  # (ny, nx) int32
    dynamic_points: int = 0  # points carved out as moving
    porous_points: int = 0  # points rays passed beneath (grass blades), out of the map
    moving: list[np.ndarray] = field(default_factory=list)  # per mapped frame: xy of its moving points
    min_points: int = 1  # points of a frame's movers in a cell before it blocks (MapSettings.min_band_points)
    grass: np.ndarray | None = None  # (ny, nx) bool: cells whose ground was opened as grass (_without_blades)
    grass_step_margin: float = 0.0  # MapSettings.grass_step_margin
    gap_slope: float = 0.0  # MapSettings.gap_slope
    edge_void: np.ndarray | None = None  # (ny, nx) bool: the voids of the edge rule alone (_edge_voids)
    # (ny, nx) bool: ground filled in only as ground no beam went on past (MapSettings.unpassed_fill_cells)
    guessed: np.ndarray | None = None
    # the static band points of the obstacle cells, xy, by cell: those of flat cell c (row * nx + col)
    # are obstacle_xy[obstacle_starts[c]:obstacle_starts[c + 1]] (where a ray meets them, not the cell)
    obstacle_xy: np.ndarray | None = None
    obstacle_starts: np.ndarray | None = None
    obstacle_z: np.ndarray | None = None  # (P,) their heights
    beams: PassingBeams | None = None  # the mapped frames' beams (MapSettings.passing_beams)

    def obstacle_points_in(self, flat_cells: np.ndarray, with_height: bool = False) -> np.ndarray:
        """(P, 2) the obstacle points of these flat cells, (P, 3) `with_height`; none where the map
        keeps no points."""
        if self.obstacle_xy is None or len(flat_cells) == 0:
            return np.zeros((0, 3 if with_height else 2))
        xy = self._in_cells(self.obstacle_xy, flat_cells)
        return np.column_stack([xy, self._in_cells(self.obstacle_z, flat_cells)]) if with_height else xy

    def _in_cells(self, values: np.ndarray, flat_cells: np.ndarray) -> np.ndarray:
        starts, ends = self.obstacle_starts[flat_cells], self.obstacle_starts[flat_cells + 1]
        return np.concatenate([values[a:b] for a, b in zip(starts, ends, strict=True)])

    def cells(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(row, col, inside) of positions; row and col are clipped where outside."""
        col = np.floor((np.asarray(x) - self.x0) / self.cell).astype(np.int64)
        row = np.floor((np.asarray(y) - self.y0) / self.cell).astype(np.int64)
        ny, nx = self.ground.shape
        inside = (row >= 0) & (row < ny) & (col >= 0) & (col < nx)
        return np.clip(row, 0, ny - 1), np.clip(col, 0, nx - 1), inside

    def height_at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """The ground height at positions, NaN outside the map or where none was seen (a void for
        cad_train.sim.ground_truth, whose rules label the map)."""
        row, col, inside = self.cells(x, y)
        return np.where(inside, self.ground[row, col], np.nan)

    def moving_cells(self, k: int) -> np.ndarray:
        """(ny, nx) bool: cells holding at least min_points of frame k's moving points (in band),
        obstacles of that frame only. A lone return is noise here as in the static map: the mixed
        returns at the robot's edge land somewhere else every frame, so carving finds them moving."""
        counts = np.zeros(self.ground.shape, np.int32)
        if k < len(self.moving) and len(self.moving[k]):
            row, col, inside = self.cells(self.moving[k][:, 0], self.moving[k][:, 1])
            np.add.at(counts, (row[inside], col[inside]), 1)
        return counts >= self.min_points

    def centres(self) -> tuple[np.ndarray, np.ndarray]:
        """x and y (ny, nx) of every cell's centre."""
        ny, nx = self.ground.shape
        return np.meshgrid(self.x0 + (np.arange(nx) + 0.5) * self.cell, self.y0 + (np.arange(ny) + 0.5) * self.cell)

    def value_at(self, grid: np.ndarray, x: np.ndarray, y: np.ndarray, outside=0):
        row, col, inside = self.cells(x, y)
        return np.where(inside, grid[row, col], outside)


def build_static_map(
    poses: list[np.ndarray], clouds: list[np.ndarray], vehicle: VehicleProfile, radius: float, settings: MapSettings
) -> StaticMap:
    """The map of frames whose sensor poses (4x4 sensor -> odom) and points (N, 3, odom frame) are given."""
    origins = [p[:3, 3] for p in poses]
    if not clouds:
        raise ValueError("no frames to map")
    s = settings
    centres = np.array([o[:2] for o in origins])
    lo = centres.min(axis=0) - radius - s.margin
    hi = centres.max(axis=0) + radius + s.margin
    nx, ny = (np.ceil((hi - lo) / s.cell).astype(int) + 1).tolist()
    empty = np.zeros((ny, nx))
    counts = empty.astype(np.int32)
    m = StaticMap(lo[0], lo[1], s.cell, empty + np.nan, empty.astype(bool), counts, counts, counts)
    m.min_points, m.grass_step_margin, m.gap_slope = s.min_band_points, s.grass_step_margin, s.gap_slope
    # Rays to returns beyond the map still carve what they passed on the way (a walker who left,
    # before a wall 20 m off); only the map's points are mapped.
    rays = [c[np.isfinite(c).all(axis=1)] for c in clouds]
    if s.passing_beams:
        m.beams = PassingBeams(origins, rays)
    keep = [_inside(m, c) for c in clouds]
    clouds = [c[k] for c, k in zip(clouds, keep, strict=True)]
    points = np.concatenate(clouds)
    frame_of = np.concatenate([np.full(len(c), k) for k, c in enumerate(clouds)])
    row, col, _ = m.cells(points[:, 0], points[:, 1])
    flat = row * nx + col
    # Grass: blades that other beams passed beneath are neither ground nor obstacle. Every cell keeps
    # how many frames saw anything there, for the lasting test of obstacles below. Rays are followed
    # as far as the map reaches: until stop 50 only those up to the reliable range (12 m), so the
    # beams that went on past a trail's far blades to the grass beyond never passed beneath them.
    passes = RayPasses(m.x0, m.y0, (nx * s.cell, ny * s.cell), origins, clouds, s.porous, s.carve_rays,
                       radius + s.margin)  # fmt: skip
    under = passes.under(points)  # the lowest height a ray crossed each point's column at
    porous = porous_points(points, under, s.porous)
    m.porous_points = int(porous.sum())
    porous_count = np.bincount(flat[porous], minlength=ny * nx)
    meadow = _porous_around(porous_count.reshape(ny, nx), np.bincount(flat, minlength=ny * nx).reshape(ny, nx), s)
    frames_seeing = _frames_per_cell(flat, frame_of, ny * nx)
    # Nearer than its frame's beams reach the ground, a return is something standing on it (a walker
    # passing behind the robot), never the ground: in cells no frame saw from beyond its blind ring,
    # the walker's lowest returns had stood as ground 0.5-1 m up.
    blind = _blind_ring(poses, clouds)
    in_ring = np.concatenate([_in_blind_ring(pose, cloud, blind) for pose, cloud in zip(poses, clouds, strict=True)])
    points, frame_of, flat, in_ring, under = (a[~porous] for a in (points, frame_of, flat, in_ring, under))
    canopy = _canopy_points(flat, points[:, 2], vehicle.vehicle_height, ny * nx)
    # A return that a ray passed beneath, above the blades' layer, is not the ground either: a
    # rack's beam or a table's top over a floor that no beam reached (the loading dock's racks).
    overhead = np.zeros(len(points), bool)
    if s.overhead_above is not None:
        overhead = points[:, 2] > under + s.overhead_above
    seen_ground = ~canopy & ~in_ring & ~overhead
    first_ground = _percentile_per_cell(flat[seen_ground], points[seen_ground, 2], s.ground_percentile, ny * nx)
    lowest_near = _neighbour_min(first_ground.reshape(ny, nx)).reshape(-1)
    around = _neighbour_median(first_ground.reshape(ny, nx)).reshape(-1)
    # The band starts at the cell's own ground, unless the cell's lowest points stand more than a
    # step above the ground around it (legs, a bin: not ground) or hang more than the vehicle's
    # height over it (a canopy, a sign): those measure from the ground around.
    overhang_only = first_ground > lowest_near + vehicle.vehicle_height
    if s.underside_reach > 0:
        overhang_only |= _undersides(points, frame_of, flat, seen_ground, first_ground, origins, (ny, nx),
                                     vehicle.vehicle_height, round(s.underside_reach / s.cell))  # fmt: skip
    raised = first_ground > around + vehicle.step_height
    floor = np.where(np.isfinite(around), around, lowest_near)
    band_floor = np.where(overhang_only | raised | np.isnan(first_ground), floor, first_ground).reshape(ny, nx)
    point_floor = band_floor.reshape(-1)[flat]
    above = points[:, 2] - point_floor
    # Steep beams (a dome's) put hundreds of noisy ground returns in a cell near the sensor: their
    # tail would clear a step above the 10th percentile. The band starts above that noise.
    noise = _ground_noise(flat, points[:, 2], first_ground, 2 * vehicle.step_height, ny * nx)
    # Far grass cells hold a few returns whose spread says little: blades 0.1-0.16 m up stood as
    # obstacles there (the VLP-16 trail's free directions: 298 of 766 that ended short).
    if s.meadow_noise:
        noise = _meadow_noise(noise.reshape(ny, nx), meadow).reshape(-1)
    in_band = (above > vehicle.step_height + s.noise_sigmas * noise[flat]) & (above < vehicle.vehicle_height)
    # ray samples carve only clearly above the band's floor: rays skim the ground they end on
    carve_floor = band_floor + 2 * vehicle.step_height
    dynamic = _carved(m, _Frames(poses, rays, frame_of), points, in_band, carve_floor, s)
    m.dynamic_points = int(dynamic.sum())
    static = ~dynamic
    not_ground = (overhang_only | raised)[flat]
    near_floor = np.abs(points[:, 2] - first_ground[flat]) <= vehicle.step_height
    ground_point = static & near_floor & ~not_ground & ~in_ring & ~overhead
    ground = _percentile_per_cell(flat[ground_point], points[ground_point, 2], s.ground_percentile, ny * nx)
    # In grass, blades no beam passed beneath still stand as narrow bumps of ground: opened away.
    # Elsewhere a narrow bump is a rock or a box whose top was taken for ground: it stays a step.
    m.ground, m.grass = _without_blades(ground.reshape(ny, nx), meadow, s.opening_cells, s.grass_edge)
    m.ground_frames = _frames_per_cell(flat[ground_point], frame_of[ground_point], ny * nx).reshape(ny, nx)
    obstacle_point = static & in_band
    counts = np.bincount(flat[obstacle_point], minlength=ny * nx).reshape(ny, nx)
    m.obstacle_frames = _frames_per_cell(flat[obstacle_point], frame_of[obstacle_point], ny * nx).reshape(ny, nx)
    # A blade no beam passed beneath still lands in the band now and then; a rock in the grass
    # shows in most frames that see its cell (the trail: 3 of 6 frames against 35 of 40). So does a
    # person who stood a while before a wall, where no ray passed through them to carve them.
    lasting = m.obstacle_frames.reshape(-1) >= s.lasting_share * frames_seeing
    m.obstacle = (counts >= s.min_band_points) & lasting.reshape(ny, nx)
    # Band points whose cells fail the lasting test stood there in their own frames only: a walker
    # keeping pace ahead of the robot, whom the later rays end just behind and so never carve (the
    # corridor VLP-16: 900 returns 1.6 m ahead in frames 0-7, neither static nor moving, and every
    # direction through them free). They are their frames' obstacles, as carved movers are; in grass
    # they are blades.
    transient = obstacle_point & ~m.obstacle.reshape(-1)[flat]
    if m.grass is not None:
        transient &= ~m.grass.reshape(-1)[flat]
    transient |= _standing_in_the_ring(points, frame_of, point_floor, poses, vehicle, s.self_reach)
    m.moving = [points[(dynamic | transient) & (frame_of == k), :2] for k in range(len(clouds))]
    kept = obstacle_point & m.obstacle.reshape(-1)[flat]
    order = np.argsort(flat[kept], kind="stable")
    m.obstacle_xy, m.obstacle_z = points[kept][order, :2], points[kept][order, 2]
    m.obstacle_starts = np.concatenate([[0], np.cumsum(np.bincount(flat[kept], minlength=ny * nx))])
    _path_ground(m, poses, vehicle, s.footprint)
    m.looked, passed, went_past = _looked(m, poses, clouds, s, vehicle, blind)
    void = _voids(m.ground, m.looked)
    if s.void_edges:
        # cells no return at all fell in (frames_seeing counts grass and every other return): floor
        # a ray passed a few cm under is out of the map but was seen
        returned = frames_seeing.reshape(ny, nx) > 0
        m.edge_void = _edge_voids(m.ground, np.where(returned, 0, passed)) & ~void
        void |= m.edge_void
    m.ground = _fill_blind_ring(m, poses, blind, void)
    nearer = _fill_unseen(m.ground, void, s.fill_cells)
    pad = round(s.far_ground / s.cell)
    far = _far_ground(m, rays, origins, vehicle.sensor_height / 2, pad, s.ground_percentile)
    ground = np.where(np.isnan(far), np.pad(m.ground, pad, constant_values=np.nan), far)
    padded = _fill_unseen(ground, np.pad(void, pad, constant_values=True), s.fill_cells,
                          np.pad(went_past == 0, pad, constant_values=False), s.unpassed_fill_cells)  # fmt: skip
    m.ground = padded[pad : pad + ny, pad : pad + nx]
    m.guessed = np.isnan(nearer) & np.isfinite(m.ground)
    return m


def _standing_in_the_ring(points, frame_of, floor, poses, vehicle: VehicleProfile, reach: float) -> np.ndarray:
    """Points in cells where no ground was seen in or around (`floor` NaN: inside the blind ring,
    under whatever walks ahead of the robot) that stand in the vehicle's band above the ground below
    their frame's sensor, beyond the self filter's `reach` of it (nearer is the robot's own): a
    walker keeping pace 1.5-3 m ahead of a VLP-16, whose returns had no floor to stand on and were
    neither obstacle nor mover. They count as their frame's movers only, never as the static map's:
    a robot's own stray returns stand there in every frame."""
    sensor = np.array([pose[:3, 3] for pose in poses])[frame_of]
    height = points[:, 2] - (sensor[:, 2] - vehicle.sensor_height)
    away = np.hypot(points[:, 0] - sensor[:, 0], points[:, 1] - sensor[:, 1]) >= reach
    return np.isnan(floor) & away & (height > vehicle.step_height) & (height < vehicle.vehicle_height)


PATH_RING = (0.5, 4.0)  # m around a pose: the seen ground whose median is the ground it stood on
PATH_RING_CELLS = 30  # seen cells in that ring, at least (a car's roof LiDAR sees none: left alone)


def _path_ground(m: StaticMap, poses: list[np.ndarray], vehicle: VehicleProfile, footprint: float) -> None:
    """The ground the vehicle stood on, in place: cells within the footprint of a pose's sensor whose
    ground stands more than a step above the seen ground around the pose (its median in PATH_RING)
    take that median. Returns standing there are the vehicle's own (its body, which the self filter
    left) or a mover's: a cell made of them had the map's ground 0.6 m up under a robot in a
    corridor, and every direction of its frames ended at a step down 0.15 m out. The ring's median,
    not the mount's height: a recorded mount is often off by more than a step (real scans: up to
    0.2 m). Obstacles stay: a pole inside the footprint says the path or the truth is wrong."""
    if footprint <= 0:
        return
    gx, gy = m.centres()
    for pose in poses:
        distance = np.hypot(gx - pose[0, 3], gy - pose[1, 3])
        ring = (distance > PATH_RING[0]) & (distance < PATH_RING[1]) & (m.ground_frames > 0) & np.isfinite(m.ground)
        if ring.sum() < PATH_RING_CELLS:
            continue
        floor = float(np.median(m.ground[ring]))
        near = distance < max(footprint, m.cell / 2)
        above = near & ~(m.ground <= floor + vehicle.step_height)  # NaN too: the wheels stood there
        m.ground[above] = floor
        m.ground_frames[above] = np.maximum(m.ground_frames[above], 1)


PLANE_REACH = 8.0  # m around a sensor whose seen ground spans the plane under its blind ring


def _fill_blind_ring(m: StaticMap, poses: list[np.ndarray], blind: np.ndarray, void: np.ndarray) -> np.ndarray:
    """The ground with the blind ring filled in: the cells nearer a frame's sensor than its beams
    reach the ground in their sector (`_blind_ring`), unseen and not a void, take the plane that the
    seen ground within PLANE_REACH of that sensor spans (least squares over the cells near their
    median height). They lie between the vehicle, which stands on drivable ground, and the ground
    seen beyond; a roof-mounted sensor's ring (5-6 m on a car) is wider than seen ground on both
    sides can enclose. A plane has no seams: filling it from its edges inward left the two sides'
    heights meeting at a seam that a car's 8 cm step read as a curb at the wheels."""
    out = m.ground.copy()
    gx, gy = m.centres()
    cells = np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)], 1)
    seen = np.isfinite(m.ground).ravel()
    heights = m.ground.ravel()
    for pose in poses:
        local = (cells - pose[:3, 3]) @ pose[:3, :3]
        distance = np.hypot(local[:, 0], local[:, 1])
        inside = (distance < blind[_azimuth_bin(local, SECTORS)]) & np.isnan(out.ravel()) & ~void.ravel()
        near = seen & (distance < PLANE_REACH)
        if not inside.any() or near.sum() < 20:
            continue
        z = heights[near]
        typical = np.abs(z - np.median(z)) < 0.3  # the road, not a bin or a step down
        a = np.column_stack([gx.ravel()[near][typical], gy.ravel()[near][typical], np.ones(typical.sum())])
        plane, *_ = np.linalg.lstsq(a, z[typical], rcond=None)
        flat = out.reshape(-1)
        flat[inside] = gx.ravel()[inside] * plane[0] + gy.ravel()[inside] * plane[1] + plane[2]
    return out


AROUND = np.ones((5, 5))  # the cells around a cell that say whether it lies in grass
TEXTURE = np.ones((9, 9))
TEXTURE_SHARE = 0.15  # of the seen cells in TEXTURE that the opening lowers: grass, not one rock


def _undersides(points, frame_of, flat, seen_ground, first_ground, origins, shape, clearance: float,
                reach: int) -> np.ndarray:  # fmt: skip
    """Cells whose every candidate ground return lay above the sensor that saw it (a surface seen
    from below: a rack's load, a table top, a beam) and more than `clearance` above the lowest
    ground within `reach` cells. Under a 1.1 m deep rack every cell holds the loads' undersides
    1.6 m up and no floor return (a VLP-16's rings leave that floor unseen), so each cell's
    neighbours were loads too and their 1.6 m stood as ground, a wall across the free aisle. A
    surface seen from below is never one a vehicle stands on; a hillside rising above the sensor
    does not rise a vehicle's height within a few cells."""
    size = shape[0] * shape[1]
    sensor_z = np.array([o[2] for o in origins])
    from_below = seen_ground & (points[:, 2] > sensor_z[frame_of])
    candidates = np.bincount(flat[seen_ground], minlength=size)
    only_below = (candidates > 0) & (np.bincount(flat[from_below], minlength=size) == candidates)
    lowest = first_ground.reshape(shape)
    for _ in range(reach):  # the minimum within `reach` cells, a 3 x 3 minimum at a time
        lowest = _neighbour_min(lowest)
    return only_below & (first_ground > lowest.reshape(-1) + clearance)


def _porous_around(porous: np.ndarray, points: np.ndarray, s: MapSettings) -> np.ndarray:
    """Cells in grass by its blades: at least `meadow_share` of the points in the AROUND cells are
    porous. A rock's edges have porous points too (rays pass beside it in the same column), but
    few among the ground's around it."""
    total = np.maximum(convolve(points.astype(float), AROUND, mode="constant"), 1.0)
    return convolve(porous.astype(float), AROUND, mode="constant") >= s.meadow_share * total


def _without_blades(ground: np.ndarray, meadow: np.ndarray, size: int, edge: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The ground opened (`_opened`) in grass: cells near porous returns (`meadow`), and cells where
    the opening lowers a TEXTURE_SHARE of the seen cells around by more than 3 cm. Far grass has
    few rays passing beneath its blades, but its bumps are everywhere; a lone rock's are one patch
    (a 0.5 m rock 0.15 m high on bare ground keeps its step: tests/test_autolabel.py). Returns the
    ground and the cells taken for grass."""
    opened = _opened(ground, size)
    lowered = convolve((ground - opened > 0.03).astype(float), TEXTURE, mode="constant")
    seen = np.maximum(convolve(np.isfinite(ground).astype(float), TEXTURE, mode="constant"), 1.0)
    grass = meadow | (lowered >= TEXTURE_SHARE * seen)
    lowered_in = grass
    if edge > 0:  # from the meadow's body: a few grass cells at a rock's edges do not spread over its top
        body = binary_opening(grass, np.ones((3, 3), bool))
        lowered_in = grass | binary_dilation(body, np.ones((2 * edge + 1,) * 2, bool))
    return np.where(lowered_in, opened, ground), grass


def _opened(ground: np.ndarray, size: int) -> np.ndarray:
    """The seen ground lowered by a grey opening of `size` cells (the minimum, then the maximum of
    that, over size x size): a bump narrower than the window goes, a kerb and a stair's tread
    are wider and keep their height. Unseen cells stay NaN and take no part."""
    if size <= 1:
        return ground
    seen = np.isfinite(ground)
    low = minimum_filter(np.where(seen, ground, np.inf), size=size, mode="constant", cval=np.inf)
    opened = maximum_filter(np.where(np.isfinite(low), low, -np.inf), size=size, mode="constant", cval=-np.inf)
    return np.where(seen & np.isfinite(opened), np.minimum(opened, ground), ground)


def _inside(m: StaticMap, cloud: np.ndarray) -> np.ndarray:
    ny, nx = m.ground.shape
    x, y = cloud[:, 0], cloud[:, 1]
    ok = np.isfinite(cloud).all(axis=1)
    return ok & (x >= m.x0) & (x < m.x0 + nx * m.cell) & (y >= m.y0) & (y < m.y0 + ny * m.cell)


def _percentile_per_cell(flat: np.ndarray, z: np.ndarray, percentile: float, size: int) -> np.ndarray:
    """The `percentile` of z per cell index (nearest rank), NaN for cells without points."""
    out = np.full(size, np.nan)
    if not len(flat):
        return out
    order = np.lexsort((z, flat))
    cells, start, count = np.unique(flat[order], return_index=True, return_counts=True)
    rank = start + np.floor(percentile / 100.0 * (count - 1)).astype(np.int64)
    out[cells] = z[order][rank]
    return out


CANOPY_SPREAD = 0.3  # m: leaves spread over height; a floor seen above a stairwell does not


def _canopy_points(flat: np.ndarray, z: np.ndarray, clearance: float, size: int) -> np.ndarray:
    """Points more than `clearance` above their cell's lowest one, in cells where those points
    spread over height (a crown): a tree's crown over a sidewalk can outnumber the sidewalk's
    returns in its cells many times, and would be taken for the ground. A flat level above
    (the floor at a stairwell's edge) stays."""
    lowest = np.full(size, np.inf)
    np.minimum.at(lowest, flat, z)
    high = z > lowest[flat] + clearance
    count = np.bincount(flat[high], minlength=size)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.bincount(flat[high], z[high], size) / count
        spread = np.sqrt(np.maximum(np.bincount(flat[high], z[high] ** 2, size) / count - mean**2, 0.0))
    return high & (spread[flat] > CANOPY_SPREAD)


def _ground_noise(flat: np.ndarray, z: np.ndarray, floor: np.ndarray, window: float, size: int) -> np.ndarray:
    """Per cell, the standard deviation of its ground returns, from the points within `window` of its
    floor (its low percentile): (median - 10th percentile) / 1.28, as for a normal spread. A wall's
    points far above the floor do not enter it; 0 for cells without points."""
    near = np.abs(z - floor[flat]) <= window
    low = _percentile_per_cell(flat[near], z[near], 10.0, size)
    middle = _percentile_per_cell(flat[near], z[near], 50.0, size)
    return np.nan_to_num(np.maximum(middle - low, 0.0) / 1.28)


def _meadow_noise(noise: np.ndarray, meadow: np.ndarray) -> np.ndarray:
    """In grass, a cell's ground noise is at least the median of the grass cells' within 2 cells:
    its blades spread its returns as theirs, though a far cell has too few returns to show it."""
    values = np.where(meadow & (noise > 0), noise, np.nan)
    with _quiet_nan():
        around = np.nanmedian(_neighbours(values, np.nan, centre=True, reach=2), axis=0)
    return np.where(meadow, np.fmax(noise, np.nan_to_num(around)), noise)


def _frames_per_cell(flat: np.ndarray, frame: np.ndarray, size: int) -> np.ndarray:
    """How many distinct frames put a point in each cell."""
    if not len(flat):
        return np.zeros(size, np.int32)
    pairs = np.unique(flat.astype(np.int64) * 1_000_003 + frame)
    return np.bincount(pairs // 1_000_003, minlength=size).astype(np.int32)


def _voids(ground: np.ndarray, looked: np.ndarray) -> np.ndarray:
    """Cells without ground that rings crossed in several frames, in patches of at least 3 x 3:
    single missing cells among seen ground are dropouts or occlusion, not water or a drop."""
    candidate = np.isnan(ground) & (looked >= VOID_LOOKS)
    core = _neighbours(candidate, False, centre=True).all(axis=0)
    return candidate & _neighbours(core, False, centre=True).any(axis=0)


def _edge_voids(ground: np.ndarray, passed: np.ndarray) -> np.ndarray:
    """Cells without ground that beams went on past in several frames (`passed`, _looked), beside a
    3 x 3 patch that no frame saw ground in: a far ring crosses a drop's edge in a strip one or two
    cells wide, too narrow for _voids, and the stairs beyond, which descend away from every beam,
    were looked at by none (the stair hall's VLP-16 from 10 m: the strip past the top step stood
    filled in with the floor's height, and the stairs were free)."""
    unseen = np.isnan(ground)
    beside_unseen = _neighbours(_neighbours(unseen, False, centre=True).all(axis=0), False, centre=True).any(axis=0)
    return unseen & (passed >= VOID_LOOKS) & beside_unseen


def _neighbours(grid: np.ndarray, fill, centre: bool = False, reach: int = 1) -> np.ndarray:
    """The cells within `reach` of every cell (8 for 1; with the cell itself when `centre`), stacked
    on a first axis; `fill` beyond the map's edges."""
    padded = np.pad(grid, reach, constant_values=fill)
    ny, nx = grid.shape
    near = range(-reach, reach + 1)
    return np.stack([padded[reach + dy : reach + dy + ny, reach + dx : reach + dx + nx]
                     for dy in near for dx in near if centre or (dy, dx) != (0, 0)])  # fmt: skip


def _neighbour_min(grid: np.ndarray) -> np.ndarray:
    with _quiet_nan():
        return np.nanmin(_neighbours(grid, np.nan, centre=True), axis=0)


def _neighbour_median(grid: np.ndarray) -> np.ndarray:
    with _quiet_nan():
        return np.nanmedian(_neighbours(grid, np.nan), axis=0)


def _fill_unseen(
    ground: np.ndarray, void: np.ndarray, iterations: int, unpassed: np.ndarray | None = None, unpassed_reach: int = 0
) -> np.ndarray:
    """Ground nobody could have seen but that seen ground encloses (the blind ring around the path,
    gaps between rings) takes the median of its seen neighbours, growing inward. Cells beams should
    have hit that returned nothing (`void`), and unseen ground that is not enclosed (beyond the last
    return, as past a canal's edge), stay voids: a region that returns nothing is not drivable.
    Cells that no beam went on past (`unpassed`: none pointed at them, or the ones that did returned
    just before them, at a ring's edge) are filled where seen ground encloses them within
    `unpassed_reach`: two far rings of a 16-beam LiDAR meet level ground 6 m apart (the park
    VLP-16's 9 and 15 m, where the grass fell away and the second met it at 19 m), and the cells
    near the first had stood as a void that no beam had looked at. A canal's water, which beams
    pointed at and went on past, stays a void."""
    out = ground.copy()
    fillable = _enclosed(np.isfinite(ground), iterations)
    if unpassed is not None and unpassed_reach > iterations:
        fillable |= unpassed & _enclosed(np.isfinite(ground), unpassed_reach)
    fillable &= np.isnan(ground) & ~void
    for _ in range(max(iterations, unpassed_reach if unpassed is not None else 0)):
        stack = _neighbours(out, np.nan)
        grow = np.isnan(out) & fillable & (np.isfinite(stack).sum(axis=0) >= 3)
        if not grow.any():
            break
        with _quiet_nan():
            out[grow] = np.nanmedian(stack[:, grow], axis=0)
    return out


def _far_ground(m: StaticMap, rays, origins, below: float, pad: int, percentile: float) -> np.ndarray:
    """The map's grid grown by `pad` cells on every side, NaN inside the map and, in the border, the
    ground of the returns that fell there (a cell's `percentile` of those more than `below` under
    the sensor that saw them). Only _fill_unseen reads it: the carving, the grass and the rays'
    other tests keep to the map, where a wider map moved the hand-labelled OS1-128 frames' labels
    5 m out (docs/autolabel.md, stop 53)."""
    ny, nx = m.ground.shape
    big = StaticMap(m.x0 - pad * m.cell, m.y0 - pad * m.cell, m.cell, np.full((ny + 2 * pad, nx + 2 * pad), np.nan),
                    None, None, None, None)  # fmt: skip
    if pad <= 0:
        return big.ground
    far = [r[~_inside(m, r) & _inside(big, r) & (r[:, 2] < o[2] - below)] for r, o in zip(rays, origins, strict=True)]
    far = np.concatenate(far)
    row, col, _ = big.cells(far[:, 0], far[:, 1])
    shape = big.ground.shape
    return _percentile_per_cell(row * shape[1] + col, far[:, 2], percentile, shape[0] * shape[1]).reshape(shape)


def _enclosed(seen: np.ndarray, reach: int) -> np.ndarray:
    """Cells with seen ground within `reach` cells on both sides along the rows, the columns or one
    of the diagonals."""
    out = np.zeros_like(seen)
    for dy, dx in ((0, 1), (1, 0), (1, 1), (1, -1)):
        ahead, behind = np.zeros_like(seen), np.zeros_like(seen)
        for k in range(1, reach + 1):
            ahead |= _shifted(seen, k * dy, k * dx)
            behind |= _shifted(seen, -k * dy, -k * dx)
        out |= ahead & behind
    return out


def _shifted(mask: np.ndarray, dy: int, dx: int) -> np.ndarray:
    """mask moved so that out[y, x] = mask[y + dy, x + dx] (False beyond the edges)."""
    out = np.zeros_like(mask)
    ny, nx = mask.shape
    ys, yd = slice(max(dy, 0), ny + min(dy, 0)), slice(max(-dy, 0), ny + min(-dy, 0))
    xs, xd = slice(max(dx, 0), nx + min(dx, 0)), slice(max(-dx, 0), nx + min(-dx, 0))
    out[yd, xd] = mask[ys, xs]
    return out


@contextlib.contextmanager
def _quiet_nan():
    """nanmin / nanmedian of all-NaN stacks are NaN, as wanted, without their warning."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        yield


class _Frames(NamedTuple):
    poses: list[np.ndarray]  # each frame's sensor pose (4x4 sensor -> odom)
    rays: list[np.ndarray]  # each frame's returns (odom frame), those beyond the map too
    frame_of: np.ndarray  # the frame of each mapped point


def _carved(m, frames: _Frames, points, in_band, carve_floor, s: MapSettings) -> np.ndarray:
    """Band points in voxels that other frames' rays passed through more often than they hit them
    (free-space carving); ray samples below `carve_floor` (per cell) do not count. A ray is a
    return, or an upward beam that returned nothing (`beams.missing_rays`), carving to
    `reliable_range`: a walker keeping pace beside the robot has only the sky behind its old cells."""
    poses, returns, frame_of = frames
    v = s.cell
    reach = _map_reach(m, poses)  # m: where each frame's rays leave the map
    keys = _voxel_keys(points[in_band], m, v)
    hit_voxels, hit_inverse = np.unique(keys, return_inverse=True)
    hit_frames = _frames_per_cell(hit_inverse, frame_of[in_band], len(hit_voxels))
    passed = np.zeros(len(hit_voxels), np.int64)
    rng = np.random.default_rng(0)
    for pose, cloud, far in zip(poses, returns, reach, strict=True):
        origin = pose[:3, 3]
        rays = cloud if len(cloud) <= s.carve_rays else cloud[rng.choice(len(cloud), s.carve_rays, replace=False)]
        if s.carve_missing and len(hit_voxels):
            sky = missing_rays(pose, cloud)
            if len(sky) > s.carve_rays // 2:
                sky = sky[rng.choice(len(sky), s.carve_rays // 2, replace=False)]
            rays = np.concatenate([rays, origin + sky * (s.reliable_range + 2 * v)])
        offsets = rays - origin
        length = np.linalg.norm(offsets, axis=1)
        steps = np.arange(v, max(min(float(length.max(initial=0.0)), far) - 2 * v, v), v)
        if not len(steps) or not len(hit_voxels):
            continue
        before_hit = steps[None, :] < length[:, None] - 2 * v  # not the voxel the ray ends in
        t = steps[None, :] / np.maximum(length[:, None], 1e-6)
        samples = (origin + offsets[:, None, :] * t[..., None])[before_hit]
        high = samples[:, 2] > m.value_at(carve_floor, samples[:, 0], samples[:, 1], np.nan)
        crossed = np.unique(_voxel_keys(samples[high], m, v))
        at = np.searchsorted(hit_voxels, crossed)
        ok = at < len(hit_voxels)
        at, crossed = at[ok], crossed[ok]
        passed[at[hit_voxels[at] == crossed]] += 1
    moving_voxel = (passed >= 2) & (passed > hit_frames)
    dynamic = np.zeros(len(points), bool)
    dynamic[np.flatnonzero(in_band)[moving_voxel[hit_inverse]]] = True
    return dynamic


def _map_reach(m: StaticMap, poses) -> list[float]:
    """Per frame, the distance from its sensor to the map's farthest corner (xy)."""
    ny, nx = m.ground.shape
    corners = np.array([[m.x0, m.y0], [m.x0 + nx * m.cell, m.y0 + ny * m.cell]])
    out = []
    for pose in poses:
        far = np.abs(corners - pose[:2, 3]).max(axis=0)
        out.append(float(np.hypot(*far)))
    return out


def _voxel_keys(xyz: np.ndarray, m: StaticMap, v: float) -> np.ndarray:
    ix = np.floor((xyz[:, 0] - m.x0) / v).astype(np.int64)
    iy = np.floor((xyz[:, 1] - m.y0) / v).astype(np.int64)
    iz = np.floor((xyz[:, 2] + 50.0) / v).astype(np.int64)
    return (iy * 100_000 + ix) * 1_000 + iz


SECTORS = 72  # azimuth sectors of 5 degrees for the blind ring around the sensor


BLIND_MARGIN = 0.9  # of the blind ring's radius: a ring's own returns scatter about it


def _in_blind_ring(pose: np.ndarray, cloud: np.ndarray, blind: np.ndarray) -> np.ndarray:
    """(N,) bool: the frame's returns nearer its sensor than BLIND_MARGIN of the blind ring in
    their sector."""
    local = sensor_axes(pose, cloud)
    return np.hypot(local[:, 0], local[:, 1]) < BLIND_MARGIN * blind[_azimuth_bin(local, SECTORS)]


def _blind_ring(poses, clouds) -> np.ndarray:
    """Per azimuth sector of the sensor's own frame, the range below which its beams do not reach
    the ground: the median over frames of the nearest returns below the sensor. The vehicle's body
    shadows the same sectors in every frame; a pool ahead shadows only the frames near it."""
    nearest = np.full((len(clouds), SECTORS), np.inf)
    for k, (pose, cloud) in enumerate(zip(poses, clouds, strict=True)):
        local = sensor_axes(pose, cloud)
        low = cloud[:, 2] - pose[2, 3] < -0.2  # below the sensor in the map's axes, however it is tilted
        np.minimum.at(nearest[k], _azimuth_bin(local[low], SECTORS), np.hypot(local[low, 0], local[low, 1]))
    return np.median(nearest, axis=0)


PASSED_BEYOND = 1.0  # m a beam must go on past a cell's ground before it says the ground is not there
ELEVATION_BIN = 0.25  # degrees, from ELEVATION_MIN to ELEVATION_MAX: every beam of a tilted LiDAR too


def _looked(
    m: StaticMap, poses, clouds, s: MapSettings, vehicle: VehicleProfile, blind: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Frames per cell that should have seen its ground: a beam of the sensor points at it (an
    elevation, in the sensor's own tilted frame, at which the frame has many returns), nothing
    nearer stopped that beam in its 1-degree sector, the cell lies beyond the blind ring of its
    sector, within `reliable_range` and at least `void_depression` below the sensor (a grazing beam
    on dark ground returns nothing). A cell beams reached and that returned nothing is a void
    (water, a drop), not a gap between rings or a patch behind a bush. Also the frames per cell
    whose beams there went on past it, so far that they passed a step below its level (no return of
    theirs, nor of the neighbouring elevations, within that reach): over a drop's edge they do; at a
    ring's outer edge, which the elevations' tolerance counts as looked at too, the ring's own
    returns lie just before it, and before a wall the wall's foot stops them. And, at any range and
    depression, the frames whose beams pointed at it and went on past it so."""
    sensor_height, step_height = vehicle.sensor_height, vehicle.step_height
    ny, nx = m.ground.shape
    gx, gy = m.centres()
    looked = np.zeros((ny, nx), np.int32)
    passed = np.zeros((ny, nx), np.int32)
    went_past = np.zeros((ny, nx), np.int32)
    # Where a beam would meet unseen ground: at the height of the seen ground around it, not at the
    # foot of the pose. On a slope the foot's level lies a beam-gap off at grazing angles: the park
    # VLP-16's gap between its -7 and -5 degree rings, 0.1 m below the robot, was "looked at" by the
    # -5 degree ring and read as a void (free directions ending at 6-9 m).
    expected = _fill_unseen(m.ground, np.zeros(m.ground.shape, bool), s.fill_cells)
    bins = int((ELEVATION_MAX - ELEVATION_MIN) / ELEVATION_BIN)
    for pose, cloud in zip(poses, clouds, strict=True):
        origin, rotation = pose[:3, 3], pose[:3, :3]
        local = sensor_axes(pose, cloud)  # the sensor's own frame: beams at fixed elevations there
        r = np.hypot(local[:, 0], local[:, 1])
        e_bin = _elevation_bin(local[:, 2], r, bins)
        sector = _azimuth_bin(local, 360)
        nearest = np.full((360, bins + 2), np.inf)
        np.minimum.at(nearest, (sector, e_bin), r)
        ground = np.where(np.isnan(expected), origin[2] - sensor_height, expected).ravel()
        offsets = np.stack([gx.ravel(), gy.ravel(), ground], 1) - origin  # the map's axes, z up
        cells = offsets @ rotation
        distance = np.hypot(cells[:, 0], cells[:, 1])
        low, high = _aimed_span(cells, distance, m.cell)
        aimed = _aimed_at(local, low, high)
        cell_bin = _elevation_bin(cells[:, 2], distance, bins)
        cell_sector = _azimuth_bin(cells, 360)
        # a beam at the cell's elevation that went on this far beyond it passed a step below its level,
        # and more than PASSED_BEYOND: a ring's inner and outer edges lie that near its returns
        grazing = np.degrees(np.arctan2(-offsets[:, 2], np.hypot(offsets[:, 0], offsets[:, 1])))
        beyond = 2 * m.cell + np.maximum(PASSED_BEYOND, step_height / np.tan(np.radians(np.maximum(grazing, 0.1))))
        stopped = np.zeros(len(distance), bool)
        for shift in (-1, 0, 1):  # the beam's own bin and its neighbours
            stopped |= nearest[cell_sector, np.clip(cell_bin + shift, 0, bins + 1)] < distance - 2 * m.cell
        # the returns of its bin and its neighbours, and of every beam _aimed_at counts as pointing at it
        short = np.zeros(len(distance), bool)
        for shift in range(-AIMED_BINS, AIMED_BINS + 1):
            b = np.clip(cell_bin + shift, 0, bins + 1)
            start = ELEVATION_MIN + (b - 1) * ELEVATION_BIN
            spans = ((start < high) & (start + ELEVATION_BIN > low)) | (abs(shift) <= 1)
            short |= spans & (nearest[cell_sector, b] <= distance + beyond)
        seen_from_here = aimed & ~stopped & (distance >= blind[_azimuth_bin(cells, SECTORS)])
        went_past += (seen_from_here & ~short).reshape(ny, nx)
        seen_from_here &= distance <= s.reliable_range
        # a beam that grazes the ground (dark asphalt, a low sensor's far rings) often returns nothing;
        # the angle it meets the ground at is the map's, whatever the sensor's own pitch
        seen_from_here &= grazing >= s.void_depression
        looked += seen_from_here.reshape(ny, nx)
        passed += (seen_from_here & ~short).reshape(ny, nx)
    return looked, passed, went_past


def _aimed_at(local: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """Whether one of the frame's beams (an elevation at which many of its returns lie, in its own
    frame) points at each cell's ground: within the elevations from `low` to `high` (degrees,
    _aimed_span). Between two beams' rings lies ground no beam of this frame aims at."""
    beam = beam_bins(elevation_deg(local))
    cumulative = np.concatenate([[0], np.cumsum(beam)])
    lo = np.clip(((low - ELEVATION_MIN) / FINE_BIN).astype(np.int64), 0, len(beam))
    hi = np.clip(((high - ELEVATION_MIN) / FINE_BIN).astype(np.int64) + 1, 0, len(beam))
    return cumulative[hi] - cumulative[lo] > 0


AIMED_BINS = 12  # ELEVATION_BINs either side of a cell's own whose returns may be those of a beam aimed at it


def _aimed_span(cells: np.ndarray, distance: np.ndarray, cell: float) -> tuple[np.ndarray, np.ndarray]:
    """The elevations (degrees, low and high) a beam may have to point at each cell's ground: those
    the cell spans, plus the beams' jitter."""
    e_cell = np.degrees(np.arctan2(cells[:, 2], np.maximum(distance, 1e-6)))
    height = np.maximum(-cells[:, 2], 0.05)
    half = np.degrees(cell * height / (distance**2 + height**2)) / 2 + FINE_BIN
    return e_cell - half, e_cell + half


def _azimuth_bin(local: np.ndarray, sectors: int) -> np.ndarray:
    """Sector of points given in the sensor's frame (x forward)."""
    angle = np.arctan2(local[:, 1], local[:, 0])
    return (np.floor((angle + np.pi) / (2 * np.pi) * sectors).astype(np.int64)) % sectors


def _elevation_bin(dz: np.ndarray, r: np.ndarray, bins: int) -> np.ndarray:
    """Bins of ELEVATION_BIN degrees from ELEVATION_MIN; 0 and bins + 1 collect what lies outside."""
    elevation = np.degrees(np.arctan2(dz, np.maximum(r, 1e-6)))
    return np.clip(np.floor((elevation - ELEVATION_MIN) / ELEVATION_BIN).astype(np.int64) + 1, 0, bins + 1)
