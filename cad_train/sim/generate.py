"""Generate a sequence: world + ego motion -> LiDAR frames, poses, CAD ground truth, optional bag."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydantic import Field, model_validator

from cad_layer import GridSpec, __version__
from cad_layer.ground import Mount
from cad_train.common.profiles import VehicleProfile, vehicle_profile
from cad_train.common.progress import progress
from cad_train.common.strict import Strict
from cad_train.data.labels import CATEGORY_NAMES
from cad_train.sim.bag import BagWriter
from cad_train.sim.dataset import SequenceWriter
from cad_train.sim.ground_truth import accessible_depth
from cad_train.sim.grounded import stand_on_the_ground
from cad_train.sim.lidar import SensorEffects, simulate_scan
from cad_train.sim.path_objects import clear_the_way
from cad_train.sim.scenarios import FAMILIES, build_world
from cad_train.sim.sensors import SensorModel, sensor_model
from cad_train.sim.walkers import CLEARANCE, keep_clear_of_ego
from cad_train.sim.world import World

DEFAULT_VEHICLE = {"hdl64": "car"}  # every other sensor rides on the UGV by default
SWEEP_STEPS = 8  # poses per sweep when the effects ask for sweep motion


class SequenceConfig(Strict):
    """One generated sequence. The same config gives the same files, byte for byte."""

    scenario: str
    seed: int = Field(0, ge=0)
    frames: int = Field(50, ge=1, le=100_000)
    sensor: str = "vlp16"
    vehicle: str | None = None
    sensor_height: float | None = Field(None, gt=0.0, le=5.0, description="overrides the vehicle's mount height")
    vehicle_height: float | None = Field(None, gt=0.0, le=5.0, description="overrides the vehicle's height (a mast)")
    params: dict = Field(default_factory=dict)
    start_time: float = Field(0.0, ge=0.0)
    ego_tilt_deg: float = Field(0.5, ge=0.0, le=10.0, description="amplitude of the ego's pitch and roll sway")
    mount_tilt_deg: tuple[float, float] = Field((0.0, 0.0), description="roll, pitch of the LiDAR on the vehicle")
    height_error: float = Field(0.0, ge=-0.5, le=0.5, description="m; the recorded mount height minus the true one")
    effects: SensorEffects = SensorEffects()
    num_directions: int = Field(384, ge=4)
    radius: float = Field(15.0, gt=0.0)
    sequence: str = Field("00", pattern=r"^[A-Za-z0-9_\-]+$")

    @model_validator(mode="after")
    def _known(self) -> SequenceConfig:
        if self.scenario not in FAMILIES:
            raise ValueError(f"unknown scenario {self.scenario!r}; known: {', '.join(sorted(FAMILIES))}")
        sensor_model(self.sensor)
        self.resolved_vehicle()  # a vehicle height at or below the step height is refused here
        return self

    def resolved_sensor(self) -> SensorModel:
        return sensor_model(self.sensor)

    def resolved_vehicle(self) -> VehicleProfile:
        profile = vehicle_profile(self.vehicle or DEFAULT_VEHICLE.get(self.sensor, "ugv"))
        profile = profile.with_sensor_height(self.sensor_height) if self.sensor_height else profile
        return profile.with_vehicle_height(self.vehicle_height) if self.vehicle_height else profile

    def grid(self) -> GridSpec:
        return GridSpec(radius=self.radius, num_directions=self.num_directions)

    def frame_times(self) -> list[float]:
        """Each frame's stamp (s): the sequence's start, then one per sensor period."""
        rate = self.resolved_sensor().rate_hz
        return [self.start_time + k / rate for k in range(self.frames)]

    def mount(self) -> Mount:
        """The mount as a user would record it (tf, sensor.yaml): height (with its error) and tilt."""
        roll, pitch = self.mount_tilt_deg
        height = self.resolved_vehicle().sensor_height + self.height_error
        return Mount(round(height, 4), roll, pitch, source="the sequence's mount")


def within_margin(world: World, x: float, y: float, margin: float) -> bool:
    """Whether (x, y) lies at least `margin` m inside the world's ground."""
    x0, y0, x1, y1 = world.ground.extent
    return min(x - x0, x1 - x, y - y0, y1 - y) >= margin


def check_margin(world: World, pose: np.ndarray, radius: float) -> None:
    x, y = pose[0, 3], pose[1, 3]
    if not within_margin(world, x, y, radius + 0.5):
        raise ValueError(
            f"scenario {world.name}: the ego at ({x:.1f}, {y:.1f}) is within R = {radius} m of the "
            f"world's edge; its ground truth would end at the edge"
        )


