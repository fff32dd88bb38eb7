"""sensor_msgs/PointCloud2 -> (N, 4) float32 (x, y, z, intensity), decoded in the native core.

Works on any message-like object with the PointCloud2 attributes: rospy messages, rosbags
dataclasses, or a hand-made one. Intensity comes from the first field named intensity, i,
reflectivity or remission; a cloud without one gets zeros.
"""

from __future__ import annotations

import numpy as np

from cad_layer import _native

POINT_FIELD_DATATYPES = {
    1: "INT8",
    2: "UINT8",
    3: "INT16",
    4: "UINT16",
    5: "INT32",
    6: "UINT32",
    7: "FLOAT32",
    8: "FLOAT64",
}


def pointcloud2_to_array(msg: object) -> np.ndarray:
    """Decode a PointCloud2 into height * width rows; non-finite points are kept (the pillarizer drops them).

    Raises ValueError when the message is inconsistent (missing x/y/z, fields beyond point_step,
    a buffer shorter than row_step * height, unknown datatypes).
    """
    try:
        fields = [(str(f.name), int(f.offset), int(f.datatype), int(f.count)) for f in msg.fields]
        header = {name: int(getattr(msg, name)) for name in ("height", "width", "point_step", "row_step")}
        is_bigendian = bool(msg.is_bigendian)
        data = msg.data
    except AttributeError as error:
        raise ValueError(f"PointCloud2: message lacks an attribute: {error}") from error
    for name, offset, datatype, count in fields:
        if datatype not in POINT_FIELD_DATATYPES:
            raise ValueError(f"PointCloud2: field '{name}' has unknown datatype {datatype}")
        if not (0 <= offset < 2**32 and 0 <= count < 2**32):  # uint32 in the message definition
            raise ValueError(f"PointCloud2: field '{name}' has offset {offset} and count {count}, out of range")
    for name, value in header.items():
        if not 0 <= value < 2**32:
            raise ValueError(f"PointCloud2: {name} = {value} is out of range")
    return _native._parse_pointcloud2(_as_bytes(data), fields, is_bigendian=is_bigendian, **header)


def _as_bytes(data: object) -> np.ndarray:
    """rospy gives bytes, rosbags a uint8 array, older code a list of ints: view all as uint8."""
    if isinstance(data, bytes | bytearray | memoryview):
        return np.frombuffer(data, dtype=np.uint8)
    array = np.asarray(data)
    if array.dtype != np.uint8:
        array = array.astype(np.uint8)
    return np.ascontiguousarray(array.reshape(-1))
