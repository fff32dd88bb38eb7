"""Convolutions on the polar grid (radial axis H, direction axis W): the direction axis wraps
around, so it is padded circularly; the radial axis is padded with zeros."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn


def wrap_directions(x: torch.Tensor) -> torch.Tensor:
    """One cell of circular padding along directions for a 3x3 kernel; the kernel pads the radius
    with zeros itself (padding=(1, 0)), which saves a pass over the map."""
    return torch.cat([x[..., -1:], x, x[..., :1]], dim=-1)  # one copy; F.pad's circular mode makes several


class PointwiseConv(nn.Sequential):
    """1x1 conv + BatchNorm + ReLU."""

    def __init__(self, in_channels: int, out_channels: int):
        super().__init__(
            nn.Conv2d(in_channels, out_channels, 1, bias=False), nn.BatchNorm2d(out_channels), nn.ReLU(inplace=True)
        )


class PolarConv(nn.Module):
    """3x3 conv + BatchNorm + ReLU with circular padding along the direction axis."""

    def __init__(self, in_channels: int, out_channels: int, stride: int = 1):
        super().__init__()
        self.conv = nn.Conv2d(in_channels, out_channels, 3, stride=stride, padding=(1, 0), bias=False)
        self.norm = nn.BatchNorm2d(out_channels)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return F.relu(self.norm(self.conv(wrap_directions(x))))


class DoubleConv(nn.Module):
    def __init__(self, in_channels: int, out_channels: int):
        super().__init__()
        self.first = PolarConv(in_channels, out_channels)
        self.second = PolarConv(out_channels, out_channels)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.second(self.first(x))


def upsample_cat(x: torch.Tensor, skip: torch.Tensor) -> torch.Tensor:
    return torch.cat([F.interpolate(x, size=[skip.shape[-2], skip.shape[-1]], mode="nearest"), skip], dim=1)


class PolarUNet(nn.Module):
    """UNet with 3 down and 3 up stages (so N_r and N_phi must be multiples of 8)."""

    def __init__(self, in_channels: int, base: int):
        super().__init__()
        c1, c2, c3, c4 = base, 2 * base, 4 * base, 8 * base
        self.inc = DoubleConv(in_channels, c1)
        self.down1, self.down2, self.down3 = DoubleConv(c1, c2), DoubleConv(c2, c3), DoubleConv(c3, c4)
        self.up3, self.up2, self.up1 = DoubleConv(c4 + c3, c3), DoubleConv(c3 + c2, c2), DoubleConv(c2 + c1, c1)
        self.out_channels = c1

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x1 = self.inc(x)
        x2 = self.down1(F.max_pool2d(x1, 2))
        x3 = self.down2(F.max_pool2d(x2, 2))
        x4 = self.down3(F.max_pool2d(x3, 2))
        y = self.up3(upsample_cat(x4, x3))
        y = self.up2(upsample_cat(y, x2))
        return self.up1(upsample_cat(y, x1))
