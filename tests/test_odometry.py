"""KISS-ICP odometry for recordings without poses (cad_train.label.odometry, `cad-train autolabel
--poses`): a scene with known motion, the real OS1-128 frames, failures that say where, and the
command choosing its pose source."""

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from rosbags.rosbag1 import Reader, Writer
from scipy.spatial.transform import Rotation

from cad_layer.ground import Mount
from cad_train.data.kitti import Sequence
from cad_train.label.odometry import OdometryError, check_step, lidar_odometry, recording_odometry
from cad_train.sim.generate import SequenceConfig, generate_sequence

CLI = [sys.executable, "-m", "cad_train"]
REAL = Path(__file__).resolve().parents[2] / "shared" / "data" / "real_unlabelled" / "ouster_os1_128_street"
HEIGHT = 0.8


def structured_world(rng: np.random.Generator) -> np.ndarray:
    """Ground, 60 poles and 12 walls at random places and headings within 25 m: structure in every
    direction, so no direction of travel is unobservable (unlike a straight simulated street). The
    ground points lie at random: a regular grid aliases the motion (0.3 m read as 0.05 m on a
    0.25 m grid)."""
    parts = [np.column_stack([rng.uniform(-30, 30, (60_000, 2)), np.zeros(60_000)])]
    for x, y in rng.uniform(-25, 25, (60, 2)):
        angle, z = np.meshgrid(np.linspace(0, 2 * np.pi, 16, endpoint=False), np.arange(0.0, 3.0, 0.1))
        parts.append(np.stack([x + 0.15 * np.cos(angle.ravel()), y + 0.15 * np.sin(angle.ravel()), z.ravel()], 1))
    for x, y, heading in zip(*rng.uniform(-25, 25, (2, 12)), rng.uniform(0, np.pi, 12), strict=True):
        along, z = np.meshgrid(np.arange(-3.0, 3.0, 0.1), np.arange(0.0, 2.0, 0.1))
        parts.append(np.stack([x + along.ravel() * np.cos(heading), y + along.ravel() * np.sin(heading), z.ravel()], 1))
    return np.concatenate(parts)


def drive(world: np.ndarray, frames: int = 12) -> tuple[list[np.ndarray], np.ndarray]:
    """Scans (sensor frame, within 30 m) of a sensor HEIGHT up driving 0.3 m a frame and turning
    0.5 deg a frame; and its true sensor -> world poses."""
    poses, scans = [], []
    for k in range(frames):
        yaw = np.deg2rad(0.5 * k)
        pose = np.eye(4)
        pose[:3, :3] = [[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]]
        pose[:3, 3] = [0.3 * k, 0.02 * k * k, HEIGHT]
        local = (world - pose[:3, 3]) @ pose[:3, :3]
        local = local[np.linalg.norm(local[:, :2], axis=1) < 30.0]
        scans.append(np.column_stack([local, np.ones(len(local))]).astype(np.float32))
        poses.append(pose)
    return scans, np.stack(poses)


def relative(poses: np.ndarray) -> np.ndarray:
    return np.linalg.inv(poses[0]) @ poses


def test_odometry_follows_a_known_drive_through_a_structured_scene():
    scans, truth = drive(structured_world(np.random.default_rng(0)))
    poses = lidar_odometry(scans, len(scans), Mount(HEIGHT))
    np.testing.assert_allclose(poses[0], Mount(HEIGHT).model_frame(), atol=1e-9)  # odom: the first ground frame
    error = np.linalg.norm(relative(poses)[:, :3, 3] - relative(truth)[:, :3, 3], axis=1)
    assert error.max() < 0.05, error
    yaw = np.arctan2(relative(poses)[-1, 1, 0], relative(poses)[-1, 0, 0])
    assert abs(np.rad2deg(yaw) - 0.5 * (len(scans) - 1)) < 0.3


def roll_pitch_deg(poses: np.ndarray) -> np.ndarray:
    return np.rad2deg(Rotation.from_matrix(poses[:, :3, :3]).as_euler("ZYX")[:, 1:])


