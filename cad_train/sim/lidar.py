"""One LiDAR frame: cast the sensor's beams into the world, then noise, dropout and intensity, and
the artefacts real drivers deliver (SensorEffects): sweep motion, ego-body returns, mixed pixels,
dark-surface dropouts, the intensity scale of the make."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from pydantic import Field

from cad_train.common.strict import Strict
from cad_train.sim.ground import ABSORBED, MATERIAL_IDS, MATERIALS, VEGETATION, Ground
from cad_train.sim.objects import VEGETATION as FOLIAGE
from cad_train.sim.raycast import HeightField, cast_rays
from cad_train.sim.sensors import SensorModel
from cad_train.sim.world import Primitives, World

GROUND_HIT, OBJECT_HIT = 1, 2
# A return from the robot's own body: no object, SemanticKITTI class 0 (unlabeled). The caster's
# kinds are 0 none, 1 ground, 2 object, 3 absorbed (water, glass).
EGO_HIT = 4
GAP_STEP = 0.02  # m: a beam through a gap in foliage goes on from just past the leaf it met
INTENSITY_SCALE = {"unit": 1.0, "byte": 255.0, "reflectivity": 255.0, "none": 0.0}


class SensorEffects(Strict):
    """What differs between a clean beam model and a real driver's cloud (drawn per sequence)."""

    intensity: Literal["unit", "byte", "reflectivity", "none"] = Field(
        "unit", description="0..1 remission (KITTI), 0..255, Ouster-style reflectivity, or no intensity (zeros)"
    )
    range_noise_scale: float = Field(1.0, ge=0.0, le=5.0)
    dark_dropout: float = Field(0.0, ge=0.0, le=1.0, description="extra loss on dark surfaces (remission < 0.15)")
    mixed_pixels: float = Field(0.0, ge=0.0, le=1.0, description="share of depth edges with a return in between")
    sweep_motion: bool = Field(False, description="rays fired over the sweep from the moving ego (no deskew)")
    ego_body: tuple[float, float, float, float, float] | None = Field(
        None,
        description="the robot's body as a box around the sensor's axis: front, back, left, right (m; LiDARs "
        "often sit off the centreline) and its top below the sensor",
    )
    foliage_depth_m: float = Field(
        0.0, ge=0.0, le=2.0,
        description="mean depth (m) that returns reach into foliage (bushes, hedges, crowns): leaves scatter "
        "a beam over the plant's depth; 0: a solid surface",
    )  # fmt: skip
    foliage_gaps: float = Field(
        0.0, ge=0.0, le=0.9,
        description="share of the beams meeting foliage that find a gap and return from what lies behind it "
        "(the ground, a wall); 0: foliage stops every beam",
    )  # fmt: skip
    ego_hood: tuple[float, float, float, float, float] | None = Field(
        None,
        description="a second, lower box of the body in the same form: a car's hood and trunk below a roof-rack "
        "LiDAR's roof (ego_body), which the road beyond the roof's edge is seen over",
    )
    body_level: bool = Field(
        False, description="the body boxes are level with the vehicle when the LiDAR is tilted on it (off: they "
        "tilt with the LiDAR, as the benchmark sets were drawn; a LiDAR pitched 15 degrees raises the back of such "
        "a box above itself)",
    )  # fmt: skip
    grass_on_its_ground: bool = Field(
        False, description="a beam ending on grass comes back from a blade only where the ground below that "
        "blade lies within the grass's height (off: as the benchmark sets were drawn, where a beam ending on a "
        "ditch's grassy far wall came back from a 'blade' floating over the ditch at the bank's height)",
    )  # fmt: skip
    walkers_keep_clear: bool = Field(
        False, description="people and cyclists whose lane would take them through the ego during the sequence "
        "cross it earlier or later (cad_train.sim.walkers; off: as the benchmark sets were drawn, where a walker "
        "could stand inside the robot and the truth end every direction at 0 m)",
    )  # fmt: skip
    objects_on_the_ground: bool = Field(
        False, description="people and cyclists keep to the stretch of their lane that has ground under it, and "
        "a wall that runs on over a void goes down into it (cad_train.sim.grounded; off: as the benchmark sets were "
        "drawn, where a person could walk on air beside the stair hall's stairs and its side walls hang over the "
        "gallery)",
    )  # fmt: skip
    objects_off_the_path: bool = Field(
        False, description="a static object that stands where the ego drives (its footprint within 0.25 m of the "
        "sensor at a frame) leaves the world (cad_train.sim.path_objects.clear_the_way; off: as the benchmark sets "
        "were drawn, where the canal's ego drove through a bollard and the truth ended every direction at 0 m)",
    )  # fmt: skip


