"""The rows of objects a robot drives at (cad_train.evaluation.facing), against models whose answers
are known in closed form."""

import math

import numpy as np

from cad_layer import GridSpec
from cad_train.evaluation.facing import facing_rows


class PlaneModel:
    """Its border: the plane x = `face` (m ahead of the newest pose) in the forward directions, free beyond
    `half` m to either side: a bar 1.5 m to either side, seen exactly, when face is its near side."""

    grid, num_frames = GridSpec(radius=15.0, num_radial=128, num_directions=96), 3

    def __init__(self, face):
        self.face = face

    def infer(self, frames, poses, mount):
        assert poses[0][0, 3] == 0.0 and poses[1][0, 3] < 0.0  # newest first, the robot closing in
        a = self.grid.direction_angles()
        depth = np.where(np.cos(a) > 0, self.face(a) / np.maximum(np.cos(a), 1e-6), self.grid.radius)
        depth = np.where(np.abs(np.tan(a)) * self.face(a) <= 1.5, depth, self.grid.radius)
        return np.minimum(depth, self.grid.radius), np.full(len(a), 0.5)


def test_a_model_that_sees_the_bar_exactly_is_right_in_every_direction_it_blocks():
    for distance in (3.0, 2.0):
        (row,) = facing_rows(PlaneModel(lambda a, d=distance: np.full(len(a), d - 0.03)), seeds=(0,),
                             distances=(distance,), names=("bar 0.7 m",))  # fmt: skip
        assert row.within == 1.0
        wide = 2 * math.degrees(math.atan(1.5 / (distance - 0.03))) / 3.75  # the bar's directions at 96
        assert wide - 1 <= row.directions <= wide + 3  # and its two posts' edges


def test_a_model_that_misses_the_bar_or_stops_short_scores_nothing():
    free = facing_rows(PlaneModel(lambda a: np.full(len(a), 20.0)), seeds=(0,), distances=(2.0,))
    assert [r.name for r in free] == ["bar 0.5 m", "bar 0.7 m", "bar 0.9 m", "table"]
    assert all(r.within == 0.0 and r.directions > 0 for r in free)
    short = facing_rows(PlaneModel(lambda a: np.full(len(a), 1.2)), seeds=(0,), distances=(2.0,), names=("bar 0.5 m",))
    assert short[0].within == 0.0  # 0.77 m / cos short of the bar in each of its directions
