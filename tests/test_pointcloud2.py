"""PointCloud2 decoding against numpy structured arrays, for the layouts real drivers publish."""

import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore

from cad_layer import pointcloud2_to_array

TYPES = get_typestore(Stores.ROS1_NOETIC).types
PointField = TYPES["sensor_msgs/msg/PointField"]
PointCloud2 = TYPES["sensor_msgs/msg/PointCloud2"]
Header = TYPES["std_msgs/msg/Header"]
Time = TYPES["builtin_interfaces/msg/Time"]
DATATYPE = {"i1": 1, "u1": 2, "i2": 3, "u2": 4, "i4": 5, "u4": 6, "f4": 7, "f8": 8}


def layout(itemsize, byteorder="<", **fields):
    """A structured dtype with explicit offsets, like a driver's point struct (padding included)."""
    names = list(fields)
    return np.dtype(
        {
            "names": names,
            "formats": [byteorder + fields[n][0] for n in names],
            "offsets": [fields[n][1] for n in names],
            "itemsize": itemsize,
        }
    )


LAYOUTS = {
    # velodyne_pointcloud PointXYZIR + time: float intensity after a pad word
    "velodyne": layout(
        32, x=("f4", 0), y=("f4", 4), z=("f4", 8), intensity=("f4", 16), ring=("u2", 20), time=("f4", 24)
    ),
    # ouster-ros legacy point: many extra fields around float intensity
    "ouster": layout(
        48,
        x=("f4", 0),
        y=("f4", 4),
        z=("f4", 8),
        intensity=("f4", 16),
        t=("u4", 20),
        reflectivity=("u2", 24),
        ring=("u2", 26),
        ambient=("u2", 28),
        range=("u4", 32),
    ),
    # a driver publishing uint16 intensity
    "uint16_intensity": layout(16, x=("f4", 0), y=("f4", 4), z=("f4", 8), intensity=("u2", 12)),
    # livox_ros_driver2: packed, unaligned float64 timestamp
    "livox": layout(
        26,
        x=("f4", 0),
        y=("f4", 4),
        z=("f4", 8),
        intensity=("f4", 12),
        tag=("u1", 16),
        line=("u1", 17),
        timestamp=("f8", 18),
    ),
    "float64_xyz": layout(25, x=("f8", 0), y=("f8", 8), z=("f8", 16), reflectivity=("u1", 24)),
    "no_intensity": layout(12, x=("f4", 0), y=("f4", 4), z=("f4", 8)),
    "big_endian": layout(16, ">", x=("f4", 0), y=("f4", 4), z=("f4", 8), intensity=("f4", 12)),
}


def structured_points(dtype, n, seed=0):
    rng = np.random.default_rng(seed)
    points = np.zeros(n, dtype=dtype)
    for name in dtype.names:
        kind = dtype[name]
        points[name] = rng.uniform(-50, 50, n) if kind.kind == "f" else rng.integers(0, 200, n)
    return points


def expected_rows(points):
    intensity_name = next((n for n in ("intensity", "i", "reflectivity", "remission") if n in points.dtype.names), None)
    columns = [points[n].astype(np.float32) for n in ("x", "y", "z")]
    columns.append(points[intensity_name].astype(np.float32) if intensity_name else np.zeros(len(points), np.float32))
    return np.stack(columns, axis=1)


def rosbags_message(points, height=1, row_padding=0):
    dtype = points.dtype
    width = len(points) // height
    fields = [
        PointField(name=n, offset=dtype.fields[n][1], datatype=DATATYPE[dtype[n].str[1:]], count=1) for n in dtype.names
    ]
    rows = points.view(np.uint8).reshape(height, width * dtype.itemsize)
    data = np.concatenate([rows, np.zeros((height, row_padding), np.uint8)], axis=1).reshape(-1)
    return PointCloud2(
        header=Header(seq=0, stamp=Time(sec=0, nanosec=0), frame_id="lidar"),
        height=height,
        width=width,
        fields=fields,
        is_bigendian=dtype[0].byteorder == ">",
        point_step=dtype.itemsize,
        row_step=width * dtype.itemsize + row_padding,
        data=data,
        is_dense=True,
    )