_MATERIAL_CLASS = np.array([cls for cls, _ in MATERIALS.values()], np.uint32)
_MATERIAL_REMISSION = np.array([r for _, r in MATERIALS.values()], np.float32)


@dataclass(frozen=True)
class Scan:
    points: np.ndarray  # (N, 4) float32 x y z intensity, sensor frame
    object_id: np.ndarray  # (N,) uint32, 0 for the ground
    label: np.ndarray  # (N,) uint32 SemanticKITTI: class | instance << 16
    world_xyz: np.ndarray  # (N, 3) float64 noise-free hit points in the world, for checks


@dataclass
class _Returns:
    """The rays of one sweep that returned, as parallel arrays, filtered together."""

    ranges: np.ndarray
    cos_incidence: np.ndarray
    primitive_id: np.ndarray
    kind: np.ndarray
    directions: np.ndarray  # sensor frame
    world_dirs: np.ndarray
    world_xyz: np.ndarray

    def keep(self, mask: np.ndarray) -> None:
        for name, values in vars(self).items():
            setattr(self, name, values[mask])


def simulate_scan(
    world: World,
    primitives: Primitives,
    ground: HeightField,
    sensor: SensorModel,
    pose: np.ndarray,
    rng: np.random.Generator,
    beam_offsets_deg: np.ndarray | None = None,
    effects: SensorEffects | None = None,
    sweep_poses: np.ndarray | None = None,
    mount_rotation: np.ndarray | None = None,
) -> Scan:
    """Returns of one sweep from `pose` (sensor -> world); the world is frozen during the sweep.

    `beam_offsets_deg` are the lasers' fixed elevation errors (a calibration, drawn once per sensor).
    `sweep_poses` (S, 4, 4), oldest first, are the sensor poses over the sweep when the effects ask
    for sweep motion: azimuth column c is fired from pose floor(c S / steps), and its returns are
    reported in that pose's frame, as a driver without deskewing does.
    `mount_rotation` (3x3, sensor -> vehicle axes) levels the body boxes when `effects.body_level`.

    The steps draw from `rng` in a fixed order (a config gives the same bytes): fire and cast,
    drop, soft ground, remission, dark dropout, range noise.
    """
    effects = effects or SensorEffects()
    returns = _cast(primitives, ground, sensor, pose, rng, beam_offsets_deg, effects, sweep_poses, mount_rotation)
    if effects.foliage_gaps > 0 and len(primitives.semantic):
        _through_foliage(returns, primitives, ground, sensor.max_range, effects.foliage_gaps, rng)
    is_object = returns.kind == OBJECT_HIT
    row = np.where(is_object, returns.primitive_id.astype(np.int64) - 1, 0)
    material = world.ground.material_at(returns.world_xyz[:, 0], returns.world_xyz[:, 1])
    lost = _soft_ground(returns, material, rng, world.ground if effects.grass_on_its_ground else None)
    if lost.any():
        keep = ~lost
        returns.keep(keep)
        is_object, row, material = is_object[keep], row[keep], material[keep]
    if effects.foliage_depth_m > 0 and len(primitives.semantic):
        _into_foliage(returns, is_object & (primitives.semantic[row] == FOLIAGE), effects.foliage_depth_m, rng)
    remission, intensity = _remission(returns, primitives, is_object, row, material, rng)
    object_id = np.where(is_object, primitives.object_id[row] if len(primitives.object_id) else 0, 0).astype(np.uint32)
    semantic = np.where(
        is_object, primitives.semantic[row] if len(primitives.semantic) else 0, _MATERIAL_CLASS[material]
    ).astype(np.uint32)
    ego = returns.kind == EGO_HIT
    semantic[ego], intensity[ego] = 0, 0.1
    ranges, directions, world_xyz = returns.ranges, returns.directions, returns.world_xyz
    if effects.dark_dropout > 0:  # dark paint and wet asphalt return too little light
        lost = (remission < 0.15) & ~ego & (rng.random(len(ranges)) < effects.dark_dropout)
        keep = ~lost
        ranges, directions, world_xyz, intensity = ranges[keep], directions[keep], world_xyz[keep], intensity[keep]
        object_id, semantic = object_id[keep], semantic[keep]
    noisy = ranges + rng.normal(0, sensor.range_noise * effects.range_noise_scale, len(ranges))
    scaled = np.clip(intensity, 0.0, 1.0) * INTENSITY_SCALE[effects.intensity]
    if effects.intensity != "unit":
        scaled = np.round(scaled)  # 8-bit and 16-bit drivers send integers
    points = np.column_stack([directions * noisy[:, None], scaled]).astype(np.float32)
    return Scan(points, object_id, semantic | (object_id << np.uint32(16)), world_xyz)


