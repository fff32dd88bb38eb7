"""End-to-end latency of cad_costmap_node: PointCloud2 receipt to LaserScan publish.

    python -m benchmarks.bench_node_latency [--frames 40]

A VLP-16 street bag (cad-sim) is played on a fresh roscore into the node, slowly enough that no
cloud waits for the previous one (the period is at least twice the model's offline inference
time), so the figures are processing latency, not queueing. The node reports median and 95th
percentile on /diagnostics. Reference, in this process: `CADModel.infer` (pillarize + model +
decode) on the same clouds with their history; the ratio says what the node adds (message
parsing, tf, publishing the scan, the 300 x 300 grid and the marker).
Models: the shipped CPU-preset model, and the paper preset (128 x 384 bins, full widths; random
weights: latency does not depend on them).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from benchmarks.machine import cpu_summary
from cad_layer.model import SHIPPED_MODEL, CADModel
from cad_train.common.ros_processes import handled_every_cloud, node, play, record, roscore, wait_for_diagnostics
from cad_train.data.bags import read_messages
from cad_train.data.kitti import Sequence
from cad_train.sim.generate import SequenceConfig, generate_sequence
from cad_train.training.config import CADConfig
from cad_train.training.export import export
from cad_train.training.model import CADNet


def paper_model(folder: Path) -> Path:
    cfg = CADConfig.load(Path(__file__).resolve().parents[1] / "config" / "paper.yaml")
    torch.manual_seed(0)
    checkpoint = folder / "paper_random.ckpt"
    torch.save({"model": CADNet(cfg.grid, cfg.model).state_dict(), "config": cfg.model_dump()}, checkpoint)
    return export(checkpoint, folder / "paper_random.pt")


def offline_ms(model: CADModel, seq: Sequence, frames: int) -> list[float]:
    times = []
    for i in range(frames):
        history = [max(i - k, 0) for k in range(model.num_frames)]
        scans, poses = [seq.scan(j) for j in history], [seq.poses[j] for j in history]
        start = time.perf_counter()
        model.infer(scans, poses, seq.mount)
        times.append(1e3 * (time.perf_counter() - start))
    return times[1:]  # the first call warms up


def node_ms(model_path: Path, bag: Path, folder: Path, rate: float) -> dict:
    recorded = folder / f"{model_path.stem}_out.bag"
    with roscore() as env:
        subprocess.run(["rosparam", "set", "use_sim_time", "true"], env=env, check=True)
        params = {"model_path": model_path, "diagnostics_period": 0.5}
        with node(env, folder / f"{model_path.stem}.log", params), record(env, recorded, ["/diagnostics"]):
            play(env, bag, rate, timeout=3600)
            wait_for_diagnostics(env, handled_every_cloud, 60, "the node to handle every cloud")
    values = {kv.key: kv.value for kv in read_messages(recorded, "/diagnostics")[-1].status[0].values}
    return {k: float(values[k]) for k in ("latency_ms_median", "latency_ms_p95", "published", "dropped_while_busy")}


def main() -> None:
    print(cpu_summary())
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--frames", type=int, default=40)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        bag = folder / "street.bag"
        generate_sequence(SequenceConfig(scenario="street", seed=77, frames=args.frames, sequence="s"), folder, bag)
        seq = Sequence(folder / "sequences" / "s")
        print(f"VLP-16 street, {args.frames} clouds of ~{np.mean([len(seq.scan(i)) for i in range(3)]):.0f} points, "
              f"torch threads {torch.get_num_threads()}")  # fmt: skip
        print("| model | offline infer median (ms) | node median (ms) | node p95 (ms) | node / offline | published |")
        print("|---|---|---|---|---|---|")
        for path in (SHIPPED_MODEL, paper_model(folder)):
            offline = statistics.median(offline_ms(CADModel.load(path), seq, min(args.frames, 15)))
            rate = min(1.0, 100.0 / (2 * offline))  # the bag's period (100 ms) >= twice the inference time
            result = node_ms(path, bag, folder, rate)
            print(
                f"| {path.stem} | {offline:.1f} | {result['latency_ms_median']:.1f} | {result['latency_ms_p95']:.1f} | "
                f"{result['latency_ms_median'] / offline:.2f} | {result['published']:.0f} of {args.frames} "
                f"(rate {rate:.2f}) |"
            )


if __name__ == "__main__":
    main()
