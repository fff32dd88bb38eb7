"""Walkers that do not walk through the ego (cad_train.sim.walkers), on lanes whose meeting with
the ego is known in closed form, and in a corridor recording where one did."""

import math

import numpy as np
import pytest

from cad_train.sim import objects as ob
from cad_train.sim.generate import SequenceConfig, frame_stream
from cad_train.sim.lidar import SensorEffects
from cad_train.sim.objects import Path
from cad_train.sim.walkers import SHIFT_STEP, keep_clear_of_ego
from tests.sim_scenes import empty_world

TIMES = np.arange(0.0, 5.0, 0.1)


def _ego_world():
    world = empty_world()
    world.ego_path = Path(np.array([[0.0, 0.0], [20.0, 0.0]]), 1.0)  # x = t
    return world


def _walker(world, a, b, speed, phase, factory=ob.pedestrian):
    path = Path(np.array([a, b], np.float64), speed)
    path.phase = phase
    return world.add(factory, np.random.default_rng(0), 0.0, 0.0, 0.0, path)


def _nearest(world, obj):
    return min(math.hypot(*(np.array(obj.pose_at(t)[:2]) - world.ego_pose(t, 0.8)[:2, 3])) for t in TIMES)


def test_a_walker_crossing_the_egos_path_as_it_passes_crosses_earlier_or_later():
    world = _ego_world()
    crossing = _walker(world, (3.0, -5.0), (3.0, 5.0), 1.0, 2.0)  # at (3, 0) at t = 3, when the ego is there
    far = _walker(world, (3.0, 8.0), (9.0, 8.0), 1.2, 0.0)
    assert _nearest(world, crossing) < 0.1
    assert keep_clear_of_ego(world, TIMES, 0.8, 1.0) == 1
    assert world.objects == [crossing, far] and far.path.phase == 0.0
    assert _nearest(world, crossing) >= 1.0
    shift = crossing.path.phase - 2.0
    assert shift != 0 and math.isclose(shift / (1.0 * SHIFT_STEP), round(shift / SHIFT_STEP))  # whole steps
    assert abs(shift) <= 3.0  # the smallest that clears: about the ego's reach either side
    xs = [crossing.pose_at(t)[0] for t in TIMES]
    assert max(xs) == min(xs) == 3.0  # still on its lane


def test_a_walker_pinned_to_the_egos_own_lane_leaves():
    world = _ego_world()
    _walker(world, (0.0, 0.2), (5.0, 0.2), 1.0, 0.0)  # back and forth along the ego's first 5 m
    _walker(world, (0.0, 0.0), (20.0, 0.0), 1.0, 1.0, ob.car)  # cars are not walkers: untouched
    assert keep_clear_of_ego(world, TIMES, 0.8, 1.0) == 1
    assert [o.name for o in world.objects] == ["car"]


def test_no_frame_of_the_corridor_recording_has_a_person_inside_the_robot():
    """The labeller's VLP-16 corridor recording (seed 3): frames 30-35 had a walker inside the robot
    and the truth at 0 m all round."""
    config = SequenceConfig(scenario="indoor_corridor", seed=3, frames=40, sensor="vlp16", sequence="s")
    inside = {"off": 0, "on": 0}
    for name, effects in (("off", SensorEffects()), ("on", SensorEffects(walkers_keep_clear=True))):
        for *_, depths, _ in frame_stream(config.model_copy(update={"effects": effects})):
            inside[name] += int(np.mean(depths < 0.3) > 0.5)
    assert inside["off"] >= 5 and inside["on"] == 0


@pytest.mark.parametrize("fix", ["walkers_keep_clear", "objects_on_the_ground", "objects_off_the_path"])
def test_the_training_stream_takes_a_walker_fix_and_the_validation_stream_stays_as_drawn(monkeypatch, fix):
    """Each fix to the walkers (and, with objects on the ground, the walls) of cad_train.sim.walkers
    and cad_train.sim.grounded, and to the objects on the ego's path (cad_train.sim.path_objects):
    on in the run's training worlds, off in its validation worlds and in a run that does not set it
    (older runs keep their worlds)."""
    from cad_layer import GridSpec
    from cad_train.training.long_run import stream as stream_module
    from cad_train.training.long_run.run import RunSettings

    seen = []

    def capture(config, world=None):
        seen.append(config.effects)
        return iter(())

    monkeypatch.setattr(stream_module, "frame_stream", capture)
    grid = GridSpec(num_radial=16, num_directions=32)
    spec = stream_module.StreamSpec(run_seed=0, grid=grid, num_history=1, **{fix: True})
    assert spec.world_samples(3, stream=0) == [] and spec.world_samples(3, stream=1) == []
    assert getattr(seen[0], fix) and not getattr(seen[1], fix)  # validation worlds stay as drawn
    plain = stream_module.StreamSpec(run_seed=0, grid=grid, num_history=1)
    assert plain.world_samples(3, stream=0) == [] and not getattr(seen[2], fix)
    assert RunSettings.model_fields[fix].default is False
