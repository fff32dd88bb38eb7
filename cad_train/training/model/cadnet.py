"""CADNet: pillar features of f+1 frames -> fusion -> polar UNet -> per-direction radial logits."""

from __future__ import annotations

import torch
from torch import nn

from cad_layer import FEATURE_NAMES, GridSpec
from cad_train.training.config import ModelConfig
from cad_train.training.model.fusion import ConcatFusion, StabilityAttention
from cad_train.training.model.layers import PolarUNet
from cad_train.training.model.pillars import PillarEncoder

INTENSITY = FEATURE_NAMES.index("intensity")


class CADNet(nn.Module):
    """The paper's architecture.

    forward(features, pillar_index, batch_size) -> logits (B, N_phi, N_r), or depth bins (B, N_phi)
    for the regression head.

    `features` and `pillar_index` are the pillarizer's output for B samples concatenated, each
    sample's indices offset by b * (f+1) * N_r * N_phi (see cad_train.data.collate).
    """

    def __init__(self, grid: GridSpec, model: ModelConfig):
        super().__init__()
        if model.fusion != "single" and model.num_history < 1:
            raise ValueError(f"fusion {model.fusion!r} needs num_history >= 1")
        self.frames = model.num_history + 1
        self.num_radial, self.num_directions = grid.num_radial, grid.num_directions
        self.fusion = model.fusion
        self.regression = model.head == "regression"
        scale = torch.ones(len(FEATURE_NAMES))
        scale[INTENSITY] = 1.0 / model.intensity_scale if model.use_intensity else 0.0
        self.register_buffer("feature_scale", scale, persistent=False)
        c = model.pillar_channels
        # "merge" pillarizes all frames into one grid and tells them apart by a time feature.
        self.encoder = PillarEncoder(len(FEATURE_NAMES) + (1 if model.fusion == "merge" else 0), model.pillar_hidden, c)
        self.sam = StabilityAttention(c, model.embed_channels, model.num_history) if model.fusion == "sam" else None
        self.concat = ConcatFusion(c, self.frames) if model.fusion == "concat" else None
        self.unet = PolarUNet(c, model.unet_channels)
        self.head = nn.Conv2d(self.unet.out_channels, 1, 1)
        self.radial_regressor = nn.Linear(grid.num_radial, 1) if self.regression else None

    def polar_features(self, features: torch.Tensor, pillar_index: torch.Tensor, batch_size: int) -> torch.Tensor:
        """F_p: (B, f+1, C_p, N_r, N_phi), or (B, 1, C_p, N_r, N_phi) for single and merge fusion."""
        per_frame = self.num_radial * self.num_directions
        features = features * self.feature_scale
        frame = (pillar_index // per_frame) % self.frames
        if self.fusion == "single":
            keep = frame == 0
            features, pillar_index, frame = features[keep], pillar_index[keep], frame[keep]
        if self.fusion in ("single", "merge"):
            sample = pillar_index // (per_frame * self.frames)
            pillar_index = sample * per_frame + pillar_index % per_frame
            frames = 1
        else:
            frames = self.frames
        if self.fusion == "merge":
            time = (frame.to(features.dtype) / float(self.frames)).unsqueeze(1)
            features = torch.cat([features, time], dim=1)
        pooled = self.encoder(features, pillar_index, batch_size * frames * per_frame)
        f_p = pooled.reshape(batch_size, frames, self.num_radial, self.num_directions, -1)
        return f_p.permute(0, 1, 4, 2, 3)

    def fused(
        self, features: torch.Tensor, pillar_index: torch.Tensor, batch_size: int
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """F_a (B, C, N_r, N_phi) and the SAM weights (B, f, 1, N_r, N_phi), empty without SAM."""
        f_p = self.polar_features(features, pillar_index, batch_size)
        weights = torch.zeros(0, device=f_p.device)
        if self.sam is not None:
            f_a, weights = self.sam(f_p)
        elif self.concat is not None:
            f_a = self.concat(f_p)
        else:
            f_a = f_p[:, 0]
        return f_a, weights

    def forward(self, features: torch.Tensor, pillar_index: torch.Tensor, batch_size: int) -> torch.Tensor:
        f_a, _ = self.fused(features, pillar_index, batch_size)
        score = self.head(self.unet(f_a)).squeeze(1)  # (B, N_r, N_phi)
        if self.radial_regressor is not None:
            # A depth in bin units per direction, in [0, N_r].
            return torch.sigmoid(self.radial_regressor(score.transpose(1, 2)).squeeze(-1)) * self.num_radial
        return score.transpose(1, 2)  # (B, N_phi, N_r): a distribution over radial bins per direction

    @torch.jit.export
    def attention_weights(self, features: torch.Tensor, pillar_index: torch.Tensor, batch_size: int) -> torch.Tensor:
        """SAM's per-frame stability weights W_k, for inspection."""
        return self.fused(features, pillar_index, batch_size)[1]
