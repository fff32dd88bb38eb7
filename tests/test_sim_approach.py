"""Head-on routes (cad_train.sim.approach) in a world whose one border is known in closed form."""

import math

import numpy as np
import pytest

from cad_train.common.profiles import UGV
from cad_train.sim.approach import STOP, head_on_path
from cad_train.sim.ground import Ground
from cad_train.sim.objects import Path
from cad_train.sim.world import World

EDGE_X = 5.0  # a bottomless drop beyond x = 5, level floor before it


def cliff_world() -> World:
    ground = Ground.flat(-40.0, -40.0, 40.0, 40.0, material="floor")
    ground.void(EDGE_X, -40.0, 40.0, 40.0, floor=-np.inf)
    return World("cliff", ground, Path(np.array([[-20.0, 0.0], [0.0, 0.0]]), 1.0))


def test_a_head_on_route_faces_the_drop_and_ends_its_stop_distance_before_it():
    world = cliff_world()
    for seed in range(8):
        route = head_on_path(world, UGV, 15.0, 1.5, np.random.default_rng(seed))
        (x0, y0), (x1, y1) = route.waypoints
        heading = math.atan2(y1 - y0, x1 - x0)
        assert math.cos(heading) > 0  # towards the drop, the only border
        to_edge = (EDGE_X - x1) / math.cos(heading)  # along the route, from its end
        assert STOP[0] - 0.05 <= to_edge <= STOP[1] + 0.05
        assert route.length == pytest.approx(math.hypot(x1 - x0, y1 - y0)) and route.length > 1.5 * route.speed
        assert -20.0 <= x0 <= EDGE_X and route.speed == world.ego_path.speed


def test_no_route_where_no_border_is_in_reach():
    world = cliff_world()
    world.ground = Ground.flat(-40.0, -40.0, 40.0, 40.0, material="floor")  # the drop filled in
    assert head_on_path(world, UGV, 15.0, 1.5, np.random.default_rng(0)) is None
