"""The obstacle layer's ROS-free core: history and fallbacks, published arrays, parameters, mailbox."""

import numpy as np
import pytest

from cad_layer.ground import Mount
from cad_layer.model import SHIPPED_MODEL, CADModel
from cad_layer.outputs import (
    FREE,
    OCCUPIED,
    UNKNOWN,
    CellRays,
    border_points,
    grid_cells,
    occupancy,
    ray_angles,
    scan_ranges,
)
from cad_layer.ros.params import NodeParams
from cad_layer.ros.slot import LatestSlot
from cad_layer.runtime import CADRuntime
from cad_train.sim.generate import SequenceConfig, frame_stream
from tests.damaged import damaged_copy

MOUNT = Mount(0.8)  # cad-sim's UGV: the LiDAR 0.8 m above the ground, level


@pytest.fixture(scope="module")
def model():
    return CADModel.load(SHIPPED_MODEL)


@pytest.fixture(scope="module")
def clouds():
    config = SequenceConfig(scenario="street", seed=11, frames=6, sequence="s")
    return [(scan.points, pose) for _, _, pose, scan, _, _ in frame_stream(config)]


def test_history_is_the_consecutive_clouds_newest_first(model, clouds):
    runtime = CADRuntime(model, mount=MOUNT)
    for k, (points, pose) in enumerate(clouds):
        runtime.push(0.1 * k, points, pose)
    frames, poses, stamp, mount = runtime.inputs()
    assert stamp == pytest.approx(0.5) and len(frames) == 5 and mount is MOUNT
    assert frames[0] is clouds[5][0] and frames[4] is clouds[1][0]
    expected, _ = model.infer([c[0] for c in clouds[5:0:-1]], [c[1] for c in clouds[5:0:-1]], Mount(0.8))
    np.testing.assert_array_equal(runtime.predict().depths, expected)


def test_clouds_without_a_pose_fall_back(model, clouds):
    runtime = CADRuntime(model, mount=MOUNT)
    runtime.push(0.0, clouds[0][0], clouds[0][1])
    runtime.push(0.1, clouds[1][0], None)  # a history frame tf could not place: left out
    runtime.push(0.2, clouds[2][0], clouds[2][1])
    frames, *_ = runtime.inputs()
    assert [f is c for f, c in zip(frames, (clouds[2][0], clouds[0][0]), strict=True)] == [True, True]
    runtime.push(0.3, clouds[3][0], None)  # the newest cannot be placed: alone, in its own frame
    frames, poses, *_ = runtime.inputs()
    assert len(frames) == 1 and frames[0] is clouds[3][0] and np.array_equal(poses[0], np.eye(4))
    assert runtime.predict().frames_used == 1


def test_a_time_jump_back_clears_the_history(model, clouds):
    runtime = CADRuntime(model)
    for k in range(3):
        runtime.push(10.0 + k, *clouds[k])
    runtime.push(1.0, *clouds[3])
    assert len(runtime.inputs()[0]) == 1 and runtime.time_jumps == 1


