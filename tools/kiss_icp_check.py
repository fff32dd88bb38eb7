"""KISS-ICP poses against recorded ones, and the auto-labels made on each (docs/autolabel.md):

    python tools/kiss_icp_check.py [--out out/kiss_icp_check] [--frames 40] [--drop-ground 0.25]

For three cad-sim recordings (VLP-16 street, VLP-16 parking lot, OS1-64 park) it runs
cad_train.label.odometry.lidar_odometry on the scans, prints its worst position error against the
simulator's poses, and scores `cad-train autolabel`'s labels made on either set of poses against the
exact truth (observable directions). With ../shared present it adds the real OS1-128 street's three
frames against the poses that came with them. `--drop-ground M` hands KISS-ICP only the points more
than M above the mount's ground plane (the experiment docs/autolabel.md reports).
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
from cad_train.label.odometry import lidar_odometry
from cad_train.sim.generate import SequenceConfig, generate_sequence

RECORDINGS = (("street", "vlp16", 3), ("parking_lot", "vlp16", 5), ("park", "os1-64", 4))
REAL = Path(__file__).resolve().parents[2] / "shared" / "data" / "real_unlabelled" / "ouster_os1_128_street"


def worst_error(estimate: np.ndarray, truth: np.ndarray) -> float:
    """The largest distance between the two tracks, each relative to its first pose."""
    a, b = np.linalg.inv(estimate[0]) @ estimate, np.linalg.inv(truth[0]) @ truth
    return float(np.linalg.norm(a[:, :3, 3] - b[:, :3, 3], axis=1).max())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=Path("out/kiss_icp_check"))
    parser.add_argument("--frames", type=int, default=40)
    parser.add_argument("--drop-ground", type=float, default=None, metavar="M")
    args = parser.parse_args()

    def scans_of(scans, mount: Mount):
        above = mount.model_frame()[2]  # height over the mount's ground plane of each sensor-frame point
        for scan in scans:
            yield scan if args.drop_ground is None else scan[scan[:, :3] @ above[:3] + above[3] > args.drop_ground]

    shutil.rmtree(args.out, ignore_errors=True)
    print("| recording | KISS-ICP position error, worst frame | labels, observable: recorded poses "
          "| on KISS-ICP poses |")  # fmt: skip
    print("|---|---|---|---|")
    for scenario, sensor, seed in RECORDINGS:
        config = SequenceConfig(scenario=scenario, seed=seed, frames=args.frames, sensor=sensor, sequence=scenario)
        recording = Sequence(generate_sequence(config, args.out / "data"))
        scans = scans_of((recording.scan(i) for i in range(len(recording))), recording.mount)
        estimate = lidar_odometry(scans, len(recording), recording.mount)
        vehicle, settings = sequence_vehicle(recording), AutolabelSettings()
        scores = [
            score_against_truth(
                recording,
                Sequence(autolabel(recording, args.out / f"{scenario}_{name}", vehicle, settings, poses=poses)),
            )  # fmt: skip
            for name, poses in (("recorded", None), ("kiss_icp", estimate))
        ]
        print(f"| {sensor} {scenario} (seed {seed}) | {worst_error(estimate, recording.poses):.2f} m | "
              f"{100 * scores[0]['observable']:.1f}% | {100 * scores[1]['observable']:.1f}% |")  # fmt: skip
    if REAL.exists():
        scans = [np.fromfile(REAL / f"{i:06d}.bin", "<f4").reshape(-1, 4) for i in range(3)]
        given = np.tile(np.eye(4), (3, 1, 1))
        given[:, :3] = np.loadtxt(REAL / "poses.txt").reshape(-1, 3, 4)
        estimate = lidar_odometry(scans_of(scans, Mount(2.1)), 3, Mount(2.1))
        print(f"| the real OS1-128 street (3 frames) | {worst_error(estimate, given):.2f} m | - | - |")


if __name__ == "__main__":
    main()
