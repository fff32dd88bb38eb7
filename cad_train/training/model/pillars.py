"""PointNet stage: a shared MLP on the pillarizer's per-point features, max-pooled per (frame,
sector pillar) with scatter_reduce, giving F_p of shape (B, f+1, C_p, N_r, N_phi)."""

from __future__ import annotations

import torch
from torch import nn


class PillarEncoder(nn.Module):
    def __init__(self, in_features: int, hidden: int, out_channels: int):
        super().__init__()
        self.mlp = nn.Sequential(
            nn.Linear(in_features, hidden),
            nn.LayerNorm(hidden),
            nn.ReLU(inplace=True),
            nn.Linear(hidden, out_channels),
            nn.LayerNorm(out_channels),
            nn.ReLU(inplace=True),
        )
        self.out_channels = out_channels

    def forward(self, features: torch.Tensor, pillar_index: torch.Tensor, num_pillars: int) -> torch.Tensor:
        """features (M, C_in), pillar_index (M,) into [0, num_pillars) -> (num_pillars, C_p).

        Empty pillars stay 0: the MLP ends in a ReLU, so 0 is the neutral element of the max.
        """
        encoded = self.mlp(features)
        pooled = encoded.new_zeros((num_pillars, self.out_channels))
        index = pillar_index.unsqueeze(1).expand(-1, self.out_channels)
        return pooled.scatter_reduce(0, index, encoded, reduce="amax", include_self=True)
