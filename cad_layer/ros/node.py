"""cad_costmap_node: PointCloud2 + tf -> CAD rays as LaserScan, OccupancyGrid, border Marker.

Thin on purpose: convert the message (C++ parser), look up poses with tf2, call CADRuntime,
publish. Clouds wait in a one-slot mailbox, so a slow model drops old clouds instead of queueing.
"""

from __future__ import annotations

import collections
import logging
import math
import threading
import time
from pathlib import Path

import numpy as np
import rospy
import tf2_ros
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import Header

from cad_layer import outputs
from cad_layer.backends import shared_threads
from cad_layer.ground import Mount
from cad_layer.model import SHIPPED_MODEL, CADModel
from cad_layer.pointcloud2 import pointcloud2_to_array
from cad_layer.ros import messages
from cad_layer.ros.health import diagnosis
from cad_layer.ros.master import MasterWatch
from cad_layer.ros.params import NodeParams
from cad_layer.ros.slot import LatestSlot
from cad_layer.runtime import CADRuntime, Refusal
from cad_layer.transforms import transform_to_matrix

NAME = "cad_costmap_node"
MOUNT_FIRST_WAIT = 0.5  # s the first cloud of a frame waits for tf ground_frame <- frame
LATENCY_WINDOW = 1000  # clouds the latency figures of /diagnostics cover (100 s at 10 Hz)


def resolve_model_path(path: str) -> Path:
    return Path(path).expanduser() if path else SHIPPED_MODEL


