"""cad_costmap_node against a real roscore (Debian's ROS 1), a generated bag and rosbag play/record.

One node run plays malformed clouds and then the bag, and is recorded; the tests below read that
recording. Further runs: a bag without /tf (single-frame fallback) and models that must not load.
"""

import subprocess
import sys

import numpy as np
import pytest
from rosbags.rosbag1 import Reader, Writer

from cad_layer.ground import Mount
from cad_layer.model import SHIPPED_MODEL, CADModel
from cad_layer.outputs import FREE, OCCUPIED, UNKNOWN
from cad_train.common.ros_processes import handled_every_cloud, node, play, record, roscore, wait_for_diagnostics
from cad_train.data.bags import read_messages, stamp_ns, typestore
from cad_train.data.labels import read_depths
from cad_train.methods.registry import SCORING_BACKEND
from cad_train.sim.generate import SequenceConfig, generate_sequence
from tests.damaged import damaged_copy

pytestmark = pytest.mark.ros
FRAMES = 16
TOPICS = ["/cad/scan", "/cad/grid", "/cad/border", "/diagnostics", "/points"]


def assert_every_cloud_accounted_for(recorded, clouds: int, scans) -> None:
    """Every cloud the node took it published or dropped, and what it published was recorded. The
    newest cloud wins while the node is busy (and rospy's one-message queue while a callback waits
    for tf): how many of each depends on the machine, that none is unaccounted for does not."""
    last = {kv.key: int(float(kv.value)) for kv in read_messages(recorded, "/diagnostics")[-1].status[0].values
            if "latency" not in kv.key}  # fmt: skip
    assert 1 <= last["received"] <= clouds
    assert last["published"] + last["dropped_while_busy"] + last.get("expired", 0) == last["received"]
    assert len(scans) == last["published"] >= 1


def drop_tf(src, dst, topics=("/tf",)):
    """The bag without /tf: no cloud can be placed in odom (without /tf_static: no mount either)."""
    store = typestore()
    with Reader(src) as reader, Writer(dst) as writer:
        out = {}
        for c in reader.connections:
            if c.topic not in topics:
                latching = int(c.topic == "/tf_static")
                out[c.id] = writer.add_connection(c.topic, c.msgtype, typestore=store, latching=latching)
        for c, t, raw in reader.messages():
            if c.id in out:
                writer.write(out[c.id], t, raw)


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    root = tmp_path_factory.mktemp("ros_node")
    bag = root / "street.bag"
    generate_sequence(SequenceConfig(scenario="street", frames=FRAMES, seed=7, sequence="s"), root / "data", bag)
    return root, bag


@pytest.fixture(scope="module")
def played(world):
    # The node runs float32 ONNX Runtime, as cad-eval scores: "auto" may pick OpenVINO's bfloat16 on a
    # CPU with bf16 units, whose borders differ from float32's in a few rays (tests/test_cpu_model.py
    # bounds that), and these tests compare the node's conversions with offline predictions.
    root, bag = world
    with roscore() as env:
        subprocess.run(["rosparam", "set", "use_sim_time", "true"], env=env, check=True)
        with node(env, root / "node.log", {"backend": SCORING_BACKEND}), record(env, root / "out.bag", TOPICS):
            bad = subprocess.run(
                [sys.executable, "tests/ros_bad_clouds.py"], env=env, capture_output=True, text=True, timeout=60
            )
            assert bad.returncode == 0, bad.stderr
            play(env, bag, rate=0.5)
            wait_for_diagnostics(env, lambda message, _: message == "input stopped", 30, "input stopped")
    return root, bag, root / "out.bag", (root / "node.log").read_text()


