"""Faults at cad_costmap_node, each against a real roscore (issue 14, part 2).

One node run takes a live stream of cad-sim clouds with tf (tests/ros_cloud_source.py) through a
list of faults: tf late, missing, jumping; the clock going back; a 200 Hz burst; clouds of 0, 1 and
2 million points; NaN and Inf fields; the wrong frame; the input stopping. The tests read what the
node published in each phase, what it logged and what /diagnostics said. Further runs: a roscore
restarted under the node, SIGINT and SIGTERM, damaged model files.
"""

import contextlib
import json
import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from cad_layer.ground import Mount
from cad_layer.model import SHIPPED_MODEL, CADModel
from cad_layer.ros.health import ERROR, OK, STALE, WARN
from cad_train.common.ros_processes import free_port, node, roscore
from cad_train.methods.registry import SCORING_BACKEND

pytestmark = pytest.mark.ros
# float32 ONNX Runtime, as the offline predictions below: "auto" may pick OpenVINO's bf16 on a CPU
# with bf16 units, whose borders differ from float32's in a few rays (tests/test_cpu_model.py)
PARAMS = {"sensor_frame": "lidar", "diagnostics_period": 0.5, "backend": SCORING_BACKEND}
SOURCE = [sys.executable, "tests/ros_cloud_source.py"]


@pytest.fixture(scope="module")
def faults(tmp_path_factory):
    root = tmp_path_factory.mktemp("faults")
    with roscore() as env, node(env, root / "node.log", PARAMS):
        run = subprocess.run([*SOURCE, "faults", str(root / "phases.json")], env=env, capture_output=True,
                             text=True, timeout=300)  # fmt: skip
    assert run.returncode == 0, run.stderr[-2000:]
    phases = json.loads((root / "phases.json").read_text())
    return phases, (root / "node.log").read_text(), np.load(root / "phases_clouds.npz")


def first_message(env: dict, topic: str, timeout: float = 60) -> None:
    subprocess.run(["rostopic", "echo", "-n", "1", "--noarr", topic], env=env, timeout=timeout, check=True,
                   capture_output=True)  # fmt: skip


def totals(phases: dict, name: str) -> dict[str, int]:
    """The node's counters in its last summary of phase `name`."""
    last = phases[name]["diagnostics"][-1]
    return {k: int(v) for k, v in last.items() if k not in ("time", "level", "message") and "latency" not in k}


def counted(phases: dict, name: str, key: str) -> int:
    """How much `key` grew during phase `name`."""
    names = list(phases)
    before = totals(phases, names[names.index(name) - 1]) if names.index(name) else {}
    return totals(phases, name).get(key, 0) - before.get(key, 0)


def levels(phases: dict, name: str) -> list[tuple[int, str]]:
    return [(d["level"], d["message"]) for d in phases[name]["diagnostics"]]


def test_steady_clouds_are_published_and_reported_ok(faults):
    phases, log, _ = faults
    assert phases["steady"]["scans"] and counted(phases, "steady", "arrived") == 15
    assert levels(phases, "steady")[-1] == (OK, "running")
    assert "LiDAR mount from tf base_footprint <- lidar" in log and "Traceback" not in log


def test_late_tf_within_the_tolerance_still_places_the_cloud(faults):
    phases, _, _ = faults
    assert counted(phases, "tf_late", "no_pose") == 0
    assert phases["tf_late"]["scans"]
    assert all(level == OK for level, _ in levels(phases, "tf_late"))


def test_missing_tf_degrades_to_single_frame_and_warns(faults):
    phases, log, _ = faults
    arrived = counted(phases, "tf_missing", "arrived")
    assert arrived >= 1 and counted(phases, "tf_missing", "no_pose") == arrived
    assert phases["tf_missing"]["scans"]  # still published, from each cloud alone
    assert any(level == WARN and "no_pose" in message for level, message in levels(phases, "tf_missing"))
    assert "no tf odom <- lidar at" in log and "single-frame prediction" in log
    assert levels(phases, "steady_after_tf")[-1] == (OK, "running")  # and well again when tf is back


def test_a_jump_of_odom_clears_the_history_once(faults):
    phases, log, _ = faults
    assert counted(phases, "tf_jump", "pose_jumps") == 1
    assert "odom jumped 30." in log and "history cleared" in log
    assert any(level == WARN and "pose_jumps 1" in message for level, message in levels(phases, "tf_jump"))
    assert phases["tf_jump"]["scans"]


def test_the_clock_going_back_clears_history_and_tf_and_goes_on(faults):
    phases, log, _ = faults
    phase = phases["clock_back"]
    assert counted(phases, "clock_back", "time_jumps") == 1
    assert re.search(r"time jumped back (19\.9\d\d|20\.0\d\d) s", log) and "tf buffer and mounts cleared" in log
    back = [s for s, _, _ in phase["scans"] if s < phase["begin"] - 10]
    assert back  # the clouds stamped 20 s earlier are published
    assert counted(phases, "clock_back", "no_pose") <= 2  # tf at the old stamps is found again
    assert levels(phases, "steady_after_clock")[-1] == (OK, "running")