class CADCostmapNode:
    def __init__(self, params: NodeParams):
        self.p = params
        model = CADModel.load(  # raises with the reason
            resolve_model_path(params.model_path), params.device, params.backend, params.threads or shared_threads()
        )
        ego_box = tuple(params.ego_box) if params.ego_box else None
        self.runtime = CADRuntime(
            model, None if params.num_history < 0 else params.num_history, ego_box=ego_box,
            max_speed=params.max_speed, max_yaw_rate=params.max_yaw_rate, sensor_frame=params.sensor_frame,
        )  # fmt: skip
        self.grid = model.grid
        self.tf = tf2_ros.Buffer(cache_time=rospy.Duration(30.0))
        self.tf_listener = tf2_ros.TransformListener(self.tf)
        self.scan_pub = rospy.Publisher("cad/scan", messages.LaserScan, queue_size=1)
        self.grid_pub = (
            rospy.Publisher("cad/grid", messages.OccupancyGrid, queue_size=1) if params.publish_grid else None
        )
        self.border_pub = (
            rospy.Publisher("cad/border", messages.Marker, queue_size=1) if params.publish_border else None
        )
        self.diag_pub = rospy.Publisher("/diagnostics", messages.DiagnosticArray, queue_size=5)
        self.cells, self.corner = outputs.grid_cells(params.grid_size, params.grid_resolution)
        # (grid frame, base -> sensor) -> the cells' rays: recomputed only when the mount moves.
        self.cell_rays: tuple[str, np.ndarray | None, outputs.CellRays] | None = None
        self.slot = LatestSlot()
        self.latency_ms: collections.deque[float] = collections.deque(maxlen=LATENCY_WINDOW)
        self.counts = collections.Counter()
        self.warned: dict[str, float] = {}  # refusal kind -> when it was last logged
        self.reported: dict[str, int] = {}  # the totals of the last /diagnostics summary
        self.last_arrival: float | None = None  # time.monotonic() of the last cloud, used or not
        self.mounts: dict[str, Mount] = {}  # cloud frame -> its mount, while tf is static
        self.mount_asked: set[str] = set()  # cloud frames whose mount was looked up once (with a wait)
        self.stale_reported = False
        self.lock = threading.Lock()
        self.sub = rospy.Subscriber("points", PointCloud2, self.on_cloud, queue_size=1, buff_size=1 << 25)
        self.master_watch = MasterWatch(NAME)
        self.log_start(model)

    def log_start(self, model: CADModel) -> None:
        rospy.loginfo("%s: parameters %s", NAME, self.p.model_dump())
        rospy.loginfo(
            "%s: model %s (%s, f=%d used of %d, %d x %d bins, R %.1f m, backend %s); directions below "
            "confidence %.2f are published unknown (NaN / -1)",
            NAME, resolve_model_path(self.p.model_path), model.meta.fusion, self.runtime.num_history,
            model.num_frames - 1, self.grid.num_radial, self.grid.num_directions, self.grid.radius,
            model.backend_name, self.p.min_confidence,
        )  # fmt: skip
        rospy.loginfo(
            "%s: waiting for sensor_msgs/PointCloud2 on %s, tf %s <- <cloud frame> (history) and tf %s <- "
            "<cloud frame> (the LiDAR's height; fallback ~sensor_height %s)",
            NAME, self.sub.resolved_name, self.p.odom_frame, self.p.ground_frame,
            f"{self.p.sensor_height:.2f} m" if self.p.sensor_height > 0 else "unset",
        )  # fmt: skip

    # -- the loop ---------------------------------------------------------------------------
    def spin(self) -> None:
        while not rospy.is_shutdown():
            item = self.slot.take(timeout=0.05)
            if item is not None:
                self.stale_reported = False
                try:
                    self.process(*item)
                except Exception as error:  # a bad frame must not stop the worker: log it, go on
                    self.counts["failed"] += 1
                    rospy.logerr_throttle(5.0, "%s: inference failed, frame dropped: %r", NAME, error)
            elif self._input_stopped():
                self._report_stale()

    def report(self) -> None:
        """/diagnostics every diagnostics_period of wall time, on its own thread: a long inference (a
        2-million-point cloud) or a paused bag clock must not silence it."""
        while not rospy.core.is_shutdown_requested():
            rospy.rostime.wallsleep(self.p.diagnostics_period)
            try:
                self.publish_diagnostics()
            except rospy.ROSException:  # shutting down: the publisher is closed
                return

    def _input_stopped(self) -> bool:
        last = self.slot.last_receipt
        return last is not None and time.monotonic() - last > self.p.input_timeout

    def _report_stale(self) -> None:
        if not self.stale_reported:
            rospy.logwarn(
                "%s: no cloud on %s for %.1f s: publishing nothing until clouds return (outputs would be stale)",
                NAME, self.sub.resolved_name, self.p.input_timeout,
            )  # fmt: skip
            self.stale_reported = True

    # -- one cloud: converted and placed on arrival, inferred when the worker is free ---------------
    def on_cloud(self, msg: PointCloud2) -> None:
        received = self.last_arrival = time.monotonic()
        self.counts["arrived"] += 1
        frame = msg.header.frame_id.lstrip("/")
        if self._refused(self.runtime.refuse_frame(frame)):
            return
        try:
            points = pointcloud2_to_array(msg)
        except ValueError as error:
            self._refused(Refusal("malformed", f"a malformed cloud: {error}"))
            return
        if self._refused(self.runtime.refuse_points(points)):
            return
        stamp = msg.header.stamp.to_sec()
        if self.runtime.jumped_back(stamp):  # the runtime clears its history (and logs it) in push
            self.tf.clear()  # a bag started again: its transforms start again too
            self.mounts.clear()
            self.mount_asked.clear()
            rospy.logwarn("%s: time jumped back: tf buffer and mounts cleared", NAME)
        mount = self.mount(frame)
        if mount is None:
            self.counts["no_sensor_height"] += 1
            rospy.logerr_throttle(
                5.0, "%s: dropped a cloud: no tf %s <- %s and no ~sensor_height, so the LiDAR's height is unknown",
                NAME, self.p.ground_frame, frame,
            )  # fmt: skip
            return
        pose = self.lookup(self.p.odom_frame, frame, msg.header.stamp)
        if pose is None:
            self.counts["no_pose"] += 1
            rospy.logwarn_throttle(
                5.0, "%s: no tf %s <- %s at %.3f: single-frame prediction", NAME, self.p.odom_frame, frame, stamp
            )
        with self.lock:
            period = self.runtime.push(stamp, points, pose, mount, frame)
            inputs = self.runtime.inputs()
        self.slot.put((msg.header, frame, period, inputs), received)

    def _refused(self, refusal: Refusal | None) -> bool:
        """Counts and logs a refused cloud: one warning per kind every 5 s (rospy throttles per call
        site, which would let one kind hide the others)."""
        if refusal is None:
            return False
        self.counts[refusal.counter] += 1
        now = time.monotonic()
        if now - self.warned.get(refusal.counter, -math.inf) >= 5.0:
            self.warned[refusal.counter] = now
            rospy.logwarn("%s: dropped %s", NAME, refusal.reason)
        return True

    def process(self, item, received: float) -> None:
        header, frame, period, inputs = item
        if time.monotonic() - received > self.p.input_timeout:
            self.counts["expired"] += 1  # waited longer than the input timeout: stale
            return
        result = self.runtime.predict(inputs)
        if result.frames_used < self.runtime.num_history + 1:
            self.counts["partial_history"] += 1
        self.publish(header, frame, result, period)
        self.latency_ms.append(1e3 * (time.monotonic() - received))
        self.counts["published"] += 1

    def mount(self, frame: str) -> Mount | None:
        """The LiDAR's mount from tf ground_frame <- frame (cached: mounts are static), else ~sensor_height."""
        if frame in self.mounts:
            return self.mounts[frame]
        # The latest mount. Without a ~sensor_height to fall back on, the first cloud of a frame waits up
        # to MOUNT_FIRST_WAIT for it (a bag's or a driver's /tf_static can arrive just after the first
        # cloud, which would otherwise be dropped); later ones, and any with a fallback, do not wait.
        first = frame not in self.mount_asked and self.p.sensor_height <= 0
        self.mount_asked.add(frame)
        transform = self.lookup(self.p.ground_frame, frame, rospy.Time(0), timeout=MOUNT_FIRST_WAIT if first else 0.0) \
            if self.p.ground_frame else None  # fmt: skip
        try:
            if transform is not None:
                self.mounts[frame] = Mount.from_tf(transform, f"tf {self.p.ground_frame} <- {frame}")
                rospy.loginfo("%s: LiDAR mount from tf %s <- %s: %s", NAME, self.p.ground_frame, frame,
                              self.mounts[frame])  # fmt: skip
                return self.mounts[frame]
        except ValueError as error:
            rospy.logerr_throttle(5.0, "%s: tf %s <- %s is no mount: %s", NAME, self.p.ground_frame, frame, error)
        if self.p.sensor_height > 0:
            rospy.logwarn_once("%s: no tf %s <- %s: using ~sensor_height %.2f m, level", NAME, self.p.ground_frame,
                               frame, self.p.sensor_height)  # fmt: skip
            return Mount(self.p.sensor_height, source="~sensor_height")
        return None

    def lookup(self, target: str, source: str, stamp, timeout: float | None = None) -> np.ndarray | None:
        """The transform at `stamp`, waiting up to `timeout` s (default ~transform_tolerance) of wall
        time: tf2's own timeout runs on the ROS clock, which stops with a paused or finished bag under
        use_sim_time and would hang the node."""
        deadline = time.monotonic() + (self.p.transform_tolerance if timeout is None else timeout)
        while True:
            try:
                t = self.tf.lookup_transform(target, source, stamp)  # no wait
            except tf2_ros.TransformException:  # lookup, connectivity, extrapolation
                if time.monotonic() >= deadline or rospy.is_shutdown():
                    return None
                time.sleep(0.002)
                continue
            return transform_to_matrix(t.transform)

    def publish(self, header: Header, frame: str, result, period: float) -> None:
        known = outputs.known_mask(result.confidence, self.p.min_confidence)
        radius = self.grid.radius
        ranges = outputs.scan_ranges(result.depths, known, radius, self.p.use_inf)
        out_header = Header(stamp=header.stamp, frame_id=frame)
        self.scan_pub.publish(messages.laser_scan(out_header, ranges, result.confidence, radius, period))
        if self.grid_pub is not None:
            self.grid_pub.publish(self.grid_message(out_header, frame, result.depths, known))
        if self.border_pub is not None:
            xy = outputs.border_points(result.depths, known, radius)
            self.border_pub.publish(messages.border_marker(out_header, xy))

    def grid_message(self, header: Header, frame: str, depths: np.ndarray, known: np.ndarray):
        """The window centred on base_frame (or the sensor when it cannot be placed)."""
        grid_frame, base_to_sensor = frame, None
        if self.p.base_frame and self.p.base_frame != frame:
            base_to_sensor = self.lookup(frame, self.p.base_frame, header.stamp)
            if base_to_sensor is None:
                rospy.logwarn_throttle(5.0, "%s: no tf %s <- %s: cad/grid in %s", NAME, frame, self.p.base_frame, frame)
            else:
                grid_frame = self.p.base_frame
        data = outputs.occupancy(depths, known, self.grid.radius, self.rays_of_cells(grid_frame, base_to_sensor))
        grid_header = Header(stamp=header.stamp, frame_id=grid_frame)
        return messages.occupancy_grid(grid_header, data, self.p.grid_resolution, self.corner, header.stamp)

    def rays_of_cells(self, grid_frame: str, base_to_sensor: np.ndarray | None) -> outputs.CellRays:
        if self.cell_rays is not None:
            frame, placed, rays = self.cell_rays
            unmoved = (placed is None) == (base_to_sensor is None) and (
                placed is None or np.allclose(placed, base_to_sensor, atol=1e-6)
            )
            if frame == grid_frame and unmoved:
                return rays
        cells = self.cells
        if base_to_sensor is not None:
            flat = np.concatenate([cells.reshape(-1, 2), np.zeros((cells[..., 0].size, 1))], axis=1)
            cells = (flat @ base_to_sensor[:3, :3].T + base_to_sensor[:3, 3])[:, :2].reshape(cells.shape)
        rays = outputs.CellRays(cells, self.grid.num_directions)
        self.cell_rays = (grid_frame, base_to_sensor, rays)
        return rays

    def publish_diagnostics(self) -> None:
        lat = np.asarray(self.latency_ms)
        totals = {
            "received": self.slot.received,
            "dropped_while_busy": self.slot.dropped,
            "time_jumps": self.runtime.time_jumps,
            "pose_jumps": self.runtime.pose_jumps,
            "roscore_restarts": self.master_watch.restarts,
            **dict(self.counts),
        }
        period = {k: v - self.reported.get(k, 0) for k, v in totals.items()}  # since the last summary
        self.reported = totals
        stopped = self.last_arrival is not None and time.monotonic() - self.last_arrival > self.p.input_timeout
        level, message = diagnosis(self.counts["arrived"], stopped, period)
        values = {
            "latency_ms_median": float(np.median(lat)) if lat.size else float("nan"),
            "latency_ms_p95": float(np.percentile(lat, 95)) if lat.size else float("nan"),
            **totals,
        }
        header = Header(stamp=rospy.Time.now())
        self.diag_pub.publish(messages.diagnostics(header, f"{NAME}: {rospy.get_name()}", level, message, values))


