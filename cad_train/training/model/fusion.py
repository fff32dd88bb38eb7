"""Multi-frame fusion of F_p (B, f+1, C_p, H, W) into one (B, C, H, W) map.

`StabilityAttention` is the paper's SAM; `ConcatFusion` stacks frames into channels (the paper's
"Concat." baseline); "single" keeps only the current frame; "merge" (all points in one grid with a
time feature) needs no module here: CADNet pillarizes all frames into frame 0's grid.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from cad_train.training.model.layers import PointwiseConv, PolarConv


class StabilityAttention(nn.Module):
    """SAM: frames whose features agree with the rest of the sequence keep a high weight.

    F_p is down-sampled 2x (the paper's F_p'), each frame embedded into a query and a key by a
    1x1-conv MLP (the current frame into a key only). For history frame k the correlation vector
    v_k = [Q_k . K_n for n != k] (length f) goes through one learnable linear layer to w_k, squashed
    to (0, 1) by a sigmoid (the paper leaves this open). W_k' is up-sampled to W_k, F_h =
    sum_k F_p^k * W_k and F_a = conv(concat(F_p^0, F_h)).
    """

    def __init__(self, channels: int, embed: int, num_history: int, fuse_kernel: int = 3):
        super().__init__()
        self.num_history = num_history
        self.query = nn.Sequential(nn.Conv2d(channels, embed, 1), nn.ReLU(inplace=True), nn.Conv2d(embed, embed, 1))
        self.key = nn.Sequential(nn.Conv2d(channels, embed, 1), nn.ReLU(inplace=True), nn.Conv2d(embed, embed, 1))
        self.weight = nn.Linear(num_history, 1)
        # The paper's 3x3 fuse; the CPU network fuses by 1x1 (its 3x3 context comes in the stages after).
        self.fuse = PolarConv(2 * channels, channels) if fuse_kernel == 3 else PointwiseConv(2 * channels, channels)
        self.scale = float(embed) ** -0.5
        # others[k-1, m] is the m-th frame n != k that history frame k is compared with, as one-hot rows.
        others = torch.tensor([[n for n in range(num_history + 1) if n != k] for k in range(1, num_history + 1)])
        self.register_buffer("others", F.one_hot(others, num_history + 1).float(), persistent=False)

    def forward(self, f_p: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """f_p (B, f+1, C, H, W) -> (F_a (B, C, H, W), weights W (B, f, 1, H, W))."""
        b, frames, c, h, w = f_p.shape
        small = F.max_pool2d(f_p.reshape(b * frames, c, h, w), 2)
        keys = self.key(small).reshape(b, frames, -1)  # (B, f+1, E * H/2 * W/2)
        queries = self.query(small).reshape(b, frames, -1, h // 2, w // 2)[:, 1:]
        # w_k = sigmoid(b + sum_m a_m Q_k . K_others[k,m]) = sigmoid(b + Q_k . sum_m a_m K_others[k,m]):
        # the linear layer mixes the keys first, so no (f x f+1) correlation tensor is built.
        mix = (self.weight.weight.reshape(1, -1, 1) * self.others).sum(dim=1)  # (f, f+1)
        mixed = torch.matmul(mix, keys).reshape(queries.shape)  # (B, f, E, H/2, W/2)
        w_small = torch.sigmoid((queries * mixed).sum(dim=2) * self.scale + self.weight.bias)
        weights = F.interpolate(w_small, size=(h, w), mode="nearest").unsqueeze(2)  # (B, f, 1, H, W)
        # An explicit sum over the few history frames: ONNX Runtime's ReduceSum over this axis took
        # longer than the rest of the SAM.
        f_h = f_p[:, 1] * weights[:, 0]
        for k in range(1, self.num_history):
            f_h = f_h + f_p[:, k + 1] * weights[:, k]
        return self.fuse(torch.cat([f_p[:, 0], f_h], dim=1)), weights


class ConcatFusion(nn.Module):
    def __init__(self, channels: int, frames: int):
        super().__init__()
        self.fuse = PolarConv(channels * frames, channels)

    def forward(self, f_p: torch.Tensor) -> torch.Tensor:
        b, frames, c, h, w = f_p.shape
        return self.fuse(f_p.reshape(b, frames * c, h, w))