@pytest.mark.parametrize("name", sorted(LAYOUTS))
def test_driver_layouts_decode_like_numpy(name):
    points = structured_points(LAYOUTS[name], 500)
    rows = pointcloud2_to_array(rosbags_message(points))
    assert rows.dtype == np.float32 and rows.shape == (500, 4)
    np.testing.assert_array_equal(rows, expected_rows(points))


def test_organized_cloud_with_row_padding():
    points = structured_points(LAYOUTS["velodyne"], 4 * 25, seed=1)
    rows = pointcloud2_to_array(rosbags_message(points, height=4, row_padding=12))
    np.testing.assert_array_equal(rows, expected_rows(points))


def test_non_finite_points_are_kept_for_the_pillarizer_to_drop():
    points = structured_points(LAYOUTS["no_intensity"], 3)
    points["x"][1] = np.nan
    rows = pointcloud2_to_array(rosbags_message(points))
    assert np.isnan(rows[1, 0]) and np.isfinite(rows[[0, 2]]).all()


def test_empty_cloud_gives_no_rows():
    msg = rosbags_message(structured_points(LAYOUTS["velodyne"], 0))
    assert pointcloud2_to_array(msg).shape == (0, 4)


@pytest.mark.ros
def test_messages_built_by_debian_sensor_msgs_point_cloud2():
    from sensor_msgs import point_cloud2
    from sensor_msgs.msg import PointField as RosPointField
    from std_msgs.msg import Header as RosHeader

    fields = [
        RosPointField("x", 0, RosPointField.FLOAT32, 1),
        RosPointField("y", 4, RosPointField.FLOAT32, 1),
        RosPointField("z", 8, RosPointField.FLOAT32, 1),
        RosPointField("intensity", 12, RosPointField.UINT16, 1),
        RosPointField("ring", 14, RosPointField.UINT16, 1),
    ]
    values = [(1.5, -2.0, 0.25, 300, 7), (np.nan, 0.0, 1.0, 0, 1), (10.0, 20.0, -1.0, 65535, 63)]
    msg = point_cloud2.create_cloud(RosHeader(frame_id="velodyne"), fields, values)
    rows = pointcloud2_to_array(msg)
    expected = np.array([v[:4] for v in values], dtype=np.float32)
    np.testing.assert_array_equal(rows, expected)
    decoded = np.array(list(point_cloud2.read_points(msg, field_names=("x", "y", "z", "intensity"))), np.float32)
    np.testing.assert_array_equal(rows, decoded)


def broken(**changes):
    msg = rosbags_message(structured_points(LAYOUTS["velodyne"], 10))
    for key, value in changes.items():
        setattr(msg, key, value)
    return msg


@pytest.mark.parametrize(
    ("msg", "message"),
    [
        (broken(data=np.zeros(100, np.uint8)), "bytes but the header needs"),
        (broken(fields=[PointField(name="y", offset=4, datatype=7, count=1)]), "'x' is missing"),
        (broken(fields=[PointField(name="x", offset=30, datatype=7, count=1)]), "does not fit in point_step"),
        (broken(fields=[PointField(name="x", offset=0, datatype=9, count=1)]), "unknown datatype 9"),
        (broken(fields=[PointField(name="x", offset=0, datatype=7, count=0)]), "count 0"),
        (broken(point_step=0, row_step=0), "point_step is 0"),
        (broken(row_step=16), "row_step 16 is smaller"),
        (broken(width=-1), "out of range"),
        (object(), "lacks an attribute"),
    ],
)
def test_malformed_messages_raise_value_error(msg, message):
    with pytest.raises(ValueError, match=message):
        pointcloud2_to_array(msg)


def test_bytes_and_list_payloads_decode_like_arrays():
    points = structured_points(LAYOUTS["velodyne"], 20)
    msg = rosbags_message(points)
    as_array = pointcloud2_to_array(msg)
    msg.data = bytes(msg.data)
    np.testing.assert_array_equal(pointcloud2_to_array(msg), as_array)
    msg.data = list(msg.data)
    np.testing.assert_array_equal(pointcloud2_to_array(msg), as_array)
