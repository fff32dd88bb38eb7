"""Frames from ROS 1 bags, read with rosbags (no ROS install needed): unlabelled training data,
and, with their ground-truth LaserScans, evaluation data for `cad-eval bag`.

A bag is converted once into a KITTI-style sequence (velodyne/*.bin, poses.txt), so that training
reads bags and folders through one code path. Sensor poses come from /tf and /tf_static: the chain
from the cloud's frame up to the odom frame, at the cloud's stamp.
"""

from __future__ import annotations

import contextlib
import json
import logging
from bisect import bisect_right
from pathlib import Path

import numpy as np
from rosbags.rosbag1 import Reader, ReaderError
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from cad_layer import pointcloud2_to_array
from cad_layer.ground import Mount
from cad_layer.transforms import transform_to_matrix
from cad_train.data.labels import write_categories, write_depths

log = logging.getLogger(__name__)


BAG_MAGIC = b"#ROSBAG V2.0"


@contextlib.contextmanager
def open_bag(path: str | Path):
    """A rosbags Reader of a ROS 1 bag; a missing file, another kind of file or a damaged bag is a
    one-line error naming the file (the CLIs print it and exit 2), not rosbags' traceback."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such bag")
    with path.open("rb") as f:
        head = f.read(len(BAG_MAGIC))
    if head != BAG_MAGIC:
        raise ValueError(f"{path}: not a ROS 1 bag (it starts {head[:12]!r}, a bag with {BAG_MAGIC.decode()!r})")
    try:
        reader = Reader(path)
        reader.open()
    except ReaderError as error:
        raise ValueError(f"{path}: a damaged ROS 1 bag ({error}); a partial copy, or a recording cut short?") from None
    try:
        yield reader
    except ReaderError as error:
        raise ValueError(f"{path}: a damaged ROS 1 bag ({error}); a partial copy, or a recording cut short?") from None
    finally:
        reader.close()


def typestore():
    """Noetic's types plus tf2_msgs/TFMessage, which rosbags does not ship."""
    store = get_typestore(Stores.ROS1_NOETIC)
    store.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", "tf2_msgs/msg/TFMessage"))
    return store


class TransformTree:
    """parent <- child transforms over time; lookups take the latest at or before a stamp."""

    def __init__(self):
        self.links: dict[str, tuple[str, list[int], list[np.ndarray]]] = {}
        self.static: dict[str, tuple[str, np.ndarray]] = {}

    def add(self, msg, static: bool) -> None:
        for tf in msg.transforms:
            child, parent = tf.child_frame_id.lstrip("/"), tf.header.frame_id.lstrip("/")
            if static:
                self.static[child] = (parent, transform_to_matrix(tf.transform))
                continue
            stamp = tf.header.stamp.sec * 1_000_000_000 + tf.header.stamp.nanosec
            _, stamps, mats = self.links.setdefault(child, (parent, [], []))
            k = bisect_right(stamps, stamp)
            stamps.insert(k, stamp)
            mats.insert(k, transform_to_matrix(tf.transform))

    def lookup(self, target: str, source: str, stamp: int, tolerance_ns: int) -> np.ndarray | None:
        """target <- source at stamp, or None when the chain is broken or too old."""
        pose, frame = np.eye(4), source.lstrip("/")
        for _ in range(64):
            if frame == target:
                return pose
            if frame in self.static:
                parent, m = self.static[frame]
            elif frame in self.links:
                parent, stamps, mats = self.links[frame]
                k = bisect_right(stamps, stamp) - 1
                if k < 0 or stamp - stamps[k] > tolerance_ns:
                    return None
                m = mats[k]
            else:
                return None
            pose, frame = m @ pose, parent
        return None


class UnplacedBag(ValueError):
    """A bag whose clouds tf cannot place in the odom frame (no /tf, or not that frame)."""


