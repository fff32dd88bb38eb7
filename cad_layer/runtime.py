"""The obstacle layer's core loop without ROS: keep the last f clouds with their poses, run the
model on what can be placed, and say what was used. The ROS node only converts and publishes.
"""

from __future__ import annotations

import logging
import time
from collections import deque
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from cad_layer.ground import Mount, crop_ego_body
from cad_layer.model import CADModel
from cad_layer.mount_check import MountWatch
from cad_layer.transforms import motion_between

log = logging.getLogger(__name__)


@dataclass
class RayResult:
    depths: np.ndarray  # (N_phi,) metres, in the current cloud's sensor frame
    confidence: np.ndarray  # (N_phi,) max probability
    frames_used: int  # the current cloud plus the history frames that could be placed
    inference_ms: float


class Inputs(NamedTuple):
    frames: list[np.ndarray]
    poses: list[np.ndarray]
    stamp: float
    mount: Mount | None


class Refusal(NamedTuple):
    counter: str  # the diagnostics counter it adds to
    reason: str  # for the log


@dataclass
class _Frame:
    stamp: float
    points: np.ndarray
    pose: np.ndarray | None  # sensor -> odom, None when no transform was found
    mount: Mount | None  # the LiDAR over the ground (cad_layer.ground), None: the runtime's default


class CADRuntime:
    """Feeds clouds to a CADModel with their history.

    `push(stamp, points, pose)` every cloud as it arrives (cheap), `predict()` on the newest when
    there is time: the history stays the consecutive clouds the model was trained on, even when
    inference skips some. `pose` is the cloud's sensor -> odom transform, or None when tf could not
    place it. History frames without a pose are left out; with no pose for the newest cloud the
    model runs on it alone (single frame). A stamp earlier than the last clears the history (a bag
    started again). `mount` (the LiDAR over the ground, cad_layer.ground) places the clouds for the
    model: the default given here, or one per cloud in `push` (tf knows the mount)."""

    def __init__(
        self,
        model: CADModel,
        num_history: int | None = None,
        mount: Mount | None = None,
        ego_box: tuple[float, float, float, float] | None = None,
        max_speed: float = 20.0,
        max_yaw_rate: float = 3.0,
        sensor_frame: str = "",
    ):
        available = model.num_frames - 1
        if num_history is not None and not 0 <= num_history <= available:
            raise ValueError(f"num_history must be within 0..{available} (the model's f), got {num_history}")
        self.model = model
        self.num_history = available if num_history is None else num_history
        self.frames: deque[_Frame] = deque(maxlen=self.num_history + 1)  # newest first
        self.time_jumps = 0
        self.pose_jumps = 0
        self.max_speed, self.max_yaw_rate = max_speed, max_yaw_rate
        self.sensor_frame = sensor_frame  # clouds in any other frame are refused; "": any named frame
        self.mount = mount
        self.ego_box = ego_box  # the robot's own body, cropped from each cloud once, on arrival
        self.mount_watch = MountWatch()  # warns once per frame whose ground stays off its mount

    def clear(self) -> None:
        self.frames.clear()

    def refuse_frame(self, frame: str) -> Refusal | None:
        """Why a cloud in `frame` cannot be used (checked before it is decoded), or None."""
        if not frame or (self.sensor_frame and frame != self.sensor_frame):
            expected = self.sensor_frame or "a named frame"
            return Refusal("wrong_frame", f"a cloud in frame {frame!r} (expected {expected})")
        return None

    def refuse_points(self, points: np.ndarray) -> Refusal | None:
        """Why a decoded cloud cannot be used, or None: without one finite point there is nothing to see."""
        if not np.isfinite(points[:, :3]).all(axis=1).any():
            return Refusal("empty", f"an empty or all-NaN cloud ({len(points)} points): nothing published")
        return None

    def push(
        self, stamp: float, points: np.ndarray, pose: np.ndarray | None, mount: Mount | None = None, frame: str = ""
    ) -> float:
        """Adds the newest cloud; returns the time since the previous one (0 for the first or after a
        jump back: a LaserScan's scan_time). Every so often its ground is checked against its mount
        (cad_layer.mount_check): a mount that stays off is logged once per `frame`."""
        period = stamp - self.frames[0].stamp if self.frames and stamp > self.frames[0].stamp else 0.0
        if self.jumped_back(stamp):
            log.warning("time jumped back %.3f s (bag loop?): history cleared", self.frames[0].stamp - stamp)
            self.frames.clear()
            self.time_jumps += 1
        elif pose is not None and self.frames and self.frames[0].pose is not None:
            jump = self._pose_jump(self.frames[0], stamp, pose)
            if jump:
                log.warning("odom jumped %s: history cleared", jump)
                self.frames.clear()
                self.pose_jumps += 1
        self.frames.appendleft(_Frame(stamp, crop_ego_body(points, self.ego_box), pose, mount))
        placed = mount or self.mount
        if placed is not None:
            self.mount_watch.check(frame or self.sensor_frame or "the sensor", self.frames[0].points, placed)
        return period

    def jumped_back(self, stamp: float) -> bool:
        """Whether `stamp` is earlier than the newest cloud's: time went back (a bag started again)."""
        return bool(self.frames) and stamp < self.frames[0].stamp

    def _pose_jump(self, last: _Frame, stamp: float, pose: np.ndarray) -> str:
        """Why `pose` at `stamp` cannot follow `last` by motion ('' when it can). The slack covers tf's
        jitter between clouds with (nearly) the same stamp."""
        dt = stamp - last.stamp
        shift, turn = motion_between(last.pose, pose)
        if shift > self.max_speed * dt + 0.1:
            return f"{shift:.2f} m in {dt:.3f} s (max_speed {self.max_speed:g} m/s)"
        if turn > self.max_yaw_rate * dt + 0.05:
            return f"{turn:.2f} rad in {dt:.3f} s (max_yaw_rate {self.max_yaw_rate:g} rad/s)"
        return ""

    def inputs(self) -> Inputs:
        """The newest cloud with its history frames that are placed, and its mount."""
        if not self.frames:
            raise ValueError("no cloud pushed yet")
        newest = self.frames[0]
        mount = self.mount if newest.mount is None else newest.mount
        if newest.pose is None:
            return Inputs([newest.points], [np.eye(4)], newest.stamp, mount)
        placed = [f for f in self.frames if f.pose is not None]
        return Inputs([f.points for f in placed], [f.pose for f in placed], newest.stamp, mount)

    def predict(self, inputs: Inputs | None = None) -> RayResult:
        frames, poses, _, mount = inputs or self.inputs()
        start = time.perf_counter()
        depths, confidence = self.model.infer(frames, poses, mount)
        return RayResult(depths, confidence, len(frames), 1e3 * (time.perf_counter() - start))

    def step(self, stamp: float, points: np.ndarray, pose: np.ndarray | None, mount: Mount | None = None) -> RayResult:
        self.push(stamp, points, pose, mount)
        return self.predict()
