"""The quick screen of candidates (cad_train.reports.screen): the scorecard's own gate functions on
each model, a table against the reference with each gate's noise, and clear errors."""

from pathlib import Path

from typer.testing import CliRunner

from cad_train.cli.eval import app
from cad_train.reports import screen


def test_the_table_puts_the_reference_first_and_bolds_a_gate_beyond_its_noise():
    rows = {
        "cand.pt": {"v1_total": 89.2, "stairwell_5m": 86.0, "real_blocked": 0.3, "kitti_beyond": 3.7},
        "shipped.pt": {"v1_total": 90.0, "stairwell_5m": 87.5, "real_blocked": 0.0, "kitti_beyond": 3.7},
    }
    lines = screen.screen_table(rows, "shipped.pt").splitlines()
    assert lines[0].startswith("| model | v1 | stairwell 5 m | real streets within 2 m | SemanticKITTI beyond |")
    assert lines[2].startswith("| shipped.pt |") and lines[2].endswith("| reference |")
    # v1 -0.8 points at a noise of 0.5: -1.6 units, beyond it; the stairwell -1.5 at 5: -0.3; the
    # real streets 0.3 points more blocked at 1: -0.3; SemanticKITTI level
    assert lines[3] == "| cand.pt | **89.2%** | 86.0% | 0.3% | 3.7% | -2.2 |"


def test_a_models_screen_is_the_scorecards_gates_on_it(monkeypatch, tmp_path):
    calls = []

    class Method:
        model = "the loaded model"

        def __init__(self, path):
            calls.append(("load", Path(path).name))

    monkeypatch.setattr(screen, "CADMethod", Method)

    def v1_gate(method, v1):
        calls.append(("v1", v1.name))
        return {"v1_total": 89.0}

    def stairwell_gates(model, distances):
        calls.append(("stair", model, distances))
        return {"stairwell_5m": 80.0}

    monkeypatch.setattr(screen, "v1_gate", v1_gate)
    monkeypatch.setattr(screen, "stairwell_gates", stairwell_gates)
    monkeypatch.setattr(screen, "real_gates", lambda method, real: {"real_blocked": 1.0, "real_labelled": 88.0})
    monkeypatch.setattr(screen, "kitti_gates", lambda method, kitti: {"kitti_beyond": 4.0, "kitti_semantic": 30.0})
    scores = screen.screen_scores(tmp_path / "m.pt", tmp_path / "v1_test")
    assert scores == {"v1_total": 89.0, "stairwell_5m": 80.0, "real_blocked": 1.0, "real_labelled": 88.0,
                      "kitti_beyond": 4.0}  # fmt: skip
    assert calls == [("load", "m.pt"), ("v1", "v1_test"), ("stair", "the loaded model", (5.0,))]
    monkeypatch.setattr(screen, "vls128_gate", lambda method, folder: {"v2_vls128": 41.0, "other": 1.0})
    scores = screen.screen_scores(tmp_path / "m.pt", tmp_path / "v1_test", vls128=tmp_path / "v2_vls128")
    assert list(scores) == ["v1_total", "v2_vls128", "stairwell_5m", "real_blocked", "real_labelled", "kitti_beyond"]
    assert scores["v2_vls128"] == 41.0


def test_the_vls128_street_is_scored_against_its_noise_of_2_points():
    rows = {"cand.pt": {"v1_total": 90.0, "v2_vls128": 42.0}, "shipped.pt": {"v1_total": 90.0, "v2_vls128": 46.5}}
    lines = screen.screen_table(rows, "shipped.pt").splitlines()
    assert lines[0].startswith("| model | v1 | v2 VLS-128 street, observable |")
    assert lines[3] == "| cand.pt | 90.0% | **42.0%** | -2.2 |"  # -4.5 points at a noise of 2


def test_the_cli_names_a_missing_model_in_one_line(tmp_path):
    result = CliRunner().invoke(app, ["screen", str(tmp_path / "nope.pt"), "--data", str(tmp_path)])
    assert result.exit_code == 2 and "no model at" in result.output and "nope.pt" in result.output