def test_the_recordings_odometry_takes_the_travel_without_the_ground_and_the_sway_from_it(tmp_path):
    """A cad-sim street (VLP-16, 20 frames, the ego swaying): one KISS-ICP pass reads the travel
    short and the sway 0.3-0.4 degrees off, more than a ground map of 8 cm steps allows at 10 m; the
    two passes and each scan's ground get both right (docs/autolabel.md)."""
    config = SequenceConfig(scenario="street", seed=3, frames=20, sensor="vlp16", sequence="s")
    recording = Sequence(generate_sequence(config, tmp_path))
    truth = relative(recording.poses)
    one = relative(lidar_odometry((recording.scan(k) for k in range(20)), 20, recording.mount))
    odometry = recording_odometry(recording.scan, 20, recording.mount)
    assert odometry.how.endswith("roll and pitch from the ground plane of 20 of 20 scans")
    two = relative(odometry.poses)

    def errors(poses):  # worst position error (m), worst roll or pitch error (deg) beside a constant tilt
        tilt = roll_pitch_deg(poses) - roll_pitch_deg(truth)
        return np.linalg.norm(poses[:, :3, 3] - truth[:, :3, 3], axis=1).max(), np.abs(tilt - tilt.mean(0)).max()

    assert errors(one)[0] > 0.2 and errors(one)[1] > 0.2
    assert errors(two)[0] < 0.1 and errors(two)[1] < 0.1


def test_an_open_field_has_no_travel_pass_and_the_recordings_odometry_says_so():
    rng = np.random.default_rng(5)
    field = np.column_stack([rng.uniform(-30, 30, (60_000, 2)), np.zeros(60_000)])
    scans, _ = drive(field, frames=4)
    odometry = recording_odometry(lambda k: scans[k], len(scans), Mount(HEIGHT))
    assert odometry.how.startswith("KISS-ICP on the full scans (without the ground it failed: scan 0: 0 points")
    assert odometry.poses.shape == (4, 4, 4)


@pytest.mark.skipif(not REAL.exists(), reason="../shared/data/real_unlabelled is not here")
def test_odometry_agrees_with_the_real_os1_128_frames_poses():
    """Three consecutive real frames (about 0.25 m apart) and the poses that came with them:
    measured 1-3 cm apart over 0.5 m (docs/autolabel.md)."""
    scans = [np.fromfile(REAL / f"{i:06d}.bin", "<f4").reshape(-1, 4) for i in range(3)]
    given = np.tile(np.eye(4), (3, 1, 1))
    given[:, :3] = np.loadtxt(REAL / "poses.txt").reshape(-1, 3, 4)
    poses = lidar_odometry(scans, 3, Mount(2.1))
    error = np.linalg.norm(relative(poses)[:, :3, 3] - given[:, :3, 3], axis=1)
    assert error.max() < 0.05, error


def test_odometry_that_cannot_work_says_which_scan_and_why():
    scans, _ = drive(structured_world(np.random.default_rng(1)), frames=3)
    with pytest.raises(OdometryError, match="at least 2 scans"):
        lidar_odometry(scans[:1], 1, Mount(HEIGHT))
    sparse = [scans[0], scans[1][:50]]
    with pytest.raises(OdometryError, match="scan 1: 50 points"):
        lidar_odometry(sparse, 2, Mount(HEIGHT))
    jumped = np.eye(4)
    jumped[:3, 3] = [4.0, 0.0, 0.0]  # 4 m between two scans: a lost track, not a robot
    with pytest.raises(OdometryError, match="scan 7: KISS-ICP moved the sensor 4.00 m and 0 deg"):
        check_step(np.eye(4), jumped, 7)
    check_step(np.eye(4), np.eye(4), 1)  # standing still is fine


@pytest.fixture(scope="module")
def unposed(tmp_path_factory):
    """The structured drive as a KITTI-layout folder with its mount and no poses.txt."""
    folder = tmp_path_factory.mktemp("unposed") / "drive"
    scans, truth = drive(structured_world(np.random.default_rng(2)), frames=10)
    (folder / "velodyne").mkdir(parents=True)
    for k, scan in enumerate(scans):
        scan.astype("<f4").tofile(folder / "velodyne" / f"{k:06d}.bin")
    (folder / "sensor.yaml").write_text(yaml.safe_dump(Mount(HEIGHT).as_mapping()))
    return folder, truth


def test_a_folder_without_poses_is_labelled_on_kiss_icp_poses_and_the_command_says_so(unposed, tmp_path):
    folder, truth = unposed
    out = subprocess.run([*CLI, "autolabel", str(folder), "--out", str(tmp_path / "auto")], capture_output=True,
                         text=True)  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert "poses from KISS-ICP" in out.stdout
    labelled = Sequence(tmp_path / "auto")
    assert len(labelled) == 10 and (labelled.path / "cad" / "000009.data").exists()
    error = np.linalg.norm(relative(labelled.poses)[:, :3, 3] - relative(truth)[:, :3, 3], axis=1)
    assert error.max() < 0.05
    assert "KISS-ICP" in (labelled.path / "cad" / "meta.json").read_text()
    refused = subprocess.run([*CLI, "autolabel", str(folder), "--out", str(tmp_path / "b"), "--poses", "recording"],
                             capture_output=True, text=True)  # fmt: skip
    assert refused.returncode == 2 and "no poses.txt" in refused.stderr and not (tmp_path / "b").exists()


