"""Where a dataset's LiDAR height comes from: cad-sim metadata, sensor.yaml, the override, and errors."""

import json

import numpy as np
import pytest

from cad_layer.ground import Mount
from cad_train.data.kitti import Sequence, find_sequences


def sequence_folder(root, meta=None, sensor_yaml=None):
    folder = root / "sequences" / "00"
    (folder / "velodyne").mkdir(parents=True)
    np.zeros((3, 4), "<f4").tofile(folder / "velodyne" / "000000.bin")
    np.savetxt(folder / "poses.txt", np.eye(4)[:3].reshape(1, 12))
    if meta is not None:
        (folder / "cad").mkdir()
        (folder / "cad" / "meta.json").write_text(json.dumps(meta))
    if sensor_yaml is not None:
        (folder / "sensor.yaml").write_text(sensor_yaml)
    return folder


def test_sensor_yaml_gives_height_and_tilt(tmp_path):
    seq = Sequence(sequence_folder(tmp_path, sensor_yaml="sensor_height: 1.73\npitch_deg: 2.0\n"))
    assert seq.mount.as_mapping() == {"sensor_height": 1.73, "roll_deg": 0.0, "pitch_deg": 2.0}
    np.testing.assert_allclose(seq.model_frame, Mount(1.73, pitch_deg=2.0).model_frame())


def test_cad_sim_metadata_gives_the_mount_and_v1_sets_their_vehicle_height(tmp_path):
    v2 = {"format": "cad-sim/1", "mount": {"sensor_height": 2.0, "roll_deg": 1.0, "pitch_deg": -1.0}}
    assert Sequence(sequence_folder(tmp_path / "a", v2)).mount.roll_deg == 1.0
    v1 = {"format": "cad-sim/1", "vehicle": {"sensor_height": 0.8}}
    assert Sequence(sequence_folder(tmp_path / "b", v1)).mount.height == 0.8


def test_the_override_wins_and_keeps_the_known_tilt(tmp_path):
    folder = sequence_folder(tmp_path, sensor_yaml="sensor_height: 1.73\nroll_deg: 3.0\n")
    (seq,) = find_sequences(tmp_path, sensor_height=1.5)
    assert seq.mount.as_mapping() == {"sensor_height": 1.5, "roll_deg": 3.0, "pitch_deg": 0.0} and seq.path == folder


def test_contradicting_missing_and_impossible_heights_are_refused(tmp_path):
    meta = {"format": "cad-sim/1", "mount": {"sensor_height": 0.8}}
    both = Sequence(sequence_folder(tmp_path / "a", meta, "sensor_height: 1.73\n"))
    with pytest.raises(ValueError, match="contradicting sensor heights"):
        both.model_frame  # noqa: B018
    bag_meta = {"source": "run.bag", "vehicle": {"sensor_height": 0.8}}  # a vehicle profile is no mount
    with pytest.raises(ValueError, match="no sensor height known"):
        Sequence(sequence_folder(tmp_path / "b", bag_meta)).model_frame  # noqa: B018
    with pytest.raises(ValueError, match="needs `sensor_height"):
        Sequence(sequence_folder(tmp_path / "c", sensor_yaml="height: 1.7\n")).mount  # noqa: B018
    with pytest.raises(ValueError, match="--sensor-height must be"):
        find_sequences(tmp_path / "a", sensor_height=-1.0)