def test_a_burst_at_200_hz_drops_old_clouds_and_builds_no_queue(faults):
    phases, _, _ = faults
    arrived = counted(phases, "burst", "arrived")
    assert arrived >= 2 and counted(phases, "burst", "dropped_while_busy") > 0
    assert counted(phases, "burst", "published") < arrived
    latency = [r - s for s, r, _ in phases["after_burst"]["scans"]]  # the next clouds: no backlog
    assert latency and max(latency) < 0.5
    final = totals(phases, "stopped")  # every cloud that arrived is accounted for, once
    dropped = sum(final.get(k, 0) for k in ("wrong_frame", "malformed", "empty", "no_sensor_height"))
    used = final["published"] + final["dropped_while_busy"] + final.get("expired", 0) + final.get("failed", 0)
    assert final["arrived"] == dropped + final["received"] and final["received"] == used


def test_clouds_of_0_1_and_2_million_points(faults):
    phases, log, _ = faults
    phase = phases["sizes"]
    empty, one, big = phase["stamps"]
    published = {s for s, _, _ in phase["scans"]}
    assert empty not in published and "empty or all-NaN cloud (0 points)" in log
    assert counted(phases, "sizes", "empty") == 1
    assert one in published and big in published
    big_latency = next(r - s for s, r, _ in phase["scans"] if s == big)
    assert big_latency < 10.0


def test_nan_and_inf_points_are_left_out_and_the_rest_predicted(faults):
    phases, _, clouds = faults
    model = CADModel.load(SHIPPED_MODEL, backend=SCORING_BACKEND)
    mount = Mount(float(clouds["height"]))
    ranges = phases["nan_inf"]["ranges"]
    checked = 0
    for k, stamp in enumerate(phases["nan_inf"]["stamps"]):
        if str(stamp) not in ranges:
            continue  # dropped while busy
        bad = clouds[f"cloud{k}"]
        good = bad[np.isfinite(bad).all(axis=1)]
        assert len(good) < 0.85 * len(bad)
        depths, _ = model.infer([good], [np.eye(4)], mount)  # no odom tf: single frame
        published = np.minimum(np.asarray(ranges[str(stamp)], np.float64), model.grid.radius)
        assert np.isclose(published, depths, atol=1e-4).mean() >= 0.99
        checked += 1
    assert checked >= 2
    assert counted(phases, "nan_inf", "failed") == 0


def test_clouds_in_the_wrong_frame_are_dropped_and_diagnostics_say_error(faults):
    phases, log, _ = faults
    assert counted(phases, "wrong_frame", "wrong_frame") == counted(phases, "wrong_frame", "arrived") >= 1
    assert not [s for s, _, _ in phases["wrong_frame"]["scans"] if s > phases["wrong_frame"]["begin"] + 0.2]
    errors = [message for level, message in levels(phases, "wrong_frame") if level == ERROR]
    assert errors and all(message.startswith("nothing published: wrong_frame") for message in errors)
    assert "dropped a cloud in frame 'camera' (expected lidar)" in log
    assert levels(phases, "steady_last")[-1] == (OK, "running")


def test_stopped_input_is_stale(faults):
    phases, log, _ = faults
    assert levels(phases, "stopped")[-1] == (STALE, "input stopped")
    assert "no cloud on /points for 1.0 s" in log


def test_a_restarted_roscore_is_registered_with_again(tmp_path):
    port = free_port()
    stream = [*SOURCE, "soak", "--rate", "10", "--seconds", "3"]
    with contextlib.ExitStack() as stack:
        with roscore(port=port) as env:
            stack.enter_context(node(env, tmp_path / "node.log", PARAMS))
            before = subprocess.run([*stream, str(tmp_path / "1.csv")], env=env, capture_output=True, text=True,
                                    timeout=120)  # fmt: skip
        assert before.returncode == 0, before.stderr[-2000:]
        # the master stays down until the node has seen it gone (it polls every second: a new master
        # up within that second would be noticed only as a restart)
        deadline = time.monotonic() + 15.0
        while "roscore unreachable at" not in (tmp_path / "node.log").read_text() and time.monotonic() < deadline:
            time.sleep(0.2)
        with roscore(port=port) as env:  # the same address, a new master that knows nobody
            after = subprocess.run([*stream, str(tmp_path / "2.csv")], env=env, capture_output=True, text=True,
                                   timeout=120)  # fmt: skip
            assert after.returncode == 0, after.stderr[-2000:]
    log = (tmp_path / "node.log").read_text()
    assert "roscore unreachable at" in log and "roscore restarted (run_id" in log
    sent = int(after.stdout.split()[1])  # "published N clouds in ..."
    received = [int(json.loads((tmp_path / f"{k}_diagnostics.json").read_text())[-1]["received"]) for k in (1, 2)]
    assert received[1] - received[0] == sent  # every cloud to the new master reached the node
    assert len((tmp_path / "2.csv").read_text().strip().splitlines()) > 1  # and scans came back


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_sigint_and_sigterm_stop_the_node_cleanly_with_no_process_left(tmp_path, sig):
    with roscore() as env:
        source = subprocess.Popen([*SOURCE, "soak", str(tmp_path / "s.csv"), "--seconds", "20", "--rate", "10"],
                                  env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
        try:
            with node(env, tmp_path / "node.log", PARAMS) as process:
                first_message(env, "/cad/scan")  # mid-stream, inference running
                os.kill(process.pid, sig)
                code = process.wait(timeout=15)
                with pytest.raises(ProcessLookupError):
                    os.killpg(process.pid, 0)  # its process group is empty: no orphan
        finally:
            source.kill()
            source.wait()
    assert code == 0
    log = (tmp_path / "node.log").read_text()
    assert "stopped (clean)" in log and "Traceback" not in log
