"""The auto-label study's table (tools/auto_adaptation.py): each auto-label row's gap closed is
measured against the same recipe on the exact labels, in accuracy and in MAE."""

from tools.auto_adaptation import table


def _row(accuracy, mae, labelled=160, unlabelled=0):
    return {"total_accuracy": accuracy, "total_mae": mae, "labelled": labelled, "unlabelled": unlabelled}


def test_each_auto_row_closes_its_gap_against_its_own_recipe_on_exact_labels():
    rows = {
        "shipped": {"total_accuracy": 0.60, "total_mae": 2.0},
        "auto": _row(0.66, 1.5),
        "auto_teacher": _row(0.70, 1.0, 160, 160),
        "all": _row(0.75, 1.2),
        "exact_auto": _row(0.72, 1.0),
        "exact_teacher": _row(0.80, 0.5, 160, 160),
    }
    lines = {line.split(" | ")[0].lstrip("| "): line for line in table(rows, None).splitlines()[2:]}
    assert lines["auto-labels only (adapt_auto.yaml)"].endswith("| 50% / 50% (of exact_auto) |")  # 6/12, 0.5/1.0
    teacher = next(v for k, v in lines.items() if k.startswith("auto-labels + mean teacher"))
    assert teacher.endswith("| 50% / 67% (of exact_teacher) |")  # 10/20, 1.0/1.5
    ceilings = [v for k, v in lines.items() if k.startswith("every frame")]
    assert len(ceilings) == 3 and all(v.endswith("| - |") for v in ceilings)


def test_without_its_recipe_ceiling_a_row_is_measured_against_the_adapt_yaml_row():
    rows = {"shipped": {"total_accuracy": 0.60, "total_mae": 2.0}, "auto": _row(0.66, 1.5), "all": _row(0.72, 1.0)}
    (auto,) = [line for line in table(rows, None).splitlines() if line.startswith("| auto-labels only")]
    assert auto.endswith("| 50% / 50% (of all) |")