def frame_stream(config: SequenceConfig, world: World | None = None):
    """Yields (index, t, pose, scan, depths, categories) for each frame of the sequence."""
    world = world or build_world(config.scenario, config.seed, **config.params)
    sensor, vehicle = config.resolved_sensor(), config.resolved_vehicle()
    if config.effects.objects_on_the_ground:  # walkers and walls of `world` kept off its voids
        stand_on_the_ground(world)
    if config.effects.objects_off_the_path:  # static objects the ego would drive through leave `world`
        poses = [world.ego_pose(float(t), vehicle.sensor_height) for t in config.frame_times()]
        clear_the_way(world, poses, vehicle.vehicle_height)
    if config.effects.walkers_keep_clear:  # moves walkers of `world` along their lanes in time
        clearance = CLEARANCE.get(vehicle.name, CLEARANCE["ugv"])
        keep_clear_of_ego(world, np.array(config.frame_times()), vehicle.sensor_height, clearance)
    angles = config.grid().direction_angles()
    native_ground = world.ground.native()
    rng = np.random.default_rng([config.seed, 1])  # the world used stream [seed]; noise uses its own
    beam_offsets = rng.normal(0.0, sensor.beam_jitter_deg, sensor.num_beams)  # this sensor's calibration
    sway = np.deg2rad(config.ego_tilt_deg) * rng.uniform(0.5, 1.0, 2)
    phase = rng.uniform(0, 2 * np.pi, 2)
    mount_roll, mount_pitch = np.deg2rad(config.mount_tilt_deg)
    # sensor -> vehicle axes, the mount's true tilt (ego_pose tilts the sensor by it)
    mount_rotation = Mount(vehicle.sensor_height, *config.mount_tilt_deg).model_frame()[:3, :3]

    def sensor_pose(t: float) -> np.ndarray:
        pitch, roll = sway * np.sin(2 * np.pi * t / np.array([3.7, 2.9]) + phase)
        return world.ego_pose(t, vehicle.sensor_height, pitch + mount_pitch, roll + mount_roll)

    for k, t in enumerate(config.frame_times()):
        pose = sensor_pose(t)
        check_margin(world, pose, config.radius)
        primitives = world.primitives_at(t)
        sweep = None
        if config.effects.sweep_motion:  # the sweep ends at t, the frame's stamp
            sweep = np.stack(
                [sensor_pose(t - (SWEEP_STEPS - 1 - s) / (SWEEP_STEPS * sensor.rate_hz)) for s in range(SWEEP_STEPS)]
            )
        scan = simulate_scan(
            world, primitives, native_ground, sensor, pose, rng, beam_offsets, config.effects, sweep, mount_rotation
        )
        depths, categories = accessible_depth(world.ground, primitives, pose, angles, vehicle, config.radius)
        yield k, t, pose, scan, depths, categories


def world_meta(world: World, sensor: SensorModel, vehicle: VehicleProfile, mount: Mount, grid: GridSpec) -> dict:
    """cad/meta.json of a sequence recorded in `world`, whoever drove it (a cad-sim path, a cad-nav run)."""
    return {
        "format": "cad-sim/1",
        "generator_version": __version__,
        "sensor": sensor.model_dump(),
        "vehicle": vehicle.model_dump(),
        "mount": mount.as_mapping(),
        "grid": {"num_directions": grid.num_directions, "radius": grid.radius},
        "categories": list(CATEGORY_NAMES),
        "objects": [{"id": o.object_id, "name": o.name, "dynamic": o.dynamic, "thin": o.thin} for o in world.objects],
    }


def sequence_meta(config: SequenceConfig, world: World) -> dict:
    sensor, vehicle = config.resolved_sensor(), config.resolved_vehicle()
    meta = world_meta(world, sensor, vehicle, config.mount(), config.grid())
    return meta | {"config": config.model_dump()}


def generate_sequence(config: SequenceConfig, out: str | Path, bag: str | Path | None = None) -> Path:
    world = build_world(config.scenario, config.seed, **config.params)
    writer = SequenceWriter(out, config.sequence)
    bag_writer = BagWriter(bag, config.mount().model_frame(), config.grid()) if bag else None
    try:
        for k, t, pose, scan, depths, categories in progress(
            frame_stream(config, world), f"{config.scenario} {config.sequence}", total=config.frames
        ):
            writer.add(k, t, pose, scan.points, scan.label, scan.object_id, depths, categories)
            if bag_writer:
                bag_writer.add(int(round(t * 1e9)) + 1_000_000_000, pose, scan.points, depths, categories)
    finally:
        if bag_writer:
            bag_writer.close()
    return writer.finish(sequence_meta(config, world))
