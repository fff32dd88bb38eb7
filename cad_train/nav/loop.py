"""One closed-loop run: the world, the LiDAR from the robot's true pose every 0.1 s, the method's
costmap delayed by its real compute time, the planner, the motion, and the outcome.

The method runs on this machine and its wall time is honoured: its costmap reaches the planner
that many seconds of simulated time after the scan, the robot keeps driving on the previous one
meanwhile, and scans that arrive while it is busy are only kept as history (as the node does).
"""

from __future__ import annotations

import logging
import time
import traceback
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from cad_layer.ground import Mount
from cad_train.nav.contact import Contact
from cad_train.nav.costmap import OdomRaster
from cad_train.nav.planner import PlannerParams, RouteFollower
from cad_train.nav.robot import RobotSpec
from cad_train.nav.scenarios import NavScenario
from cad_train.nav.world_sim import OUTCOMES, SENSOR_PERIOD, WorldSim

log = logging.getLogger(__name__)

__all__ = ["OUTCOMES", "Frame", "RunResult", "run"]


@dataclass
class Frame:
    """What an animation needs of one control period."""

    t: float
    pose: tuple[float, float, float]
    lethal: np.ndarray  # the planner's costmap window, odom frame
    window: tuple[float, float, float, float]  # its extent x0, x1, y0, y1
    pedestrians: np.ndarray  # (P, 2)
    local_goal: np.ndarray


@dataclass
class RunResult:
    scenario: str
    mode: str
    seed: int
    method: str
    outcome: str
    time: float  # s simulated
    distance: float  # m driven
    trajectory: np.ndarray  # (T, 4) t, x, y, yaw in the world
    compute_ms: np.ndarray
    skipped: int = 0  # scans that arrived while the method was busy
    contact: Contact | None = None
    error: str | None = None
    frames: list[Frame] = field(default_factory=list)

    @property
    def speed(self) -> float:
        return self.distance / self.time if self.time > 0 else 0.0

    def summary(self) -> dict:
        return {
            "scenario": self.scenario,
            "mode": self.mode,
            "seed": self.seed,
            "method": self.method,
            "outcome": self.outcome,
            "collision": self.contact.kind if self.contact else None,
            "collision_at": [self.contact.x, self.contact.y] if self.contact else None,
            "collided_with": self.contact.what if self.contact else None,
            "time_s": round(self.time, 2),
            "distance_m": round(self.distance, 2),
            "speed_mps": round(self.speed, 3),
            "compute_ms_median": round(float(np.median(self.compute_ms)), 1) if len(self.compute_ms) else None,
            "skipped_scans": self.skipped,
            "error": self.error,
        }


def run(
    scenario: NavScenario,
    perception,
    spec: RobotSpec | None = None,
    params: PlannerParams | None = None,
    sensor: str = "vlp16",
    record: bool = False,
    latency_s: float | None = None,
) -> RunResult:
    """The run to its end; an exception inside it becomes a 'crashed' result, never a lost run.
    Each costmap arrives after the method's measured compute time, or after `latency_s` where
    given: a run that repeats whatever else the machine is doing (the scorecard's)."""
    if latency_s is not None and not latency_s >= 0:
        raise ValueError(f"latency_s must be >= 0 s, got {latency_s}")
    spec = spec or RobotSpec()
    trajectory: list[tuple[float, float, float, float]] = []
    compute: list[float] = []
    result = RunResult(
        scenario.name, scenario.mode, scenario.seed, perception.name, "timeout", 0.0, 0.0, np.zeros((0, 4)), np.zeros(0)
    )
    try:
        _drive(scenario, perception, spec, params or PlannerParams(), sensor, record, result, trajectory, compute,
               latency_s)  # fmt: skip
    except Exception as error:  # a crashed run is reported, never dropped (issue: table integrity)
        log.error(
            "%s %s seed %d, %s crashed:\n%s",
            scenario.name,
            scenario.mode,
            scenario.seed,
            perception.name,
            traceback.format_exc(),
        )
        result.outcome, result.error = "crashed", f"{type(error).__name__}: {error}"
    result.trajectory = np.asarray(trajectory, np.float64).reshape(-1, 4)
    result.compute_ms = np.asarray(compute, np.float64)
    if len(result.trajectory) > 1:
        result.distance = float(np.linalg.norm(np.diff(result.trajectory[:, 1:3], axis=0), axis=1).sum())
    return result


def _drive(scenario, perception, spec, params, sensor_name, record, result, trajectory, compute, latency_s) -> None:
    sim = WorldSim(scenario, spec, sensor_name)
    vehicle = scenario.vehicle
    raster = OdomRaster.around(scenario.route, margin=params.window + 16.0)
    planner = RouteFollower(scenario.route, spec, params)
    history: deque = deque(maxlen=perception.num_frames)
    mount = Mount(vehicle.sensor_height, source="the robot's LiDAR")
    if hasattr(perception, "bind"):  # methods that read the world itself (the oracle, the recorder)
        perception.bind(sim)
    pending: tuple[float, OdomRaster] | None = None
    busy_until = 0.0
    command = (0.0, 0.0)
    k = 0
    try:
        while sim.outcome is None:
            t = sim.t
            if pending is not None and t >= pending[0]:
                raster, pending = pending[1], None
            if k % SENSOR_PERIOD == 0:
                history.appendleft(sim.scan())
                if t >= busy_until:
                    start = time.perf_counter()
                    frames, poses = [f for f, _ in history], [p for _, p in history]
                    fresh = perception.process(frames, poses, mount, sim.odom.pose(), raster, t, vehicle)
                    elapsed = time.perf_counter() - start
                    compute.append(1e3 * elapsed)
                    busy_until = t + (elapsed if latency_s is None else latency_s)
                    pending = (busy_until, fresh)
                else:
                    result.skipped += 1
                plan = planner.plan(sim.believed(), sim.localisation(), raster, t)
                command = (plan.v, plan.w)
                if record:
                    result.frames.append(_frame(sim, raster, params, plan))
            sim.advance(*command)
            k += 1
    finally:
        trajectory.extend(sim.trajectory)
        result.time, result.contact = sim.t, sim.contact
        result.outcome = sim.outcome or result.outcome


def _frame(sim: WorldSim, raster: OdomRaster, params: PlannerParams, plan) -> Frame:
    rows, cols = raster.window(sim.odom.x, sim.odom.y, params.window)
    res = raster.resolution
    extent = (raster.x0 + cols.start * res, raster.x0 + cols.stop * res, raster.y0 + rows.start * res,
              raster.y0 + rows.stop * res)  # fmt: skip
    pose = (sim.state.x, sim.state.y, sim.state.yaw)
    return Frame(sim.t, pose, raster.lethal[rows, cols].copy(), extent, sim.pedestrians(), plan.local_goal)