def test_scans_match_offline_predictions_for_the_same_frames(played, tmp_path):
    root, bag, out, _ = played
    predictions = tmp_path / "pred"
    subprocess.run(
        [sys.executable, "-m", "cad_train.cli.eval", "bag", str(bag), "--method", str(SHIPPED_MODEL),
         "--save-predictions", str(predictions)],
        check=True, capture_output=True,
    )  # fmt: skip
    clouds = [stamp_ns(m) for m in read_messages(bag, "/points")]
    scans = read_messages(out, "/cad/scan")
    model = CADModel.load(SHIPPED_MODEL, backend="torchscript")  # its grid only
    n, radius = model.grid.num_directions, model.grid.radius
    assert_every_cloud_accounted_for(out, len(clouds), scans)
    for scan in scans:
        assert len(scan.ranges) == n and scan.header.frame_id == "lidar"
        assert scan.angle_min == pytest.approx(-np.pi + np.pi / n, abs=1e-6)
        assert scan.angle_increment == pytest.approx(2 * np.pi / n, abs=1e-7)
        assert scan.range_max == pytest.approx(radius)
        frame = clouds.index(stamp_ns(scan))
        offline = read_depths(predictions / "cad_cpu_sim" / "street" / f"{frame:06d}.data")
        ranges = np.asarray(scan.ranges, np.float64)
        assert np.isinf(ranges).sum() == (offline >= radius - 1e-6).sum()  # free to R -> +inf (REP 117)
        agree = np.isclose(np.minimum(ranges, radius), offline, atol=1e-4)
        assert agree.mean() >= 0.99, f"frame {frame}: {agree.mean():.3f} of the rays agree"


