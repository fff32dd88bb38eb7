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
    auto = "auto"  # the recording's own (tf, poses.txt) unless they drift, KISS-ICP where there are none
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
    bag without tf (UnplacedBag) or a folder without poses.txt gets KISS-ICP odometry, and a
    recording with poses keeps them unless KISS-ICP's hold its scans clearly better together
    (cad_train.label.pose_check: drifting tf); with `recording`, its own poses unchecked, and a
    recording without them is refused."""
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
    if not use_odometry and poses == PoseSource.recording:
        return OpenedRecording(sequence, None, recorded)
    import kiss_icp

    if not use_odometry:  # auto with the recording's poses: kept unless they drift (label.pose_check)
        return _unless_drifting(sequence, recorded, f"KISS-ICP {kiss_icp.__version__}")
    placed = recording_odometry(sequence.scan, len(sequence), sequence.mount)
    return OpenedRecording(sequence, placed.poses, f"KISS-ICP {kiss_icp.__version__} odometry ({placed.how})")


def _unless_drifting(sequence: Sequence, recorded: str, kiss: str) -> OpenedRecording:
    """The recording's poses, or KISS-ICP's where those hold the scans clearly better together."""
    from cad_train.label.odometry import OdometryError, recording_odometry
    from cad_train.label.pose_check import alignment_errors, holds_better

    try:
        placed = recording_odometry(sequence.scan, len(sequence), sequence.mount)
    except OdometryError as error:
        return OpenedRecording(sequence, None, f"{recorded} (KISS-ICP could not check them: {error})")
    own, other = alignment_errors(sequence.scan, [sequence.poses, placed.poses], sequence.mount)
    if own is None or other is None:
        return OpenedRecording(sequence, None, f"{recorded} (too little structure to check them against KISS-ICP)")
    measured = f"scans 1 s apart {own:.3f} m apart on them, {other:.3f} m on {kiss}'s"
    if holds_better(own, other):
        return OpenedRecording(
            sequence, placed.poses, f"{kiss} odometry ({placed.how}): {recorded} drifts ({measured})"
        )
    return OpenedRecording(sequence, None, f"{recorded} (checked against {kiss}: {measured})")