def _cast(primitives, ground, sensor, pose, rng, beam_offsets_deg, effects, sweep_poses, mount_rotation) -> _Returns:
    """Fires the sweep and keeps the rays that return: hits within range that dropout spares."""
    directions = sensor.directions(rng.uniform(0, 2 * np.pi / sensor.azimuth_steps), beam_offsets_deg, rng)
    if sensor.angle_noise_deg > 0:
        directions = directions + rng.normal(0, np.deg2rad(sensor.angle_noise_deg), directions.shape)
        directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    ray_poses = _ray_poses(pose, sweep_poses if effects.sweep_motion else None, sensor.azimuth_steps, len(directions))
    world_dirs = np.einsum("nij,nj->ni", ray_poses[:, :3, :3], directions)
    origins = np.ascontiguousarray(ray_poses[:, :3, 3])
    ranges, cos_incidence, primitive_id, kind = cast_rays(
        ground, primitives.boxes, primitives.cylinders, origins, world_dirs, sensor.max_range
    )
    level = effects.body_level and mount_rotation is not None
    body_directions = directions @ np.asarray(mount_rotation).T if level else directions  # the vehicle's axes
    for body in (effects.ego_body, effects.ego_hood):
        if body is not None:
            _ego_body_returns(body_directions, ranges, kind, body)
    if effects.mixed_pixels > 0:
        _mixed_pixels(ranges, kind, sensor.azimuth_steps, effects.mixed_pixels, rng)
    hit = ((kind == GROUND_HIT) | (kind == OBJECT_HIT) | (kind == EGO_HIT)) & (ranges >= sensor.min_range)
    loss = sensor.dropout + sensor.far_dropout * (np.where(hit, ranges, 0.0) / sensor.max_range) ** 2
    keep = hit & (rng.random(len(ranges)) >= loss)
    ranges, world_dirs, origins = ranges[keep], world_dirs[keep], origins[keep]
    world_xyz = origins + world_dirs * ranges[:, None]
    return _Returns(
        ranges, cos_incidence[keep], primitive_id[keep], kind[keep], directions[keep], world_dirs, world_xyz
    )


# m: the ground below a blade may lie this much lower than the blade's rise says (a 6% slope over the
# 1.5 m a grazing beam is pulled back at most)
BLADE_SLOPE_MARGIN = 0.1


def _soft_ground(
    returns: _Returns, material: np.ndarray, rng: np.random.Generator, ground: Ground | None = None
) -> np.ndarray:
    """Rays that end in vegetation's blades come back early (returns is moved); the mask of rays
    that water and glass swallow. Soft materials draw random numbers only where they are hit:
    worlds without them (the v1 and v2 benchmark sets) keep their random streams, and so their bytes.
    With `ground`, a blade stands on the ground below it: a beam that ends on a steep grassy face (a
    ditch's far wall) comes back from the face itself where the pulled-back point would hang higher
    above the ground under it than blades grow."""
    on_ground = returns.kind == GROUND_HIT
    n = len(returns.ranges)
    for name, top in VEGETATION.items():
        cover = on_ground & (material == MATERIAL_IDS[name])
        if cover.any():
            rise = rng.uniform(0.0, top, n) * (cover & (rng.random(n) < 0.8))
            back = np.minimum(rise / np.maximum(-returns.world_dirs[:, 2], 0.05), 1.5)
            if ground is not None:
                blade = returns.world_xyz - returns.world_dirs * back[:, None]
                hangs = blade[:, 2] - ground.height_at(blade[:, 0], blade[:, 1]) > top + BLADE_SLOPE_MARGIN
                back = np.where(hangs, 0.0, back)  # over a void (NaN) the blade stays, as before
            returns.ranges = returns.ranges - back
            returns.world_xyz = returns.world_xyz - returns.world_dirs * back[:, None]
    lost = np.zeros(n, bool)
    for name, share in ABSORBED.items():
        wet = on_ground & (material == MATERIAL_IDS[name])
        if wet.any():
            lost |= wet & (rng.random(n) < share)
    return lost


