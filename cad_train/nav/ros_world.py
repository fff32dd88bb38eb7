"""`cad-sim live` / `rosrun cad_layer cad_sim_world`: a navigation scenario as a ROS 1 robot.

Publishes /clock (simulated time, advanced in step with the wall clock), /tf map -> odom (a perfect
localisation) and odom -> base_footprint (the drifting odometry), /tf_static base_footprint -> lidar
(the mount), the LiDAR's PointCloud2 on `points` at 10 Hz, the route on `route` (nav_msgs/Path in
map, latched); drives the robot by
geometry_msgs/Twist on `cmd_vel` (a command older than 0.5 s is a stop); judges the run as the
ROS-free loop does (cad_train.nav.world_sim) and publishes its outcome as JSON on `outcome`
(std_msgs/String, latched). Start the other nodes with use_sim_time true.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np
import rospy
import tf2_ros
from geometry_msgs.msg import PoseStamped, TransformStamped, Twist
from nav_msgs.msg import Path as PathMsg
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import PointCloud2, PointField
from std_msgs.msg import Header, String

from cad_train.nav.scenarios import build_scenario
from cad_train.nav.world_sim import PHYSICS_DT, SENSOR_PERIOD, WorldSim
from cad_train.sim.bag import FOOTPRINT_FRAME, ODOM_FRAME, SENSOR_FRAME, quaternion

MAP_FRAME = "map"

T0 = 100.0  # s of simulated time at the start (0 means "latest" to tf)
COMMAND_TIMEOUT = 0.5  # s of wall time after which an unrepeated command stops the robot
NAME = "cad_sim_world"


def cloud_message(header: Header, points: np.ndarray) -> PointCloud2:
    fields = [PointField(name, 4 * i, PointField.FLOAT32, 1) for i, name in enumerate(("x", "y", "z", "intensity"))]
    data = np.ascontiguousarray(points, np.float32)
    return PointCloud2(
        header=header, height=1, width=len(data), fields=fields, is_bigendian=False, point_step=16,
        row_step=16 * len(data), data=data.tobytes(), is_dense=True,
    )  # fmt: skip


def transform(stamp, parent: str, child: str, matrix: np.ndarray) -> TransformStamped:
    msg = TransformStamped()
    msg.header.stamp, msg.header.frame_id, msg.child_frame_id = stamp, parent, child
    msg.transform.translation.x, msg.transform.translation.y, msg.transform.translation.z = matrix[:3, 3]
    q = quaternion(matrix[:3, :3])
    msg.transform.rotation.x, msg.transform.rotation.y, msg.transform.rotation.z, msg.transform.rotation.w = q
    return msg


def route_message(stamp, route: np.ndarray) -> PathMsg:
    msg = PathMsg(header=Header(stamp=stamp, frame_id=MAP_FRAME))
    for x, y in route:
        pose = PoseStamped(header=msg.header)
        pose.pose.position.x, pose.pose.position.y = float(x), float(y)
        pose.pose.orientation.w = 1.0
        msg.poses.append(pose)
    return msg


class LiveWorld:
    def __init__(self, scenario: str, mode: str, seed: int, wait: float = 60.0):
        self.built = build_scenario(scenario, mode, seed)
        self.sim = WorldSim(self.built)
        self.command = (0.0, 0.0, -math.inf)  # v, w, wall time received
        self.clock = rospy.Publisher("/clock", Clock, queue_size=10)
        self.points = rospy.Publisher("points", PointCloud2, queue_size=2)
        self.route = rospy.Publisher("route", PathMsg, queue_size=1, latch=True)
        self.outcome = rospy.Publisher("outcome", String, queue_size=1, latch=True)
        self.tf = tf2_ros.TransformBroadcaster()
        self.tf_static = tf2_ros.StaticTransformBroadcaster()
        self.cmd = rospy.Subscriber("cmd_vel", Twist, self.on_command, queue_size=1)
        self.wait = wait

    def on_command(self, msg: Twist) -> None:
        self.command = (msg.linear.x, msg.angular.z, time.monotonic())

    def stamp(self) -> rospy.Time:
        return rospy.Time.from_sec(T0 + self.sim.t)

    def _wait_for_peers(self) -> None:
        """Until something listens to the clouds and something commands the robot: the model and the
        planner take seconds to load, and the run's clock must not start without them."""
        deadline = time.monotonic() + self.wait
        while not rospy.is_shutdown() and time.monotonic() < deadline:
            self.clock.publish(Clock(clock=self.stamp()))
            if self.points.get_num_connections() > 0 and self.cmd.get_num_connections() > 0:
                return
            time.sleep(0.1)
        rospy.logwarn("%s: starting after %.0f s without a cloud subscriber and a cmd_vel publisher", NAME, self.wait)

    def spin(self) -> dict:
        sim, built = self.sim, self.built
        mount = np.eye(4)
        mount[2, 3] = built.vehicle.sensor_height
        self.tf_static.sendTransform(transform(self.stamp(), FOOTPRINT_FRAME, SENSOR_FRAME, mount))
        self.route.publish(route_message(self.stamp(), built.route))
        rospy.loginfo("%s: %s %s seed %d, route %.1f m; waiting for the obstacle layer and a planner",
                      NAME, built.name, built.mode, built.seed, built.route_length)  # fmt: skip
        self._wait_for_peers()
        start, k = time.monotonic(), 0
        while not rospy.is_shutdown() and sim.outcome is None:
            stamp = self.stamp()
            self.clock.publish(Clock(clock=stamp))
            if k % SENSOR_PERIOD == 0:
                points, sensor_pose = sim.scan()
                base = sensor_pose.copy()
                base[2, 3] = 0.0
                self.tf.sendTransform(transform(stamp, ODOM_FRAME, FOOTPRINT_FRAME, base))
                self.tf.sendTransform(transform(stamp, MAP_FRAME, ODOM_FRAME, sim.odom_in_world()))
                self.points.publish(cloud_message(Header(stamp=stamp, frame_id=SENSOR_FRAME), points))
            v, w, received = self.command
            fresh = time.monotonic() - received < COMMAND_TIMEOUT
            sim.advance(v if fresh else 0.0, w if fresh else 0.0)
            k += 1
            time.sleep(max(0.0, start + k * PHYSICS_DT - time.monotonic()))
        summary = self.summary()
        self.outcome.publish(String(json.dumps(summary)))
        rospy.loginfo("%s: %s", NAME, summary)
        return summary

    def summary(self) -> dict:
        sim, c = self.sim, self.sim.contact
        return {
            "scenario": self.built.name, "mode": self.built.mode, "seed": self.built.seed,
            "outcome": sim.outcome or "stopped", "collision": c.kind if c else None,
            "collided_with": c.what if c else None, "time_s": round(sim.t, 2),
        }  # fmt: skip


def main(scenario: str | None = None, mode: str | None = None, seed: int | None = None) -> dict:
    """The node; arguments override the private parameters ~scenario, ~mode, ~seed. With
    ~summary_file the outcome is also written there as JSON."""
    rospy.init_node(NAME)
    world = LiveWorld(
        scenario or rospy.get_param("~scenario", "driveway"),
        mode or rospy.get_param("~mode", "static"),
        int(seed if seed is not None else rospy.get_param("~seed", 0)),
        float(rospy.get_param("~wait", 60.0)),
    )
    summary = world.spin()
    summary_file = rospy.get_param("~summary_file", "")
    if summary_file:
        Path(summary_file).write_text(json.dumps(summary, indent=1))
    if rospy.get_param("~linger", 2.0) > 0:  # latched outcome stays readable a moment, the clock ticks on
        end = time.monotonic() + float(rospy.get_param("~linger", 2.0))
        while not rospy.is_shutdown() and time.monotonic() < end:
            world.clock.publish(Clock(clock=world.stamp()))
            time.sleep(0.05)
    return summary
