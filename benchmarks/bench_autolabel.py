"""The offline labeller's speed: seconds per recording and frames per second against the recording's
own 10 Hz (how long hours of bags take).

    python -m benchmarks.bench_autolabel [--repeats 3] [--frames 40]

One VLP-16 recording of `--frames` frames of each scene family below (cad-sim, seed 3, grass on its
ground, generated into a temporary folder first), labelled `--repeats` times with the default
settings; the median per recording.
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import tempfile
import time
from pathlib import Path

from benchmarks.machine import cpu_summary
from cad_train.data.kitti import Sequence, sequence_vehicle
from cad_train.label.autolabel import AutolabelSettings, autolabel
from cad_train.sim.generate import SequenceConfig, generate_sequence
from cad_train.sim.lidar import SensorEffects

FAMILIES = ("street", "stair_hall", "trail")


def main() -> None:
    print(cpu_summary())
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--frames", type=int, default=40)
    args = parser.parse_args()
    print("| recording | frames | median s | frames/s | x the recording's 10 Hz |")
    print("|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for family in FAMILIES:
            # as autolabel_check records
            effects = SensorEffects(
                grass_on_its_ground=True, walkers_keep_clear=True, objects_on_the_ground=True, objects_off_the_path=True
            )
            config = SequenceConfig(scenario=family, seed=3, frames=args.frames, sensor="vlp16", sequence="s",
                                    effects=effects)  # fmt: skip
            recording = Sequence(generate_sequence(config, Path(tmp) / family / "data"))
            seconds = []
            for _ in range(args.repeats):
                out = Path(tmp) / family / "auto"
                shutil.rmtree(out, ignore_errors=True)
                start = time.perf_counter()
                autolabel(recording, out, sequence_vehicle(recording), AutolabelSettings())
                seconds.append(time.perf_counter() - start)
            median = statistics.median(seconds)
            rate = args.frames / median
            print(f"| {family}, VLP-16 | {args.frames} | {median:.1f} | {rate:.2f} | {rate / 10:.2f} |", flush=True)


if __name__ == "__main__":
    main()
