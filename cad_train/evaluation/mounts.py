"""A model on one unseen street seen from every mount a robot has: an OS1-64 from 0.3 m to a 2.2 m
mast, and tilted by 5 degrees. What differs between mounts is what the LiDAR sees (from 2.2 m it
sees no ground within 5.3 m), so a model that reads the scene in the ground frame should find the
borders from each. The robot is as tall as its mast (VehicleProfile.mast_height)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cad_train.common.profiles import UGV
from cad_train.data.kitti import resample_directions
from cad_train.data.metrics import CORRECT_WITHIN
from cad_train.sim.generate import SequenceConfig, frame_stream


@dataclass(frozen=True)
class MountRow:
    height: float  # m, the LiDAR's origin above the ground
    tilt: tuple[float, float] = (0.0, 0.0)  # roll, pitch (deg) on the vehicle

    @property
    def name(self) -> str:
        tilted = f", roll {self.tilt[0]:g} pitch {self.tilt[1]:g} deg" if any(self.tilt) else ""
        return f"{self.height:g} m{tilted}"


MOUNT_ROWS = (MountRow(0.3), MountRow(0.8), MountRow(1.5), MountRow(1.8), MountRow(2.2), MountRow(1.2, (0.0, 5.0)),
              MountRow(1.2, (-5.0, 0.0)))  # fmt: skip


def mount_accuracy(model, row: MountRow, sensor="os1-64", scenario="street", seed=999, frames=8) -> float:
    """Share of the directions within CORRECT_WITHIN of the exact truth, over the frames that have a
    full history (a `cad_layer.model.CADModel`)."""
    config = SequenceConfig(scenario=scenario, seed=seed, frames=frames, sensor=sensor, vehicle="ugv",
                            sensor_height=row.height, vehicle_height=UGV.mast_height(row.height),
                            mount_tilt_deg=row.tilt, params={"clear_ego_track": True})  # fmt: skip
    mount = config.mount()
    history, poses, errors = [], [], []
    for k, _, pose, scan, depths, _ in frame_stream(config):
        history.insert(0, scan.points)
        poses.insert(0, pose)
        if k >= model.num_frames - 1:
            n = model.num_frames
            predicted, _ = model.infer(history[:n], poses[:n], mount)
            errors.append(np.abs(predicted - resample_directions(depths, model.grid.num_directions)[0]))
    return float((np.concatenate(errors) <= CORRECT_WITHIN).mean())
