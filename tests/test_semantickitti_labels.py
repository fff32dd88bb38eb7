"""CAD labels from SemanticKITTI classes, on hand-made clouds with known borders."""

import numpy as np

from cad_layer import GridSpec
from cad_train.common.profiles import CAR
from cad_train.data.labels import DYNAMIC, FREE, OTHER, THIN, read_depths
from cad_train.data.semantickitti import frame_labels, label_sequence

GRID = GridSpec()
ROAD, SIDEWALK, CAR_CLASS, POLE, VEGETATION, MOVING_PERSON = 40, 48, 10, 80, 70, 254


def ring(r, z, cls, n=2000, a0=-np.pi, a1=np.pi):
    a = np.linspace(a0, a1, n, endpoint=False)
    return np.column_stack([r * np.cos(a), r * np.sin(a), np.full(n, z)]), np.full(n, cls)


def cloud(*parts):
    points = np.concatenate([p for p, _ in parts])
    classes = np.concatenate([c for _, c in parts])
    return points, classes


def test_road_is_free_and_a_sidewalk_is_a_border():
    road = [ring(r, -1.73, ROAD) for r in np.arange(4, 9, 0.5)]
    points, classes = cloud(*road, ring(9.0, -1.6, SIDEWALK))
    depths, categories = frame_labels(points, classes, np.zeros(len(classes), bool), GRID, CAR)
    np.testing.assert_allclose(depths, 9.0, atol=1e-6)
    assert (categories == OTHER).all()


def test_obstacles_block_in_the_band_only_and_thin_classes_are_thin():
    road = [ring(r, -1.73, ROAD) for r in np.arange(3, 15, 0.5)]
    canopy = ring(6.0, -1.73 + CAR.vehicle_height + 1.0, VEGETATION, a0=-0.3, a1=0.3)  # above the car
    pole = ring(7.0, -1.0, POLE, n=50, a0=1.0, a1=1.1)
    parked = ring(5.0, -1.2, CAR_CLASS, n=200, a0=2.0, a1=2.5)
    points, classes = cloud(*road, canopy, pole, parked)
    depths, categories = frame_labels(points, classes, np.zeros(len(classes), bool), GRID, CAR)
    angles = GRID.direction_angles()
    free_ahead = np.abs(angles) < 0.25
    assert (depths[free_ahead] == GRID.radius).all() and (categories[free_ahead] == FREE).all()
    in_pole = (angles > 1.01) & (angles < 1.09)
    np.testing.assert_allclose(depths[in_pole], 7.0, atol=1e-6)
    assert (categories[in_pole] == THIN).all()
    in_car = (angles > 2.01) & (angles < 2.49)
    assert (categories[in_car] == OTHER).all() and np.allclose(depths[in_car], 5.0)


def test_moving_points_count_in_the_current_frame_as_dynamic():
    road = [ring(r, -1.73, ROAD) for r in np.arange(3, 15, 0.5)]
    person = ring(4.0, -1.0, MOVING_PERSON, n=40, a0=-0.05, a1=0.05)
    points, classes = cloud(*road, person)
    moving = classes >= 252
    depths, categories = frame_labels(points, classes, moving, GRID, CAR)
    ahead = np.argmin(np.abs(GRID.direction_angles()))
    assert categories[ahead] == DYNAMIC and depths[ahead] == 4.0


def test_label_sequence_accumulates_static_points_from_neighbour_frames(tmp_path):
    seq = tmp_path / "sequences" / "00"
    (seq / "velodyne").mkdir(parents=True)
    (seq / "labels").mkdir()
    road = [ring(r, -1.73, ROAD, n=400) for r in np.arange(3, 15, 0.5)]
    wall_far = ring(20.0, -1.0, 50, n=400)  # outside R in frame 0
    poses = []
    for k in range(3):
        parts = [*road] if k < 2 else [*road, wall_far]  # the last frame sees a wall 20 m away...
        points, classes = cloud(*parts)
        np.column_stack([points, np.zeros(len(points))]).astype(np.float32).tofile(seq / "velodyne" / f"{k:06d}.bin")
        classes.astype(np.uint32).tofile(seq / "labels" / f"{k:06d}.label")
        pose = np.eye(4)
        pose[0, 3] = 8.0 * k  # ...from 16 m further on: its far side is 4 m behind frame 0's sensor
        poses.append(pose[:3].reshape(-1))
    np.savetxt(seq / "poses.txt", np.array(poses))
    assert label_sequence(seq, GRID, CAR, window=2) == 3
    depths = read_depths(seq / "cad" / "000000.data", 384)
    behind = 0  # ray 0 points backwards (-pi + half a step)
    assert abs(depths[behind] - 4.0) < 0.01
    assert (read_depths(seq / "cad" / "000002.data", 384) <= GRID.radius).all()


def test_cli_labels_a_sequence_and_records_the_cars_mount(tmp_path):
    from typer.testing import CliRunner

    from cad_train.cli.train import app
    from cad_train.data.kitti import Sequence

    seq = tmp_path / "sequences" / "00"
    (seq / "velodyne").mkdir(parents=True)
    (seq / "labels").mkdir()
    points, classes = cloud(*[ring(r, -1.73, ROAD, n=400) for r in np.arange(3, 15, 0.5)])
    np.column_stack([points, np.zeros(len(points))]).astype(np.float32).tofile(seq / "velodyne" / "000000.bin")
    classes.astype(np.uint32).tofile(seq / "labels" / "000000.label")
    np.savetxt(seq / "poses.txt", np.eye(4)[:3].reshape(1, 12))
    result = CliRunner().invoke(app, ["label", "semantickitti", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert (seq / "cad" / "000000.data").exists() and "wrote sensor_height 1.73" in result.output
    assert Sequence(seq).mount.height == 1.73
