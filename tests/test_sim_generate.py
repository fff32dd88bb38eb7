"""cad-sim end to end: the dataset layout, determinism, bags that ROS reads and plays, bad configs."""

import json
import subprocess
import sys

import numpy as np
import pytest
from pydantic import ValidationError
from rosbags.rosbag1 import Reader

from cad_layer import pointcloud2_to_array
from cad_train.common.ros_processes import roscore
from cad_train.data.bags import typestore
from cad_train.data.labels import CATEGORY_NAMES, read_depths
from cad_train.sim.bag import GROUND_TRUTH_TOPIC, POINTS_TOPIC
from cad_train.sim.benchmark_set import load_benchmark_set
from cad_train.sim.generate import SequenceConfig, generate_sequence

CONFIG = SequenceConfig(scenario="street", frames=4, seed=11, sensor="vlp16")


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    root = tmp_path_factory.mktemp("sim")
    folder = generate_sequence(CONFIG, root / "a", bag=root / "a.bag")
    return root, folder


def test_layout_is_kitti_style_with_cad_labels(generated):
    _, folder = generated
    meta = json.loads((folder / "cad" / "meta.json").read_text())
    assert meta["grid"] == {"num_directions": 384, "radius": 15.0} and meta["categories"] == list(CATEGORY_NAMES)
    assert meta["vehicle"]["name"] == "ugv" and meta["sensor"]["name"] == "vlp16"
    poses = np.loadtxt(folder / "poses.txt").reshape(-1, 3, 4)
    assert poses.shape == (4, 3, 4) and "Tr:" in (folder / "calib.txt").read_text()
    for k in range(4):
        name = f"{k:06d}"
        points = np.fromfile(folder / "velodyne" / f"{name}.bin", np.float32).reshape(-1, 4)
        labels = np.fromfile(folder / "labels" / f"{name}.label", np.uint32)
        objects = np.fromfile(folder / "cad" / f"{name}.object", np.uint32)
        assert len(points) == len(labels) == len(objects) > 1000
        np.testing.assert_array_equal(labels >> 16, objects)  # instance id = object id
        depths = read_depths(folder / "cad" / f"{name}.data", 384)
        category = np.fromfile(folder / "cad" / f"{name}.category", np.uint8)
        assert ((depths > 0) & (depths <= 15.0)).all() and category.max() < len(CATEGORY_NAMES)
        assert ((depths == 15.0) == (category == 0)).all()
    dynamic_ids = {o["id"] for o in meta["objects"] if o["dynamic"]}
    assert dynamic_ids and any(
        np.isin(np.fromfile(folder / "cad" / f"{k:06d}.object", np.uint32), list(dynamic_ids)).any() for k in range(4)
    )


def test_same_seed_same_bytes_other_seed_other_world(generated, tmp_path):
    root, folder = generated
    again = generate_sequence(CONFIG, tmp_path / "b", bag=tmp_path / "b.bag")
    files = sorted(p.relative_to(folder) for p in folder.rglob("*") if p.is_file())
    assert len(files) > 20
    for rel in files:
        assert (folder / rel).read_bytes() == (again / rel).read_bytes(), rel
    assert (root / "a.bag").read_bytes() == (tmp_path / "b.bag").read_bytes()
    other = generate_sequence(CONFIG.model_copy(update={"seed": 12}), tmp_path / "c")
    assert (other / "velodyne" / "000000.bin").read_bytes() != (folder / "velodyne" / "000000.bin").read_bytes()


def test_bag_round_trips_through_rosbags(generated):
    root, folder = generated
    store = typestore()
    with Reader(root / "a.bag") as reader:
        topics = {c.topic for c in reader.connections}
        assert topics == {POINTS_TOPIC, GROUND_TRUTH_TOPIC, "/tf", "/tf_static"}
        clouds = [store.deserialize_ros1(raw, c.msgtype) for c, _, raw in reader.messages() if c.topic == POINTS_TOPIC]
        scans = [
            store.deserialize_ros1(raw, c.msgtype) for c, _, raw in reader.messages() if c.topic == GROUND_TRUTH_TOPIC
        ]
    assert len(clouds) == len(scans) == 4
    for k, (cloud, scan) in enumerate(zip(clouds, scans, strict=True)):
        points = np.fromfile(folder / "velodyne" / f"{k:06d}.bin", np.float32).reshape(-1, 4)
        np.testing.assert_array_equal(pointcloud2_to_array(cloud), points)
        depths = read_depths(folder / "cad" / f"{k:06d}.data", 384)
        np.testing.assert_array_equal(np.asarray(scan.ranges), depths.astype(np.float32))
        assert scan.angle_min == pytest.approx(-np.pi + np.pi / 384) and len(scan.ranges) == 384


