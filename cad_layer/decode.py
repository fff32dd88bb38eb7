"""CAD rays from the network's output, and labels in the network's class form (design.md).

Radial class d covers [d * dr, (d + 1) * dr); the last class also means "free to R". A class
decodes to its bin centre, the last one to R. Confidence is the winning class's probability.
"""

from __future__ import annotations

import torch

from cad_layer.grid import GridSpec


def depth_to_class(depths: torch.Tensor, grid: GridSpec) -> torch.Tensor:
    """Depths (m) -> class indices (int64); depths at or beyond R fall in the last class."""
    classes = torch.floor(depths / grid.radial_step).to(torch.int64)
    return classes.clamp(0, grid.num_radial - 1)


def class_to_depth(classes: torch.Tensor, grid: GridSpec) -> torch.Tensor:
    depth = (classes.to(torch.float32) + 0.5) * grid.radial_step
    return torch.where(classes >= grid.num_radial - 1, torch.full_like(depth, grid.radius), depth)


def decode(logits: torch.Tensor, grid: GridSpec) -> tuple[torch.Tensor, torch.Tensor]:
    """logits (..., N_phi, N_r) -> depth (..., N_phi) in metres and confidence (..., N_phi) in [0, 1]."""
    if logits.shape[-1] != grid.num_radial:
        raise ValueError(f"logits have {logits.shape[-1]} radial bins, the grid {grid.num_radial}")
    probabilities = torch.softmax(logits, dim=-1)
    confidence, classes = probabilities.max(dim=-1)
    return class_to_depth(classes, grid), confidence


def decode_regression(bins: torch.Tensor, grid: GridSpec) -> torch.Tensor:
    """The regression head's output (depth in bin units) -> metres, R in the last bin."""
    return class_to_depth(torch.floor(bins).to(torch.int64).clamp(0, grid.num_radial - 1), grid)


def decode_output(output: torch.Tensor, grid: GridSpec, regression: bool) -> tuple[torch.Tensor, torch.Tensor | None]:
    """Depth (m) and confidence of either head; the regression head has no confidence (None)."""
    if regression:
        return decode_regression(output, grid), None
    return decode(output, grid)