def bag_to_sequence(
    bag: str | Path,
    out: str | Path,
    points_topic: str | None = None,
    odom_frame: str = "odom",
    tolerance_s: float = 0.2,
    truth_topic: str | None = None,
    ground_frame: str = "base_footprint",
    placed: bool = True,
) -> Path:
    """Writes out/velodyne/*.bin, out/poses.txt and out/times.txt (stamps, s); returns out. Frames
    without a pose are skipped; with `placed` False every cloud is kept and no poses.txt is written
    (their poses come from elsewhere: cad_train.label.odometry). With `truth_topic` (a LaserScan:
    ranges = accessible depths, intensities = category codes, as cad-sim writes them) a scan with a
    cloud's exact stamp becomes that frame's label (cad/<frame>.data, .category); clouds without one
    stay unlabelled. The LiDAR's mount (height and tilt over `ground_frame`, from /tf_static) goes
    into cad/meta.json when known."""
    bag, out = Path(bag), Path(out)
    store = typestore()
    tree = TransformTree()
    with open_bag(bag) as reader:
        clouds = [c for c in reader.connections if c.msgtype == "sensor_msgs/msg/PointCloud2"]
        if points_topic:
            clouds = [c for c in clouds if c.topic == points_topic]
        if not clouds:
            raise ValueError(f"{bag}: no PointCloud2 topic" + (f" named {points_topic}" if points_topic else ""))
        if len({c.topic for c in clouds}) > 1:
            raise ValueError(f"{bag}: several PointCloud2 topics {sorted({c.topic for c in clouds})}; pick one")
        truths = _truth_scans(reader, store, truth_topic, bag) if truth_topic else {}
        tfs = [c for c in reader.connections if c.topic in ("/tf", "/tf_static")]
        # rosbags reads every message for an empty connection list, so a bag without tf skips this
        for connection, _, raw in reader.messages(connections=tfs) if tfs else ():
            tree.add(store.deserialize_ros1(raw, connection.msgtype), connection.topic == "/tf_static")
        (out / "velodyne").mkdir(parents=True, exist_ok=True)
        poses, stamps, skipped, mount = [], [], 0, None
        for connection, _, raw in reader.messages(connections=clouds):
            msg = store.deserialize_ros1(raw, connection.msgtype)
            stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            pose = tree.lookup(odom_frame, msg.header.frame_id, stamp, int(tolerance_s * 1e9)) if placed else None
            if pose is None and placed:
                skipped += 1
                continue
            if mount is None:
                mount = tree.lookup(ground_frame, msg.header.frame_id, stamp, int(tolerance_s * 1e9))
            points = pointcloud2_to_array(msg)
            name = f"{len(poses):06d}"
            points.astype("<f4").tofile(out / "velodyne" / f"{name}.bin")
            if stamp in truths:
                _write_truth(out / "cad", name, *truths[stamp][:2])
            poses.append(pose)
            stamps.append(stamp)
    if not poses and placed:
        raise UnplacedBag(f"{bag}: no cloud could be placed in frame {odom_frame!r} (missing /tf?)")
    if not poses:
        raise ValueError(f"{bag}: no cloud")
    if skipped:
        log.warning("%s: %d clouds had no transform to %s and were skipped", bag, skipped, odom_frame)
    if placed:
        np.savetxt(out / "poses.txt", np.array([p[:3].reshape(-1) for p in poses]), fmt="%.9e")
    (out / "times.txt").write_text("".join(f"{t / 1e9:.9f}\n" for t in stamps))
    meta: dict = {"source": str(bag.name)}
    if truths:
        depths, _, range_max = next(iter(truths.values()))
        meta["grid"] = {"radius": range_max, "num_directions": len(depths)}
    if mount is not None:
        meta["mount"] = Mount.from_tf(mount).as_mapping()
    (out / "cad").mkdir(parents=True, exist_ok=True)
    (out / "cad" / "meta.json").write_text(json.dumps(meta, indent=1))
    return out


def _truth_scans(reader, store, topic: str, bag: Path) -> dict[int, tuple[np.ndarray, np.ndarray, float]]:
    """stamp (ns) -> (depths, categories, range_max) of the ground-truth LaserScans."""
    connections = [c for c in reader.connections if c.topic == topic]
    if not connections:
        raise ValueError(f"{bag}: no topic {topic} (topics: {sorted({c.topic for c in reader.connections})})")
    if connections[0].msgtype != "sensor_msgs/msg/LaserScan":
        raise ValueError(f"{bag}: {topic} is {connections[0].msgtype}, ground truth must be a LaserScan")
    truths = {}
    for connection, _, raw in reader.messages(connections=connections):
        scan = store.deserialize_ros1(raw, connection.msgtype)
        ranges = np.nan_to_num(np.asarray(scan.ranges, np.float64), nan=scan.range_max, posinf=scan.range_max)
        categories = np.asarray(scan.intensities, np.float64)
        if categories.size != ranges.size:
            categories = np.zeros(ranges.size)
        stamp = scan.header.stamp.sec * 1_000_000_000 + scan.header.stamp.nanosec
        truths[stamp] = (np.minimum(ranges, scan.range_max), np.rint(categories).astype(np.uint8), scan.range_max)
    return truths


def _write_truth(folder: Path, name: str, depths: np.ndarray, categories: np.ndarray) -> None:
    folder.mkdir(exist_ok=True)
    write_depths(folder / f"{name}.data", depths)
    write_categories(folder / f"{name}.category", categories)


def read_messages(bag: str | Path, topic: str) -> list:
    """Every message of one topic, deserialized with rosbags (an empty list when the topic is absent)."""
    store = typestore()
    with open_bag(bag) as reader:
        connections = [c for c in reader.connections if c.topic == topic]
        if not connections:  # rosbags reads every topic when given none
            return []
        return [store.deserialize_ros1(raw, c.msgtype) for c, _, raw in reader.messages(connections=connections)]


def stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
