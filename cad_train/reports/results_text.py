"""The text of docs/results.md around the numbers `cad-eval report` produced."""

from __future__ import annotations

from math import nan

from cad_train.evaluation.tables import CATEGORIES, comparison_table, ihd_cell, paper_style_table
from cad_train.reports.studies import SEMI_ROWS

# Quoted from the paper (Table "Comparison with BEV-based methods", SIM; ablation and semi-supervised
# tables on KITTI), for reference only: other data, other sensor, a GPU and 400 epochs.
PAPER_SIM_CAD = {
    "method": "paper: CAD on SIM (quoted)",
    **{
        f"{k}_accuracy": v
        for k, v in dict(total=0.9747, thin=0.9256, dynamic=0.9241, negative=0.9846, other=0.9683).items()
    },
    **{
        f"{k}_mae_correct": v
        for k, v in dict(total=0.050, thin=0.051, dynamic=0.047, negative=0.051, other=0.047).items()
    },
}
PAPER_ABLATION = """| paper (KITTI, quoted) | MAE total | MAE curb | Worst-5 | Worst-20 | IHD n (ratio) |
|---|---|---|---|---|---|
| L1-Loss | 0.274 | 0.301 | 2.801 | 1.588 | - |
| CE-Loss | 0.213 | 0.203 | 4.310 | 2.239 | - |
| Single | 0.177 | 0.187 | 3.052 | 1.334 | - |
| Merge | 0.157 | 0.168 | 3.391 | 1.677 | 197 (6.79%) |
| Concat. | 0.169 | 0.177 | 3.603 | 1.838 | 122 (4.20%) |
| SAM-5 | 0.129 | 0.130 | 3.025 | 1.321 | 32 (1.10%) |
| SAM-9 | 0.129 | 0.135 | 3.074 | 1.323 | 39 (0.98%) |"""
PAPER_SEMI = """| paper (KITTI, quoted) | training set | primary MAE | primary conf. | comparison MAE | comp. conf. |
|---|---|---|---|---|---|
| PRI A, CMP B | P_l | 0.259 | 35.89% | 0.337 | 32.61% |
| | P_l + P_u | 0.247 | 62.10% | 0.308 | 58.68% |
| | P_l + P_u + C_u | 0.246 | 59.94% | 0.248 | 65.88% |
| PRI B, CMP A | P_l | 0.174 | 50.40% | 0.318 | 49.03% |
| | P_l + P_u | 0.164 | 70.21% | 0.286 | 69.03% |
| | P_l + P_u + C_u | 0.163 | 58.80% | 0.266 | 70.80% |"""

DIFFERENCES = """## Where and why our numbers differ from the paper's

- **Model size and schedule.** The paper trains its full network (R 15 m, 128 x 384 bins) for 400
  epochs on a GPU. Every model here uses the CPU preset (`config/cpu.yaml`: 64 x 192 bins, narrower
  channels, tens of epochs for the shipped model and 8 for each study model) on two CPU cores.
  Accuracy and MAE are therefore well below the paper's; the MAE over correct directions is not,
  since it mostly measures where inside its 0.23 m bin a border falls.
- **Data.** The paper's SIM is a Gazebo world with its own sensor; ours is `cad-sim`'s benchmark set
  (VLP-16, five scenario families) with exact ground truth. The paper's ablation and
  semi-supervised tables are on KITTI; ours are on the synthetic set, with groups A (street, canal)
  and B (park, corridor, stairs) in the roles of the paper's KITTI groups. The quoted tables are
  there for the shape of the result, not for a like-for-like comparison.
- **Study budgets.** The ablation and semi-supervised models are small budgets by design (the whole
  report must be regenerable on a laptop CPU). Differences between rows smaller than the spread
  one would see across seeds should not be read as findings; one seed per row was run.
- **Semi-supervised.** The paper's gain from unlabelled data (lower MAE, higher confidence) does
  not show at these budgets: with a quarter of a group's labelled frames and 8 epochs the
  unlabelled terms (entropy and variance, lambda 0.5) pull the predictions before the labelled
  term has shaped them. docs/training.md records the same at other sizes and lambdas, and what we
  would try next; the shipped model is trained on labelled data only.
- **Free directions.** The paper reports thin, dynamic, negative, others and total; we add free
  (directions whose ground truth is R), where the geometric baselines are strong.
- **IHD** uses the same four history frames for every method (the paper's f = 4), so single-frame
  rows act as a control: their IHD counts wrong predictions that happen to stop where a dynamic
  object was, without having seen it.
"""


def _pct(v: float) -> str:
    return f"{100 * v:.2f}%"