def test_the_grid_agrees_with_the_scan(played):
    _, _, out, _ = played
    scans = {stamp_ns(m): m for m in read_messages(out, "/cad/scan")}
    grids = read_messages(out, "/cad/grid")
    assert grids and all(g.header.frame_id == "base_link" for g in grids)
    grid = grids[len(grids) // 2]
    scan = scans[stamp_ns(grid)]
    data = np.asarray(grid.data, np.int8).reshape(grid.info.height, grid.info.width)
    res, corner = grid.info.resolution, grid.info.origin.position.x

    def cell(x, y):  # base_link == lidar in x, y (the sensor sits straight above base_link)
        return data[int((y - corner) // res), int((x - corner) // res)]

    checked = 0
    ranges = np.asarray(scan.ranges)
    for j, r in enumerate(ranges):
        angle = scan.angle_min + j * scan.angle_increment
        direction = np.array([np.cos(angle), np.sin(angle)])
        # a 0.1 m cell near the sensor is wider than a ray's sector: check where the neighbours agree
        neighbours = ranges[[j - 1, (j + 1) % len(ranges)]]
        steady = np.isfinite(neighbours).all() and np.isfinite(r) and (np.abs(neighbours - r) < 0.3).all()
        if steady and 1.0 < r < scan.range_max - 1.0:
            assert cell(*(direction * (r - 0.4))) == FREE
            assert cell(*(direction * (r + 0.4))) == OCCUPIED
            checked += 1
        elif np.isinf(r):
            assert cell(*(direction * (scan.range_max - 0.4))) == FREE
        beyond = direction * (scan.range_max + 0.5)
        if np.abs(beyond).max() < -corner - res:  # the window's corners lie beyond R
            assert cell(*beyond) == UNKNOWN
    assert checked > 10


def test_malformed_clouds_are_logged_and_survived(played):
    _, _, out, log = played
    assert "dropped a malformed cloud" in log
    assert "empty or all-NaN cloud" in log
    assert "dropped a cloud in frame ''" in log
    assert len(read_messages(out, "/cad/scan")) > 0  # the good clouds after them were processed
    last = read_messages(out, "/diagnostics")[-1].status[0]
    values = {kv.key: kv.value for kv in last.values}
    assert int(values["malformed"]) == 2 and int(values["empty"]) == 2 and int(values["wrong_frame"]) == 1
    assert "Traceback" not in log


def test_a_stop_of_the_input_stops_the_output(played):
    _, bag, out, log = played
    assert "no cloud on /points for 1.0 s: publishing nothing" in log
    scans, clouds = read_messages(out, "/cad/scan"), [stamp_ns(m) for m in read_messages(bag, "/points")]
    assert len(scans) <= len(clouds) and stamp_ns(scans[-1]) <= clouds[-1]
    last = read_messages(out, "/diagnostics")[-1].status[0]
    assert last.message == "input stopped"
    values = {kv.key: float(kv.value) for kv in last.values}
    assert values["latency_ms_median"] > 0 and values["published"] == len(scans)


def test_missing_transforms_degrade_to_single_frame_without_stopping(world, tmp_path):
    _, bag = world
    no_tf = tmp_path / "no_tf.bag"
    drop_tf(bag, no_tf)
    with roscore() as env:
        subprocess.run(["rosparam", "set", "use_sim_time", "true"], env=env, check=True)
        params = {"transform_tolerance": 0.05, "backend": SCORING_BACKEND}
        with node(env, tmp_path / "node.log", params), record(env, tmp_path / "o.bag", TOPICS):
            play(env, no_tf, rate=0.5)
            wait_for_diagnostics(env, handled_every_cloud, 60, "every cloud handled")
    log = (tmp_path / "node.log").read_text()
    assert "no tf odom <- lidar" in log and "single-frame prediction" in log
    scans = read_messages(tmp_path / "o.bag", "/cad/scan")
    assert_every_cloud_accounted_for(tmp_path / "o.bag", len(read_messages(no_tf, "/points")), scans)
    model = CADModel.load(SHIPPED_MODEL, backend=SCORING_BACKEND)
    from cad_layer import pointcloud2_to_array

    clouds = {stamp_ns(m): m for m in read_messages(no_tf, "/points")}
    scan = scans[-1]
    single, _ = model.infer([pointcloud2_to_array(clouds[stamp_ns(scan)])], [np.eye(4)], Mount(0.8))
    ranges = np.minimum(np.asarray(scan.ranges, np.float64), model.grid.radius)
    assert np.isclose(ranges, single, atol=1e-4).mean() >= 0.99


def test_without_a_mount_in_tf_the_sensor_height_parameter_places_the_ground(world, tmp_path):
    _, bag = world
    bare = tmp_path / "bare.bag"
    drop_tf(bag, bare, ("/tf", "/tf_static"))
    logs = {}
    for name, params in (("fallback", {"sensor_height": 0.8, "backend": SCORING_BACKEND}), ("none", {})):
        with roscore() as env:
            subprocess.run(["rosparam", "set", "use_sim_time", "true"], env=env, check=True)
            with node(env, tmp_path / f"{name}.log", params), record(env, tmp_path / f"{name}.bag", TOPICS):
                play(env, bare, rate=0.5)
                wait_for_diagnostics(env, handled_every_cloud, 60, "every cloud handled")
        logs[name] = (tmp_path / f"{name}.log").read_text()
    assert "using ~sensor_height 0.80 m" in logs["fallback"]
    scans = read_messages(tmp_path / "fallback.bag", "/cad/scan")
    assert_every_cloud_accounted_for(tmp_path / "fallback.bag", len(read_messages(bare, "/points")), scans)
    from cad_layer import pointcloud2_to_array

    clouds = {stamp_ns(m): m for m in read_messages(bare, "/points")}
    model = CADModel.load(SHIPPED_MODEL, backend=SCORING_BACKEND)
    expected, _ = model.infer([pointcloud2_to_array(clouds[stamp_ns(scans[-1])])], [np.eye(4)], Mount(0.8))
    ranges = np.minimum(np.asarray(scans[-1].ranges, np.float64), model.grid.radius)
    assert np.isclose(ranges, expected, atol=1e-4).mean() >= 0.99
    assert "the LiDAR's height is unknown" in logs["none"]
    assert read_messages(tmp_path / "none.bag", "/cad/scan") == []


@pytest.fixture(scope="module")
def shared_master():
    """One roscore for the tests whose nodes never get to publish (each starts and refuses)."""
    with roscore() as env:
        yield env


@pytest.mark.parametrize(
    "bad, message",
    [
        ("/nonexistent/model.pt", "no model file at"),
        ("package.xml", "is not a TorchScript CAD model"),
        ("truncated", "is not a TorchScript CAD model"),
        ("damaged", "fails its CRC-32 check"),
    ],
)
def test_a_missing_foreign_or_damaged_model_refuses_to_start(shared_master, tmp_path, bad, message):
    if bad in ("truncated", "damaged"):
        bad = str(damaged_copy(SHIPPED_MODEL, tmp_path / f"{bad}.pt", bad)[0])
    run = subprocess.run(
        ["rosrun", "cad_layer", "cad_costmap_node", f"_model_path:={bad}"],
        env=shared_master, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert run.returncode == 1
    assert "cannot start" in run.stdout + run.stderr and message in run.stdout + run.stderr
