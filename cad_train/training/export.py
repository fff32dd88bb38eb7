"""`cad-train export`: a checkpoint -> one model file that carries its metadata.

The file is TorchScript (any torch runs it); a model on per-pillar statistics also carries the same
network as ONNX (`ONNX_FILE` inside the archive), which ONNX Runtime or OpenVINO run faster on a
CPU. cad_layer.model picks the fastest backend present at load time (docs/cpu_realtime.md).
"""

from __future__ import annotations

import io
from pathlib import Path

import torch

from cad_layer import FEATURE_NAMES, STAT_NAMES, __version__
from cad_layer.decode import check_quantile
from cad_layer.ground import INPUT_FRAME
from cad_layer.model import METADATA_FILE, ONNX_FILE, archive_kind, quiet_torchscript
from cad_layer.model_meta import MODEL_FORMAT, ModelMeta
from cad_train.training.config import CADConfig, ModelConfig
from cad_train.training.model import build_model, input_kind
from cad_train.training.model.cpu_net import PlanarInput


def load_checkpoint(path: str | Path) -> tuple[torch.nn.Module, CADConfig, dict]:
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no checkpoint at {path}")
    kind = archive_kind(path)
    if kind in ("model", "scripted"):
        raise ValueError(f"{path} is an exported model, not a cad-train checkpoint (checkpoints/best.pt of a run)")
    if kind != "checkpoint":
        raise ValueError(f"{path} is not a cad-train checkpoint: not a torch archive (truncated, or another file?)")
    state = torch.load(path, map_location="cpu", weights_only=False)
    if not isinstance(state, dict) or "model" not in state or "config" not in state:
        raise ValueError(f"{path} is not a cad-train checkpoint")
    cfg = CADConfig(**state["config"])
    net = build_model(cfg.grid, cfg.model)
    try:
        net.load_state_dict(state["model"])
    except RuntimeError as error:  # missing, unexpected or reshaped weights: a damaged or edited file
        detail = str(error).splitlines()[-1].strip()
        raise ValueError(f"{path}: its weights do not fit its own configuration: {detail}") from None
    return net.eval(), cfg, state


def metadata(cfg: CADConfig, state: dict, decode_quantile: float | None = None) -> ModelMeta:
    meta = {
        "format": MODEL_FORMAT,
        "version": __version__,
        "preset": cfg.name,
        "grid": cfg.grid.as_dict(),
        "num_history": cfg.model.num_history,
        "input": input_kind(cfg.model),
        "feature_names": list(FEATURE_NAMES),
        "stat_names": list(STAT_NAMES),
        "stats_layout": stats_layout(cfg.model),
        "fusion": cfg.model.fusion,
        "head": cfg.model.head,
        "decode_quantile": decode_quantile,
        "intensity_scale": cfg.model.intensity_scale,
        "use_intensity": cfg.model.use_intensity,
        "input_frame": INPUT_FRAME,
        "epoch": state.get("epoch"),
        "best_val_mae": state.get("best_val_mae"),
        "training_data": state.get("data", {}),
        "config": cfg.model_dump(),
    }
    return ModelMeta.read(meta)


def script(net: torch.nn.Module) -> torch.jit.ScriptModule:
    with quiet_torchscript():
        return torch.jit.script(net)


def stats_layout(model: ModelConfig) -> str:
    """How the exported network reads its statistics: planar for the half stem (PlanarInput)."""
    return "planar" if model.arch == "cpu" and model.stem == "half" else "channels_last"


def as_run(net: torch.nn.Module, cfg: CADConfig) -> torch.nn.Module:
    """The network as its file runs it: in the layout stats_layout names."""
    return PlanarInput(net) if stats_layout(cfg.model) == "planar" else net


def stats_example(cfg: CADConfig) -> torch.Tensor:
    """The shape the runtime feeds: one sample of (f+1, N_r, N_phi, stats), or planar (f+1, stats,
    N_r, N_phi)."""
    g, frames, s = cfg.grid, cfg.model.num_history + 1, len(STAT_NAMES)
    if stats_layout(cfg.model) == "planar":
        return torch.zeros(1, frames, s, g.num_radial, g.num_directions)
    return torch.zeros(1, frames, g.num_radial, g.num_directions, s)


def to_onnx(net: torch.nn.Module, cfg: CADConfig) -> bytes:
    """The network as ONNX with static shapes (batch 1: what the runtime runs), weights inside."""
    buffer = io.BytesIO()
    with quiet_torchscript():
        torch.onnx.export(
            as_run(net, cfg),
            (stats_example(cfg),),
            buffer,
            input_names=["stats"],
            output_names=["logits"],
            dynamo=False,
            opset_version=17,
        )
    return buffer.getvalue()


def export(checkpoint: str | Path, out: str | Path, decode_quantile: float | None = None) -> Path:
    """The checkpoint as a model file; `decode_quantile` is how the runtime turns each ray's class
    distribution into a depth (cad_layer.decode; None: argmax)."""
    check_quantile(decode_quantile)
    net, cfg, state = load_checkpoint(checkpoint)
    meta = metadata(cfg, state, decode_quantile)  # checked before anything is written
    scripted = script(as_run(net, cfg))
    extra = {METADATA_FILE: meta.to_json()}
    if input_kind(cfg.model) == "pillar_stats":
        extra[ONNX_FILE] = to_onnx(net, cfg)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with quiet_torchscript():
        torch.jit.save(scripted, str(out), _extra_files=extra)
    return out
