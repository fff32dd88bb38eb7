"""cad-eval end to end on tiny generated data: tables, JSON, predictions, plots, bags, bad input."""

import json
import shutil

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from cad_layer import GridSpec
from cad_layer.ground import Mount
from cad_layer.model import CADModel
from cad_train.cli.eval import app
from cad_train.data.kitti import Sequence, sequence_vehicle
from cad_train.data.labels import read_depths
from cad_train.methods.baselines import HeightBand
from cad_train.methods.registry import DEFAULT_BASELINES, SCORING_BACKEND
from cad_train.sim.generate import SequenceConfig, generate_sequence
from tests.test_shipped_model import SHIPPED
from tests.tiny import tiny_dataset

FRAMES = 6


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    root = tmp_path_factory.mktemp("bench")
    bag = root / "test_street.bag"
    tiny_dataset(root, FRAMES, "street", "test_street", seed=3, bag=bag)
    tiny_dataset(root, FRAMES, "indoor_corridor", "train_corridor", seed=4)
    entries = [
        {"sequence": "test_street", "split": "test", "group": "A"},
        {"sequence": "train_corridor", "split": "train", "group": "B"},
    ]
    (root / "benchmark.yaml").write_text(yaml.safe_dump({"name": "tiny", "sequences": entries}))
    return root


def cad_eval(*args):
    result = CliRunner().invoke(app, [str(a) for a in args])
    return result.exit_code, result.output


def test_dataset_prints_the_table_and_writes_json_predictions_and_plots(bench, tmp_path):
    code, out = cad_eval(
        "dataset", bench, "--method", "height-band", "--method", "ground-fit",
        "--json", tmp_path / "s.json", "--plots", tmp_path / "plots", "--save-predictions", tmp_path / "pred",
    )  # fmt: skip
    assert code == 0, out
    assert "| height-band |" in out and "| ground-fit |" in out
    rows = json.loads((tmp_path / "s.json").read_text())["methods"]
    assert [r["method"] for r in rows] == ["height-band", "ground-fit"]
    assert rows[0]["frames"] == FRAMES and 0 <= rows[0]["total_accuracy"] <= 1
    assert {p.name for p in (tmp_path / "plots").iterdir()} == {
        "accuracy_by_category.png", "frame_top_view.png", "error_by_range.png",
    }  # fmt: skip
    # the saved prediction is the baseline's answer for that frame, at the labels' 64 directions
    seq = Sequence(bench / "sequences" / "test_street")
    band = HeightBand(**DEFAULT_BASELINES["height-band"])
    expected = band.predict(
        [seq.scan(2)], [seq.poses[2]], sequence_vehicle(seq), GridSpec(radius=8.0, num_directions=64), seq.model_frame
    )
    np.testing.assert_allclose(read_depths(tmp_path / "pred" / "height-band" / "test_street" / "000002.data"), expected)


def test_scores_agree_with_the_metrics_of_the_saved_predictions(bench, tmp_path):
    code, out = cad_eval("dataset", bench, "--method", "ground-fit", "--json", tmp_path / "s.json",
                         "--save-predictions", tmp_path / "pred")  # fmt: skip
    assert code == 0, out
    seq = Sequence(bench / "sequences" / "test_street")
    saved = tmp_path / "pred" / "ground-fit" / "test_street"
    errors = np.concatenate(
        [np.abs(read_depths(saved / f"{i:06d}.data") - np.minimum(seq.depths(i), 8.0)) for i in range(FRAMES)]
    )
    row = json.loads((tmp_path / "s.json").read_text())["methods"][0]
    assert row["total_accuracy"] == pytest.approx(np.mean(errors <= 0.5))
    assert row["total_mae"] == pytest.approx(errors.mean())


def test_frames_without_labels_are_predicted_but_not_scored(bench, tmp_path):
    shutil.copytree(bench / "sequences" / "test_street", tmp_path / "seq")
    (tmp_path / "seq" / "cad" / "000003.data").unlink()
    code, out = cad_eval("dataset", tmp_path / "seq", "--method", "height-band", "--json", tmp_path / "s.json",
                         "--save-predictions", tmp_path / "pred")  # fmt: skip
    assert code == 0, out
    row = json.loads((tmp_path / "s.json").read_text())["methods"][0]
    assert row["frames_predicted"] == FRAMES and row["frames"] == FRAMES - 1
    assert (tmp_path / "pred" / "height-band" / "seq" / "000003.data").exists()


@pytest.mark.parametrize(
    "damage, message",
    [
        (lambda seq: (seq / "poses.txt").unlink(), "no poses.txt"),
        (lambda seq: (seq / "poses.txt").write_text("1 0 0 0 0 1 0 0 0 0 1 0\n"), "scans but 1 poses"),
        (lambda seq: shutil.copy(seq / "cad" / "000000.data", seq / "cad" / "000099.data"), "have no scan"),
    ],
)
def test_broken_sequences_are_refused_with_the_reason(bench, tmp_path, damage, message):
    shutil.copytree(bench / "sequences" / "test_street", tmp_path / "seq")
    damage(tmp_path / "seq")
    code, out = cad_eval("dataset", tmp_path / "seq", "--method", "height-band")
    assert code == 2 and message in out


