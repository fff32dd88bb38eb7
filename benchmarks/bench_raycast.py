"""LiDAR ray caster speed: HDL-64E frames per second on one core, and a numpy brute force beside it.

    python -m benchmarks.bench_raycast [--frames 20]

1. The street scenario (curbs, buildings, cars, trees, people; 120 m x 55 m at 5 cm): the native
   caster alone, a whole simulated frame (rays, noise, intensity, labels), and a frame with its
   CAD ground truth, each as a median over --frames poses along the ego path.
2. Ratio: the same rays and primitives over a flat ground, native against a vectorised numpy
   brute force (every ray against every primitive, analytic ground plane) that must agree with it.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

from benchmarks.machine import cpu_summary
from benchmarks.timing import median_ms
from cad_train.common.profiles import CAR
from cad_train.sim.generate import SequenceConfig, frame_stream
from cad_train.sim.ground import Ground
from cad_train.sim.raycast import cast_rays
from cad_train.sim.scenarios import build_world
from cad_train.sim.sensors import SENSORS
from reference.native import brute_force_cast


def main() -> None:
    print(cpu_summary())
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--frames", type=int, default=20)
    args = parser.parse_args()
    os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    sensor = SENSORS["hdl64"]
    world = build_world("street", seed=0, ego_on="road", ego_speed=8.0)
    ground = world.ground.native()
    dirs_sensor = sensor.directions()
    cast_times, frame_times = [], []
    config = SequenceConfig(
        scenario="street", seed=0, sensor="hdl64", frames=args.frames, params={"ego_on": "road", "ego_speed": 8.0}
    )
    for k in range(args.frames):
        t = k / sensor.rate_hz
        pose, prims = world.ego_pose(t, CAR.sensor_height), world.primitives_at(t)
        d = dirs_sensor @ pose[:3, :3].T
        o = np.broadcast_to(pose[:3, 3], d.shape)
        start = time.perf_counter()
        cast_rays(ground, prims.boxes, prims.cylinders, o, d, sensor.max_range)
        cast_times.append(time.perf_counter() - start)
    stream = frame_stream(config, world)
    for _ in range(args.frames):
        start = time.perf_counter()
        next(stream)
        frame_times.append(time.perf_counter() - start)
    cast_ms, frame_ms = 1000 * statistics.median(cast_times), 1000 * statistics.median(frame_times)
    print(
        f"street world, HDL-64E ({len(dirs_sensor)} rays/frame, {len(prims.boxes) + len(prims.cylinders)} "
        f"primitives, {world.ground.surface.size / 1e6:.1f} M ground cells), one core:"
    )
    print("| step | median ms/frame | frames/s |\n|---|---|---|")
    print(f"| native ray casting | {cast_ms:.1f} | {1000 / cast_ms:.1f} |")
    print(f"| whole frame: scan + CAD ground truth | {frame_ms:.1f} | {1000 / frame_ms:.1f} |")

    flat = Ground.flat(*world.ground.extent).native()
    pose, prims = world.ego_pose(0.0, CAR.sensor_height), world.primitives_at(0.0)
    subset = (dirs_sensor @ pose[:3, :3].T)[:: max(1, len(dirs_sensor) // 20000)]
    origins = np.broadcast_to(pose[:3, 3], subset.shape)
    native_ms = median_ms(lambda: cast_rays(flat, prims.boxes, prims.cylinders, origins, subset, 120.0), 10)
    reference_ms = median_ms(
        lambda: brute_force_cast(prims.boxes, prims.cylinders, pose[:3, 3], subset, 0.0, world.ground.extent, 120.0), 3
    )
    native = cast_rays(flat, prims.boxes, prims.cylinders, origins, subset, 120.0)[0]
    reference = brute_force_cast(prims.boxes, prims.cylinders, pose[:3, 3], subset, 0.0, world.ground.extent, 120.0)
    both = np.isfinite(native) & np.isfinite(reference)
    agree = (np.isfinite(native) == np.isfinite(reference)).mean(), np.abs(native[both] - reference[both]).max()
    print(
        f"\nflat ground, same primitives, {len(subset)} rays: native {native_ms:.2f} ms, numpy brute force "
        f"{reference_ms:.1f} ms, ratio {reference_ms / native_ms:.0f}x; hit/miss agree on {100 * agree[0]:.3f}% "
        f"of rays, max range difference {agree[1]:.1e} m"
    )


if __name__ == "__main__":
    main()
