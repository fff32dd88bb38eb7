"""A world: ground, objects and the ego vehicle's path; its primitives at any time."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from cad_train.sim.ground import Ground
from cad_train.sim.objects import Path, SceneObject


@dataclass(frozen=True)
class Primitives:
    """All primitives at one time, in world coordinates, ready for the ray caster.

    The caster reports the primitive id (row + 1 over boxes, then cylinders); the per-primitive
    arrays map it back to its object, class and flags.
    """

    boxes: np.ndarray  # (Nb, 8): cx cy yaw hx hy z0 z1 primitive_id
    cylinders: np.ndarray  # (Nc, 6): cx cy radius z0 z1 primitive_id
    object_id: np.ndarray  # (Nb + Nc,) uint32
    semantic: np.ndarray  # (Nb + Nc,) uint32 SemanticKITTI class
    remission: np.ndarray  # (Nb + Nc,) float32
    thin: np.ndarray  # (Nb + Nc,) bool
    dynamic: np.ndarray  # (Nb + Nc,) bool


@dataclass
class World:
    name: str
    ground: Ground
    ego_path: Path
    objects: list[SceneObject] = field(default_factory=list)

    def add(
        self,
        factory: Callable,
        rng: np.random.Generator,
        x: float,
        y: float,
        yaw: float = 0.0,
        path: Path | None = None,
    ) -> SceneObject:
        name, primitives, remission, thin, step_hz = factory(rng)
        obj = SceneObject(len(self.objects) + 1, name, primitives, float(remission), x, y, yaw, path, thin, step_hz)
        self.objects.append(obj)
        return obj

    def ego_pose(self, t: float, sensor_height: float, pitch: float = 0.0, roll: float = 0.0) -> np.ndarray:
        """Sensor -> world pose at time t: on the ground under the path, facing along it, tilted by
        pitch and roll (rad) as a suspension would."""
        x, y, yaw = self.ego_path.pose_at(t)
        ground = self.ground.height_at(np.array([x]), np.array([y]))[0]
        pose = np.eye(4)
        cy, sy, cp, sp, cr, sr = (
            math.cos(yaw),
            math.sin(yaw),
            math.cos(pitch),
            math.sin(pitch),
            math.cos(roll),
            math.sin(roll),
        )
        pose[:3, :3] = (
            np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
            @ np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
            @ np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
        )
        pose[:3, 3] = [x, y, (0.0 if np.isnan(ground) else ground) + sensor_height]
        return pose

    def primitives_at(self, t: float) -> Primitives:
        boxes, cylinders, box_meta, cyl_meta = [], [], [], []
        poses = [obj.pose_at(t) for obj in self.objects]
        bases = self.ground.height_at(np.array([p[0] for p in poses]), np.array([p[1] for p in poses]))
        for obj, (ox, oy, oyaw), base in zip(self.objects, poses, bases, strict=True):
            base = 0.0 if np.isnan(base) else float(base)
            c, s = math.cos(oyaw), math.sin(oyaw)
            gait = math.sin(2 * math.pi * obj.step_hz * t) if obj.step_hz else 0.0
            for p in obj.primitives:
                lx = p.x + p.swing * gait
                x, y = ox + c * lx - s * p.y, oy + s * lx + c * p.y
                meta = (obj.object_id, obj.semantic_of(p), obj.remission, obj.thin, obj.dynamic)
                if p.kind == "box":
                    boxes.append([x, y, oyaw + p.yaw, p.hx, p.hy, base + p.z0, base + p.z1])
                    box_meta.append(meta)
                else:
                    cylinders.append([x, y, p.radius, base + p.z0, base + p.z1])
                    cyl_meta.append(meta)
        meta = box_meta + cyl_meta
        ids = np.arange(1, len(meta) + 1, dtype=np.float64)
        box_array = np.column_stack([np.asarray(boxes, np.float64).reshape(-1, 7), ids[: len(boxes)]])
        cyl_array = np.column_stack([np.asarray(cylinders, np.float64).reshape(-1, 5), ids[len(boxes) :]])
        columns = list(zip(*meta, strict=True)) if meta else [[]] * 5
        return Primitives(
            box_array,
            cyl_array,
            np.asarray(columns[0], np.uint32),
            np.asarray(columns[1], np.uint32),
            np.asarray(columns[2], np.float32),
            np.asarray(columns[3], bool),
            np.asarray(columns[4], bool),
        )
