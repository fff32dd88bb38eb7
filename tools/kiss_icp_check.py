"""KISS-ICP poses against recorded ones, and the auto-labels made on each (docs/autolabel.md):

    python tools/kiss_icp_check.py [--out out/kiss_icp_check] [--frames 40]

For three cad-sim recordings (VLP-16 street, VLP-16 parking lot, OS1-64 park) it places the scans
by one KISS-ICP pass (cad_train.label.odometry.lidar_odometry) and by what `cad-train autolabel
--poses kiss-icp` uses (recording_odometry: two passes and each scan's ground plane), prints each
one's worst position and roll / pitch error against the simulator's poses, and scores the labels
made on the recorded poses and on each estimate against the exact truth (observable directions).
With ../shared present it adds the real OS1-128 street's three frames against the poses that came
with them.
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

import numpy as np

from cad_layer.ground import Mount
from cad_train.data.kitti import Sequence, sequence_vehicle
from cad_train.label.autolabel import AutolabelSettings, autolabel
from cad_train.label.autolabel_score import score_against_truth
from cad_train.label.odometry import lidar_odometry, pitch_roll, recording_odometry
from cad_train.sim.generate import SequenceConfig, generate_sequence

RECORDINGS = (("street", "vlp16", 3), ("parking_lot", "vlp16", 5), ("park", "os1-64", 4))
REAL = Path(__file__).resolve().parents[2] / "shared" / "data" / "real_unlabelled" / "ouster_os1_128_street"


def worst_error(estimate: np.ndarray, truth: np.ndarray) -> float:
    """The largest distance between the two tracks, each relative to its first pose."""
    a, b = np.linalg.inv(estimate[0]) @ estimate, np.linalg.inv(truth[0]) @ truth
    return float(np.linalg.norm(a[:, :3, 3] - b[:, :3, 3], axis=1).max())


def worst_tilt(estimate: np.ndarray, truth: np.ndarray) -> float:
    """The largest roll or pitch error (deg) beside the one both tracks share (the odom frame's)."""

    error = np.rad2deg(pitch_roll(estimate) - pitch_roll(truth))
    return float(np.abs(error - np.median(error, axis=0)).max())


def errors(estimate: np.ndarray, truth: np.ndarray) -> str:
    return f"{worst_error(estimate, truth):.2f} m / {worst_tilt(estimate, truth):.2f} deg"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=Path("out/kiss_icp_check"))
    parser.add_argument("--frames", type=int, default=40)
    args = parser.parse_args()

    shutil.rmtree(args.out, ignore_errors=True)
    print("| recording | one pass: worst position / tilt error | two passes + ground: worst position / tilt error "
          "| labels, observable: recorded poses | one pass | two passes + ground |")  # fmt: skip
    print("|---|---|---|---|---|---|")
    for scenario, sensor, seed in RECORDINGS:
        config = SequenceConfig(scenario=scenario, seed=seed, frames=args.frames, sensor=sensor, sequence=scenario)
        recording = Sequence(generate_sequence(config, args.out / "data"))
        count, truth = len(recording), recording.poses
        one = lidar_odometry((recording.scan(i) for i in range(count)), count, recording.mount)
        two = recording_odometry(recording.scan, count, recording.mount).poses
        vehicle, settings = sequence_vehicle(recording), AutolabelSettings()
        scores = [
            score_against_truth(
                recording,
                Sequence(autolabel(recording, args.out / f"{scenario}_{name}", vehicle, settings, poses=poses)),
            )["observable"]  # fmt: skip
            for name, poses in (("recorded", None), ("one_pass", one), ("two_passes", two))
        ]
        print(f"| {sensor} {scenario} (seed {seed}) | {errors(one, truth)} | {errors(two, truth)} | "
              + " | ".join(f"{100 * s:.1f}%" for s in scores) + " |", flush=True)  # fmt: skip
    if REAL.exists():
        scans = [np.fromfile(REAL / f"{i:06d}.bin", "<f4").reshape(-1, 4) for i in range(3)]
        given = np.tile(np.eye(4), (3, 1, 1))
        given[:, :3] = np.loadtxt(REAL / "poses.txt").reshape(-1, 3, 4)
        one = lidar_odometry(scans, 3, Mount(2.1))
        two = recording_odometry(lambda k: scans[k], 3, Mount(2.1)).poses
        print(f"| the real OS1-128 street (3 frames) | {errors(one, given)} | {errors(two, given)} | - | - | - |")


if __name__ == "__main__":
    main()
