"""A live LiDAR for cad_costmap_node: cad-sim clouds published on `points` with their tf, in wall
time, and what the node answers on cad/scan and /diagnostics. Run as its own ROS process:

    python tests/ros_cloud_source.py faults OUT.json           # the fault phases (tests/test_node_faults.py)
    python tests/ros_cloud_source.py soak OUT.csv --seconds S   # a steady stream (benchmarks/soak_node.py)

The clouds are a cad-sim street sequence played forward and back again, so the robot's pose stays
continuous however long the stream runs. tf: odom -> base_footprint per cloud, base_footprint ->
lidar (the mount) and base_footprint -> base_link latched.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import threading
import time

import numpy as np
import rospy
import tf2_ros
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TransformStamped
from sensor_msgs.msg import LaserScan, PointCloud2, PointField

from cad_layer.ground import Mount
from cad_train.common.ros_processes import in_flight
from cad_train.sim.generate import SequenceConfig, frame_stream

FRAME = "lidar"
FIELDS = [PointField(n, 4 * k, PointField.FLOAT32, 1) for k, n in enumerate(("x", "y", "z", "intensity"))]


def to_cloud(points: np.ndarray, stamp: rospy.Time, frame: str = FRAME) -> PointCloud2:
    points = np.ascontiguousarray(points, np.float32)
    msg = PointCloud2(height=1, width=len(points), fields=FIELDS, is_bigendian=False, point_step=16)
    msg.header.stamp, msg.header.frame_id = stamp, frame
    msg.row_step, msg.data, msg.is_dense = 16 * len(points), points.tobytes(), False
    return msg


def transform(parent: str, child: str, matrix: np.ndarray, stamp: rospy.Time) -> TransformStamped:
    t = TransformStamped()
    t.header.stamp, t.header.frame_id, t.child_frame_id = stamp, parent, child
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = matrix[:3, 3]
    w = np.sqrt(max(1.0 + np.trace(matrix[:3, :3]), 1e-12)) / 2  # rotations here stay far from 180 degrees
    r = matrix[:3, :3]
    t.transform.rotation.x = (r[2, 1] - r[1, 2]) / (4 * w)
    t.transform.rotation.y = (r[0, 2] - r[2, 0]) / (4 * w)
    t.transform.rotation.z = (r[1, 0] - r[0, 1]) / (4 * w)
    t.transform.rotation.w = w
    return t


class Source:
    """Publishes clouds with tf; records every scan and diagnostics summary the node sends back."""

    def __init__(self, sensor: str, frames: int, seed: int = 3):
        config = SequenceConfig(scenario="street", seed=seed, frames=frames, sensor=sensor, sequence="s")
        self.height = config.resolved_vehicle().sensor_height
        self.mount = Mount(self.height).model_frame()  # base_footprint -> lidar
        stream = [(scan.points, pose) for _, _, pose, scan, _, _ in frame_stream(config)]
        self.clouds = stream + stream[-2:0:-1]  # forward, then back: the pose never jumps
        self.k = 0
        self.offset = np.eye(4)  # odom's error: moved by the tf_jump phase, kept from then on
        self.lock = threading.Lock()
        self.scans: list[tuple[float, float, int]] = []  # (stamp, receipt, finite ranges)
        self.ranges: dict[float, list[float]] = {}  # stamp -> ranges, while keep_ranges
        self.keep_ranges = False
        self.diagnostics: list[dict] = []
        self.cloud_pub = rospy.Publisher("points", PointCloud2, queue_size=2)
        self.tf = tf2_ros.TransformBroadcaster()
        self.tf_static = tf2_ros.StaticTransformBroadcaster()
        rospy.Subscriber("cad/scan", LaserScan, self._on_scan, queue_size=100)
        rospy.Subscriber("/diagnostics", DiagnosticArray, self._on_diagnostics, queue_size=100)
        now = rospy.Time.now()
        static = [
            transform("base_footprint", FRAME, self.mount, now),
            transform("base_footprint", "base_link", np.eye(4), now),
        ]
        self.tf_static.sendTransform(static)

    def wait_for_node(self, timeout: float = 60.0) -> None:
        deadline = time.monotonic() + timeout
        while self.cloud_pub.get_num_connections() == 0 or not self.diagnostics:
            if time.monotonic() > deadline:
                sys.exit("cad_costmap_node did not subscribe to points or publish /diagnostics")
            time.sleep(0.05)

    def wait_until_handled(self, timeout: float = 15.0) -> None:
        """Until a summary sent well after the last cloud (0.3 s: it has arrived) says nothing is in
        flight: every cloud the node took is published or dropped. At most `timeout` s."""
        after, deadline = time.time() + 0.3, time.monotonic() + timeout
        while time.monotonic() < deadline:
            with self.lock:
                last = self.diagnostics[-1] if self.diagnostics else {"time": 0.0}
            if last["time"] > after and in_flight(last) == 0:
                time.sleep(0.1)  # the last scan, sent before that summary, arrives
                return
            time.sleep(0.05)

    def _on_scan(self, msg: LaserScan) -> None:
        with self.lock:
            finite = int(np.isfinite(np.asarray(msg.ranges)).sum())
            self.scans.append((msg.header.stamp.to_sec(), time.time(), finite))
            if self.keep_ranges:
                self.ranges[msg.header.stamp.to_sec()] = list(msg.ranges)

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        status = msg.status[0]
        with self.lock:
            self.diagnostics.append({
                "time": time.time(), "level": int(status.level), "message": status.message,
                **{kv.key: kv.value for kv in status.values},
            })  # fmt: skip

    def next_cloud(self) -> tuple[np.ndarray, np.ndarray]:
        points, pose = self.clouds[self.k % len(self.clouds)]
        self.k += 1
        return points, pose

    def publish(self, points=None, pose=None, stamp=None, frame=FRAME, odom: bool = True, tf_delay: float = 0.0):
        """One cloud (the next of the sequence unless given) and its odom tf, `tf_delay` s after it."""
        if points is None:
            points, pose = self.next_cloud()
        stamp = stamp or rospy.Time.now()
        odom_tf = transform("odom", "base_footprint", self.offset @ pose @ np.linalg.inv(self.mount), stamp)
        if odom and tf_delay <= 0:
            self.tf.sendTransform(odom_tf)
        self.cloud_pub.publish(to_cloud(points, stamp, frame))
        if odom and tf_delay > 0:
            time.sleep(tf_delay)
            self.tf.sendTransform(odom_tf)
        return stamp

    def stream(self, count: int, rate: float, **kwargs) -> None:
        start = time.monotonic()
        for k in range(count):
            time.sleep(max(0.0, start + k / rate - time.monotonic()))
            self.publish(**kwargs)


def bad_points(points: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """The cloud with a fifth of its points given NaN or +-Inf in x, y, z or intensity."""
    bad = points.copy()
    rows = rng.choice(len(bad), len(bad) // 5, replace=False)
    bad[rows, rng.integers(0, 4, len(rows))] = rng.choice([np.nan, np.inf, -np.inf], len(rows))
    return bad


def run_faults(source: Source, out: str) -> None:
    """Each phase streams at 10 Hz (diagnostics_period 0.5 s: every phase spans summaries of its own)
    and then records the scans and summaries that arrived while it ran."""
    phases, saved = {}, {}
    rng = np.random.default_rng(0)

    def phase(name: str, action, settle: float = 0.6) -> None:
        with source.lock:
            scans0, diag0 = len(source.scans), len(source.diagnostics)
        begin = time.time()
        stamps = action()
        time.sleep(settle)
        with source.lock:
            phases[name] = {
                "begin": begin, "end": time.time(), "stamps": stamps or [],
                "scans": source.scans[scans0:], "diagnostics": source.diagnostics[diag0:],
            }  # fmt: skip

    phase("steady", lambda: source.stream(15, 10.0))
    phase("tf_late", lambda: source.stream(10, 10.0, tf_delay=0.05))
    phase("tf_missing", lambda: source.stream(10, 10.0, odom=False))
    phase("steady_after_tf", lambda: source.stream(10, 10.0))

    def tf_jump():
        source.stream(5, 10.0)
        source.offset = np.eye(4)
        source.offset[0, 3] = 30.0  # odom jumps 30 m and stays there
        source.stream(5, 10.0)

    phase("tf_jump", tf_jump)

    def clock_back():
        source.stream(5, 10.0)
        back = rospy.Duration(20.0)
        start = time.monotonic()
        for k in range(10):  # the stamps go back 20 s (a bag loop) and run on from there
            time.sleep(max(0.0, start + k / 10.0 - time.monotonic()))
            source.publish(stamp=rospy.Time.now() - back)

    phase("clock_back", clock_back)
    phase("steady_after_clock", lambda: source.stream(10, 10.0))
    # faster than the node can infer (the 128 x 384 model takes 11-25 ms a cloud: it kept up with 50 Hz)
    phase("burst", lambda: source.stream(100, 200.0), settle=1.0)
    phase("after_burst", lambda: source.stream(10, 10.0))

    def sizes():
        points, pose = source.next_cloud()
        stamps = []
        for size in (0, 1):
            stamps.append(source.publish(points[:size], pose).to_sec())
            time.sleep(0.3)
        big = np.tile(points, (2_000_000 // len(points) + 1, 1))[:2_000_000]
        big[:, :3] += rng.normal(0, 0.01, (len(big), 3)).astype(np.float32)
        stamps.append(source.publish(big, pose).to_sec())
        time.sleep(3.0)
        return stamps

    phase("sizes", sizes, settle=2.0)
    phase("after_sizes", lambda: source.stream(15, 10.0))  # the big cloud leaves the history

    def nan_inf():
        source.keep_ranges = True
        stamps = []
        for k in range(3):  # without odom tf: single-frame predictions the test can redo offline
            points, _ = source.next_cloud()
            bad = bad_points(points, rng)
            saved[f"cloud{k}"] = bad
            stamps.append(source.publish(bad, np.eye(4), odom=False).to_sec())
            time.sleep(0.5)
        return stamps

    phase("nan_inf", nan_inf)
    phases["nan_inf"]["ranges"] = {str(k): v for k, v in source.ranges.items()}
    phase("wrong_frame", lambda: source.stream(12, 10.0, frame="camera"))
    phase("steady_last", lambda: source.stream(10, 10.0))
    phase("stopped", lambda: time.sleep(1.5))
    np.savez(out.replace(".json", "_clouds.npz"), height=source.height, **saved)
    with open(out, "w") as f:
        json.dump(phases, f)


def run_soak(source: Source, out: str, seconds: float, rate: float) -> None:
    """Streams for `seconds` at `rate` Hz; writes one row per scan: when it came, its latency."""
    start = time.monotonic()
    k = 0
    while time.monotonic() - start < seconds and not rospy.is_shutdown():
        time.sleep(max(0.0, start + k / rate - time.monotonic()))
        source.publish()
        k += 1
    source.wait_until_handled()
    with open(out, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["receipt", "latency_ms"])
        with source.lock:
            writer.writerows([(f"{r:.3f}", f"{1e3 * (r - s):.2f}") for s, r, _ in source.scans])
    with open(out.replace(".csv", "_diagnostics.json"), "w") as f:
        json.dump(source.diagnostics, f)
    print(f"published {k} clouds in {time.monotonic() - start:.0f} s, got {len(source.scans)} scans")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mode", choices=["faults", "soak"])
    parser.add_argument("out")
    parser.add_argument("--seconds", type=float, default=120.0)
    parser.add_argument("--rate", type=float, default=20.0)
    parser.add_argument("--sensor", default="vlp16")
    parser.add_argument("--frames", type=int, default=12)
    args = parser.parse_args()
    rospy.init_node("cloud_source", disable_signals=True)
    source = Source(args.sensor, args.frames)
    source.wait_for_node()
    if args.mode == "faults":
        run_faults(source, args.out)
    else:
        run_soak(source, args.out, args.seconds, args.rate)


if __name__ == "__main__":
    main()
