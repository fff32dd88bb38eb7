"""Training samples from drawn worlds (cad_train.sim.draw), made in worker processes while the
model trains, and a pool that reuses each for several mirrored and turned samples.

A world's frames are simulated once, in memory; each kept frame becomes one sample: the per-pillar
statistics of it and its f predecessors in the ground frame (float16: half the memory, and the
statistics are heights, counts and spreads of a few metres) and its CAD label at the grid's
directions. Nothing is written to disk.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import queue
from dataclasses import dataclass

import numpy as np
import torch

from cad_layer import GridSpec, pillar_stats
from cad_layer.decode import depth_to_class
from cad_layer.ground import Mount
from cad_train.data.kitti import resample_directions
from cad_train.data.observability import observable_directions
from cad_train.data.samples import collate, relabel
from cad_train.sim.approach import head_on_path
from cad_train.sim.draw import STILL_SPEED, drawn_world, van_body
from cad_train.sim.generate import SequenceConfig, frame_stream
from cad_train.sim.path_objects import drop_on_path
from cad_train.sim.randomise import scene_params
from cad_train.sim.scenarios import build_world
from cad_train.sim.world import World

# Their own random streams: the worlds drawn stay the same with or without them.
MOUNT_ERROR_STREAM, FOLIAGE_STREAM, STREET_STREAM, HEAD_ON_STREAM, TALL_MOUNT_STREAM = 11, 12, 13, 14, 15
TALL_STREET_STREAM, VAN_BODY_STREAM, TILTED_MOUNT_STREAM, PATH_OBJECT_STREAM = 16, 17, 18, 19
# m: a robot's LiDAR on a mast, above the 0.3-1.2 m that randomise draws for robots (its 1.5-2.2 m
# are cars, which keep off sidewalks and so never look down a curb from there)
TALL_MOUNTS = (1.2, 2.2)
# degrees down: a robot's LiDAR pitched to see the ground near it, beyond the +-5 degrees that
# randomise draws (the shipped model of stop 41 read 63% of a 15-degree VLP-16's test directions)
TILTED_PITCH = (6.0, 20.0)
LOW_CURBS = (0.04, 0.11)  # m: either side of a robot's 8 cm step, where real kerbs often are
CURBED = ("street", "parking_lot")


@dataclass(frozen=True)
class MountError:
    """How far a recorded mount (tf, sensor.yaml) is off the sensor's real attitude and height over
    the ground, drawn uniformly per world: a road's camber, a car's lean, a tape measure. On the real
    scans the ground lies 0.5-2.5 degrees off level and up to 0.2 m off height in the frame their
    mounts give (tools/mount_error_check.py); cad-sim's own sway and height error stay below about
    1.5 degrees and 0.1 m."""

    tilt_deg: float  # roll and pitch each within +-tilt_deg
    height_m: float  # height within +-height_m

    def recorded(self, mount: Mount, rng: np.random.Generator) -> Mount:
        roll, pitch, height = rng.uniform(-1.0, 1.0, 3) * (self.tilt_deg, self.tilt_deg, self.height_m)
        return mount.moved(roll, pitch, height)


@dataclass(frozen=True)
class StreetVariety:
    """Kerbs, sidewalks and front yards as real streets have them: cad-sim's curbs are 0.10-0.20 m,
    all above a robot's 8 cm step, its sidewalks flat and its yards sparse bushes; a real kerb is
    often 0.07-0.10 m, a sidewalk rises away from the road for drainage (the labelled OS1-128
    street: a 7-10 cm kerb, then 4%), and hedges and shrub beds line it (SemanticKITTI's frame:
    vegetation is the first object in 111 of its 161 directions that have one)."""

    low_share: float  # share of curbed worlds whose curbs are drawn within low_heights
    max_cross_slope: float  # street sidewalks rise away from the road by up to this, uniform per world
    max_hedges: float = 0.0  # share of a street's sidewalk edge lined by hedges, uniform per world up to this
    low_heights: tuple[float, float] = LOW_CURBS  # m: the low curbs' heights, uniform per world

    def apply(self, config, rng: np.random.Generator):
        """The sequence config with this world's kerb and yards (an unchanged one outside CURBED)."""
        if config.scenario not in CURBED:
            return config
        params = dict(config.params)
        if rng.random() < self.low_share:
            height = round(float(rng.uniform(*self.low_heights)), 3)
            params["curb_height"] = (height, height)
        if config.scenario == "street" and self.max_cross_slope > 0:
            params["sidewalk_cross_slope"] = round(float(rng.uniform(0.0, self.max_cross_slope)), 4)
        if config.scenario == "street" and self.max_hedges > 0:  # drawn last: the kerbs above stay theirs
            params["hedges"] = round(float(rng.uniform(0.0, self.max_hedges)), 3)
        return config.model_copy(update={"params": params})


