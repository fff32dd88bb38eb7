"""Which borders the frames a model gets can show at all (issue 28: "ground truth that says what can
be known").

A direction's border at depth d is observable when the current frame and its history, moved into
the current frame, hold a return in that direction within OBSERVED_WITHIN of d (a return on the
obstacle's face, the curb, or the ground reaching a drop's edge), and a free direction (d = R) when
the ground is seen out to within FREE_SEEN_FROM of R. Scoring needs a border within 0.5 m
(metrics.CORRECT_WITHIN), so a border with no return within 0.5 m of it cannot be placed from the
frames, whatever the method: a road hidden by the car's own body, the far edge of a pool (water
returns nothing), a curb between two rings of a 16-beam LiDAR.

It is a function of the points and the label alone, so cad-eval computes it for any labelled data,
simulated or real, and training can weigh by it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from cad_layer.outputs import polar
from cad_train.data.frames import to_current_frame

OBSERVED_WITHIN = 0.5  # m either side of the border
FREE_SEEN_FROM = 2.0  # m short of R: a free direction's ground seen at least this far


def observable_directions(
    frames: Sequence[np.ndarray],
    poses: Sequence[np.ndarray],
    depths: np.ndarray,
    radius: float,
    model_frame: np.ndarray | None = None,
    z_range: tuple[float, float] = (-3.0, 3.0),
) -> np.ndarray:
    """Bool per direction of `depths` (the label, m): is its border observable from these frames
    (frames[0] current; poses sensor -> odom; z_range in the model frame, as the pillarizer crops)."""
    n = len(depths)
    moved = to_current_frame(frames, poses, model_frame)
    points = np.concatenate(moved) if moved else np.zeros((0, 3))
    keep = np.isfinite(points).all(axis=1)
    if model_frame is not None:
        keep &= (points[:, 2] >= z_range[0]) & (points[:, 2] <= z_range[1])
    index, ranges = polar(points[keep], n)
    free = depths >= radius - 1e-6
    target = np.where(free, radius, depths)[index]
    near = np.abs(ranges - target) <= OBSERVED_WITHIN
    far_enough = free[index] & (ranges >= radius - FREE_SEEN_FROM)
    seen = np.zeros(n, bool)
    seen[index[near | far_enough]] = True
    return seen
