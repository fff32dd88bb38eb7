"""Publishes malformed PointCloud2 messages on `points` (run as its own ROS process by the tests)."""

import struct
import sys
import time

import rospy
from sensor_msgs.msg import PointCloud2, PointField

F32 = PointField.FLOAT32


def cloud(fields, width, data, frame="lidar", point_step=16):
    msg = PointCloud2(height=1, width=width, fields=fields, is_bigendian=False, point_step=point_step)
    msg.header.frame_id, msg.row_step, msg.data, msg.is_dense = frame, width * point_step, data, False
    return msg


XYZI = [PointField(n, 4 * k, F32, 1) for k, n in enumerate("xyz")] + [PointField("intensity", 12, F32, 1)]
BAD = [
    cloud(XYZI[:2], 4, bytes(64)),  # no z field
    cloud(XYZI, 10, bytes(40)),  # data shorter than width * point_step
    cloud(XYZI, 0, b""),  # empty
    cloud(XYZI, 3, struct.pack("<12f", *[float("nan")] * 12)),  # all NaN
    cloud(XYZI, 1, struct.pack("<4f", 1, 2, 0, 0), frame=""),  # no frame
]

if __name__ == "__main__":
    rospy.init_node("bad_clouds", disable_signals=True)
    pub = rospy.Publisher("points", PointCloud2, queue_size=10)
    deadline = time.monotonic() + 30  # wall time: under use_sim_time there is no clock yet
    while pub.get_num_connections() == 0:
        if time.monotonic() > deadline:
            sys.exit("no subscriber on points")
        time.sleep(0.1)
    for msg in BAD:
        pub.publish(msg)
        time.sleep(0.3)
    print(f"published {len(BAD)} bad clouds")