def main_section(c: dict) -> list[str]:
    main, params = c["main"], c["params"]
    cad, band = main[0], next(r for r in main if r["method"] == "height-band")
    behind = [
        k
        for k in ("total", *CATEGORIES)
        if f"{k}_accuracy" in cad and cad[f"{k}_accuracy"] <= band.get(f"{k}_accuracy", 0)
    ]
    verdict = (
        "above the single-frame height band in every category"
        if not behind
        else "not above the single-frame height band in: " + ", ".join(behind)
    )
    lines = [
        f"## CAD vs baselines ({c['test_frames']} test frames, every frame of the 5 test sequences)",
        "",
        f"`{c['model'].name}` ({c['model_meta'].fusion}, f = {c['model_meta'].num_history}, "
        f"{c['model_meta'].grid.num_radial} x {c['model_meta'].grid.num_directions} bins) against the "
        "geometric baselines at the same 192 directions. Accuracy: share of directions within 0.5 m; "
        "MAE: over the correct directions (the paper's table), in metres.",
        "",
        paper_style_table(main, [PAPER_SIM_CAD]),
        "",
        "All metrics (MAE over all directions, Worst-K in metres, IHD, mean confidence, and the "
        "per-frame time of `predict` on this machine, pillarization included):",
        "",
        comparison_table(main),
        "",
        f"**Verdict:** the shipped model scores {_pct(cad['total_accuracy'])} in total on the test split "
        f"and is {verdict}.",
        "",
        "Baseline parameters, chosen by total accuracy on every 10th frame of the training split "
        "(`cad-eval tune`, candidates in `out/results/baseline_params.candidates.json`):",
        "",
        "| baseline | parameters |",
        "|---|---|",
        *(f"| {name} | `{ {k: v for k, v in p.items() if k != 'kind'} }` |" for name, p in params.items()),
        "",
        *(f"![{p.stem}]({p})" for p in c["plots"]),
        "",
    ]
    return lines


def ablation_section(c: dict) -> list[str]:
    b = c["budget"]
    lines = [
        f"## Ablation ({c['study_frames']} test frames: every 2nd frame of the test split)",
        "",
        f"Each row is one model: the `{b.config}` preset with one change, {b.epochs} epochs on "
        f"{b.max_samples} labelled training samples of both groups (seed 0). CADLoss and SAM-5 are the "
        "same model (CADLoss head, SAM over 4 history frames); SAM-9 has 8 history frames.",
        "",
        "| method | accuracy | MAE total (m) | MAE negative (m) | Worst-5 (m) | Worst-20 (m) | IHD n (ratio) |",
        "|---|---|---|---|---|---|---|",
    ]
    for row, r in c["ablation"].items():
        lines.append(
            f"| {row} | {_pct(r['total_accuracy'])} | {r['total_mae']:.3f} | {r.get('negative_mae', nan):.3f} | "
            f"{r['worst_5']:.2f} | {r['worst_20']:.2f} | {ihd_cell(r)} |"
        )
    return [*lines, "", PAPER_ABLATION, ""]


def semi_section(c: dict) -> list[str]:
    b = c["budget"]
    lines = [
        f"## Semi-supervised ({c['study_frames']} test frames, split by group)",
        "",
        f"Primary group: {_pct(b.labeled_fraction)} of its labelled training frames keep their labels (P_l); "
        "P_u is its unlabelled sequences, C_u the comparison group's. Scored on the test sequences of each "
        f"group; {b.epochs} epochs, the preset's lambda (seed 0).",
        "",
        "| primary, comparison | training set | primary MAE | primary conf. | primary acc. "
        "| comparison MAE | comparison conf. | comparison acc. |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for group, other in (("A", "B"), ("B", "A")):
        for k, row in enumerate(SEMI_ROWS):
            p, q = c["semi"][(group, row, "primary")], c["semi"][(group, row, "comparison")]
            label = f"PRI {group}, CMP {other}" if k == 0 else ""
            lines.append(
                f"| {label} | {row} | {p['total_mae']:.3f} | {_pct(p['confidence'])} | {_pct(p['total_accuracy'])} | "
                f"{q['total_mae']:.3f} | {_pct(q['confidence'])} | {_pct(q['total_accuracy'])} |"
            )
    return [*lines, "", PAPER_SEMI, ""]


def render(c: dict) -> str:
    head = [
        "# Results: CAD against the baselines, the ablation and the semi-supervised study",
        "",
        "Generated by one command; every number below that is not marked as quoted came from it:",
        "",
        "```",
        "cad-sim benchmark --out data/benchmark --config config/benchmark.yaml",
        f"cad-eval report data/benchmark --out docs/results.md --epochs {c['budget'].epochs} "
        f"--max-samples {c['budget'].max_samples} --labeled-fraction {c['budget'].labeled_fraction:g}",
        "```",
        "",
        f"Models trained and run on {c['device']}; no GPU. Study models, runs and cached scores "
        "live in `out/results` (a rerun reuses what matches and retrains what does not).",
        "",
    ]
    return "\n".join([*head, *main_section(c), *ablation_section(c), *semi_section(c), DIFFERENCES])