@dataclass(frozen=True)
class WorldSample:
    world: int  # the world's index in its stream
    stats: np.ndarray  # (f+1, N_r, N_phi, S) float16
    depths: np.ndarray  # (N_phi,) float32, capped at R
    categories: np.ndarray  # (N_phi,) uint8
    observable: np.ndarray  # (N_phi,) bool: the border shows in these frames (evaluation.observability)


@dataclass(frozen=True)
class StreamSpec:
    """What a producer needs to make samples: picklable, so it crosses into worker processes."""

    run_seed: int
    grid: GridSpec
    num_history: int
    frames: tuple[int, int] = (12, 20)
    frame_stride: int = 2
    distinct_worlds: int | None = None  # the training stream cycles through this many worlds (None: no end)
    still_share: float = 0.0  # worlds whose ego waits (cad_train.sim.draw)
    mount_error: MountError | None = None  # the training stream's recorded mounts, wrong by this much
    foliage_depth_m: float = 0.0  # the training stream's foliage returns reach this deep, at most (SensorEffects)
    foliage_gaps: float = 0.0  # the training stream's foliage lets up to this share of beams through
    streets: StreetVariety | None = None  # the training stream's kerbs, sidewalks and hedges
    head_on: float = 0.0  # share of training worlds whose ego drives head-on at a border (sim.approach)
    head_on_still: float = 0.0  # of those, the share whose ego waits before the border (a robot at an edge)
    tall_mounts: float = 0.0  # share of training robot worlds whose LiDAR sits TALL_MOUNTS high
    tall_mounts_mast: bool = False  # those robots are as tall as their mast (VehicleProfile.mast_height)
    tall_mount_streets: float = 0.0  # share of the tall-mount worlds redrawn as a street, the robot on its sidewalk
    tall_mount_bodies_stay: bool = False  # a tall mount's body keeps its drawn height (else it rises with the LiDAR)
    van_bodies: float = 0.0  # share of the car worlds with a body whose body is a van's flat roof (draw.van_body)
    tilted_mounts: float = 0.0  # share of the training robot worlds whose LiDAR is pitched TILTED_PITCH down
    grass_on_its_ground: bool = False  # the training stream's grass blades stand on the ground below them
    path_objects: float = 0.0  # share of training robot worlds with barriers, tables, ... dropped on the way ahead
    walkers_keep_clear: bool = False  # the training stream's people and cyclists cross the ego's path, not the ego
    objects_on_the_ground: bool = False  # the training stream's walkers and walls keep off voids (sim.grounded)
    objects_off_the_path: bool = False  # no static object of the training stream stands where its ego drives

    def _picked(self, share: float, index: int, stream: int) -> np.random.Generator | None:
        """World `index`'s generator on its own `stream` when the world is among the `share` picked
        (its first draw decides), else None; a share of 0 draws nothing."""
        if share == 0:
            return None
        rng = np.random.default_rng([self.run_seed, index, stream])
        return rng if rng.random() < share else None

    def _van_body(self, config: SequenceConfig, index: int) -> SequenceConfig:
        if config.resolved_vehicle().name != "car" or config.effects.ego_body is None:
            return config
        rng = self._picked(self.van_bodies, index, VAN_BODY_STREAM)
        if rng is None:
            return config
        roof, nose = van_body(config.resolved_vehicle().sensor_height, rng)
        return config.model_copy(
            update={"effects": config.effects.model_copy(update={"ego_body": roof, "ego_hood": nose})}
        )

    def _tall_mount(self, config: SequenceConfig, index: int) -> SequenceConfig:
        rng = self._picked(self.tall_mounts, index, TALL_MOUNT_STREAM)
        if rng is None or config.resolved_vehicle().name != "ugv":
            return config
        height = round(float(rng.uniform(*TALL_MOUNTS)), 3)
        update = {"sensor_height": height}
        if self.tall_mounts_mast:
            update["vehicle_height"] = config.resolved_vehicle().mast_height(height)
        street = np.random.default_rng([self.run_seed, index, TALL_STREET_STREAM])
        if config.scenario != "street" and self.tall_mount_streets > 0 and street.random() < self.tall_mount_streets:
            # the same robot, seed and sensor on a street's sidewalk; a robot that waits keeps waiting
            params = scene_params("street", "robot", street) | {"ego_on": "sidewalk"}
            params = {k: v for k, v in params.items() if k != "ego_speed"} | {
                k: v for k, v in config.params.items() if k == "ego_speed"
            }
            update |= {"scenario": "street", "params": params}
        body = config.effects.ego_body
        if self.tall_mount_bodies_stay and body is not None:
            # the LiDAR goes up a thin mast; the body's top stays as high above the ground as drawn
            top = round(body[4] + height - config.resolved_vehicle().sensor_height, 3)
            update["effects"] = config.effects.model_copy(update={"ego_body": (*body[:4], top)})
        return config.model_copy(update=update)

    def _tilted_mount(self, config: SequenceConfig, index: int) -> SequenceConfig:
        rng = self._picked(self.tilted_mounts, index, TILTED_MOUNT_STREAM)
        if rng is None or config.resolved_vehicle().name != "ugv":
            return config
        pitch = round(float(rng.uniform(*TILTED_PITCH)), 2)  # the recorded mount says so: the model frame is level
        effects = config.effects.model_copy(update={"body_level": True})  # the LiDAR tilts on it, not the body
        return config.model_copy(update={"mount_tilt_deg": (config.mount_tilt_deg[0], pitch), "effects": effects})

    def _head_on_world(self, config: SequenceConfig, index: int) -> World | None:
        """The world with its ego's path replaced by a head-on route (None: the family's own path)."""
        if self.head_on == 0:
            return None
        rng = np.random.default_rng([self.run_seed, index, HEAD_ON_STREAM])
        if rng.random() >= self.head_on:
            return None
        world = build_world(config.scenario, config.seed, **config.params)
        duration = (config.frames - 1) / config.resolved_sensor().rate_hz
        still = self.head_on_still > 0 and rng.random() < self.head_on_still
        speed = STILL_SPEED if still else None
        route = head_on_path(world, config.resolved_vehicle(), config.radius, duration, rng, speed)
        if route is None:
            return None
        world.ego_path = route
        return world

    def _path_objects(self, config: SequenceConfig, index: int, world: World | None) -> World | None:
        """The world with 1-3 objects dropped ahead of where its robot's sequence ends
        (cad_train.sim.path_objects); the world as it was where none is picked or none fits."""
        rng = self._picked(self.path_objects, index, PATH_OBJECT_STREAM)
        if rng is None or config.resolved_vehicle().name != "ugv":
            return world
        world = world or build_world(config.scenario, config.seed, **config.params)
        vehicle, times = config.resolved_vehicle(), config.frame_times()
        poses = [world.ego_pose(t, vehicle.sensor_height) for t in times]
        drop_on_path(world, poses, times[-1], vehicle, config.radius, rng)
        return world

    def world_samples(self, index: int, stream: int = 0) -> list[WorldSample]:
        """The samples of world `index` of a stream (the training stream wraps at distinct_worlds)."""
        if stream == 0 and self.distinct_worlds is not None:
            index %= self.distinct_worlds
        config = drawn_world(self.run_seed, index, self.frames, stream, self.still_share)
        if stream == 0:  # first: a tall mount may make the world a street, whose kerbs are drawn below
            config = self._tall_mount(config, index)
            config = self._van_body(config, index)
            config = self._tilted_mount(config, index)
        if stream == 0 and (self.foliage_depth_m > 0 or self.foliage_gaps > 0):
            rng = np.random.default_rng([self.run_seed, index, FOLIAGE_STREAM])
            share = rng.uniform(0.25, 1.0)  # drawn first, as before there were gaps
            update = {"foliage_depth_m": round(float(self.foliage_depth_m * share), 3)}
            if self.foliage_gaps > 0:
                update["foliage_gaps"] = round(float(rng.uniform(0.0, self.foliage_gaps)), 3)
            config = config.model_copy(update={"effects": config.effects.model_copy(update=update)})
        # draw nothing: only grass returns over steep ground move, and walkers that would meet the ego
        fixes = {"grass_on_its_ground": self.grass_on_its_ground, "walkers_keep_clear": self.walkers_keep_clear,
                 "objects_on_the_ground": self.objects_on_the_ground,
                 "objects_off_the_path": self.objects_off_the_path}  # fmt: skip
        if stream == 0 and any(fixes.values()):
            fixes = {k: v for k, v in fixes.items() if v}
            config = config.model_copy(update={"effects": config.effects.model_copy(update=fixes)})
        if stream == 0 and self.streets is not None:
            config = self.streets.apply(config, np.random.default_rng([self.run_seed, index, STREET_STREAM]))
        world = None
        if stream == 0:
            world = self._head_on_world(config, index)
            world = self._path_objects(config, index, world)
        mount = config.mount()
        drawn_frame = mount.model_frame()
        if stream == 0 and self.mount_error is not None:
            mount = self.mount_error.recorded(mount, np.random.default_rng([self.run_seed, index, MOUNT_ERROR_STREAM]))
        model_frame = mount.model_frame()
        scans, poses, labels = [], [], []
        for _, _, pose, scan, depths, categories in frame_stream(config, world):
            scans.append(scan.points)
            poses.append(pose)
            labels.append((depths, categories))
        samples = []
        for i in range(0, len(scans), self.frame_stride):
            history = [max(i - k, 0) for k in range(self.num_history + 1)]
            frames, frame_poses = [scans[j] for j in history], [poses[j] for j in history]
            stats = pillar_stats(frames, frame_poses, self.grid, model_frame)
            depths, categories = resample_directions(labels[i][0], self.grid.num_directions, labels[i][1])
            depths = np.minimum(depths, self.grid.radius)
            z_range = (self.grid.z_min, self.grid.z_max)
            # what the frames show does not depend on how well the mount was measured
            seen = observable_directions(frames, frame_poses, depths, self.grid.radius, drawn_frame, z_range)
            samples.append(
                WorldSample(
                    index, stats.astype(np.float16), depths.astype(np.float32), categories.astype(np.uint8), seen
                )
            )
        return samples


