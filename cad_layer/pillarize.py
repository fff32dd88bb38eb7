"""Multi-frame polar pillarization: the typed front of the native core.

Feature layout (columns of ``PillarizedFrames.features``), all in the model frame (the current
sensor frame moved by ``model_frame``: for CAD models the levelled ground below the LiDAR):

====== ===========================================================
x y z  point position after moving the frame into the current one
intensity  the LiDAR intensity as given (no scaling)
range  horizontal distance r = hypot(x, y) from the sensor axis
dx dy  offset from the pillar centre (r_c cos phi_c, r_c sin phi_c)
dr     r - r_c, with r_c = (i + 0.5) * dr the pillar's centre radius
====== ===========================================================

``pillar_stats`` reduces the same kept points to per-pillar statistics (``STAT_NAMES``, the input of
the CPU-first model): a dense (f+1, N_r, N_phi, len(STAT_NAMES)) float32 array (channels last,
the layout the network's convolutions run fastest in), empty pillars 0.

====== ===========================================================
log_count       log(1 + points in the pillar)
z_max z_min     highest and lowest z (m, model frame)
z_mean z_std    mean and population standard deviation of z
dr_mean         mean of (r - r_c) in radial steps, in [-0.5, 0.5)
intensity_mean  mean intensity as given
====== ===========================================================

``pillar_index`` is ``(frame * num_radial + i) * num_directions + j`` and points come frame-major
(current frame first), so ``scatter_reduce(..., reduce="amax")`` into a tensor of
``(f + 1) * num_radial * num_directions`` rows gives F_p of shape (f+1, C_p, N_r, N_phi).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from cad_layer import _native
from cad_layer.grid import GridSpec

FEATURE_NAMES: tuple[str, ...] = tuple(_native.FEATURE_NAMES)
STAT_NAMES: tuple[str, ...] = tuple(_native.STAT_NAMES)


@dataclass(frozen=True)
class PillarizedFrames:
    """Points kept by the pillarizer with their features and sector pillars."""

    features: np.ndarray  # (M, len(FEATURE_NAMES)) float32
    pillar_index: np.ndarray  # (M,) int64, frame-major
    frame_counts: np.ndarray  # (f + 1,) int64, points kept per frame
    grid: GridSpec

    @property
    def num_frames(self) -> int:
        return len(self.frame_counts)

    @property
    def num_pillars(self) -> int:
        """Rows of the dense pillar tensor the indices address: (f + 1) * N_r * N_phi."""
        return self.num_frames * self.grid.num_radial * self.grid.num_directions


def pillarize(
    frames: Sequence[np.ndarray],
    poses: Sequence[np.ndarray] | np.ndarray,
    grid: GridSpec,
    model_frame: np.ndarray | None = None,
) -> PillarizedFrames:
    """Pillarize the current frame ``frames[0]`` and its history ``frames[1:]``.

    ``frames[k]`` is an (N_k, 4) float32 array (x, y, z, intensity) in its own sensor frame and
    ``poses[k]`` its 4x4 sensor -> odom pose. ``model_frame`` (rigid 4x4, current sensor -> the
    model's frame, see cad_layer.ground) moves the points on; None keeps the current sensor frame.
    Non-finite points and points outside the cylinder are dropped. Raises ValueError on bad input.
    """
    points, pose_list, target = _native_args(frames, poses, model_frame)
    features, index, counts = _native._pillarize(points, pose_list, grid.native, target)
    return PillarizedFrames(features, index, counts, grid)


STATS_LAYOUTS = ("channels_last", "planar")


def pillar_stats(
    frames: Sequence[np.ndarray],
    poses: Sequence[np.ndarray] | np.ndarray,
    grid: GridSpec,
    model_frame: np.ndarray | None = None,
    layout: str = "channels_last",
) -> np.ndarray:
    """The points `pillarize` keeps, as per-pillar statistics, float32, frame-major (current frame
    first): (f+1, N_r, N_phi, len(STAT_NAMES)) channels last, or with `layout` "planar"
    (f+1, len(STAT_NAMES), N_r, N_phi), the same values as a convolution reads them. Same arguments
    and errors as `pillarize`."""
    if layout not in STATS_LAYOUTS:
        raise ValueError(f"layout must be one of {', '.join(STATS_LAYOUTS)}, got {layout!r}")
    points, pose_list, target = _native_args(frames, poses, model_frame)
    values, _ = _native._pillar_stats(points, pose_list, grid.native, target, layout == "planar")
    return values


def _native_args(frames, poses, model_frame) -> tuple[list[np.ndarray], list[np.ndarray], np.ndarray]:
    """What the binding can take. The checks themselves (float32, (N, 4), rigid 4x4 poses, as many
    poses as frames) are the native side's, once, with the frame named in the error."""
    if isinstance(frames, np.ndarray):
        raise ValueError("pillarize: frames must be a sequence of (N, 4) arrays, one per frame")
    points = [_as_points(frame, k) for k, frame in enumerate(frames)]
    pose_list = [np.asarray(pose) for pose in poses]
    target = np.eye(4) if model_frame is None else np.asarray(model_frame)
    return points, pose_list, target


def _as_points(frame: object, k: int) -> np.ndarray:
    """A C-contiguous view of an array (no dtype conversion: a float64 cloud is a caller bug the
    native side reports)."""
    if not isinstance(frame, np.ndarray):
        raise ValueError(f"frame {k}: points must be a numpy array, got {type(frame).__name__}")
    return np.ascontiguousarray(frame)