class ToRosout(logging.Handler):
    """The runtime's log records (history cleared, backend fallbacks) into rospy's log and /rosout."""

    def emit(self, record: logging.LogRecord) -> None:
        log = rospy.logerr if record.levelno >= logging.ERROR else (
            rospy.logwarn if record.levelno >= logging.WARNING else rospy.loginfo)  # fmt: skip
        log("%s: %s", NAME, record.getMessage())


def main() -> None:
    rospy.init_node(NAME)
    runtime_log = logging.getLogger("cad_layer")
    runtime_log.addHandler(ToRosout())
    runtime_log.setLevel(logging.INFO)
    runtime_log.propagate = False  # rospy's own handlers would print it a second time
    try:
        params = NodeParams.read(rospy.get_param)
        node = CADCostmapNode(params)
    except (ValueError, FileNotFoundError) as error:
        rospy.logfatal("%s: cannot start: %s", NAME, error)
        raise SystemExit(1) from None
    worker = threading.Thread(target=node.spin, name="cad_inference", daemon=True)
    worker.start()
    threading.Thread(target=node.report, name="cad_diagnostics", daemon=True).start()
    rospy.spin()  # until SIGINT, SIGTERM or rosnode kill
    worker.join(timeout=2.0)  # the frame being inferred finishes; nothing new starts
    rospy.loginfo("%s: stopped (%s); %d clouds published", NAME, "clean" if not worker.is_alive() else
                  "inference still running", node.counts["published"])  # fmt: skip
