"""What cad-eval can score: exported CAD models and the baselines, behind one small interface."""

from __future__ import annotations

import json
from pathlib import Path

from cad_layer.grid import GridSpec
from cad_layer.ground import Mount
from cad_layer.model import CADModel
from cad_train.common.profiles import VehicleProfile
from cad_train.methods.baselines import BaselineParams, HeightBand, PolarGroundFit, baseline_from_dict

# Chosen on the cad-sim benchmark's training split with `cad-eval tune` (docs/results.md); a file
# written by that command replaces them with --baseline-params.
DEFAULT_BASELINES = {
    "height-band": {"kind": "height-band", "min_height": 0.3},
    "height-band-merged": {"kind": "height-band", "min_height": 0.3, "merged_frames": 4},
    "ground-fit": {"kind": "ground-fit", "obstacle_height": 0.05, "drop_height": 0.06, "max_slope": 0.02},
    "patchwork++": {"kind": "patchwork++", "obstacle_height": 0.15},
}


# Scores must not hang on which backend wins the timing race at load, nor on a CPU's bf16 units
# (OpenVINO runs bfloat16 where they exist): a model is scored in float32 on ONNX Runtime where its
# file carries ONNX, else on TorchScript. The runtime keeps picking the fastest (speed is timed apart).
SCORING_BACKEND = "onnxruntime"


class CADMethod:
    """An exported CADNet (TorchScript, `cad-train export`), run in float32 for scoring."""

    def __init__(self, path: Path, device: str = "cpu"):
        try:
            self.model = CADModel.load(path, device, backend=SCORING_BACKEND)
        except ValueError:  # no ONNX in the file, a model on points, a GPU, or no ONNX Runtime here
            self.model = CADModel.load(path, device, backend="torchscript")
        self.name = path.stem
        self.num_frames = self.model.num_frames
        self.grid = self.model.grid
        self.num_directions, self.radius = self.grid.num_directions, self.grid.radius
        self.description = f"CADNet {self.model.meta.fusion}/{self.model.meta.head}, f={self.num_frames - 1}"

    def predict(self, frames, poses, vehicle: VehicleProfile, mount: Mount):
        return self.model.infer(frames, poses, mount)


class BaselineMethod:
    def __init__(self, name: str, params: BaselineParams, grid: GridSpec):
        self.name, self.params, self.grid = name, params, grid
        self.num_frames = params.num_frames
        self.num_directions, self.radius = grid.num_directions, grid.radius
        self.description = f"{params.kind} {params.model_dump(exclude={'kind'})}"

    def predict(self, frames, poses, vehicle: VehicleProfile, mount: Mount):
        """(depths, None): the mount's sensor -> ground frame gives the heights above the ground."""
        model_frame = mount.model_frame()
        return self.params.predict(frames, poses, vehicle, self.grid, model_frame), None


def load_baseline_params(path: Path | None) -> dict[str, dict]:
    if path is None:
        return DEFAULT_BASELINES
    if not path.is_file():
        raise FileNotFoundError(f"no baseline parameter file at {path}")
    params = json.loads(path.read_text())
    unknown = set(params) - set(DEFAULT_BASELINES)
    if unknown:
        raise ValueError(f"{path}: unknown baselines {sorted(unknown)}; known: {sorted(DEFAULT_BASELINES)}")
    return DEFAULT_BASELINES | params


def make_method(
    spec: str, grid: GridSpec | None = None, baseline_params: dict[str, dict] | None = None, device: str = "cpu"
):
    """`height-band`, `height-band-merged`, `ground-fit`, `patchwork++` (on `grid`), or the path of an
    exported model (.pt, on its own grid)."""
    params = baseline_params or DEFAULT_BASELINES
    if spec in params:
        if grid is None:
            raise ValueError(f"the baseline {spec!r} needs a grid (directions and R) to answer on")
        return BaselineMethod(spec, baseline_from_dict(params[spec]), grid)
    path = Path(spec)
    if path.suffix == ".pt" or path.exists():
        return CADMethod(path, device)
    raise ValueError(f"unknown method {spec!r}: give an exported model (.pt) or one of {sorted(params)}")


def methods_on_one_grid(
    specs: list[str],
    params: dict[str, dict],
    fallback_grid: GridSpec,
    baseline_directions: int | None = None,
    device: str = "cpu",
) -> list:
    """Methods for specs, in their order: the models first, then the baselines at the first model's
    directions and R (so CAD and the baselines answer the same question), or on `fallback_grid`
    without a model; `baseline_directions` overrides the baselines' directions."""
    models = {s: make_method(s, None, params, device) for s in specs if s not in params}
    first = next(iter(models.values()), None)
    grid = first.grid if first else fallback_grid
    grid = GridSpec(radius=grid.radius, num_directions=baseline_directions or grid.num_directions)
    return [models[s] if s in models else make_method(s, grid, params) for s in specs]


__all__ = [
    "BaselineMethod",
    "CADMethod",
    "HeightBand",
    "PolarGroundFit",
    "make_method",
    "methods_on_one_grid",
    "load_baseline_params",
]