def _produce(spec: StreamSpec, first: int, step: int, out: mp.Queue, stop, nice: int) -> None:
    """Worker process: worlds first, first + step, ... until stopped; each world's samples as one item."""
    torch.set_num_threads(1)
    if nice:
        os.nice(nice)
    index = first
    while not stop.is_set():
        item = (index, spec.world_samples(index))
        while not stop.is_set():
            try:
                out.put(item, timeout=0.5)
                break
            except queue.Full:
                continue
        index += step


class WorldProducers:
    """`workers` processes drawing worlds from `start` on (worker k: start + k, start + k + workers, ...).
    `done_below()` is the resume cursor: every world below it has been handed over."""

    def __init__(self, spec: StreamSpec, start: int, workers: int = 1, nice: int = 0):
        if workers < 1:
            raise ValueError(f"world workers must be >= 1, got {workers}")
        context = mp.get_context("spawn")  # a fork would copy the trainer's torch threads and its memory
        self.queue = context.Queue(maxsize=2 * workers)
        self.stop_event = context.Event()
        self.processes = [
            context.Process(
                target=_produce, args=(spec, start + k, workers, self.queue, self.stop_event, nice), daemon=True
            )
            for k in range(workers)
        ]
        for process in self.processes:
            process.start()
        self.cursor, self.finished = start, set()

    def take(self, timeout: float) -> list[WorldSample]:
        """The samples of every world finished so far (waits up to `timeout` s for the first)."""
        samples, wait = [], timeout
        while True:
            try:
                index, world = self.queue.get(timeout=wait) if wait > 0 else self.queue.get_nowait()
            except queue.Empty:
                break
            wait = 0
            samples += world
            self.finished.add(index)
            while self.cursor in self.finished:
                self.finished.remove(self.cursor)
                self.cursor += 1
        if not samples and not any(p.is_alive() for p in self.processes):
            raise RuntimeError("every world producer has died; see the log above")
        return samples

    def done_below(self) -> int:
        return self.cursor

    def close(self) -> None:
        self.stop_event.set()
        for process in self.processes:
            process.join(timeout=5)
            if process.is_alive():
                process.terminate()


