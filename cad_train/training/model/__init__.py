"""The networks: CADNet (paper, Methods: PointNet pillars -> SAM -> circular UNet) and CADNetCPU
(per-pillar statistics -> SAM at half resolution -> CPU-first UNet, docs/cpu_realtime.md)."""

from __future__ import annotations

import torch

from cad_layer import GridSpec
from cad_train.training.config import ModelConfig
from cad_train.training.model.cadnet import CADNet
from cad_train.training.model.cpu_net import CADNetCPU

__all__ = ["CADNet", "CADNetCPU", "build_model", "input_kind", "run_model"]


def build_model(grid: GridSpec, model: ModelConfig) -> CADNet | CADNetCPU:
    return CADNetCPU(grid, model) if model.arch == "cpu" else CADNet(grid, model)


def input_kind(model: ModelConfig) -> str:
    """What the network reads: "points" (the pillarizer's per-point features and pillar indices) or
    "pillar_stats" (cad_layer.pillar_stats)."""
    return "pillar_stats" if model.arch == "cpu" else "points"


def run_model(net: torch.nn.Module, batch: dict) -> torch.Tensor:
    """The network's output for a collated batch of either input kind."""
    if "stats" in batch:
        return net(batch["stats"])
    return net(batch["features"], batch["pillar_index"], batch["batch_size"])
