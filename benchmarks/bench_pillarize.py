"""Pillarizer speed and memory: native core against the numpy reference, in the same process; and
the per-pillar statistics (cad_layer.pillar_stats) against theirs.

    python -m benchmarks.bench_pillarize [--repeats 50] [--cloud scan.bin]

Inputs are 5-frame stacks at HDL-64E size (5 x ~120k points) and VLP-16 size (5 x ~30k), made by a
beam model of each sensor over a ground plane and walls, so that the share of points inside the
15 m cylinder is like a street scan (--cloud uses a real KITTI .bin for every frame instead). The
process is pinned to one core. Medians over --repeats runs; peak memory is the growth of peak RSS
over one call in a fresh child process (VmHWM after resetting it).
"""

from __future__ import annotations

import argparse
import multiprocessing
import os

import numpy as np

from benchmarks.machine import cpu_summary
from benchmarks.timing import median_ms, status_kib
from cad_layer import GridSpec, pillar_stats, pillarize
from reference.native import random_rigid_pose, reference_pillar_stats, reference_pillarize

SENSORS = {  # name: (beams, azimuth steps, lowest and highest elevation in degrees, mount height m)
    "HDL-64E": (64, 1875, -24.9, 2.0, 1.73),
    "VLP-16": (16, 1875, -15.0, 15.0, 0.8),
}


def beam_model_cloud(sensor: str, rng: np.random.Generator) -> np.ndarray:
    """Returns of a spinning LiDAR over flat ground with a wall at a random distance per sector."""
    beams, steps, lo, hi, height = SENSORS[sensor]
    elevation = np.deg2rad(np.linspace(lo, hi, beams))[:, None]
    azimuth = np.linspace(-np.pi, np.pi, steps, endpoint=False)[None, :]
    wall = np.repeat(rng.uniform(4.0, 60.0, steps // 25 + 1), 25)[:steps][None, :]
    with np.errstate(divide="ignore"):
        ground = np.where(elevation < 0, height / np.tan(-elevation), np.inf)
    r = np.minimum(ground, wall) * (1 + rng.normal(0, 0.002, (beams, steps)))
    z = r * np.tan(elevation)
    hit = r < 100.0
    cloud = np.stack([r * np.cos(azimuth) + 0 * z, r * np.sin(azimuth) + 0 * z, z, rng.random(z.shape)], axis=-1)
    return cloud[hit].astype(np.float32)


def make_inputs(sensor: str, cloud_file: str | None, frames: int = 5):
    rng = np.random.default_rng(0)
    if cloud_file:
        scan = np.fromfile(cloud_file, dtype=np.float32).reshape(-1, 4)
        clouds = [scan.copy() for _ in range(frames)]
    else:
        clouds = [beam_model_cloud(sensor, rng) for _ in range(frames)]
    poses = [np.eye(4)] + [random_rigid_pose(rng, 1.0) for _ in range(frames - 1)]
    return clouds, poses


def _peak_growth_child(sensor: str, cloud_file: str | None, use_reference: bool, queue) -> None:
    frames, poses = make_inputs(sensor, cloud_file)
    grid = GridSpec()
    with open("/proc/self/clear_refs", "w") as clear:
        clear.write("5")  # reset the peak-RSS mark (VmHWM) to the current RSS
    before = status_kib("VmRSS")
    result = reference_pillarize(frames, poses, grid) if use_reference else pillarize(frames, poses, grid)
    queue.put((status_kib("VmHWM") - before) / 1024.0)
    del result


def peak_growth_mib(sensor: str, cloud_file: str | None, use_reference: bool) -> float:
    """Peak RSS growth over one call, in a fresh process so nothing is cached or resident yet."""
    ctx = multiprocessing.get_context("spawn")
    queue = ctx.Queue()
    child = ctx.Process(target=_peak_growth_child, args=(sensor, cloud_file, use_reference, queue))
    child.start()
    value = queue.get(timeout=300)
    child.join()
    return value


def main() -> None:
    print(cpu_summary())
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=50)
    parser.add_argument("--reference-repeats", type=int, default=5)
    parser.add_argument("--cloud", help="a KITTI .bin scan used for every frame instead of the beam model")
    args = parser.parse_args()
    os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    grid = GridSpec()
    print(
        "| input | points in | points kept | native median (ms) | numpy median (ms) | speed-up "
        "| native peak +MiB | numpy peak +MiB |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for sensor in ["file"] if args.cloud else SENSORS:
        frames, poses = make_inputs(sensor, args.cloud)
        kept = len(pillarize(frames, poses, grid).pillar_index)
        native = median_ms(lambda frames=frames, poses=poses: pillarize(frames, poses, grid), args.repeats)
        reference = median_ms(
            lambda frames=frames, poses=poses: reference_pillarize(frames, poses, grid), args.reference_repeats
        )
        label = f"5 x {sum(len(f) for f in frames) // 5 // 1000}k ({sensor})"
        print(
            f"| {label} | {sum(len(f) for f in frames)} | {kept} | {native:.2f} | {reference:.1f} "
            f"| {reference / native:.0f}x | {peak_growth_mib(sensor, args.cloud, False):.1f} "
            f"| {peak_growth_mib(sensor, args.cloud, True):.1f} |"
        )
    print("\nPer-pillar statistics (the CPU-first model's input), same inputs, same grid:")
    print("| input | native pillar_stats median (ms) | numpy median (ms) | speed-up | pillarize median (ms) |")
    print("|---|---|---|---|---|")
    for sensor in ["file"] if args.cloud else SENSORS:
        frames, poses = make_inputs(sensor, args.cloud)
        native = median_ms(lambda frames=frames, poses=poses: pillar_stats(frames, poses, grid), args.repeats)
        reference = median_ms(
            lambda frames=frames, poses=poses: reference_pillar_stats(frames, poses, grid), args.reference_repeats
        )
        points = median_ms(lambda frames=frames, poses=poses: pillarize(frames, poses, grid), args.repeats)
        label = f"5 x {sum(len(f) for f in frames) // 5 // 1000}k ({sensor})"
        print(f"| {label} | {native:.2f} | {reference:.1f} | {reference / native:.0f}x | {points:.2f} |")


if __name__ == "__main__":
    main()