class SamplePool:
    """The newest `capacity` samples; batches are drawn from it uniformly, each sample mirrored and
    turned at random (exact for CAD labels: cad_train.data.samples.relabel)."""

    def __init__(self, capacity: int, grid: GridSpec, num_history: int, seed: int, history_repeat: float = 0.0):
        if capacity < 1:
            raise ValueError(f"pool capacity must be >= 1, got {capacity}")
        if not 0.0 <= history_repeat <= 1.0:
            raise ValueError(f"history_repeat is a share in [0, 1], got {history_repeat}")
        self.capacity, self.grid, self.history_repeat = capacity, grid, history_repeat
        self.pillars = (num_history + 1) * grid.num_radial * grid.num_directions
        self.items: list[WorldSample] = []
        self.next_slot = 0
        self.rng = np.random.default_rng(seed)

    def __len__(self) -> int:
        return len(self.items)

    def add(self, samples: list[WorldSample]) -> None:
        for sample in samples:
            if len(self.items) < self.capacity:
                self.items.append(sample)
            else:
                self.items[self.next_slot] = sample
                self.next_slot = (self.next_slot + 1) % self.capacity

    def batch(self, size: int) -> dict:
        """`size` samples, with "observable" (B, N_phi) beside what CADDataset's batches hold."""
        if not self.items:
            raise ValueError("the sample pool is empty")
        chosen = self.rng.integers(len(self.items), size=size)
        mirrors = self.rng.random(size) < 0.5
        shifts = self.rng.integers(self.grid.num_directions, size=size)
        frames = self.items[0].stats.shape[0]
        # history frames kept before the oldest repeats (frames - 1: all of them)
        kept = np.where(self.rng.random(size) < self.history_repeat, self.rng.integers(max(frames - 1, 1), size=size),
                        frames - 1)  # fmt: skip
        samples = [
            as_training_sample(self.items[i], self.grid, m, int(s), int(k))
            for i, m, s, k in zip(chosen, mirrors, shifts, kept, strict=True)
        ]
        return collate(samples, self.pillars) | {"observable": torch.stack([s["observable"] for s in samples])}


