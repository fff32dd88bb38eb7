"""Observable borders on analytic scenes (cad_train.data.observability), and their scores."""

import numpy as np
import pytest

from cad_layer.grid import ray_angles
from cad_train.data.metrics import MetricAccumulator
from cad_train.data.observability import observable_directions

N, R = 64, 15.0
ANGLES = ray_angles(N)


def ring(radius: float, rays=None, z: float = 0.0) -> np.ndarray:
    """One point per ray (all, or `rays`) at `radius` m, on the rays' centres."""
    rays = np.arange(N) if rays is None else np.asarray(rays)
    a = ANGLES[rays]
    return np.stack([radius * np.cos(a), radius * np.sin(a), np.full(len(a), z), np.zeros(len(a))], 1).astype(
        np.float32
    )


def test_a_border_with_a_return_within_half_a_metre_is_observable_and_one_without_is_not():
    depths = np.full(N, 6.0)
    cloud = np.concatenate([ring(6.2, range(0, 10)), ring(3.0, range(10, 20)), ring(6.6, range(20, 30))])
    seen = observable_directions([cloud], [np.eye(4)], depths, R)
    assert seen[:10].all()  # the wall's face, 0.2 m beyond the border's entry
    assert not seen[10:20].any()  # only ground 3 m short of it: where the border lies is not shown
    assert not seen[20:30].any()  # 0.6 m beyond: not within 0.5 m
    assert not seen[30:].any()  # no return at all (a body hides the road, a pool returns nothing)


def test_free_directions_need_the_ground_seen_near_the_radius():
    depths = np.full(N, R)
    cloud = np.concatenate([ring(13.5, range(0, 32)), ring(9.0, range(32, 64))])
    seen = observable_directions([cloud], [np.eye(4)], depths, R)
    assert seen[:32].all() and not seen[32:].any()


def test_history_frames_moved_into_the_current_frame_count():
    # the border at 5 m ahead was seen 1 m further back, 6 m ahead of the older pose
    depths = np.full(N, R)
    depths[N // 2] = 5.0  # ray N/2 points just left of +x
    before = ring(6.0, [N // 2])
    old_pose = np.eye(4)
    old_pose[0, 3] = -1.0
    now = np.zeros((0, 4), np.float32)
    assert not observable_directions([now], [np.eye(4)], depths, R)[N // 2]
    assert observable_directions([now, before], [np.eye(4), old_pose], depths, R)[N // 2]


def test_points_outside_the_models_height_range_do_not_count():
    depths = np.full(N, 6.0)
    model_frame = np.eye(4)
    model_frame[2, 3] = 1.0  # the ground 1 m below the sensor
    high = ring(6.0, z=2.5)  # 3.5 m above the ground: cropped as the pillarizer crops
    assert not observable_directions([high], [np.eye(4)], depths, R, model_frame).any()
    assert observable_directions([ring(6.0, z=-1.0)], [np.eye(4)], depths, R, model_frame).all()


def test_nan_points_are_ignored():
    cloud = ring(6.0)
    cloud[::2, 0] = np.nan
    seen = observable_directions([cloud], [np.eye(4)], np.full(N, 6.0), R)
    assert seen[1::2].all() and not seen[::2].any()


def test_scores_on_observable_directions_beside_all():
    m = MetricAccumulator()
    truth = np.array([5.0, 5.0, 5.0, 5.0])
    m.add(np.array([5.1, 6.0, 5.2, 8.0]), truth, np.zeros(4, np.uint8), observable=np.array([1, 0, 1, 0], bool))
    s = m.summary()
    assert s["total_accuracy"] == 0.5 and s["observable_accuracy"] == 1.0 and s["observable_share"] == 0.5
    assert s["observable_mae"] == pytest.approx(0.15) and s["observable_count"] == 2
    with pytest.raises(ValueError, match="every frame or for none"):
        m.add(truth, truth, np.zeros(4, np.uint8))
