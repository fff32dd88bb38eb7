"""The main job (`make demo`): a synthetic bag played through the ROS node, scored against its
ground truth beside the height-band baseline.

    python -m cad_train.reports.demo --out out/demo

1. cad-sim writes a street the models never saw (VLP-16 on the UGV) as a ROS 1 bag with its exact
   ground truth on /cad/ground_truth;
2. a roscore on a free loopback port, cad_costmap_node with the shipped model, `rosbag record` of
   its outputs and `rosbag play --clock` of the bag at the sensor's real rate;
3. every LaserScan the node published is scored against the ground truth of its cloud, and the
   height-band baseline (pointcloud_to_laserscan semantics) on the same frames; report.md and
   frame.png are written. Every process started here is stopped before it returns.
"""

from __future__ import annotations

import argparse
import subprocess
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from cad_layer.model import SHIPPED_MODEL, CADModel  # noqa: E402
from cad_train.common.ros_processes import handled_every_cloud, node, play, record, roscore, wait_for_diagnostics  # noqa: E402
from cad_train.data.bags import read_messages, stamp_ns  # noqa: E402
from cad_train.data.kitti import resample_directions  # noqa: E402
from cad_train.data.metrics import MetricAccumulator  # noqa: E402
from cad_train.evaluation.runner import evaluate  # noqa: E402
from cad_train.evaluation.session import bag_selection  # noqa: E402
from cad_train.evaluation.tables import comparison_table  # noqa: E402
from cad_train.methods.registry import make_method  # noqa: E402
from cad_train.sim.generate import SequenceConfig, generate_sequence  # noqa: E402
from cad_train.sim.preview import draw_frame  # noqa: E402

OUTPUT_TOPICS = ["/cad/scan", "/diagnostics"]


def play_through_node(bag: Path, out: Path, model_path: Path, rate: float) -> Path:
    recorded = out / "node_output.bag"
    with roscore() as env:
        subprocess.run(["rosparam", "set", "use_sim_time", "true"], env=env, check=True)
        with node(env, out / "node.log", {"model_path": model_path}), record(env, recorded, OUTPUT_TOPICS):
            play(env, bag, rate)
            wait_for_diagnostics(env, handled_every_cloud, 60, "the node to handle every cloud")
    return recorded


def score_node(recorded: Path, seq, radius: float) -> tuple[dict, dict[int, np.ndarray]]:
    """Scores of the recorded scans against their clouds' labels; frame index -> published ranges."""
    frame_of = {round(float(t) * 1e9): i for i, t in enumerate(np.loadtxt(seq.path / "times.txt", ndmin=1))}
    metrics, published = MetricAccumulator(), {}
    for scan in read_messages(recorded, "/cad/scan"):
        i = frame_of[stamp_ns(scan)]
        ranges = np.minimum(np.asarray(scan.ranges, np.float64), radius)
        truth, categories = resample_directions(seq.depths(i), len(ranges), seq.categories(i))
        metrics.add(ranges, np.minimum(truth, radius), categories, np.asarray(scan.intensities, np.float64))
        published[i] = ranges
    if not published:
        raise RuntimeError(f"the node published no scan; see {recorded.parent / 'node.log'}")
    diagnostics = read_messages(recorded, "/diagnostics")
    values = {kv.key: kv.value for kv in diagnostics[-1].status[0].values} if diagnostics else {}
    row = {"method": "cad_costmap_node", **metrics.summary()}
    for key in ("latency_ms_median", "latency_ms_p95"):
        row[key] = float(values.get(key, "nan"))
    return row | {"node": values}, published


def picture(out: Path, seq, frame: int, published: np.ndarray, band: np.ndarray, radius: float) -> Path:
    truth, categories = resample_directions(seq.depths(frame), len(published), seq.categories(frame))
    fig, ax = plt.subplots(figsize=(6.5, 6.5))
    borders = {"cad_costmap_node (cad/scan)": published, "height band": band}
    draw_frame(ax, seq.scan(frame), np.minimum(truth, radius), categories, radius,
               f"frame {frame}: ground truth (dots) and what each method publishes", borders)  # fmt: skip
    fig.tight_layout()
    fig.savefig(out / "frame.png", dpi=100)
    plt.close(fig)
    return out / "frame.png"


def run(out: Path, frames: int, seed: int, model_path: Path, rate: float) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    model = CADModel.load(model_path)
    radius = model.grid.radius
    bag = out / "street.bag"
    generate_sequence(SequenceConfig(scenario="street", seed=seed, frames=frames, sequence="street"), out / "data", bag)
    recorded = play_through_node(bag, out, model_path, rate)
    seq = bag_selection(bag, out / "from_bag", None, "/cad/ground_truth", None, "odom")[0][0]
    node_row, published = score_node(recorded, seq, radius)
    scored = sorted(published)
    band = evaluate(make_method("height-band", model.grid), [(seq, scored)], keep_records=True)
    middle = scored[len(scored) // 2]
    picture(out, seq, middle, published[middle], band.records[len(scored) // 2].depths, radius)
    write_report(out, model_path, frames, seed, rate, node_row, band.as_dict())
    return node_row


def write_report(out: Path, model_path: Path, frames: int, seed: int, rate: float, node_row: dict, band: dict) -> None:
    stats = node_row["node"]
    lines = [
        f"# CAD demo: {model_path.name} in cad_costmap_node on an unseen synthetic street",
        "",
        f"cad-sim street, seed {seed}, {frames} VLP-16 clouds at 10 Hz, played with `rosbag play --clock -r {rate:g}`"
        " into the node on a fresh roscore; its cad/scan recorded and scored against the bag's ground truth. "
        "The height band (pointcloud_to_laserscan semantics, min_height chosen on the benchmark's training split) "
        "runs offline on the same frames.",
        "",
        comparison_table([node_row, band]),
        "",
        f"Clouds received {stats.get('received', '?')}, scans published {stats.get('published', '?')}, "
        f"dropped while busy {stats.get('dropped_while_busy', '?')} (the newest cloud wins); "
        f"end-to-end latency (receipt to publish) median {node_row['latency_ms_median']:.0f} ms, "
        f"95th percentile {node_row['latency_ms_p95']:.0f} ms on this machine.",
        "",
        "![frame](frame.png)",
        "",
    ]
    (out / "report.md").write_text("\n".join(lines))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=Path("out/demo"))
    parser.add_argument("--frames", type=int, default=60)
    parser.add_argument("--seed", type=int, default=2024)
    parser.add_argument("--model", type=Path, default=SHIPPED_MODEL)
    parser.add_argument("--rate", type=float, default=1.0, help="rosbag play rate (1: the sensor's 10 Hz)")
    args = parser.parse_args()
    row = run(args.out, args.frames, args.seed, args.model, args.rate)
    print((args.out / "report.md").read_text())
    print(f"node total accuracy {100 * row['total_accuracy']:.1f}%; wrote {args.out / 'report.md'} and frame.png")


if __name__ == "__main__":
    main()