@pytest.mark.ros
def test_debian_rosbag_reads_and_plays_the_bag(generated):
    root, _ = generated
    bag = str(root / "a.bag")
    info = subprocess.run(["rosbag", "info", bag], capture_output=True, text=True, check=True).stdout
    assert "/points" in info and "sensor_msgs/PointCloud2" in info and "tf2_msgs/TFMessage" in info
    code = (
        "import rosbag, sys; b = rosbag.Bag(sys.argv[1]); "
        "print(sum(1 for _ in b.read_messages(topics=['/points', '/cad/ground_truth'])))"
    )
    count = subprocess.run(["/usr/bin/python3", "-c", code, bag], capture_output=True, text=True, check=True)
    assert count.stdout.strip() == "8"
    with roscore() as env:
        played = subprocess.run(
            ["rosbag", "play", "-q", "--immediate", bag], env=env, capture_output=True, text=True, timeout=60
        )
    assert played.returncode == 0, played.stderr


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"scenario": "moon"}, "unknown scenario"),
        ({"sensor": "kinect"}, "unknown sensor"),
        ({"vehicle": "boat"}, "unknown vehicle"),
        ({"frames": 0}, "greater than or equal to 1"),
        ({"sequence": "../x"}, "pattern"),
        ({"radius": -1.0}, "greater than 0"),
        ({"vehicle_height": 0.05}, "step_height must be below vehicle_height"),
    ],
)
def test_bad_configs_are_refused_with_the_reason(changes, message):
    with pytest.raises(ValidationError, match=message):
        SequenceConfig(**{**CONFIG.model_dump(), **changes})


@pytest.mark.parametrize(
    ("params", "message"),
    [({"pedestrians": -1}, "pedestrians"), ({"wings": 2}, "wings"), ({"ego_on": "roof"}, "ego_on")],
)
def test_bad_scenario_parameters_are_refused(params, message, tmp_path):
    with pytest.raises(ValidationError, match=message):
        generate_sequence(CONFIG.model_copy(update={"params": params}), tmp_path)


def test_an_ego_too_close_to_the_world_edge_is_refused(tmp_path):
    config = CONFIG.model_copy(update={"params": {"ego_speed": 30.0}, "frames": 1, "start_time": 1.0})
    with pytest.raises(ValueError, match="edge"):
        generate_sequence(config.model_copy(update={"radius": 40.0}), tmp_path)


def test_a_robot_is_as_tall_as_the_mast_its_lidar_rides_on():
    from cad_train.common.profiles import MAST_TOP, UGV

    assert UGV.mast_height(0.8) == UGV.vehicle_height  # the LiDAR sits below the robot's top
    assert UGV.mast_height(2.2) == pytest.approx(2.2 + MAST_TOP)
    lifted = SequenceConfig(scenario="street", sensor_height=2.2, vehicle_height=UGV.mast_height(2.2))
    vehicle = lifted.resolved_vehicle()
    assert (vehicle.sensor_height, vehicle.vehicle_height, vehicle.step_height) == (2.2, 2.3, UGV.step_height)
    assert SequenceConfig(scenario="street", sensor_height=2.2).resolved_vehicle().vehicle_height == 1.0


