"""The model shipped in models/: its targets on committed real scans, on unseen synthetic worlds at
every mount, and (where ../shared has it) on the labelled SemanticKITTI scan."""

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from cad_layer.ground import Mount
from cad_layer.model import SHIPPED_MODEL, CADModel
from cad_train.evaluation.mounts import MOUNT_ROWS, mount_accuracy
from cad_train.evaluation.real import read_scan
from cad_train.sim.generate import SequenceConfig, frame_stream

SHIPPED = SHIPPED_MODEL
REAL = Path(__file__).parent / "data" / "real"
KITTI = Path(__file__).parents[1] / ".." / "shared" / "data" / "semantickitti_sample" / "000000.bin"
OPEN_STREETS = ["ouster_os1_128_street", "ouster_os1_32", "velodyne_vls128"]
# The VLS-128's car reaches 1.05 m left and 1.9 m right of its LiDAR; in one frame its side reads as
# an obstacle 1.97 m away (docs/real_sensors.md): the node's ego_box crops it, as a user sets it.
EGO_BOX = {"velodyne_vls128": (3.0, 3.0, 1.2, 2.1)}
# the shipped model: 0.785-0.98 over these mounts on this street (2.2 m lowest; docs/training.md, stop 46)
MOUNT_ACCURACY = 0.75
# SemanticKITTI read geometrically (scorecard.kitti_gates): the share of directions whose border lies
# more than 0.5 m beyond the first physical object; the target is 2%. The semantic road-border
# labels are reported only: a UGV drives over flush curbs (docs/training.md, "The ship rule"). Measured
# 3.7% (the models shipped before: 8.1%, 12.5%).
KITTI_BEYOND = 6.0
# on the three OS1-128 street frames labelled with cad-label (docs/labelling.md): measured 89.2% (before: 84.9%, 78.0%)
LABELLED_REAL = REAL / "ouster_os1_128_street"
REAL_ACCURACY = 0.85


@pytest.fixture(scope="module")
def model():
    return CADModel.load(SHIPPED)


def test_shipped_model_works_in_the_ground_frame(model):
    assert model.meta.input_frame == "ground" and model.meta.use_intensity is False
    assert model.num_frames == 5 and model.meta.preset == "cpu-rt-half"
    assert model.meta.training_data["run"] == "cpu_rt_half" and model.meta.decode_quantile == pytest.approx(
        1 / 3, abs=1e-3
    )
    assert (model.grid.num_radial, model.grid.num_directions, model.grid.radius) == (128, 384, 15.0)  # the paper's grid


@pytest.mark.parametrize("street", OPEN_STREETS)
def test_shipped_model_leaves_an_open_real_street_open(model, street):
    """The issue's target: at most 10% of the directions blocked within 2 m (a robot can move)."""
    scan = read_scan(sorted((REAL / street).glob("*.bin"))[-1], model.num_frames - 1)
    depths, _ = model.infer(scan.frames, scan.poses, scan.mount, ego_box=EGO_BOX.get(street))
    assert (depths < 2.0).mean() <= 0.10


@pytest.mark.parametrize("height, roll, pitch", [(0.3, 0, 0), (1.2, 3.0, -5.0), (2.2, -5.0, 2.0)])
def test_the_same_cloud_at_another_mount_gives_the_same_borders(model, height, roll, pitch):
    """The ground frame makes the model blind to the mount: one VLP-16 cloud taken 0.8 m above the
    ground, moved to another height and tilt, with that mount given, gives the same depths."""
    config = SequenceConfig(scenario="street", seed=999, frames=1, sensor="vlp16", vehicle="ugv")
    _, _, _, scan, _, _ = next(frame_stream(config))
    reference, _ = model.infer([scan.points], [np.eye(4)], Mount(0.8))
    mount = Mount(height, roll_deg=roll, pitch_deg=pitch)
    # ground <- level 0.8 m mount, then sensor <- ground of the other mount
    move = np.linalg.inv(mount.model_frame()) @ Mount(0.8).model_frame()
    moved = scan.points.copy()
    moved[:, :3] = (scan.points[:, :3].astype(np.float64) @ move[:3, :3].T + move[:3, 3]).astype(np.float32)
    depths, _ = model.infer([moved], [np.eye(4)], mount)
    assert (np.abs(depths - reference) < 1e-6).mean() >= 0.99  # float rounding may move a point across a bin


@pytest.mark.parametrize("row", MOUNT_ROWS, ids=lambda r: r.name)
def test_shipped_model_finds_the_borders_from_every_mount(model, row):
    """One unseen street seen by an OS1-64 from 0.3 m to a 2.2 m mast and tilted by 5 degrees
    (cad_train.evaluation.mounts); the scorecard gates the worst of these rows."""
    assert mount_accuracy(model, row) >= MOUNT_ACCURACY


@pytest.mark.skipif(not KITTI.exists(), reason="../shared/data/semantickitti_sample is not here")
def test_shipped_model_on_the_labelled_real_kitti_scan():
    from cad_train.methods.registry import CADMethod
    from cad_train.reports.scorecard import kitti_gates

    assert kitti_gates(CADMethod(SHIPPED), KITTI)["kitti_beyond"] <= KITTI_BEYOND


def test_shipped_model_on_the_real_frames_labelled_with_cad_label():
    from cad_train.data.kitti import find_sequences
    from cad_train.evaluation.runner import evaluate
    from cad_train.methods.registry import CADMethod

    (sequence,) = find_sequences(LABELLED_REAL)
    assert all(sequence.has_label(i) for i in range(len(sequence)))
    result = evaluate(CADMethod(SHIPPED), [(sequence, list(range(len(sequence))))])
    assert result.scores["frames"] == 3 and result.scores["total_accuracy"] >= REAL_ACCURACY


def test_shipped_model_keeps_a_stairwell_inside_the_vlp16s_blind_ring(model):
    """The navigation fine-tune's point: 3 m from the edge a VLP-16 0.8 m up has no return from
    the floor before it, yet the border stays at the edge (the model before it said free to 15 m)."""
    from cad_train.nav.blind_zone import blind_zone_rows

    (far, near) = blind_zone_rows(model, distances=(5.0, 3.0))
    assert far.within >= 0.5 and near.within >= 0.8 and abs(near.model_median - near.truth_median) < 0.5


@pytest.mark.ros
def test_demo_plays_a_bag_through_the_node_and_leaves_no_process_behind(tmp_path):
    from cad_train.reports.demo import run

    row = run(tmp_path, frames=8, seed=3, model_path=SHIPPED, rate=0.5)
    report = (tmp_path / "report.md").read_text()
    assert "| cad_costmap_node |" in report and "| height-band |" in report
    assert 0 <= row["total_accuracy"] <= 1 and row["frames"] >= 1
    # every cloud, but the first may race the subscriber's connection to rosbag play on a busy machine
    assert int(row["node"]["received"]) >= 7
    assert (tmp_path / "frame.png").read_bytes()[:4] == b"\x89PNG"
    children = subprocess.run(["pgrep", "-P", str(os.getpid())], capture_output=True, text=True).stdout.split()
    assert children == []
