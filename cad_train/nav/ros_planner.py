"""`rosrun cad_layer cad_route_planner`: follows a route on the obstacle layer's cad/grid.

The planner of the ROS-free benchmark (cad_train.nav.planner) behind ROS topics: the latest
cad/grid (nav_msgs/OccupancyGrid, any frame tf can place in odom) replaces its costmap as the
`cad-grid` method does in `cad-nav`; the route comes on `route` (nav_msgs/Path in a fixed frame,
map here, moved into odom by tf at every step as a localised robot does); the pose from tf
odom <- base_footprint; `cmd_vel` (geometry_msgs/Twist) at 10 Hz. A sandbox planner for
trying the layer, not a replacement for move_base.
"""

from __future__ import annotations

import math
import threading

import numpy as np
import rospy
import tf2_ros
from geometry_msgs.msg import Twist
from nav_msgs.msg import OccupancyGrid
from nav_msgs.msg import Path as PathMsg

from cad_layer.outputs import OCCUPIED
from cad_layer.transforms import transform_to_matrix
from cad_train.nav.costmap import OdomRaster
from cad_train.nav.planner import RouteFollower
from cad_train.nav.robot import RobotSpec, RobotState

NAME = "cad_route_planner"
PERIOD = 0.1  # s


class RoutePlannerNode:
    def __init__(self, odom_frame: str = "odom", base_frame: str = "base_footprint"):
        self.odom_frame, self.base_frame = odom_frame, base_frame
        self.spec = RobotSpec()
        self.tf = tf2_ros.Buffer(cache_time=rospy.Duration(10.0))
        self.listener = tf2_ros.TransformListener(self.tf)
        self.lock = threading.Lock()
        self.follower: RouteFollower | None = None
        self.route_frame = odom_frame
        self.raster: OdomRaster | None = None
        self.last_pose: tuple[float, float, float, float] | None = None  # t, x, y, yaw
        self.velocity = (0.0, 0.0)
        self.cmd = rospy.Publisher("cmd_vel", Twist, queue_size=1)
        rospy.Subscriber("route", PathMsg, self.on_route, queue_size=1)
        rospy.Subscriber("cad/grid", OccupancyGrid, self.on_grid, queue_size=1, buff_size=1 << 24)
        self.timer = rospy.Timer(rospy.Duration(PERIOD), self.on_timer)
        rospy.loginfo("%s: waiting for a route on %s and cad/grid", NAME, rospy.resolve_name("route"))

    def on_route(self, msg: PathMsg) -> None:
        route = np.array([[p.pose.position.x, p.pose.position.y] for p in msg.poses], np.float64)
        if len(route) < 2:
            rospy.logerr("%s: a route needs two poses or more, got %d", NAME, len(route))
            return
        with self.lock:
            self.follower = RouteFollower(route, self.spec)
            self.route_frame = msg.header.frame_id or self.odom_frame
            self.raster = OdomRaster.around(route, margin=self.follower.p.window + 16.0)
        rospy.loginfo("%s: route of %d poses", NAME, len(route))

    def on_grid(self, msg: OccupancyGrid) -> None:
        with self.lock:
            raster = self.raster
        if raster is None:
            return
        try:
            t = self.tf.lookup_transform(self.odom_frame, msg.header.frame_id, msg.header.stamp, rospy.Duration(0.2))
        except (tf2_ros.LookupException, tf2_ros.ExtrapolationException, tf2_ros.ConnectivityException) as error:
            rospy.logwarn_throttle(5.0, "%s: cad/grid not placed in %s: %s", NAME, self.odom_frame, error)
            return
        info = msg.info
        cells = np.asarray(msg.data, np.int8).reshape(info.height, info.width)
        rows, cols = np.nonzero(cells == OCCUPIED)
        local = np.column_stack([info.origin.position.x + (cols + 0.5) * info.resolution,
                                 info.origin.position.y + (rows + 0.5) * info.resolution])  # fmt: skip
        m = transform_to_matrix(t.transform)
        odom = local @ m[:2, :2].T + m[:2, 3]
        fresh = OdomRaster(raster.x0, raster.y0, np.zeros_like(raster.lethal), raster.resolution)
        r, c, inside = fresh.index(odom)
        fresh.lethal[r[inside], c[inside]] = True
        with self.lock:
            self.raster = fresh

    def lookup(self, parent: str, child: str):
        try:
            return self.tf.lookup_transform(parent, child, rospy.Time(0))
        except (tf2_ros.LookupException, tf2_ros.ExtrapolationException, tf2_ros.ConnectivityException) as error:
            rospy.logwarn_throttle(5.0, "%s: no tf %s <- %s: %s", NAME, parent, child, error)
            return None

    def pose(self) -> tuple[float, float, float, float] | None:
        t = self.lookup(self.odom_frame, self.base_frame)
        if t is None:
            return None
        m = transform_to_matrix(t.transform)
        return t.header.stamp.to_sec(), m[0, 3], m[1, 3], math.atan2(m[1, 0], m[0, 0])

    def on_timer(self, _event) -> None:
        with self.lock:
            follower, raster = self.follower, self.raster
        pose = self.pose()
        placed = self.lookup(self.odom_frame, self.route_frame) if follower is not None else None
        if follower is None or raster is None or pose is None or placed is None:
            return
        m = transform_to_matrix(placed.transform)
        if self.last_pose is not None and pose[0] > self.last_pose[0]:
            dt = pose[0] - self.last_pose[0]
            turn = math.atan2(math.sin(pose[3] - self.last_pose[3]), math.cos(pose[3] - self.last_pose[3]))
            self.velocity = (math.hypot(pose[1] - self.last_pose[1], pose[2] - self.last_pose[2]) / dt, turn / dt)
        self.last_pose = pose
        state = RobotState(pose[1], pose[2], pose[3], *self.velocity)
        plan = follower.plan(state, lambda points: points @ m[:2, :2].T + m[:2, 3], raster, pose[0])
        command = Twist()
        command.linear.x, command.angular.z = plan.v, plan.w
        self.cmd.publish(command)


def main() -> None:
    rospy.init_node(NAME)
    RoutePlannerNode(rospy.get_param("~odom_frame", "odom"), rospy.get_param("~base_frame", "base_footprint"))
    rospy.spin()