def test_a_bag_without_tf_falls_back_to_kiss_icp_unless_told_to_use_the_recording(tmp_path):
    config = SequenceConfig(scenario="street", seed=5, frames=12, sensor="vlp16", sequence="s")
    generate_sequence(config, tmp_path / "data", bag=tmp_path / "run.bag")
    with Reader(tmp_path / "run.bag") as reader, Writer(tmp_path / "no_tf.bag") as writer:
        kept = {c.id: writer.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data, md5sum=c.digest)
                for c in reader.connections if c.topic not in ("/tf", "/tf_static")}  # fmt: skip
        for c, stamp, raw in reader.messages():
            if c.id in kept:
                writer.write(kept[c.id], stamp, raw)
    base = [*CLI, "autolabel", str(tmp_path / "no_tf.bag"), "--sensor-height", "0.8"]
    out = subprocess.run([*base, "--out", str(tmp_path / "auto")], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert "poses from KISS-ICP" in out.stdout and len(Sequence(tmp_path / "auto")) == 12
    refused = subprocess.run([*base, "--out", str(tmp_path / "b"), "--poses", "recording"], capture_output=True,
                             text=True)  # fmt: skip
    assert refused.returncode == 2 and "no cloud could be placed" in refused.stderr


def test_a_recording_kiss_icp_cannot_place_is_refused_in_one_line_and_nothing_is_written(tmp_path):
    """No tf, no poses.txt, and scans too sparse for odometry: one line naming the scan, exit 2."""
    folder = tmp_path / "sparse"
    (folder / "velodyne").mkdir(parents=True)
    rng = np.random.default_rng(3)
    for k in range(3):
        scan = np.column_stack([rng.uniform(-10, 10, (50, 3)), np.ones(50)]).astype("<f4")
        scan.tofile(folder / "velodyne" / f"{k:06d}.bin")
    (folder / "sensor.yaml").write_text(yaml.safe_dump(Mount(HEIGHT).as_mapping()))
    out = subprocess.run([*CLI, "autolabel", str(folder), "--out", str(tmp_path / "auto")], capture_output=True,
                         text=True)  # fmt: skip
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert out.stderr.strip().splitlines()[-1].startswith("error: scan 0:") and "KISS-ICP needs at least" in out.stderr
    assert not (tmp_path / "auto").exists()


def test_drifting_poses_hold_the_scans_together_worse_than_true_ones():
    """The structured drive: true poses put each scan's structure on the one nine frames before
    (noise-free points, thinned to 0.1 m: within a few cm); a heading drifting 0.5 degrees a frame
    moves the walls and poles by decimetres."""
    from cad_train.label.pose_check import alignment_errors, drifted, holds_better

    scans, truth = drive(structured_world(np.random.default_rng(4)), frames=12)
    true, drift = alignment_errors(lambda k: scans[k], [truth, drifted(truth, 0.5, 1.05)], Mount(HEIGHT))
    assert true < 0.06 and drift > 3 * true
    assert holds_better(drift, true) and not holds_better(true, drift) and not holds_better(true, true * 0.9)
    assert alignment_errors(lambda k: scans[k], [truth[:1]], Mount(HEIGHT)) == [None]  # one scan: nothing to compare


def test_auto_keeps_a_folders_poses_unless_they_drift_and_says_which_it_took(unposed, tmp_path):
    from cad_train.label.pose_check import drifted

    folder, truth = unposed
    for name, poses in (("true", truth), ("drifting", drifted(truth, 1.0, 1.1))):
        posed = tmp_path / name
        shutil.copytree(folder, posed)
        (posed / "poses.txt").write_text("\n".join(" ".join(f"{v:.9e}" for v in p[:3].ravel()) for p in poses) + "\n")
        out = subprocess.run([*CLI, "autolabel", str(posed), "--out", str(tmp_path / f"auto_{name}")],
                             capture_output=True, text=True)  # fmt: skip
        assert out.returncode == 0, out.stderr
        labelled = Sequence(tmp_path / f"auto_{name}")
        error = np.linalg.norm(relative(labelled.poses)[:, :3, 3] - relative(truth)[:, :3, 3], axis=1)
        if name == "true":
            assert "poses from poses.txt (checked against KISS-ICP" in out.stdout
            assert error.max() < 1e-6
        else:
            assert "poses.txt drifts" in out.stdout and "KISS-ICP" in out.stdout
            off = np.linalg.norm(relative(poses)[:, :3, 3] - relative(truth)[:, :3, 3], axis=1)
            assert error.max() < 0.05 < 0.2 < off.max()  # KISS-ICP's, not the drifting ones
