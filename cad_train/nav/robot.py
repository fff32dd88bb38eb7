"""A SCOUT-like differential-drive UGV: limits, footprint, wheels, and odometry that drifts.

The LiDAR sits above the footprint's centre (the paper's SCOUT carries its VLP-16 there at 0.8 m),
so the robot's pose and the sensor's axis share x, y and yaw.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydantic import Field

from cad_train.common.strict import Strict


class RobotSpec(Strict):
    length: float = Field(0.9, gt=0, description="m, footprint along x")
    width: float = Field(0.7, gt=0, description="m, footprint along y")
    wheel_base: float = Field(0.5, gt=0, description="m between front and rear axles")
    track: float = Field(0.58, gt=0, description="m between left and right wheels")
    max_speed: float = Field(1.0, gt=0, description="m/s forward")
    max_turn_rate: float = Field(1.5, gt=0, description="rad/s")
    max_accel: float = Field(1.0, gt=0, description="m/s^2")
    max_turn_accel: float = Field(3.0, gt=0, description="rad/s^2")
    odom_scale_error: float = Field(0.02, ge=0, le=0.2, description="at most this share of distance, per run")
    odom_yaw_drift: float = Field(0.002, ge=0, le=0.2, description="rad/s at most, a gyro bias per run")

    def footprint(self, x: float, y: float, yaw: float) -> np.ndarray:
        """(4, 2) corners, counter-clockwise from front left."""
        hx, hy = self.length / 2, self.width / 2
        local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
        return _placed(local, x, y, yaw)

    def wheels(self, x: float, y: float, yaw: float) -> np.ndarray:
        """(4, 2) wheel contact points, in the footprint's corner order."""
        hx, hy = self.wheel_base / 2, self.track / 2
        return _placed(np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]]), x, y, yaw)

    def circles(self, count: int = 3) -> tuple[np.ndarray, float]:
        """`count` equal circles (centres along x in the robot frame, radius) that cover the
        footprint: each covers a 1/count slice of its length and its whole width."""
        half_slice = self.length / (2 * count)
        centres = -self.length / 2 + half_slice * (2 * np.arange(count) + 1)
        return centres, math.hypot(half_slice, self.width / 2)


def _placed(local: np.ndarray, x: float, y: float, yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return local @ np.array([[c, s], [-s, c]]) + np.array([x, y])


@dataclass
class RobotState:
    x: float
    y: float
    yaw: float
    v: float = 0.0
    w: float = 0.0


def step(state: RobotState, spec: RobotSpec, v_cmd: float, w_cmd: float, dt: float) -> RobotState:
    """The true motion over dt: commands clipped to the limits and reached at the accelerations."""
    v_cmd = float(np.clip(v_cmd, -0.3 * spec.max_speed, spec.max_speed))
    w_cmd = float(np.clip(w_cmd, -spec.max_turn_rate, spec.max_turn_rate))
    v = state.v + float(np.clip(v_cmd - state.v, -spec.max_accel * dt, spec.max_accel * dt))
    w = state.w + float(np.clip(w_cmd - state.w, -spec.max_turn_accel * dt, spec.max_turn_accel * dt))
    yaw = state.yaw + w * dt
    mid = state.yaw + 0.5 * w * dt
    return RobotState(state.x + v * dt * math.cos(mid), state.y + v * dt * math.sin(mid), yaw, v, w)


class Odometry:
    """Wheel odometry with a scale error and a gyro bias drawn once per run: the odom frame drifts
    from the world as a real robot's does. Starts equal to the world pose."""

    def __init__(self, spec: RobotSpec, start: RobotState, rng: np.random.Generator):
        self.scale = 1.0 + rng.uniform(-spec.odom_scale_error, spec.odom_scale_error)
        self.yaw_bias = rng.uniform(-spec.odom_yaw_drift, spec.odom_yaw_drift)
        self.x, self.y, self.yaw = start.x, start.y, start.yaw

    def update(self, state: RobotState, dt: float) -> None:
        distance = state.v * dt * self.scale
        turn = (state.w + self.yaw_bias) * dt
        mid = self.yaw + 0.5 * turn
        self.x += distance * math.cos(mid)
        self.y += distance * math.sin(mid)
        self.yaw += turn

    def pose(self) -> tuple[float, float, float]:
        return self.x, self.y, self.yaw


def planar(x: float, y: float, yaw: float, z: float = 0.0) -> np.ndarray:
    """4x4 transform of a planar pose at height z."""
    c, s = math.cos(yaw), math.sin(yaw)
    m = np.eye(4)
    m[:2, :2] = [[c, -s], [s, c]]
    m[:3, 3] = [x, y, z]
    return m
