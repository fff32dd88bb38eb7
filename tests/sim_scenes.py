"""Hand-made worlds with known answers for the simulator tests."""

import numpy as np

from cad_layer import GridSpec
from cad_train.common.profiles import UGV
from cad_train.sim.ground import Ground
from cad_train.sim.objects import Path, Primitive
from cad_train.sim.world import World

GRID = GridSpec()  # 384 directions, R 15 m
ANGLES = GRID.direction_angles()


def empty_world(ground: Ground | None = None) -> World:
    """Flat ground, the ego at the origin facing +x."""
    ground = ground or Ground.flat(-40, -40, 40, 40)
    return World("test", ground, Path(np.array([[0.0, 0.0], [1.0, 0.0]]), 1.0))


def shape(*primitives: Primitive, thin: bool = False, remission: float = 0.3):
    return lambda rng: ("test_object", list(primitives), remission, thin, 0.0)


def box(hx, hy, z0, z1) -> Primitive:
    return Primitive("box", 0.0, 0.0, z0, z1, 50, hx=hx, hy=hy)


def cylinder(radius, z0, z1, semantic=80) -> Primitive:
    return Primitive("cylinder", 0.0, 0.0, z0, z1, semantic, radius=radius)


def pose_of(world: World, vehicle=UGV) -> np.ndarray:
    return world.ego_pose(0.0, vehicle.sensor_height)
