"""ROS 1 processes for the demo, the benchmarks and the tests: a fresh roscore on a free loopback
port, the node under rosrun, rosbag record and play. Subprocesses only; nothing here imports rospy,
so one Python process can use several masters one after another."""

import contextlib
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import yaml


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


PACKAGE_ROOT = Path(__file__).resolve().parents[2]  # the folder with package.xml


def package_env(base) -> dict:
    """`base` with this package on ROS_PACKAGE_PATH and this interpreter's bin first on PATH, so that
    rosrun finds the node and its `#!/usr/bin/env python3` is the interpreter that has torch."""
    env = dict(base)
    paths = [p for p in env.get("ROS_PACKAGE_PATH", "").split(":") if p]
    env["ROS_PACKAGE_PATH"] = ":".join([str(PACKAGE_ROOT), *(p for p in paths if p != str(PACKAGE_ROOT))])
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    return env


@contextlib.contextmanager
def roscore(timeout: float = 30.0, port: int | None = None):
    """Yields an environment (dict) whose ROS_MASTER_URI points at a fresh master (on `port`, else a
    free one); stops it after."""
    port = port or free_port()
    env = dict(
        package_env(os.environ),
        ROS_MASTER_URI=f"http://127.0.0.1:{port}",
        ROS_IP="127.0.0.1",
        ROS_HOME=os.environ.get("ROS_HOME", "/tmp/cad_layer_ros_home"),
    )
    process = subprocess.Popen(
        ["roscore", "-p", str(port)],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + timeout
        while subprocess.run(["rosparam", "get", "/run_id"], env=env, capture_output=True).returncode != 0:
            if process.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"roscore on port {port} did not come up")
            time.sleep(0.3)
        yield env
    finally:
        stop(process)


def stop(process: subprocess.Popen, timeout: float = 15) -> int:
    """SIGINT to the process group (started with start_new_session), SIGKILL after `timeout` s."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(process.pid, signal.SIGINT)
    try:
        return process.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGKILL)
        return process.wait()


def wait_for(predicate, timeout: float, what: str, poll: float = 0.2) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise RuntimeError(f"timed out after {timeout:.0f} s waiting for {what}")
        time.sleep(poll)


@contextlib.contextmanager
def node(env: dict, log_path, params: dict | None = None, ready: str = "waiting for sensor_msgs/PointCloud2",
         command: tuple[str, ...] = ("rosrun", "cad_layer", "cad_costmap_node")):  # fmt: skip
    """The node (`command`: rosrun's by default) with private params; waits for `ready` in its log."""
    args = [f"_{k}:={v}" for k, v in (params or {}).items()]
    with open(log_path, "w") as log:
        process = subprocess.Popen(
            [*command, *args], env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
        )
    try:
        wait_for(lambda: ready in Path(log_path).read_text() or process.poll() is not None, 90, f"log {ready!r}")
        if process.poll() is not None:
            tail = Path(log_path).read_text().strip().splitlines()[-3:]
            raise RuntimeError(f"cad_costmap_node exited ({process.returncode}): " + " | ".join(tail))
        yield process
    finally:
        stop(process)


@contextlib.contextmanager
def record(env: dict, out, topics: list[str]):
    """`rosbag record` of topics into out; waits until it subscribes to the first."""
    process = subprocess.Popen(
        ["rosbag", "record", "-q", "-O", str(out), *topics], env=env,
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
    )  # fmt: skip

    def subscribed() -> bool:
        info = subprocess.run(["rostopic", "info", topics[0]], env=env, capture_output=True, text=True).stdout
        return "record" in info.split("Subscribers:")[-1]

    try:
        wait_for(subscribed, 30, f"rosbag record to subscribe to {topics[0]}")
        yield process
    finally:
        stop(process)
        wait_for(lambda: os.path.exists(out), 10, f"{out} to be written")


def play(env: dict, bag, rate: float = 1.0, timeout: float = 120, topics=("/points", "/tf", "/tf_static")) -> None:
    """`rosbag play --clock` of the node's inputs, starting once each topic has a subscriber
    connected (without waiting, the first cloud is often lost)."""
    subprocess.run(
        ["rosbag", "play", "-q", "--clock", "--wait-for-subscribers", "-r", str(rate), str(bag), "--topics", *topics],
        env=env, check=True, timeout=timeout, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip


def diagnostics(env: dict, timeout: float = 30) -> tuple[str, dict[str, str]]:
    """The message and values of the next /diagnostics summary."""
    out = subprocess.run(["rostopic", "echo", "-n", "1", "/diagnostics"], env=env, capture_output=True, text=True,
                         timeout=timeout, check=True).stdout  # fmt: skip
    status = yaml.safe_load(out.split("\n---")[0])["status"][0]
    return status["message"], {kv["key"]: kv["value"] for kv in status["values"]}


def wait_for_diagnostics(env: dict, predicate, timeout: float, what: str) -> dict[str, str]:
    """Reads /diagnostics until predicate(message, values) holds; returns those values."""
    deadline = time.monotonic() + timeout
    while True:
        message, values = diagnostics(env, timeout)
        if predicate(message, values):
            return values
        if time.monotonic() > deadline:
            raise RuntimeError(f"timed out after {timeout:.0f} s waiting for {what}; last: {message} {values}")


def in_flight(values: dict[str, str]) -> int:
    """Clouds the node took (`received` in a /diagnostics summary) and has neither published nor
    dropped yet: the one being inferred and the one waiting."""
    done = sum(int(values.get(k, 0)) for k in ("published", "dropped_while_busy", "expired", "failed"))
    return int(values.get("received", 0)) - done


def handled_every_cloud(_: str, values: dict[str, str]) -> bool:
    """Every cloud the node took is published or dropped: nothing is being inferred or waiting."""
    return in_flight(values) == 0
