"""The world side of a navigation run, shared by the ROS-free loop and `cad-sim live`: the robot's
true motion, its drifting odometry, the yielding walkers, the LiDAR from the true pose, and the
outcome judged from the world's exact geometry."""

from __future__ import annotations

import math

import numpy as np

from cad_train.nav.contact import MOVING, Contact, object_contact, wheel_contact
from cad_train.nav.robot import Odometry, RobotSpec, RobotState, planar, step
from cad_train.nav.scenarios import NavScenario
from cad_train.sim.lidar import simulate_scan
from cad_train.sim.sensors import sensor_model

PHYSICS_DT = 0.05  # s
SENSOR_PERIOD = 2  # physics steps per LiDAR sweep and control period (10 Hz)
GOAL_RADIUS = 0.5  # m, success (design.md)
STUCK_AFTER = 20.0  # s without 0.5 m of progress towards the goal
OUTCOMES = ("success", "collision", "stuck", "timeout", "crashed")


class Walkers:
    """Pedestrians that yield as people do: one who has the robot in their way (less than `reach`
    ahead and less than `aside` to either side of their line) stands and waits until it is not;
    after `patience` s of waiting they step aside, away from the robot, until it no longer is
    (people walk round a robot that has stopped for them: waiting for ever would deadlock both).
    Holding is a shift of the walker's path phase and stepping aside a shift of the whole path, so
    their motion stays the path's."""

    def __init__(self, world, reach: float = 1.6, aside: float = 1.0, patience: float = 2.0, step: float = 0.5):
        self.walkers = [o for o in world.objects if o.name == "pedestrian" and o.path is not None]
        self.reach, self.aside, self.patience, self.sidestep = reach, aside, patience, step
        self.waited = [0.0] * len(self.walkers)

    def step(self, robot_xy: np.ndarray, t: float, dt: float) -> None:
        for k, o in enumerate(self.walkers):
            x, y, yaw = o.pose_at(t)
            rel = robot_xy - np.array([x, y])
            heading = np.array([math.cos(yaw), math.sin(yaw)])
            normal = np.array([-heading[1], heading[0]])
            ahead, lateral = float(rel @ heading), float(rel @ normal)
            if not (0.0 < ahead < self.reach and abs(lateral) < self.aside):
                self.waited[k] = 0.0
                continue
            o.path.phase -= o.path.speed * dt
            self.waited[k] += dt
            if self.waited[k] > self.patience:
                side = -1.0 if lateral > 0 else 1.0
                o.path.waypoints = o.path.waypoints + side * self.sidestep * dt * normal

    def positions(self, t: float) -> np.ndarray:
        return np.array([o.pose_at(t)[:2] for o in self.walkers]).reshape(-1, 2)


class WorldSim:
    def __init__(self, scenario: NavScenario, spec: RobotSpec | None = None, sensor: str = "vlp16"):
        self.scenario, self.spec = scenario, spec or RobotSpec()
        self.world, self.vehicle = scenario.world, scenario.vehicle
        self.sensor = sensor_model(sensor)
        self._ground = self.world.ground.native()
        self.rng = np.random.default_rng([scenario.seed, 7])
        self._beam_offsets = self.rng.normal(0.0, self.sensor.beam_jitter_deg, self.sensor.num_beams)
        self.state = RobotState(float(scenario.start[0]), float(scenario.start[1]), scenario.start_yaw)
        self.odom = Odometry(self.spec, self.state, self.rng)
        self.walkers = Walkers(self.world)
        self.primitives = self.world.primitives_at(0.0)
        self.t = 0.0
        self.trajectory: list[tuple[float, float, float, float]] = [(0.0, self.state.x, self.state.y, self.state.yaw)]
        self.outcome: str | None = None
        self.contact: Contact | None = None
        self.last_scan, self.last_pose = None, None  # the newest sweep and the sensor's true pose
        self.observers: list = []  # called with this sim after every sweep (cad-nav record)
        self._best = (math.inf, 0.0)  # distance to the goal, when

    def scan(self) -> tuple[np.ndarray, np.ndarray]:
        """The sweep from the true pose now: points (N, 4) in the sensor frame, and the sensor's
        pose in the odom frame (as tf odom <- sensor would give it)."""
        s = self.state
        ground = self.world.ground.height_at(np.array([s.x]), np.array([s.y]))[0]
        pose = planar(s.x, s.y, s.yaw, float(np.nan_to_num(ground)) + self.vehicle.sensor_height)
        scan = simulate_scan(self.world, self.primitives, self._ground, self.sensor, pose, self.rng, self._beam_offsets)
        self.last_scan, self.last_pose = scan, pose
        for observer in self.observers:
            observer(self)
        return scan.points, self.sensor_in_odom()

    def sensor_in_odom(self) -> np.ndarray:
        return planar(self.odom.x, self.odom.y, self.odom.yaw, self.vehicle.sensor_height)

    def believed(self) -> RobotState:
        """The state a planner knows: the odom pose, the measured velocities."""
        return RobotState(self.odom.x, self.odom.y, self.odom.yaw, self.state.v, self.state.w)

    def odom_in_world(self) -> np.ndarray:
        """The odom frame's pose in the world (tf map <- odom, as a localisation publishes it)."""
        true = planar(self.state.x, self.state.y, self.state.yaw)
        return true @ np.linalg.inv(planar(*self.odom.pose()))

    def localisation(self):
        """World points -> the odom frame, which has drifted from the world (a localised robot)."""
        inverse = np.linalg.inv(self.odom_in_world())
        return lambda points: points @ inverse[:2, :2].T + inverse[:2, 3]

    def pedestrians(self) -> np.ndarray:
        return self.walkers.positions(self.t)

    def advance(self, v: float, w: float) -> str | None:
        """One physics step under the command (v, w); returns the outcome once the run has one."""
        if self.outcome is not None:
            return self.outcome
        spec, vehicle, s = self.spec, self.vehicle, self.state
        before = spec.wheels(s.x, s.y, s.yaw)
        s = self.state = step(s, spec, v, w, PHYSICS_DT)
        self.odom.update(s, PHYSICS_DT)
        self.walkers.step(np.array([s.x, s.y]), self.t, PHYSICS_DT)
        self.t += PHYSICS_DT
        self.primitives = self.world.primitives_at(self.t)
        self.trajectory.append((self.t, s.x, s.y, s.yaw))
        contact = wheel_contact(self.world.ground, before, spec.wheels(s.x, s.y, s.yaw), vehicle)
        if contact is None and abs(s.v) > MOVING:
            ground = float(np.nan_to_num(self.world.ground.height_at(np.array([s.x]), np.array([s.y]))[0]))
            contact = object_contact(spec.footprint(s.x, s.y, s.yaw), self.primitives, ground, vehicle)
        distance = math.hypot(s.x - self.scenario.goal[0], s.y - self.scenario.goal[1])
        if contact is not None:
            self.outcome, self.contact = "collision", contact
        elif distance <= GOAL_RADIUS:
            self.outcome = "success"
        elif distance < self._best[0] - 0.5:
            self._best = (distance, self.t)
        elif self.t - self._best[1] > STUCK_AFTER:
            self.outcome = "stuck"
        if self.outcome is None and self.t >= self.scenario.time_limit - 1e-9:
            self.outcome = "timeout"
        return self.outcome
