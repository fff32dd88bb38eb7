"""One frame of an autolabel_check recording, labelled with the labeller of stop 52 (no fill of
ground that no beam went past, no ground beyond the map) and with the current one, over the map's
ground: the figure of docs/autolabel.md, stop 53.

    python tools/autolabel_frame_view.py [--family park] [--sensor vlp16] [--frame 35] [--out PNG]
"""

import argparse
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from cad_train.data.kitti import Sequence, sequence_vehicle  # noqa: E402
from cad_train.label import autolabel as al  # noqa: E402
from cad_train.label.static_map import MapSettings, build_static_map  # noqa: E402
from cad_train.sim.generate import SequenceConfig, generate_sequence  # noqa: E402
from cad_train.sim.lidar import SensorEffects  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--family", default="park")
    parser.add_argument("--sensor", default="vlp16")
    parser.add_argument("--frame", type=int, default=35)
    parser.add_argument("--out", type=Path, default=Path("docs/figures/label/park_vlp16_far_rings_s53.png"))
    args = parser.parse_args()
    effects = SensorEffects(
        grass_on_its_ground=True, walkers_keep_clear=True, objects_on_the_ground=True, objects_off_the_path=True
    )  # fmt: skip  (tools/autolabel_check.py's recordings)
    with tempfile.TemporaryDirectory() as tmp:
        config = SequenceConfig(scenario=args.family, seed=3, frames=40, sensor=args.sensor, sequence="s",
                                effects=effects)  # fmt: skip
        rec = Sequence(generate_sequence(config, Path(tmp)))
        s = al.AutolabelSettings()
        mount, poses, n = rec.mount, np.array(rec.poses), len(rec)
        vehicle = sequence_vehicle(rec).with_sensor_height(mount.height)
        scans = [al.crop_ego_body(rec.scan(j), s.ego_box) for j in range(n)]
        own = al._moving_with_the_sensor(scans, s.map.self_reach, s.self_share, -mount.height + al.SELF_FLOOR)
        clouds = [al._placed(scan[~o], poses[j]) for j, (scan, o) in enumerate(zip(scans, own, strict=True))]
        truth = rec.depths(args.frame)
    before = MapSettings(unpassed_fill_cells=0, far_ground=0.0)
    maps = {name: build_static_map(list(poses), clouds, vehicle, 15.0, settings)
            for name, settings in (("stop 52", before), ("stop 53", MapSettings()))}  # fmt: skip
    pose = poses[args.frame]
    ox, oy, yaw = pose[0, 3], pose[1, 3], np.arctan2(pose[1, 0], pose[0, 0])
    angles = s.grid.direction_angles()
    fig, axes = plt.subplots(1, 2, figsize=(13, 6.2))
    for ax, (name, m) in zip(axes, maps.items(), strict=True):
        label = al.label_frame(m, pose, s.grid, vehicle, mount, args.frame)
        extent = [m.x0, m.x0 + m.ground.shape[1] * m.cell, m.y0, m.y0 + m.ground.shape[0] * m.cell]
        shown = np.where(m.ground_frames > 0, 0.1, np.where(np.isfinite(m.ground), 0.35, 0.9))
        shown[m.guessed] = 0.6
        ax.imshow(shown, origin="lower", extent=extent, cmap="Greys", vmin=0, vmax=1, interpolation="nearest")
        ax.plot(ox + truth * np.cos(yaw + angles), oy + truth * np.sin(yaw + angles), "k.", ms=3, label="exact truth")
        sure = label.confidence >= 0.5
        ex, ey = ox + label.depths * np.cos(yaw + angles), oy + label.depths * np.sin(yaw + angles)
        ax.plot(ex[sure], ey[sure], ".", c="tab:green", ms=4, label="label, trusted")
        ax.plot(ex[~sure], ey[~sure], ".", c="tab:red", ms=4, label="label, abstained")
        right = np.abs(label.depths - truth) <= 0.5
        ax.set_title(f"{name}: {right.mean():.0%} of directions within 0.5 m, {sure.mean():.0%} trusted", fontsize=10)
        ax.set_xlim(ox - 17, ox + 17)
        ax.set_ylim(oy - 17, oy + 17)
        ax.set_aspect("equal")
        ax.plot(ox, oy, "b^")
    axes[0].legend(loc="lower left", fontsize=8)
    fig.suptitle(f"{args.family}, {args.sensor}, frame {args.frame}: the map's ground (white: seen; light grey: "
                 "filled in; grey: filled in as a guess; dark: none, a void)", fontsize=10)  # fmt: skip
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=70)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
