"""CAD rays from the network's output, and labels in the network's class form (design.md).

Radial class d covers [d * dr, (d + 1) * dr); the last class also means "free to R". A class
decodes to its bin centre, the last one to R. Confidence is the winning class's probability.

A ray decodes to its most probable class (the paper's argmax) or, where the model file names a
quantile q, to the first class at which the cumulative probability reaches q. "Free to R" is one
class while an obstacle's probability spreads over the bins around it, so argmax says free where
the model gives free 0.3 and an object 12 m out 0.7 spread over five bins. The q-quantile is the
estimate that minimises an absolute error in which passing the border costs (1 - q) / q times
falling short of it: 0.5 is the median, 1/3 prices an overshoot twice an undershoot.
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


def check_quantile(quantile: float | None) -> float | None:
    if quantile is not None and not 0.0 < quantile < 1.0:
        raise ValueError(f"decode quantile must lie strictly between 0 and 1 (None: argmax), got {quantile}")
    return quantile


def decode(logits: torch.Tensor, grid: GridSpec, quantile: float | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """logits (..., N_phi, N_r) -> depth (..., N_phi) in metres and confidence (..., N_phi) in [0, 1]:
    the most probable class, or with `quantile` the first class whose cumulative probability reaches
    it. Confidence is the most probable class's probability either way."""
    if logits.shape[-1] != grid.num_radial:
        raise ValueError(f"logits have {logits.shape[-1]} radial bins, the grid {grid.num_radial}")
    probabilities = torch.softmax(logits, dim=-1)
    confidence, classes = probabilities.max(dim=-1)
    if check_quantile(quantile) is not None:
        below = torch.cumsum(probabilities, dim=-1) < quantile
        classes = below.sum(dim=-1).clamp(max=grid.num_radial - 1)
    return class_to_depth(classes, grid), confidence


def decode_regression(bins: torch.Tensor, grid: GridSpec) -> torch.Tensor:
    """The regression head's output (depth in bin units) -> metres, R in the last bin."""
    return class_to_depth(torch.floor(bins).to(torch.int64).clamp(0, grid.num_radial - 1), grid)


def decode_output(
    output: torch.Tensor, grid: GridSpec, regression: bool, quantile: float | None = None
) -> tuple[torch.Tensor, torch.Tensor | None]:
    """Depth (m) and confidence of either head; the regression head has no confidence (None) and no
    distribution to take a quantile of."""
    if regression:
        if quantile is not None:
            raise ValueError("a decode quantile needs the classification head; the regression head gives one depth")
        return decode_regression(output, grid), None
    return decode(output, grid, quantile)
