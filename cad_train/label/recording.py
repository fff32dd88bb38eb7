"""A recording to auto-label, opened with the poses it will be labelled on: a ROS 1 bag (with tf or
without) or a KITTI-layout sequence folder (with poses.txt or without), and poses from the
recording itself or from KISS-ICP odometry on its scans (`cad-train autolabel --poses`)."""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the CLI imports this module for PoseSource; the rest loads when a recording opens
    import numpy as np

    from cad_train.data.kitti import Sequence


class PoseSource(StrEnum):
    auto = "auto"  # the recording's own (tf, poses.txt) where it has them, KISS-ICP where not
    recording = "recording"
    kiss_icp = "kiss-icp"


@dataclass
class OpenedRecording:
    sequence: Sequence
    poses: list[np.ndarray] | None  # KISS-ICP's, or None: the sequence's own
    source: str  # which poses, as the command reports them


def open_recording(
    recording: Path,
    work: Path,
    poses: PoseSource = PoseSource.auto,
    sensor_height: float | None = None,
    points_topic: str | None = None,
    odom_frame: str = "odom",
) -> OpenedRecording:
    """The recording as one sequence (a bag is converted into `work`), and its poses. With `auto`, a
    bag without tf (UnplacedBag) or a folder without poses.txt gets KISS-ICP odometry; with
    `recording`, such a recording is refused."""
    from cad_train.data.bags import UnplacedBag, bag_to_sequence
    from cad_train.data.kitti import find_sequences
    from cad_train.label.odometry import recording_odometry

    use_odometry = poses == PoseSource.kiss_icp
    if recording.is_file():
        if recording.suffix != ".bag":
            raise ValueError(f"{recording}: give a ROS 1 bag (.bag) or a sequence folder")
        folder = work / recording.stem
        try:
            source = bag_to_sequence(recording, folder, points_topic=points_topic, odom_frame=odom_frame,
                                     placed=not use_odometry)  # fmt: skip
        except UnplacedBag:
            if poses == PoseSource.recording:
                raise
            use_odometry = True  # auto: no tf, so KISS-ICP
            source = bag_to_sequence(recording, folder, points_topic=points_topic, placed=False)
        recorded = f"tf ({odom_frame} <- the cloud's frame)"
    elif recording.is_dir():
        source, recorded = recording, "poses.txt"
    else:
        raise FileNotFoundError(f"{recording}: no such bag or folder")
    found = find_sequences(source, sensor_height)
    if len(found) != 1:
        raise ValueError(f"{recording}: {len(found)} sequences; give one sequence folder")
    sequence = found[0]
    if poses == PoseSource.auto and not use_odometry and not (sequence.path / "poses.txt").exists():
        use_odometry = len(sequence) > 1  # a folder without poses.txt
    if not use_odometry:
        return OpenedRecording(sequence, None, recorded)
    import kiss_icp

    placed = recording_odometry(sequence.scan, len(sequence), sequence.mount)
    return OpenedRecording(sequence, placed.poses, f"KISS-ICP {kiss_icp.__version__} odometry ({placed.how})")
