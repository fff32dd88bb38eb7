"""One LiDAR frame: cast the sensor's beams into the world, then noise, dropout and intensity."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cad_layer import _native
from cad_train.sim.ground import MATERIALS
from cad_train.sim.sensors import SensorModel
from cad_train.sim.world import Primitives, World

GROUND_HIT, OBJECT_HIT = 1, 2
_MATERIAL_CLASS = np.array([cls for cls, _ in MATERIALS.values()], np.uint32)
_MATERIAL_REMISSION = np.array([r for _, r in MATERIALS.values()], np.float32)


@dataclass(frozen=True)
class Scan:
    points: np.ndarray  # (N, 4) float32 x y z intensity, sensor frame
    object_id: np.ndarray  # (N,) uint32, 0 for the ground
    label: np.ndarray  # (N,) uint32 SemanticKITTI: class | instance << 16
    world_xyz: np.ndarray  # (N, 3) float64 noise-free hit points in the world, for checks


def simulate_scan(
    world: World,
    primitives: Primitives,
    ground: _native._HeightField,
    sensor: SensorModel,
    pose: np.ndarray,
    rng: np.random.Generator,
    beam_offsets_deg: np.ndarray | None = None,
) -> Scan:
    """Returns of one sweep from `pose` (sensor -> world); the world is frozen during the sweep.

    `beam_offsets_deg` are the lasers' fixed elevation errors (a calibration, drawn once per sensor).
    """
    directions = sensor.directions(rng.uniform(0, 2 * np.pi / sensor.azimuth_steps), beam_offsets_deg)
    if sensor.angle_noise_deg > 0:
        directions = directions + rng.normal(0, np.deg2rad(sensor.angle_noise_deg), directions.shape)
        directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    world_dirs = directions @ pose[:3, :3].T
    origins = np.broadcast_to(pose[:3, 3], world_dirs.shape)
    ranges, cos_incidence, primitive_id, kind = _native._cast_rays(
        ground, primitives.boxes, primitives.cylinders, origins, world_dirs, sensor.max_range
    )
    hit = ((kind == GROUND_HIT) | (kind == OBJECT_HIT)) & (ranges >= sensor.min_range)
    loss = sensor.dropout + sensor.far_dropout * (np.where(hit, ranges, 0.0) / sensor.max_range) ** 2
    keep = hit & (rng.random(len(ranges)) >= loss)
    ranges, cos_incidence, primitive_id, kind = ranges[keep], cos_incidence[keep], primitive_id[keep], kind[keep]
    directions, world_dirs = directions[keep], world_dirs[keep]
    world_xyz = pose[:3, 3] + world_dirs * ranges[:, None]

    is_object = kind == OBJECT_HIT
    row = np.where(is_object, primitive_id.astype(np.int64) - 1, 0)
    material = world.ground.material_at(world_xyz[:, 0], world_xyz[:, 1])
    low, high = _MATERIAL_REMISSION[material, 0], _MATERIAL_REMISSION[material, 1]
    ground_remission = low + (high - low) * rng.random(len(ranges), dtype=np.float32)
    remission = np.where(is_object, primitives.remission[row] if len(primitives.remission) else 0, ground_remission)
    # KITTI remission is close to incidence-independent (calibrated); keep a mild falloff.
    intensity = remission * (0.85 + 0.15 * cos_incidence) + rng.normal(0, 0.05, len(ranges))

    object_id = np.where(is_object, primitives.object_id[row] if len(primitives.object_id) else 0, 0).astype(np.uint32)
    semantic = np.where(
        is_object, primitives.semantic[row] if len(primitives.semantic) else 0, _MATERIAL_CLASS[material]
    ).astype(np.uint32)
    noisy = ranges + rng.normal(0, sensor.range_noise, len(ranges))
    points = np.column_stack([directions * noisy[:, None], np.clip(intensity, 0.0, 1.0)]).astype(np.float32)
    return Scan(points, object_id, semantic | (object_id << np.uint32(16)), world_xyz)