def test_cli_generate_and_preview(tmp_path):
    cli = [sys.executable, "-m", "cad_train.cli.sim"]
    run = subprocess.run(
        [*cli, "generate", "--out", str(tmp_path), "--scenario", "indoor_corridor", "--frames", "2"],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    png = tmp_path / "p.png"
    run = subprocess.run(
        [*cli, "preview", str(tmp_path), "--out", str(png), "--frame", "1"], capture_output=True, text=True
    )
    assert run.returncode == 0, run.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = subprocess.run([*cli, "generate", "--out", str(tmp_path), "--param", "trees"], capture_output=True, text=True)
    assert bad.returncode != 0 and "key=value" in bad.stderr


def test_the_shipped_benchmark_set_config_is_valid():
    spec = load_benchmark_set("config/benchmark.yaml")
    assert {s.split for s in spec.sequences} == {"train", "val", "test"}
    assert {s.group for s in spec.sequences} >= {"A", "B"}


def test_a_part_of_a_benchmark_set_keeps_the_split_and_names_asked_for():
    spec = load_benchmark_set("config/benchmark.yaml")
    tests = spec.subset(split="test")
    assert {s.split for s in tests.sequences} == {"test"} and len(tests.sequences) == 5
    assert tests.name == "cad-sim-benchmark-v1-test"
    part = spec.subset(only=["val_street", "test_park"], max_frames=7)
    assert [(s.sequence, s.frames) for s in part.sequences] == [("val_street", 7), ("test_park", 7)]
    assert part.sequences[0].seed == 301  # the rest of each entry as it was
    with pytest.raises(ValueError, match="has no sequence nope"):
        spec.subset(only=["nope"])
    with pytest.raises(ValueError, match="has no train sequence among val_street"):
        spec.subset(split="train", only=["val_street"])
    with pytest.raises(ValueError, match="train, val or test"):
        spec.subset(split="tests")


def test_cli_realism_compares_a_scan_with_a_synthetic_frame(generated, tmp_path):
    _, folder = generated  # stands in for the real scan: the test must not depend on KITTI data
    scan = tmp_path / "scan.bin"
    scan.write_bytes((folder / "velodyne" / "000000.bin").read_bytes())
    scan.with_suffix(".label").write_bytes((folder / "labels" / "000000.label").read_bytes())
    png = tmp_path / "realism.png"
    run = subprocess.run(
        [sys.executable, "-m", "cad_train.cli.sim", "realism", "--real", str(scan), "--out", str(png)],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    assert "| points within 15 m |" in run.stdout and "ground share within 15 m" in run.stdout
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_an_interrupted_benchmark_keeps_its_finished_sequences_and_redoes_the_rest(tmp_path, monkeypatch):
    from cad_train.sim import benchmark_set
    from cad_train.sim.benchmark_set import BenchmarkSet, generate_benchmark_set

    entries = [{"sequence": name, "scenario": "street", "seed": seed, "frames": 2, "split": "train"}
               for name, seed in (("first", 1), ("second", 2))]  # fmt: skip
    spec = BenchmarkSet(name="resume", sequences=entries)
    real = benchmark_set.generate_sequence

    def killed_on_the_second(config, out, bag=None):
        if config.sequence == "second":
            (tmp_path / "sequences" / "second" / "velodyne").mkdir(parents=True)
            (tmp_path / "sequences" / "second" / "velodyne" / "000007.bin").write_bytes(b"half")
            raise KeyboardInterrupt  # the process stopped half way through this sequence
        return real(config, out, bag)

    monkeypatch.setattr(benchmark_set, "generate_sequence", killed_on_the_second)
    with pytest.raises(KeyboardInterrupt):
        generate_benchmark_set(spec, tmp_path)
    finished = tmp_path / "sequences" / "first" / "cad" / "meta.json"
    older = json.loads(finished.read_text())
    del older["config"]["vehicle_height"]  # written before that field was added: its default
    finished.write_text(json.dumps(older))
    stamp = finished.stat().st_mtime_ns
    monkeypatch.setattr(benchmark_set, "generate_sequence", real)
    generate_benchmark_set(spec, tmp_path)
    assert finished.stat().st_mtime_ns == stamp  # kept, not generated again
    second = tmp_path / "sequences" / "second"
    assert sorted(p.name for p in (second / "velodyne").iterdir()) == ["000000.bin", "000001.bin"]  # no stale file
    assert (second / "cad" / "meta.json").exists() and (tmp_path / "benchmark.yaml").exists()
    changed = BenchmarkSet(name="resume", sequences=[{**entries[0], "frames": 3}, entries[1]])
    generate_benchmark_set(changed, tmp_path)  # another config for "first": generated again
    assert len(list((tmp_path / "sequences" / "first" / "velodyne").iterdir())) == 3
