"""The main job until the ROS node lands: simulate, run the shipped model, score it, draw it.

    python -m cad_train.demo --out out/demo          (make demo)

Generates a synthetic street sequence the model never saw (VLP-16 on the UGV), runs
models/cad_cpu_sim.pt on every frame with its history, scores it against the exact ground truth
per category, and writes report.md and a picture of one frame with both borders.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from cad_layer.model import SHIPPED_MODEL, CADModel  # noqa: E402
from cad_train.data.kitti import resample_directions  # noqa: E402
from cad_train.metrics import MetricAccumulator, markdown_table  # noqa: E402
from cad_train.sim.generate import SequenceConfig, frame_stream  # noqa: E402
from cad_train.sim.preview import draw_frame  # noqa: E402

SHIPPED = SHIPPED_MODEL


def run(out: Path, frames: int, seed: int, model_path: Path) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    model = CADModel.load(model_path)
    n = model.grid.num_directions
    metrics, history, latencies, shown = MetricAccumulator(), [], [], None
    config = SequenceConfig(scenario="street", seed=seed, frames=frames, sensor="vlp16")
    for k, _, pose, scan, depths, categories in frame_stream(config):
        history = [(scan.points, pose)] + history[: model.num_frames - 1]
        start = time.perf_counter()
        predicted, confidence = model.infer([h[0] for h in history], [h[1] for h in history])
        latencies.append(time.perf_counter() - start)
        truth, truth_categories = resample_directions(depths, n, categories)
        metrics.add(predicted, truth, truth_categories, confidence)
        if k == frames // 2:
            shown = (scan.points, truth, truth_categories, predicted)
    scores = metrics.summary()
    fig, ax = plt.subplots(figsize=(6.5, 6.5))
    points, truth, truth_categories, predicted = shown
    draw_frame(
        ax,
        points,
        truth,
        truth_categories,
        model.grid.radius,
        f"street seed {seed}, frame {frames // 2}: ground truth (dots), CADNet (line)",
        {"CADNet prediction": predicted},
    )
    fig.tight_layout()
    fig.savefig(out / "frame.png", dpi=100)
    plt.close(fig)
    lines = [
        f"# CAD demo: {model_path.name} on an unseen synthetic street ({frames} frames, seed {seed})",
        "",
        markdown_table(scores),
    ]
    lines += [
        "",
        f"Inference (pillarize + model + decode) median "
        f"{1000 * float(np.median(latencies)):.0f} ms per frame on this CPU.",
        "",
        "![frame](frame.png)",
        "",
    ]
    (out / "report.md").write_text("\n".join(lines))
    return scores


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=Path("out/demo"))
    parser.add_argument("--frames", type=int, default=40)
    parser.add_argument("--seed", type=int, default=2024)
    parser.add_argument("--model", type=Path, default=SHIPPED)
    args = parser.parse_args()
    scores = run(args.out, args.frames, args.seed, args.model)
    print((args.out / "report.md").read_text())
    print(f"total accuracy {100 * scores['total_accuracy']:.1f}%; wrote {args.out / 'report.md'} and frame.png")


if __name__ == "__main__":
    main()