def test_unknown_methods_splits_and_parameter_files_are_refused(bench, tmp_path):
    assert cad_eval("dataset", bench, "--method", "voxel-layer")[1].count("unknown method") == 1
    code, out = cad_eval("dataset", bench, "--method", "height-band", "--split", "val")
    assert code == 2 and "no sequences match split 'val'" in out
    (tmp_path / "p.json").write_text(json.dumps({"laser": {}}))
    code, out = cad_eval("dataset", bench, "--method", "height-band", "--baseline-params", tmp_path / "p.json")
    assert code == 2 and "unknown baselines" in out


def test_bag_scores_the_same_as_the_dataset_it_was_written_with(bench, tmp_path):
    code, out = cad_eval("bag", bench / "test_street.bag", "--method", "height-band", "--json", tmp_path / "b.json")
    assert code == 0, out
    code, out = cad_eval("dataset", bench, "--method", "height-band", "--json", tmp_path / "d.json")
    assert code == 0, out
    from_bag = json.loads((tmp_path / "b.json").read_text())["methods"][0]
    from_dataset = json.loads((tmp_path / "d.json").read_text())["methods"][0]
    assert from_bag["frames"] == FRAMES
    assert from_bag["total_accuracy"] == pytest.approx(from_dataset["total_accuracy"], abs=1e-9)
    assert from_bag["total_mae"] == pytest.approx(from_dataset["total_mae"], abs=1e-4)


def test_bag_errors_name_what_is_missing(bench, tmp_path):
    code, out = cad_eval("bag", bench / "test_street.bag", "--method", "height-band", "--truth-topic", "/nope")
    assert code == 2 and "no topic /nope" in out
    code, out = cad_eval("bag", bench / "test_street.bag", "--method", "height-band", "--points-topic", "/lidar")
    assert code == 2 and "no PointCloud2 topic named /lidar" in out
    code, out = cad_eval("bag", tmp_path / "missing.bag", "--method", "height-band")
    assert code == 2 and "no bag at" in out
    (tmp_path / "labels").mkdir()
    code, out = cad_eval("bag", bench / "test_street.bag", "--method", "height-band", "--labels", tmp_path / "labels")
    assert code == 2 and f"0 label files for {FRAMES} clouds" in out


def test_an_exported_model_is_scored_with_its_history(tmp_path):
    config = SequenceConfig(scenario="street", frames=3, seed=5, sequence="s")
    generate_sequence(config, tmp_path / "data")
    code, out = cad_eval("dataset", tmp_path / "data", "--method", SHIPPED, "--save-predictions", tmp_path / "pred")
    assert code == 0, out
    model, seq = CADModel.load(SHIPPED, backend=SCORING_BACKEND), Sequence(tmp_path / "data" / "sequences" / "s")
    history = [2, 1, 0, 0, 0]
    expected, _ = model.infer([seq.scan(i) for i in history], [seq.poses[i] for i in history], Mount(0.8))
    np.testing.assert_allclose(read_depths(tmp_path / "pred" / "cad_cpu_sim" / "s" / "000002.data"), expected)


def test_a_study_model_is_trained_once_and_retrained_when_its_config_changes(bench, tmp_path):
    from cad_train.reports.studies import StudyRun, budget_config, trained_model
    from tests.tiny import tiny_config

    run = StudyRun("tiny", budget_config(tiny_config(), 1, 4), groups=("B",))
    path = trained_model(run, bench, tmp_path)
    assert CADModel.load(path).meta.training_data["study_run"]["groups"] == ["B"]
    stamp = path.stat().st_mtime_ns
    assert trained_model(run, bench, tmp_path).stat().st_mtime_ns == stamp  # reused
    changed = StudyRun("tiny", budget_config(tiny_config(), 1, 4, fusion="merge"), groups=("B",))
    assert CADModel.load(trained_model(changed, bench, tmp_path)).meta.fusion == "merge"


def test_the_report_verdict_names_the_categories_where_cad_is_not_above_the_height_band():
    from cad_train.reports.results_text import main_section

    cad = {"method": "cad", "total_accuracy": 0.9, "thin_accuracy": 0.8, "negative_accuracy": 0.9}
    band = {"method": "height-band", "total_accuracy": 0.7, "thin_accuracy": 0.85, "negative_accuracy": 0.1}
    context = {
        "main": [cad, band], "params": {"height-band": {"kind": "height-band", "min_height": 0.3}},
        "test_frames": 10, "model": SHIPPED, "model_meta": CADModel.load(SHIPPED).meta, "plots": [],
    }  # fmt: skip
    text = "\n".join(main_section(context))
    assert "not above the single-frame height band in: thin" in text
    assert "| cad | 80.00 |" in text  # the paper-shaped table starts with thin
    cad["thin_accuracy"] = 0.9
    assert "above the single-frame height band in every category" in "\n".join(main_section(context))
