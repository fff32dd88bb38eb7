"""Loading and running an exported CAD model (TorchScript) with the metadata it carries.

The file says what it needs (grid, number of frames, feature layout, intensity scale, head), so a
model cannot be run with the wrong settings: a mismatch refuses to load, with the reason.
"""

from __future__ import annotations

import json
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch

from cad_layer import FEATURE_NAMES, GridSpec, __version__, pillarize
from cad_layer.decode import decode_output
from cad_layer.ground import INPUT_FRAME, crop_ego_body, ground_transform
from cad_layer.pillarize import PillarizedFrames

MODEL_FORMAT = "cad-model/1"
FRAME_HELP = (
    "pass sensor_height (m of the LiDAR above the ground) or model_frame (sensor -> ground, "
    "cad_layer.ground): the model works in the ground frame"
)
METADATA_FILE = "cad_model.json"
# The pretrained default, shipped in the package's models/ folder (docs/training.md says how it was made).
SHIPPED_MODEL = Path(__file__).resolve().parents[1] / "models" / "cad_cpu_sim.pt"


def jit_load(path: Path, extra: dict, device: torch.device):
    with warnings.catch_warnings():  # torch 2.13 marks torch.jit deprecated; TorchScript is the artefact
        warnings.filterwarnings("ignore", category=DeprecationWarning, module=r"torch\.jit")
        warnings.filterwarnings("ignore", message=r".*torch\.jit.*", category=DeprecationWarning)
        return torch.jit.load(str(path), map_location=device, _extra_files=extra)


class CADModel:
    """An exported CADNet ready to run: `infer(frames, poses)` -> (depths m, confidence) per direction."""

    def __init__(self, module: torch.jit.ScriptModule, meta: dict, device: torch.device):
        self.module, self.meta, self.device = module, meta, device
        self.grid = GridSpec(**meta["grid"])
        self.num_frames = int(meta["num_history"]) + 1
        self.regression = meta["head"] == "regression"

    @classmethod
    def load(cls, path: str | Path, device: str = "cpu") -> CADModel:
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"no model file at {path}")
        if device == "cuda" and not torch.cuda.is_available():
            raise ValueError("device cuda requested but no CUDA device is available")
        extra = {METADATA_FILE: ""}
        try:
            module = jit_load(path, extra, torch.device(device))
        except RuntimeError as error:
            raise ValueError(f"{path} is not a TorchScript CAD model: {str(error).splitlines()[0]}") from error
        if not extra[METADATA_FILE]:
            raise ValueError(f"{path} carries no {METADATA_FILE}: export it with `cad-train export`")
        meta = json.loads(extra[METADATA_FILE])
        check_metadata(meta, path)
        module.eval()
        return cls(module, meta, torch.device(device))

    @torch.no_grad()
    def infer_pillarized(self, batch: PillarizedFrames) -> tuple[np.ndarray, np.ndarray]:
        features = torch.from_numpy(batch.features).to(self.device)
        index = torch.from_numpy(batch.pillar_index).to(self.device)
        output = self.module(features, index, 1)
        depth, confidence = decode_output(output, self.grid, self.regression)
        if confidence is None:
            confidence = torch.ones_like(depth)
        return depth[0].cpu().numpy().astype(np.float64), confidence[0].cpu().numpy().astype(np.float64)

    def infer(
        self,
        frames: Sequence[np.ndarray],
        poses: Sequence[np.ndarray],
        sensor_height: float | None = None,
        model_frame: np.ndarray | None = None,
        ego_box: tuple[float, float, float, float] | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """frames[0] is the current scan; with fewer than num_frames the oldest one repeats (as in
        training at the start of a sequence), with more the oldest are dropped. The points are moved
        into the ground frame by `model_frame` (sensor -> ground, with tilt) or, for a level mount, by
        `sensor_height` alone; one of them is required. `ego_box` (front, back, left, right, m around
        the LiDAR's axis) crops the robot's own returns from every frame (cad_layer.ground)."""
        if model_frame is None:
            if sensor_height is None:
                raise ValueError(f"no sensor height: {FRAME_HELP}")
            model_frame = ground_transform(sensor_height)
        if len(frames) == 0 or len(frames) != len(poses):
            raise ValueError(f"need as many poses as frames, at least one; got {len(frames)} and {len(poses)}")
        frames, poses = list(frames[: self.num_frames]), list(poses[: self.num_frames])
        if ego_box is not None:
            frames = [crop_ego_body(np.asarray(f), ego_box) for f in frames]
        while len(frames) < self.num_frames:
            frames.append(frames[-1])
            poses.append(poses[-1])
        return self.infer_pillarized(pillarize(frames, poses, self.grid, model_frame))


def check_metadata(meta: dict, path: Path | str = "model") -> None:
    if meta.get("format") != MODEL_FORMAT:
        raise ValueError(f"{path}: model format {meta.get('format')!r}, this runtime reads {MODEL_FORMAT!r}")
    if tuple(meta.get("feature_names", ())) != FEATURE_NAMES:
        raise ValueError(
            f"{path}: trained on features {meta.get('feature_names')}, the pillarizer gives "
            f"{list(FEATURE_NAMES)} (cad_layer {__version__})"
        )
    frame = meta.get("input_frame", "sensor")  # files before the ground frame carried no entry
    if frame != INPUT_FRAME:
        raise ValueError(
            f"{path}: trained on points in the {frame!r} frame; this runtime feeds the model points in the "
            f"{INPUT_FRAME!r} frame (origin on the ground below the LiDAR): retrain it with `cad-train fit`"
        )
    missing = {"grid", "num_history", "head"} - set(meta)
    if missing:
        raise ValueError(f"{path}: metadata lacks {sorted(missing)}")
    GridSpec(**meta["grid"])
