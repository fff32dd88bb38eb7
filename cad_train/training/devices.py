"""Where training runs: the device (--device cpu / cuda), torchrun's process group, tensors moved there."""

from __future__ import annotations

import os

import torch
import torch.distributed as dist


def resolve_device(name: str) -> torch.device:
    if name == "cuda" and not torch.cuda.is_available():
        raise ValueError("--device cuda: no CUDA device is available (torch.cuda.is_available() is False)")
    if name not in ("cpu", "cuda"):
        raise ValueError(f"--device must be cpu or cuda, got {name!r}")
    return torch.device(name)


def init_distributed(device_name: str) -> tuple[int, int, torch.device]:
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world == 1:
        return 0, 1, resolve_device(device_name)
    backend = "nccl" if device_name == "cuda" else "gloo"
    dist.init_process_group(backend)
    rank, local = dist.get_rank(), int(os.environ.get("LOCAL_RANK", "0"))
    device = resolve_device(device_name)
    if device.type == "cuda":
        torch.cuda.set_device(local)
        device = torch.device("cuda", local)
    return rank, world, device


def place(model: torch.nn.Module, kind: str, device: torch.device) -> torch.nn.Module:
    """The model on its training device; channels last for the network on pillar statistics, whose
    convolutions (oneDNN) train about 2x faster in it (docs/cpu_realtime.md)."""
    return model.to(device, memory_format=torch.channels_last) if kind == "pillar_stats" else model.to(device)


def to_device(batch: dict, device: torch.device) -> dict:
    return {k: v.to(device, non_blocking=True) if isinstance(v, torch.Tensor) else v for k, v in batch.items()}
