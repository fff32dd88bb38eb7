"""The offline labeller against cad-sim's exact truth, per scene family and sensor, and against the
hand labels of the real OS1-128 frames: the tables of docs/autolabel.md.

    python tools/autolabel_check.py [--frames 40] [--sensor vlp16 ...] [--family park ...] [--real-only]
        [--foliage-depth 1.2 --foliage-gaps 0.3] [--porous-top 0] [--opening-cells 5] [--walkers-through]
"""

import argparse
import platform
import tempfile
import time
from pathlib import Path

from cad_train.data.kitti import Sequence, sequence_vehicle
from cad_train.label.autolabel import AutolabelSettings, autolabel
from cad_train.label.autolabel_score import real_agreement, score_against_truth
from cad_train.label.porous import PorousSettings
from cad_train.label.static_map import MapSettings
from cad_train.sim.generate import SequenceConfig, generate_sequence
from cad_train.sim.lidar import SensorEffects
from cad_train.sim.scenarios import FAMILIES


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--frames", type=int, default=40)
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--sensor", action="append", default=None)
    parser.add_argument("--family", action="append", default=None, help="scene families (default: all)")
    parser.add_argument("--real-only", action="store_true", help="only the hand-labelled real frames")
    parser.add_argument("--foliage-depth", type=float, default=0.0, help="m: foliage returns from inside the plant")
    parser.add_argument("--foliage-gaps", type=float, default=0.0, help="share of beams foliage lets through")
    parser.add_argument("--porous-top", type=float, default=PorousSettings().top, help="0: keep grass in the map")
    parser.add_argument("--opening-cells", type=int, default=MapSettings().opening_cells,
                        help="the ground map's opening in grass (cells)")  # fmt: skip
    parser.add_argument("--grass-step-margin", type=float, default=MapSettings().grass_step_margin,
                        help="m a step in grass must clear the step height by")  # fmt: skip
    parser.add_argument("--walkers-through", action="store_true", help="walkers may walk through the robot")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        s = real_agreement(Path(tmp) / "os1_128")
    cats = ", ".join(f"{k} {100 * v:.0f}% ({n})" for k, (v, n) in s["categories"].items())
    print("| recording | within 0.5 m of the hand labels, observable | trusted | abstained | per category (trusted) |")
    print("|---|---|---|---|---|")
    print(f"| OS1-128 street, 3 frames | {100 * s['observable']:.1f}% | {100 * s['trusted']:.1f}% "
          f"| {100 * s['abstain']:.1f}% | {cats} |\n")  # fmt: skip
    if args.real_only:
        return
    sensors = args.sensor or ["vlp16", "os1-64"]
    print(f"{args.frames} frames per recording, seed {args.seed}; {platform.processor() or platform.machine()}")
    print("| family | sensor | within 0.5 m: observable | trusted | abstained | per category (trusted) | s |")
    print("|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        # grass on its ground (stop 44): before, the trail's ditches held 'blades' floating over them;
        # walkers that keep clear of the robot (stop 45): before, a person stood inside it in 6 of the
        # corridor recording's 40 frames, and the truth ended every direction at 0 m; objects on the
        # ground (stop 49): before, a person walked on air beside the stair hall's stairs; objects off the
        # path (stop 50): before, the canal's robot drove through a bollard
        effects = SensorEffects(
            foliage_depth_m=args.foliage_depth, foliage_gaps=args.foliage_gaps, grass_on_its_ground=True,
            walkers_keep_clear=not args.walkers_through, objects_on_the_ground=True, objects_off_the_path=True,
        )  # fmt: skip
        settings = AutolabelSettings(
            map=MapSettings(
                porous=PorousSettings(top=args.porous_top),
                opening_cells=args.opening_cells,
                grass_step_margin=args.grass_step_margin,
            )
        )
        for family in args.family or sorted(FAMILIES):
            for sensor in sensors:
                root = Path(tmp) / f"{family}_{sensor}"
                config = SequenceConfig(
                    scenario=family, seed=args.seed, frames=args.frames, sensor=sensor, sequence="s", effects=effects
                )
                recording = Sequence(generate_sequence(config, root / "data"))
                start = time.perf_counter()
                labelled = Sequence(autolabel(recording, root / "auto", sequence_vehicle(recording), settings))
                seconds = time.perf_counter() - start
                s = score_against_truth(recording, labelled)
                cats = ", ".join(f"{k} {100 * v:.0f}% ({n})" for k, (v, n) in s["categories"].items())
                print(
                    f"| {family} | {sensor} | {100 * s['observable']:.1f}% | {100 * s['trusted']:.1f}% "
                    f"| {100 * s['abstain']:.1f}% | {cats} | {seconds:.0f} |",
                    flush=True,
                )


if __name__ == "__main__":
    main()