def repeat_history(stats: np.ndarray, kept: int) -> np.ndarray:
    """Stats (frames, N_r, N_phi, C) as if only `kept` history frames existed: the older slots repeat
    the oldest kept frame, as the runtime fills them at a start (kept 0: the current frame alone)."""
    out = stats.copy()
    out[kept + 1 :] = stats[kept]
    return out


def as_training_sample(
    sample: WorldSample, grid: GridSpec, mirror: bool = False, shift: int = 0, kept: int | None = None
) -> dict:
    """The dict CADDataset gives, for one (mirrored and turned) pool sample; `kept` < its history
    frames repeats the oldest kept one in the older slots (repeat_history)."""
    stats = sample.stats.astype(np.float32)
    if kept is not None and kept < stats.shape[0] - 1:
        stats = repeat_history(stats, kept)
    if mirror or shift:
        stats = np.ascontiguousarray(relabel(stats.transpose(2, 0, 1, 3), mirror, shift).transpose(1, 2, 0, 3))
    depths = torch.from_numpy(np.ascontiguousarray(relabel(sample.depths, mirror, shift)).astype(np.float64))
    categories = np.ascontiguousarray(relabel(sample.categories, mirror, shift))
    return {
        "stats": torch.from_numpy(stats),
        "labels": depth_to_class(depths, grid),
        "depths": depths,
        "categories": torch.from_numpy(categories.astype(np.int64)),
        "labeled": True,
        "has_label": True,
        "key": f"world/{sample.world:07d}",
        "observable": torch.from_numpy(np.ascontiguousarray(relabel(sample.observable, mirror, shift))),
    }