def moved(pose: np.ndarray, dx: float = 0.0, yaw: float = 0.0) -> np.ndarray:
    step = np.eye(4)
    step[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
    step[0, 3] = dx
    return pose @ step


@pytest.mark.parametrize(
    "dx, yaw, cleared",
    [(1.5, 0.0, False), (2.5, 0.0, True), (0.0, 0.3, False), (0.0, np.pi / 2, True), (50.0, 0.0, True)],
)
def test_a_jump_of_odom_clears_the_history_and_motion_does_not(model, clouds, dx, yaw, cleared):
    runtime = CADRuntime(model)  # max_speed 20 m/s, max_yaw_rate 3 rad/s: 2.1 m or 0.35 rad in 0.1 s
    for k in range(3):
        runtime.push(0.1 * k, *clouds[k])
    runtime.push(0.3, clouds[3][0], moved(clouds[2][1], dx, yaw))
    assert len(runtime.inputs()[0]) == (1 if cleared else 4)
    assert runtime.pose_jumps == int(cleared) and runtime.time_jumps == 0
    runtime.push(0.4, clouds[4][0], moved(clouds[2][1], dx, yaw))  # standing still after it: history again
    assert len(runtime.inputs()[0]) == (2 if cleared else 5)


def test_each_cloud_may_bring_its_own_mount_and_none_is_refused(model, clouds):
    runtime = CADRuntime(model)
    runtime.push(0.0, *clouds[0])
    with pytest.raises(ValueError, match="no sensor height"):
        runtime.predict()
    tilted = Mount(0.8, pitch_deg=3.0)
    runtime.push(0.1, *clouds[1], tilted)
    assert runtime.inputs().mount is tilted
    expected, _ = model.infer([clouds[1][0], clouds[0][0]], [clouds[1][1], clouds[0][1]], tilted)
    np.testing.assert_array_equal(runtime.predict().depths, expected)


def test_num_history_is_bounded_by_the_model(model):
    assert CADRuntime(model, 2).num_history == 2
    with pytest.raises(ValueError, match="within 0..4"):
        CADRuntime(model, 5)
    with pytest.raises(ValueError, match="no cloud"):
        CADRuntime(model).inputs()


def test_scan_ranges_follow_rep_117():
    depths = np.array([3.0, 15.0, 7.0, 15.0])
    known = np.array([True, True, False, True])
    with_inf = scan_ranges(depths, known, 15.0, use_inf=True)
    assert with_inf.dtype == np.float32
    assert with_inf[0] == 3.0 and np.isinf(with_inf[1]) and np.isnan(with_inf[2]) and np.isinf(with_inf[3])
    assert scan_ranges(depths, known, 15.0, use_inf=False)[1] == 15.0
    angles = ray_angles(4)
    assert angles[0] == pytest.approx(-np.pi + np.pi / 4) and np.diff(angles) == pytest.approx([np.pi / 2] * 3)


def test_occupancy_is_free_before_the_border_occupied_after_and_unknown_beyond_r():
    # 4 rays: ray j covers [-180 + 90 j, -90 + 90 j) degrees
    depths = np.array([4.0, 10.0, 10.0, 10.0])  # ray 0 blocked at 4 m
    known = np.array([True, True, True, False])  # ray 3 untrusted
    cells = {
        (-2.0, -2.0): FREE,  # ray 0, r 2.8 < 4
        (-3.5, -3.5): OCCUPIED,  # ray 0, r 4.9: beyond the border
        (20.0, -0.1): UNKNOWN,  # beyond R
        (-3.0, 3.0): UNKNOWN,  # ray 3: untrusted
        (3.0, 3.0): FREE,  # ray 2, free to R
        (0.5, -9.0): FREE,  # ray 1, r 9.01 < R
    }
    out = occupancy(depths, known, 10.0, np.array(list(cells)))
    assert out.tolist() == list(cells.values())
    rays = CellRays(np.array(list(cells)), 4)  # precomputed once: the same raster
    assert occupancy(depths, known, 10.0, rays).tolist() == list(cells.values())
    with pytest.raises(ValueError, match="indexed for 4 rays"):
        occupancy(np.full(8, 10.0), np.ones(8, bool), 10.0, rays)


def test_grid_cells_are_centred_on_the_origin():
    cells, corner = grid_cells(2.0, 0.5)
    assert cells.shape == (4, 4, 2) and corner == -1.0
    assert cells[0, 0].tolist() == [-0.75, -0.75] and cells[0, 3].tolist() == [0.75, -0.75]  # row = y


def test_border_points_leave_out_free_and_untrusted_rays():
    depths = np.array([2.0, 15.0, 3.0, 4.0])
    xy = border_points(depths, np.array([True, True, True, False]), 15.0)
    angles = ray_angles(4)
    np.testing.assert_allclose(
        xy, [[2 * np.cos(angles[0]), 2 * np.sin(angles[0])], [3 * np.cos(angles[2]), 3 * np.sin(angles[2])]]
    )


def test_node_params_are_read_once_with_defaults_and_validated():
    asked = []

    def get_param(name, default):
        asked.append(name)
        return {"~min_confidence": 0.3, "~use_inf": False}.get(name, default)

    params = NodeParams.read(get_param)
    assert params.min_confidence == 0.3 and params.use_inf is False and params.odom_frame == "odom"
    assert sorted(asked) == sorted(f"~{k}" for k in NodeParams.model_fields)
    with pytest.raises(ValueError, match="min_confidence"):
        NodeParams.read(lambda name, default: 2.0 if name == "~min_confidence" else default)


def test_the_mailbox_keeps_only_the_newest_and_counts_drops():
    slot = LatestSlot()
    assert slot.take(timeout=0.01) is None
    for k in range(3):
        slot.put(k)
    item, received = slot.take(timeout=0.01)
    assert item == 2 and slot.dropped == 2 and slot.received == 3 and received > 0
    assert slot.take(timeout=0.01) is None


def test_the_runtime_crops_the_robots_own_returns_once_on_arrival(model, clouds):
    box = (1.0, 1.0, 1.0, 1.0)
    runtime = CADRuntime(model, mount=MOUNT, ego_box=box)
    body = np.array([[0.5, 0.2, -0.3, 0.1], [-0.8, -0.9, -0.6, 0.1]], np.float32)  # on the robot's deck
    runtime.push(0.0, np.vstack([clouds[0][0], body]), clouds[0][1])
    stored = runtime.inputs().frames[0]
    assert len(stored) == len(clouds[0][0]) - int(
        ((np.abs(clouds[0][0][:, 0]) <= 1.0) & (np.abs(clouds[0][0][:, 1]) <= 1.0) & (clouds[0][0][:, 2] < 0)).sum()
    )
    expected, _ = model.infer([clouds[0][0]], [clouds[0][1]], Mount(0.8), ego_box=box)
    np.testing.assert_array_equal(runtime.predict().depths, expected)


def test_a_damaged_model_file_refuses_to_load_with_the_reason(tmp_path):
    path, entry = damaged_copy(SHIPPED_MODEL, tmp_path / "damaged.pt", "damaged")
    with pytest.raises(ValueError, match=rf"{entry} fails its CRC-32 check"):
        CADModel.load(path)
    for how in ("truncated", "empty"):
        with pytest.raises(ValueError, match="not a TorchScript CAD model"):
            CADModel.load(damaged_copy(SHIPPED_MODEL, tmp_path / f"{how}.pt", how)[0])


def test_clouds_in_another_frame_or_without_a_finite_point_are_refused_with_their_counter(model):
    runtime = CADRuntime(model, sensor_frame="lidar")
    assert runtime.refuse_frame("lidar") is None
    assert runtime.refuse_frame("camera") == ("wrong_frame", "a cloud in frame 'camera' (expected lidar)")
    assert CADRuntime(model).refuse_frame("") == ("wrong_frame", "a cloud in frame '' (expected a named frame)")
    assert CADRuntime(model).refuse_frame("camera") is None
    nan = np.full((3, 4), np.nan, np.float32)
    assert runtime.refuse_points(nan).counter == "empty" and "(3 points)" in runtime.refuse_points(nan).reason
    assert runtime.refuse_points(np.zeros((0, 4), np.float32)).counter == "empty"
    nan[1, :3] = 1.0  # one finite point is a cloud
    assert runtime.refuse_points(nan) is None


def test_push_gives_the_period_since_the_previous_cloud(model, clouds):
    runtime = CADRuntime(model)
    assert runtime.push(10.0, *clouds[0]) == 0.0
    assert runtime.push(10.1, *clouds[1]) == pytest.approx(0.1)
    assert runtime.jumped_back(5.0) and not runtime.jumped_back(10.2)
    assert runtime.push(5.0, *clouds[2]) == 0.0 and runtime.time_jumps == 1


def test_a_level_mount_can_be_given_by_its_height_alone(model, clouds):
    """infer(..., sensor_height=h) is infer(..., Mount(h)): the short form for a level LiDAR."""
    frames, poses = [clouds[1][0], clouds[0][0]], [clouds[1][1], clouds[0][1]]
    by_height, _ = model.infer(frames, poses, sensor_height=0.8)
    by_mount, _ = model.infer(frames, poses, Mount(0.8))
    np.testing.assert_array_equal(by_height, by_mount)
    with pytest.raises(ValueError, match="height above the ground"):
        model.infer(frames, poses, sensor_height=-1.0)
