"""`cad-eval report-real`: the section of docs/results.md on real sensors, between two markers.

The shipped model and the baselines on the committed real scans (and the labelled SemanticKITTI
scan where ../shared has it), with top views; on benchmark v2's test split, by sensor and scene;
and on the v1 test split beside the figures of the previous (sensor-frame) model. `cad-eval
report` keeps this section when it rewrites the rest of the file.
"""

from __future__ import annotations

from pathlib import Path

from cad_layer.model import SHIPPED_MODEL, CADModel
from cad_train.common.doc_sections import markers, replace_section
from cad_train.evaluation.real import REAL_GRID, read_scan, score_scan, top_view
from cad_train.evaluation.runner import evaluate
from cad_train.evaluation.session import dataset_selection
from cad_train.evaluation.tables import breakdown_table, comparison_table
from cad_train.methods.registry import load_baseline_params, methods_on_one_grid

SECTION = "real-sensors"
BEGIN, END = markers(SECTION)
REAL = Path(__file__).resolve().parents[2] / "tests" / "data" / "real"
KITTI = REAL.parents[2] / ".." / "shared" / "data" / "semantickitti_sample" / "000000.bin"
BASELINES = ("height-band", "ground-fit")
# The previous shipped model (sensor frame, VLP-16 at 0.8 m only), as docs/results.md reported it at
# commit 89143c7 (`cad-eval report data/benchmark`) and tools/real_scan_ablation.py measured it.
V1_MODEL_ON_V1 = "89.83% total (thin 91.59, dynamic 81.94, negative 86.11, other 92.14, free 91.25)"
V1_MODEL_BLOCKED = {"ouster_os1_128_street": 0.630, "ouster_os1_32": 0.786, "velodyne_vls128": 0.651, "kitti": 0.760}


def model_and_baselines(model: Path) -> list:
    return methods_on_one_grid([str(model), *BASELINES], load_baseline_params(None), REAL_GRID)


def real_rows(model: Path, figures: Path) -> tuple[list[str], list[Path]]:
    methods = model_and_baselines(model)
    cad = methods[0]
    scans = [(sorted((REAL / name).glob("*.bin"))[-1], None, name) for name in V1_MODEL_BLOCKED if name != "kitti"]
    if KITTI.exists():
        scans.append((KITTI, 1.73, "kitti"))
    head = "| scan | sensor height (m) | " + " | ".join(f"{m.name} blocked < 2 m" for m in methods)
    head += " | previous model blocked < 2 m | " + " | ".join(f"{m.name} accuracy" for m in methods) + " |"
    lines, pictures = [head, "|" + "---|" * (head.count("|") - 1)], []
    for path, height, key in scans:
        scan = read_scan(path, cad.num_frames - 1, height)
        rows = {m.name: score_scan(m, scan) for m in methods}
        blocked = " | ".join(f"{100 * r['blocked_2m']:.1f}%" for r in rows.values())
        accuracy = " | ".join(f"{100 * r['accuracy']:.1f}%" if "accuracy" in r else "-" for r in rows.values())
        label = "SemanticKITTI HDL-64E (labelled)" if key == "kitti" else scan.name
        before = f"{100 * V1_MODEL_BLOCKED[key]:.1f}%"
        lines.append(f"| {label} | {scan.mount.height:.2f} | {blocked} | {before} | {accuracy} |")
        pictures.append(top_view(scan, rows, figures / f"{key}.png"))
    return lines, pictures


def dataset_tables(model: Path, data: Path) -> tuple[str, str, int]:
    selection = dataset_selection(data, "test", None, 1)
    results = [evaluate(m, selection) for m in model_and_baselines(model)]
    frames = sum(len(f) for _, f in selection)
    return comparison_table([r.as_dict() for r in results]), breakdown_table(results), frames


def section(model: Path | None, v2: Path, v1: Path | None, out: Path) -> str:
    chosen = f" --model {model}" if model else ""
    model = model or SHIPPED_MODEL
    figures = out.parent / "figures" / "real"
    real, pictures = real_rows(model, figures)
    preset = CADModel.load(model, backend="torchscript").meta.preset
    v2_table, v2_breakdown, v2_frames = dataset_tables(model, v2)
    parts = [
        BEGIN,
        "## The shipped model on real LiDAR and on benchmark v2",
        "",
        "```",
        f"cad-sim benchmark --config config/benchmark_v2.yaml --out {v2}",
        f"cad-eval report-real{chosen} --v2 {v2}" + (f" --v1 {v1}" if v1 else "") + f" --out {out}",
        "```",
        "",
        f"`{model.name}`: the model of the `{preset}` preset (config/), trained on cad-sim data only (no real "
        "scans). Real scans: the share of directions blocked within 2 m (on these open "
        "streets a robot must be free to move) and, on the labelled SemanticKITTI scan, the accuracy against "
        "its road-border labels (`cad_train/data/semantickitti.py`); the previous model's figures from "
        "`tools/real_scan_ablation.py` at commit 89143c7. What caused the previous model's failure, what "
        "changed and where this one misses the targets: [real_sensors.md](real_sensors.md).",
        "",
        *real,
        "",
        *(f"![{p.stem}](figures/real/{p.name})" for p in pictures),
        "",
        f"### Benchmark v2, test split ({v2_frames} frames: 14 sensor and scene pairings of the training families, "
        "4 scenes no training sequence has)",
        "",
        v2_table,
        "",
        "By sensor and by scenario (total accuracy %, MAE m):",
        "",
        v2_breakdown,
        "",
    ]
    if v1 is not None:
        v1_table, _, v1_frames = dataset_tables(model, v1)
        parts += [f"### Benchmark v1, test split ({v1_frames} frames, VLP-16 at 0.8 m)", "", v1_table, "",
                  f"The previous model (trained on v1 only) scored {V1_MODEL_ON_V1} there.", ""]  # fmt: skip
    return "\n".join([*parts, END])


def write_real_section(model: Path | None, v2: Path, v1: Path | None, out: Path) -> Path:
    document = out.read_text() if out.exists() else "# Results\n"
    out.write_text(replace_section(document, SECTION, section(model, v2, v1, out)))
    return out
