"""History frames in the current frame: the one transform every method and the observability rule share."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def to_current_frame(
    frames: Sequence[np.ndarray], poses: Sequence[np.ndarray], model_frame: np.ndarray | None = None
) -> list[np.ndarray]:
    """Each frame's xyz moved into frames[0]'s sensor frame, and on by `model_frame` when given."""
    inverse = np.linalg.inv(poses[0]) if model_frame is None else np.asarray(model_frame) @ np.linalg.inv(poses[0])
    out = []
    for points, pose in zip(frames, poses, strict=True):
        m = inverse @ pose
        out.append(points[:, :3].astype(np.float64) @ m[:3, :3].T + m[:3, 3])
    return out