def _through_foliage(returns: _Returns, primitives: Primitives, ground: HeightField, max_range: float,
                     share: float, rng: np.random.Generator) -> None:  # fmt: skip
    """A `share` of the beams that meet foliage pass through a gap and return from what lies behind
    it: the ground, a wall, another object (in place; beams that then meet nothing in range are
    dropped). Behind SemanticKITTI's vegetation about a quarter of the returns within 3 m are ground.
    Only the hits on foliage draw numbers; the ground truth keeps the plant's hull as its border."""
    semantic = primitives.semantic[np.maximum(returns.primitive_id.astype(np.int64) - 1, 0)]
    foliage = np.flatnonzero((returns.kind == OBJECT_HIT) & (semantic == FOLIAGE))
    through = foliage[rng.random(len(foliage)) < share]
    if not len(through):
        return
    solid = [a[primitives.semantic[a[:, -1].astype(np.int64) - 1] != FOLIAGE] if len(a) else a
             for a in (primitives.boxes, primitives.cylinders)]  # fmt: skip
    start = returns.world_xyz[through] + returns.world_dirs[through] * GAP_STEP
    dirs = np.ascontiguousarray(returns.world_dirs[through])
    beyond, cos_incidence, primitive_id, kind = cast_rays(
        ground, solid[0], solid[1], np.ascontiguousarray(start), dirs, max_range
    )
    ranges = returns.ranges[through] + GAP_STEP + beyond
    found = ((kind == GROUND_HIT) | (kind == OBJECT_HIT)) & (ranges <= max_range)
    hit = through[found]
    returns.ranges[hit], returns.cos_incidence[hit] = ranges[found], cos_incidence[found]
    returns.primitive_id[hit], returns.kind[hit] = primitive_id[found], kind[found]
    returns.world_xyz[hit] = start[found] + dirs[found] * beyond[found, None]
    keep = np.ones(len(returns.ranges), bool)
    keep[through[~found]] = False
    returns.keep(keep)


def _into_foliage(returns: _Returns, foliage: np.ndarray, mean_depth: float, rng: np.random.Generator) -> None:
    """Returns from foliage come from a leaf somewhere inside the plant, not from its hull: each goes
    deeper along its ray by an exponential depth (mean `mean_depth`, at most three times it), so a
    hedge gives the scatter over depth a real one does. Only the hits on foliage draw numbers. The
    ground truth keeps the plant's hull as its border."""
    if not foliage.any():
        return
    depth = np.minimum(rng.exponential(mean_depth, int(foliage.sum())), 3.0 * mean_depth)
    returns.ranges[foliage] += depth
    returns.world_xyz[foliage] += returns.world_dirs[foliage] * depth[:, None]


def _remission(returns: _Returns, primitives, is_object, row, material, rng) -> tuple[np.ndarray, np.ndarray]:
    """(remission, intensity before the driver's scale) of each return."""
    n = len(returns.ranges)
    low, high = _MATERIAL_REMISSION[material, 0], _MATERIAL_REMISSION[material, 1]
    ground_remission = low + (high - low) * rng.random(n, dtype=np.float32)
    remission = np.where(is_object, primitives.remission[row] if len(primitives.remission) else 0, ground_remission)
    # KITTI remission is close to incidence-independent (calibrated); keep a mild falloff.
    intensity = remission * (0.85 + 0.15 * returns.cos_incidence) + rng.normal(0, 0.05, n)
    return remission, intensity


def _ray_poses(pose: np.ndarray, sweep: np.ndarray | None, steps: int, rays: int) -> np.ndarray:
    """The pose each ray is fired from: `pose` for all, or the sweep's pose of its azimuth column."""
    if sweep is None:
        return np.broadcast_to(pose, (rays, 4, 4))
    column = np.arange(rays) % steps
    return sweep[(column * len(sweep)) // steps]


def _ego_body_returns(directions: np.ndarray, ranges: np.ndarray, kind: np.ndarray, body) -> None:
    """Rays that meet the robot's own body (a box below the sensor) end there (in place)."""
    front, back, left, right, top = body
    low = np.array([-back, -right, -50.0])
    high = np.array([front, left, -top])
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = low / directions, high / directions
    enter = np.nanmax(np.minimum(t1, t2), axis=1)
    leave = np.nanmin(np.maximum(t1, t2), axis=1)
    meets = (enter > 0) & (enter <= leave) & ((enter < ranges) | (kind == 0) | (kind == 3))
    ranges[meets], kind[meets] = enter[meets], EGO_HIT


def _mixed_pixels(ranges: np.ndarray, kind: np.ndarray, steps: int, share: float, rng: np.random.Generator) -> None:
    """At depth edges a beam's footprint covers both surfaces; some returns land in between (in place)."""
    r = ranges.reshape(-1, steps)
    k = kind.reshape(-1, steps)
    nxt = np.roll(r, -1, axis=1)
    with np.errstate(invalid="ignore"):  # misses are +inf
        jump = np.abs(r - nxt) > 0.5
    edge = (k > 0) & (np.roll(k, -1, axis=1) > 0) & jump & (rng.random(r.shape) < share)
    mix = rng.uniform(0.2, 0.8, r.shape)
    r[edge] = (mix * r + (1 - mix) * nxt)[edge]
