"""CADNet-CPU: the CPU-first network on per-pillar statistics (docs/cpu_realtime.md).

The paper's first layer (a shared MLP on every point, max-pooled per pillar) costs more than the
rest of the network on a 5 x 120k HDL-64E stack; here the native core hands over per-pillar
statistics (cad_layer.STAT_NAMES) and the network starts dense. What keeps it cheap at 128 x 384:

- only the current frame at full resolution (one 1x1 layer); every frame embedded straight to half
  resolution by a 2x2 stride-2 conv, and the SAM fusing them there;
- 3x3 context paid for at 64 x 192 and below: stride-2 3x3 convs, depthwise-separable blocks,
  capacity in the cheap deep stages (`deep_channels`), and at the deepest one a cumulative sum
  along each ray (`ray_context`), so a cell knows what lies between it and the sensor;
- the current frame's full-resolution features joined back before a 3x3 head, so the radial cell
  of a border is decided where the points are;
- no BatchNorm at full resolution (it cost more training time than the layers it normalised).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from cad_layer import STAT_NAMES, GridSpec
from cad_train.training.config import ModelConfig
from cad_train.training.model.fusion import StabilityAttention
from cad_train.training.model.layers import PointwiseConv, PolarConv, wrap_directions

INTENSITY = STAT_NAMES.index("intensity_mean")


class SeparableBlock(nn.Module):
    """Residual depthwise 3x3 (circular along directions) + pointwise 1x1, each with BN + ReLU."""

    def __init__(self, channels: int):
        super().__init__()
        self.depthwise = nn.Conv2d(channels, channels, 3, padding=(1, 0), groups=channels, bias=False)
        self.norm1 = nn.BatchNorm2d(channels)
        self.pointwise = nn.Conv2d(channels, channels, 1, bias=False)
        self.norm2 = nn.BatchNorm2d(channels)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = F.relu(self.norm1(self.depthwise(wrap_directions(x))))
        return F.relu(x + self.norm2(self.pointwise(y)))


class ScaledEmbedding(nn.Module):
    """kxk stride-k conv + ReLU on the statistics whose input channels are scaled by a fixed vector
    folded into the weights (the intensity column's scale, or 0 to ignore it), so no pass over the
    input is spent. BatchNorm only below full resolution: at full resolution it costs more training
    time than the rest of the layer."""

    def __init__(self, scale: torch.Tensor, out_channels: int, stride: int = 1):
        super().__init__()
        self.stride = stride
        self.conv = nn.Conv2d(len(scale), out_channels, stride, stride=stride, bias=stride == 1)
        self.norm = nn.BatchNorm2d(out_channels) if stride > 1 else nn.Identity()
        self.register_buffer("scale", scale.reshape(1, -1, 1, 1), persistent=False)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return F.relu(self.norm(F.conv2d(x, self.conv.weight * self.scale, self.conv.bias, stride=self.stride)))


class Stage(nn.Sequential):
    """Down-sampling by a stride-2 3x3 conv, then separable blocks."""

    def __init__(self, in_channels: int, out_channels: int, blocks: int):
        super().__init__(
            PolarConv(in_channels, out_channels, stride=2), *[SeparableBlock(out_channels) for _ in range(blocks)]
        )


class RayContext(nn.Module):
    """Adds to each cell what lies between it and the sensor along its ray: a cumulative sum over
    the radial axis of 1x1-projected features, normalised, mixed back by a 1x1 conv. The first
    border of a ray is the first cell whose ray holds no obstacle nearer the sensor; a stack of
    3x3 convolutions sees only a few metres of that, this sees the whole ray at any depth."""

    def __init__(self, channels: int):
        super().__init__()
        self.project = nn.Conv2d(channels, channels, 1)
        self.norm = nn.BatchNorm2d(channels)
        self.mix = PointwiseConv(channels, channels)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        nearer = torch.cumsum(F.relu(self.project(x)), dim=2)
        return x + self.mix(self.norm(nearer))


class Up(nn.Module):
    """2x nearest up-sampling, concatenation with the skip, 1x1 conv and one separable block."""

    def __init__(self, in_channels: int, skip_channels: int, out_channels: int):
        super().__init__()
        self.mix = PointwiseConv(in_channels + skip_channels, out_channels)
        self.block = SeparableBlock(out_channels)

    def forward(self, x: torch.Tensor, skip: torch.Tensor) -> torch.Tensor:
        return self.block(self.mix(torch.cat([upsample2(x), skip], dim=1)))


def upsample2(x: torch.Tensor) -> torch.Tensor:
    """Nearest 2x up-sampling."""
    return F.interpolate(x, scale_factor=2.0, mode="nearest")


def rays_of_blocks(x: torch.Tensor) -> torch.Tensor:
    """(B, 4, N_r/2, N_phi/2), channels (radial offset, direction offset) -> logits (B, N_phi, N_r):
    each half-resolution cell gives its 2 x 2 pillars back, rays first."""
    b, _, h, w = x.shape
    return x.reshape(b, 2, 2, h, w).permute(0, 4, 2, 3, 1).reshape(b, 2 * w, 2 * h)


class CADNetCPU(nn.Module):
    """forward(stats) -> logits (B, N_phi, N_r).

    `stats` is (B, f+1, N_r, N_phi, len(STAT_NAMES)): cad_layer.pillar_stats for each sample,
    channels last, as the convolutions read it (a permuted view, no copy).
    """

    def __init__(self, grid: GridSpec, model: ModelConfig):
        super().__init__()
        if model.head == "regression":
            raise ValueError("the cpu architecture has the cadloss and classification heads only")
        if model.fusion not in ("sam", "single"):
            raise ValueError(f"the cpu architecture fuses frames by sam or single, not {model.fusion!r}")
        if model.fusion == "sam" and model.num_history < 1:
            raise ValueError("fusion 'sam' needs num_history >= 1")
        self.frames = model.num_history + 1
        self.fusion = model.fusion
        self.regression = False
        scale = torch.ones(len(STAT_NAMES))
        scale[INTENSITY] = 1.0 / model.intensity_scale if model.use_intensity else 0.0
        c0, c1 = model.pillar_channels, model.unet_channels
        deep = model.deep_channels or [2 * c1, 4 * c1]
        blocks = model.deep_blocks or [1] + [2] * (len(deep) - 1)
        if len(blocks) != len(deep):
            raise ValueError(f"deep_blocks has {len(blocks)} entries, deep_channels {len(deep)}")
        step = 2 ** (len(deep) + 1)
        if grid.num_radial % step or grid.num_directions % step:
            raise ValueError(
                f"the cpu architecture with {len(deep)} deep stages needs num_radial and num_directions "
                f"divisible by {step}, not {grid.num_radial} x {grid.num_directions}"
            )
        self.half = model.stem == "half"
        if self.half:  # the current frame too straight to half resolution, its own weights, c1 wide
            self.current = ScaledEmbedding(scale, c1, stride=2)
            self.frame_embed = ScaledEmbedding(scale, c0, stride=2)
        else:
            self.current = ScaledEmbedding(scale, c0)
            # Every frame, straight to half resolution: a 2x2 stride-2 conv on the statistics.
            self.frame_embed = ScaledEmbedding(scale, c0, stride=2)
        self.sam = (
            StabilityAttention(c0, model.embed_channels, model.num_history, fuse_kernel=1)
            if model.fusion == "sam"
            else None
        )
        self.down1 = nn.Identity() if self.half else PolarConv(c0, c1, stride=2)
        self.merge1 = nn.Sequential(PointwiseConv(c1 + c0, c1), SeparableBlock(c1))
        widths = [c1, *deep]
        self.down = nn.ModuleList(Stage(a, b, n) for a, b, n in zip(widths[:-1], deep, blocks, strict=True))
        self.context = RayContext(deep[-1]) if model.ray_context else nn.Identity()
        # Deepest first: each joins the stage below's output with the skip of the stage above.
        self.up = nn.ModuleList(Up(widths[k + 1], widths[k], widths[k]) for k in reversed(range(len(deep))))
        # The current frame joined back (half: at its c1 channels), a 3x3 head: context for the
        # border's exact cell (half: the 4 pillars of each cell).
        joined = c1 if self.half else c0
        self.up0 = nn.Sequential(nn.Conv2d(c1 + joined, joined, 1), nn.ReLU(inplace=True))
        self.head = nn.Conv2d(joined, 4 if self.half else 1, 3, padding=(1, 0))

    def fused(self, stats: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The frames fused at half resolution (B, C_p, N_r/2, N_phi/2) and the SAM weights
        (B, f, 1, N_r/2, N_phi/2), empty without SAM."""
        return self._fused_planar(stats.permute(0, 1, 4, 2, 3))

    def _fused_planar(self, stats: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        b, frames, s, h, w = stats.shape
        if self.sam is None:
            return self.frame_embed(stats[:, 0]), torch.zeros(0, device=stats.device)
        f_p = self.frame_embed(stats.reshape(b * frames, s, h, w)).reshape(b, frames, -1, h // 2, w // 2)
        return self.sam(f_p)

    def forward(self, stats: torch.Tensor) -> torch.Tensor:
        if self.half:
            return self.forward_planar(stats.permute(0, 1, 4, 2, 3))
        x0 = self.current(stats[:, 0].permute(0, 3, 1, 2))  # full resolution, the current frame only
        history, _ = self.fused(stats)
        y = self.up0(torch.cat([upsample2(self._body(torch.cat([self.down1(x0), history], dim=1))), x0], dim=1))
        return self.head(wrap_directions(y)).squeeze(1).transpose(1, 2)

    def forward_planar(self, stats: torch.Tensor) -> torch.Tensor:
        """The half stem on planar statistics (B, f+1, S, N_r, N_phi), the layout its exported file
        reads (cad_layer.pillar_stats(..., layout="planar")): nothing is transposed at run time."""
        x0 = self.current(stats[:, 0])
        history, _ = self._fused_planar(stats)
        y = self.up0(torch.cat([self._body(torch.cat([x0, history], dim=1)), x0], dim=1))
        return rays_of_blocks(self.head(wrap_directions(y)))

    def _body(self, first: torch.Tensor) -> torch.Tensor:
        """Half resolution in, half resolution out: the stages down, the ray context, the way up."""
        skips = [self.merge1(first)]
        for stage in self.down:
            skips.append(stage(skips[-1]))
        y = self.context(skips[-1])
        for i, up in enumerate(self.up):
            y = up(y, skips[-2 - i])
        return y

    @torch.jit.export
    def attention_weights(self, stats: torch.Tensor) -> torch.Tensor:
        return self.fused(stats)[1]


class PlanarInput(nn.Module):
    """A half-stem network as its file runs it: on planar statistics (B, f+1, S, N_r, N_phi), so
    neither the native core nor the backend transposes them (docs/cpu_realtime.md)."""

    def __init__(self, net: CADNetCPU):
        super().__init__()
        if not net.half:
            raise ValueError("only a network with stem 'half' reads planar statistics")
        self.net = net

    def forward(self, stats: torch.Tensor) -> torch.Tensor:
        return self.net.forward_planar(stats)

    @torch.jit.export
    def attention_weights(self, stats: torch.Tensor) -> torch.Tensor:
        return self.net._fused_planar(stats)[1]
