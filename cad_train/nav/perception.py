"""The methods a navigation run compares, each turning clouds into the planner's lethal cells.

Every method gets the newest cloud with its history (sensor frame, odom poses) and returns the
costmap it would give move_base: CAD through the node's cad/grid semantics, the height band and
ground-fit as a LaserScan into an ObstacleLayer, the voxel layer from the points themselves.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cad_layer import GridSpec
from cad_layer.model import SHIPPED_MODEL
from cad_train.methods.registry import DEFAULT_BASELINES, make_method
from cad_train.nav.costmap import OdomRaster, cad_grid, obstacle_layer
from cad_train.nav.voxels import VoxelLayer, VoxelParams
from cad_train.sim.ground_truth import accessible_depth

METHODS = ("cad", "cad-grid", "height-band", "stvl", "ground-fit", "patchwork++", "truth")
LABELS = {
    "cad": "CAD, cad/scan into an ObstacleLayer (config/costmap_cad.yaml)",
    "cad-grid": "CAD, cad/grid (occupied from the border to R)",
    "height-band": "height band into an ObstacleLayer",
    "stvl": "STVL-like decaying voxels",
    "ground-fit": "ground-fit into an ObstacleLayer",
    "patchwork++": "Patchwork++ ground segmentation into an ObstacleLayer",
    "truth": "exact CAD from the world's geometry into an ObstacleLayer (the planner's ceiling)",
}
BASELINE_GRID = GridSpec()  # the paper's grid (384 directions to 15 m), as the CAD outputs


class DepthPerception:
    """A per-direction depth (a CAD model or a geometric baseline) into one of the costmap layers."""

    def __init__(self, name: str, method, layer):
        self.name, self.method, self.layer = name, method, layer
        self.num_frames = method.num_frames

    def process(self, frames, poses, mount, pose, raster: OdomRaster, t: float, vehicle) -> OdomRaster:
        depths, _ = self.method.predict(frames, poses, vehicle, mount)
        return self.layer(raster, np.asarray(depths, np.float64), pose, self.method.radius)


class VoxelPerception:
    name = "stvl"
    num_frames = 1

    def __init__(self, params: VoxelParams | None = None):
        self.layer = VoxelLayer(params)

    def process(self, frames, poses, mount, pose, raster: OdomRaster, t: float, vehicle) -> OdomRaster:
        model_frame = mount.model_frame()
        points = frames[0][:, :3].astype(np.float64)
        level = points @ model_frame[:3, :3].T + model_frame[:3, 3]  # z above the ground
        x, y, yaw = pose
        c, s = np.cos(yaw), np.sin(yaw)
        xyz = np.column_stack(
            [x + c * level[:, 0] - s * level[:, 1], y + s * level[:, 0] + c * level[:, 1], level[:, 2]]
        )
        self.layer.update(xyz, np.array([x, y, model_frame[2, 3]]), t)
        return self.layer.raster(raster)


class TruthPerception:
    """The oracle: the exact accessible depth of the world at the sensor's true pose (what a perfect
    CAD model would say), through the same ObstacleLayer as `cad`. Its row is what the planner can
    do with perfect perception, so the other rows' losses split into perception's and planning's."""

    name = "truth"
    num_frames = 1

    def __init__(self, grid: GridSpec | None = None):
        grid = grid or BASELINE_GRID
        self.radius = grid.radius
        self.angles = grid.direction_angles()
        self.sim = None

    def bind(self, sim) -> None:
        self.sim = sim

    def truth(self) -> tuple[np.ndarray, np.ndarray]:
        """Depths and categories of the newest sweep's pose."""
        if self.sim is None or self.sim.last_pose is None:
            raise RuntimeError("the truth method needs a bound WorldSim that has scanned")
        sim = self.sim
        return accessible_depth(sim.world.ground, sim.primitives, sim.last_pose, self.angles, sim.vehicle, self.radius)

    def process(self, frames, poses, mount, pose, raster: OdomRaster, t: float, vehicle) -> OdomRaster:
        return obstacle_layer(raster, self.truth()[0], pose, self.radius)


MODEL_METHODS = ("cad", "cad-grid")  # the methods a CAD model file drives


def model_path(model: Path | None) -> Path:
    return Path(model) if model else SHIPPED_MODEL


def make_perception(spec: str, model: Path | None = None):
    """`cad` and `cad-grid` (the shipped model, or `model`, through the node's two outputs),
    `height-band`, `stvl`, `ground-fit`, `patchwork++`, `truth` (the oracle)."""
    if spec in MODEL_METHODS:
        path = model_path(model)
        if not path.is_file():
            raise FileNotFoundError(f"no CAD model at {path}")
        layer = cad_grid if spec == "cad-grid" else obstacle_layer
        return DepthPerception(spec, make_method(str(path)), layer)
    if spec == "stvl":
        return VoxelPerception()
    if spec == "truth":
        return TruthPerception()
    if spec in ("height-band", "ground-fit", "patchwork++"):
        method = make_method(spec, BASELINE_GRID, DEFAULT_BASELINES)
        return DepthPerception(spec, method, obstacle_layer)
    raise ValueError(f"unknown navigation method {spec!r}; known: {', '.join(METHODS)}")
