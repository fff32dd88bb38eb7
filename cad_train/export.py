"""`cad-train export`: a checkpoint -> a TorchScript model that carries its metadata."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import torch

from cad_layer import FEATURE_NAMES, __version__
from cad_layer.ground import INPUT_FRAME
from cad_layer.model import METADATA_FILE, MODEL_FORMAT, check_metadata
from cad_train.config import CADConfig
from cad_train.model import CADNet


def load_checkpoint(path: str | Path) -> tuple[CADNet, CADConfig, dict]:
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no checkpoint at {path}")
    state = torch.load(path, map_location="cpu", weights_only=False)
    if not isinstance(state, dict) or "model" not in state or "config" not in state:
        raise ValueError(f"{path} is not a cad-train checkpoint")
    cfg = CADConfig(**state["config"])
    net = CADNet(cfg.grid, cfg.model)
    net.load_state_dict(state["model"])
    return net.eval(), cfg, state


def metadata(cfg: CADConfig, state: dict) -> dict:
    meta = {
        "format": MODEL_FORMAT,
        "version": __version__,
        "preset": cfg.name,
        "grid": cfg.grid.model_dump(),
        "num_history": cfg.model.num_history,
        "feature_names": list(FEATURE_NAMES),
        "fusion": cfg.model.fusion,
        "head": cfg.model.head,
        "intensity_scale": cfg.model.intensity_scale,
        "use_intensity": cfg.model.use_intensity,
        "input_frame": INPUT_FRAME,
        "epoch": state.get("epoch"),
        "best_val_mae": state.get("best_val_mae"),
        "training_data": state.get("data", {}),
        "config": cfg.model_dump(),
    }
    check_metadata(meta)
    return meta


def script(net: CADNet) -> torch.jit.ScriptModule:
    with warnings.catch_warnings():  # torch 2.13 marks torch.jit deprecated; TorchScript is the artefact
        warnings.filterwarnings("ignore", category=DeprecationWarning)
        return torch.jit.script(net)


def export(checkpoint: str | Path, out: str | Path) -> Path:
    net, cfg, state = load_checkpoint(checkpoint)
    scripted = script(net)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=DeprecationWarning)
        torch.jit.save(scripted, str(out), _extra_files={METADATA_FILE: json.dumps(metadata(cfg, state), indent=1)})
    return out
