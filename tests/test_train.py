"""cad-train: fit, resume, export, the runtime loader, data selection, DDP with torchrun, bags."""

import csv
import json
import os
import subprocess
import sys

import numpy as np
import pytest
import torch

from cad_layer import GridSpec, pillarize
from cad_layer.decode import decode
from cad_layer.ground import Mount
from cad_layer.model import METADATA_FILE, CADModel
from cad_train.common.ros_processes import free_port
from cad_train.data.kitti import find_sequences, resample_directions
from cad_train.data.selection import select
from cad_train.training.export import export, load_checkpoint, script
from cad_train.training.fit import fit
from tests.tiny import tiny_config, tiny_dataset, write_config

CLI = [sys.executable, "-m", "cad_train"]


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    root = tmp_path_factory.mktemp("tiny")
    tiny_dataset(root, frames=10, sequence="00")
    tiny_dataset(root, frames=6, sequence="01", scenario="stair_hall", seed=1)
    return root


@pytest.fixture(scope="module")
def trained(data, tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    train, val = select([data], [])
    best = fit(tiny_config(), train, val, out)
    return out, best


def read_metrics(out):
    with open(out / "metrics.csv") as f:
        return list(csv.DictReader(f))


def test_fit_writes_checkpoints_metrics_and_config(trained):
    out, best = trained
    rows = read_metrics(out)
    assert [int(r["epoch"]) for r in rows] == [0, 1]
    for row in rows:
        assert np.isfinite(float(row["train_loss"])) and 0 <= float(row["val_total_accuracy"]) <= 1
        assert float(row["samples_per_s"]) > 0
    assert best.exists() and (out / "checkpoints" / "last.pt").exists() and (out / "config.yaml").exists()
    assert json.loads((out / "data.json").read_text())["train_samples"] > 0


def test_resume_continues_where_it_stopped(trained, data):
    out, _ = trained
    train, val = select([data], [])
    fit(tiny_config(train={"epochs": 3}), train, val, out, resume=True)
    assert [int(r["epoch"]) for r in read_metrics(out)] == [0, 1, 2]


def test_training_lowers_the_loss_on_a_fixed_set(data, tmp_path):
    train, _ = select([data], [])
    train = train[:4]
    # CE switched in from the start, so the loss means the same thing in every epoch.
    fit(tiny_config(train={"epochs": 8, "lr": 0.02}, loss={"mu_1": -20.0}), train, train, tmp_path)
    losses = [float(r["train_loss"]) for r in read_metrics(tmp_path)]
    assert losses[-1] < 0.7 * losses[0]


def test_exported_model_equals_the_eager_model_and_carries_its_metadata(trained, data, tmp_path):
    _, best = trained
    path = export(best, tmp_path / "model.pt")
    net, cfg, _ = load_checkpoint(best)
    model = CADModel.load(path)
    assert model.grid == cfg.grid and model.num_frames == 3
    assert model.meta.fusion == "sam" and model.meta.training_data["train_samples"] > 0
    seq = find_sequences(data)[0]
    frames, poses = [seq.scan(i) for i in (4, 3, 2)], [seq.poses[i] for i in (4, 3, 2)]
    batch = pillarize(frames, poses, cfg.grid, seq.model_frame)
    features, index = torch.from_numpy(batch.features), torch.from_numpy(batch.pillar_index)
    with torch.no_grad():
        eager = net(features, index, 1)
        scripted = script(net)(features, index, 1)
    torch.testing.assert_close(scripted, eager, rtol=1e-5, atol=1e-5)
    depth, confidence = model.infer(frames, poses, seq.mount)
    expected_depth, expected_confidence = decode(eager, cfg.grid)
    np.testing.assert_allclose(depth, expected_depth[0].numpy(), atol=1e-6)
    np.testing.assert_allclose(confidence, expected_confidence[0].numpy(), atol=1e-5)
    depth_one, _ = model.infer(frames[:1], poses[:1], Mount(0.8))  # a missing history repeats the current frame
    assert depth_one.shape == depth.shape


def test_an_exported_decode_quantile_is_how_the_runtime_decodes(trained, data, tmp_path):
    _, best = trained
    net, cfg, _ = load_checkpoint(best)
    model = CADModel.load(export(best, tmp_path / "median.pt", decode_quantile=0.5))
    assert (
        model.meta.decode_quantile == 0.5
        and CADModel.load(export(best, tmp_path / "a.pt")).meta.decode_quantile is None
    )
    seq = find_sequences(data)[0]
    frames, poses = [seq.scan(i) for i in (4, 3, 2)], [seq.poses[i] for i in (4, 3, 2)]
    batch = pillarize(frames, poses, cfg.grid, seq.model_frame)
    with torch.no_grad():
        logits = net(torch.from_numpy(batch.features), torch.from_numpy(batch.pillar_index), 1)
    depth, _ = model.infer(frames, poses, seq.mount)
    np.testing.assert_allclose(depth, decode(logits, cfg.grid, 0.5)[0][0].numpy(), atol=1e-6)
    with pytest.raises(ValueError, match="strictly between 0 and 1"):
        export(best, tmp_path / "bad.pt", decode_quantile=1.0)
    assert not (tmp_path / "bad.pt").exists()


def test_models_that_do_not_match_the_runtime_refuse_to_load(trained, tmp_path):
    _, best = trained
    good = export(best, tmp_path / "good.pt")
    extra = {METADATA_FILE: ""}
    module = torch.jit.load(str(good), _extra_files=extra)
    meta = json.loads(extra[METADATA_FILE])
    for change, message in [
        ({"feature_names": ["x", "y", "z"]}, "trained on features"),
        ({"format": "cad-model/0"}, "model format"),
        ({"input_frame": "sensor"}, "trained on points in the 'sensor' frame"),
        ({"num_history": "four"}, "bad model metadata: num_history"),
        ({"grid": {"radius": -1.0}}, "bad model metadata: GridSpec: radius"),
        ({"decode_quantile": 1.2}, "bad model metadata: decode_quantile"),
        ({"head": "regression", "decode_quantile": 0.5}, "bad model metadata"),
    ]:
        bad = tmp_path / "bad.pt"
        torch.jit.save(module, str(bad), _extra_files={METADATA_FILE: json.dumps({**meta, **change})})
        with pytest.raises(ValueError, match=message):
            CADModel.load(bad)
    torch.jit.save(module, str(tmp_path / "bare.pt"))
    with pytest.raises(ValueError, match="carries no"):
        CADModel.load(tmp_path / "bare.pt")
    (tmp_path / "junk.pt").write_bytes(b"not a model")
    with pytest.raises(ValueError, match="not a TorchScript CAD model"):
        CADModel.load(tmp_path / "junk.pt")
    with pytest.raises(FileNotFoundError):
        CADModel.load(tmp_path / "missing.pt")


def test_selection_fractions_keys_and_validation_split(data):
    train, val = select([data], [], stride=1)
    assert len(val) >= 2 and all(r.labeled for r in train)
    labeled = {f"{r.sequence.name}/{r.index:06d}" for r in train}
    few, _ = select([data], [], labeled_fraction=0.5, seed=3)
    assert 0 < len(few) < len(train) and {f"{r.sequence.name}/{r.index:06d}" for r in few} <= labeled
    keys, _ = select([data], [], labeled_frames={"00/000001", "00/000003"})
    assert [(r.sequence.name, r.index) for r in keys] == [("00", 1), ("00", 3)]
    mixed, _ = select([data], [data], labeled_fraction=1.0)
    assert sum(not r.labeled for r in mixed) == 16  # every frame of both sequences, unlabelled
    rest, _ = select([data], [], labeled_fraction=0.5, seed=3, rest_unlabeled=True)
    assert len(rest) == len(train) and {(r.sequence.name, r.index) for r in rest if r.labeled} == {
        (r.sequence.name, r.index) for r in few
    }
    none, _ = select([data], [], labeled_fraction=0.0, rest_unlabeled=True)  # a study's "no labels" row
    assert len(none) == len(train) and not any(r.labeled for r in none)
    tiny_share, _ = select([data], [], labeled_fraction=0.001)  # a share above 0 keeps at least one
    assert len(tiny_share) == 1


def test_a_sequence_labelled_in_part_trains_its_other_frames_unlabelled(data, tmp_path):
    import shutil

    folder = tmp_path / "robot"
    shutil.copytree(data / "sequences" / "00", folder)
    for i in (0, 2, 3, 4, 5, 6, 7, 9):  # cad-label was used on frames 1 and 8 only
        (folder / "cad" / f"{i:06d}.data").unlink()
    train, val = select([folder], [])
    assert [r.index for r in val] == []  # the last 10% (frame 9) has no label: nothing to validate on
    assert sorted(r.index for r in train if r.labeled) == [1, 8]
    assert sorted(r.index for r in train if not r.labeled) == [0, 2, 3, 4, 5, 6, 7, 9]


def test_the_adaptation_preset_fine_tunes_the_shipped_network():
    from cad_layer.model import SHIPPED_MODEL
    from cad_train.training.config import CADConfig, ModelConfig

    shipped = CADModel.load(SHIPPED_MODEL, backend="torchscript").meta.config
    presets = {name: CADConfig.load(f"config/{name}.yaml") for name in ("adapt", "adapt_auto", "adapt_auto_teacher")}
    for adapt in presets.values():  # parsed, so that settings added since (with their defaults) compare alike
        assert adapt.model == ModelConfig(**shipped["model"]) and adapt.grid.as_dict() == shipped["grid"]
    adapt, auto, both = presets.values()
    assert adapt.loss.unlabeled_mode == "teacher" and adapt.train.labeled_share == 0.5
    assert auto.train.labeled_share is None and auto.train.min_label_confidence == 0.5  # every frame auto-labelled
    # auto-labels and the same frames unlabelled: the teacher's half, the labeller's unsure directions left out
    assert both.train.labeled_share == 0.5 and both.train.min_label_confidence == 0.5
    assert both.loss == adapt.loss and both.train.samples_per_epoch == adapt.train.samples_per_epoch


def test_a_fine_tune_starts_from_the_shipped_files_own_weights():
    """`cad-train fit --init models/cad_cpu_sim.pt`: a network on per-pillar statistics is exported
    inside the wrapper that reads them (its names under `net.`); the weights come out whole."""
    from cad_layer.model import SHIPPED_MODEL, jit_load
    from cad_train.training.checkpoint import initial_weights
    from cad_train.training.config import CADConfig
    from cad_train.training.model import build_model

    adapt = CADConfig.load("config/adapt.yaml")
    model = build_model(adapt.grid, adapt.model)
    weights = initial_weights(SHIPPED_MODEL, model)
    model.load_state_dict(weights)  # strict: every name, every shape
    exported = jit_load(SHIPPED_MODEL, {}, torch.device("cpu")).state_dict()
    assert all(torch.equal(weights[name], exported[f"net.{name}"]) for name in weights)
    other = build_model(adapt.grid, adapt.model.model_copy(update={"deep_blocks": [1, 1, 1]}))
    with pytest.raises(KeyError):
        initial_weights(SHIPPED_MODEL, other)  # another network: refused, not half loaded


def test_a_labelled_share_per_batch_and_a_fixed_epoch_length(data):
    from cad_train.training.loaders import epoch_sampler

    refs, _ = select([data], [], labeled_fraction=0.2, seed=0, rest_unlabeled=True)
    labeled = np.array([r.labeled for r in refs])
    drawn = np.array(list(epoch_sampler(refs, 0.5, 4000, seed=0)))
    assert len(drawn) == 4000 and labeled.sum() <= 3
    assert 0.45 < labeled[drawn].mean() < 0.55  # half of the draws, from the 20% labelled
    uniform = np.array(list(epoch_sampler(refs, None, 4000, seed=0)))
    assert abs(labeled[uniform].mean() - labeled.mean()) < 0.05


def test_the_mean_teacher_follows_the_model_slowly_and_trains_unlabelled_frames(data, tmp_path):
    from cad_train.training.loop import Run

    cfg = tiny_config(loss={"unlabeled_mode": "teacher", "teacher_decay": 0.9})
    student, teacher = torch.nn.BatchNorm1d(2), torch.nn.BatchNorm1d(2)
    with torch.no_grad():
        student.weight.fill_(1.0), teacher.weight.fill_(0.0)
    student.num_batches_tracked.fill_(7)
    run = Run(cfg, student, None, None, torch.device("cpu"), teacher=teacher)
    run.update_teacher()
    assert torch.allclose(teacher.weight, torch.full((2,), 0.1)) and int(teacher.num_batches_tracked) == 7
    refs, val = select([data], [], labeled_fraction=0.3, seed=0, rest_unlabeled=True)
    cfg = tiny_config(loss={"unlabeled_mode": "teacher"}, train={"labeled_share": 0.5, "samples_per_epoch": 6})
    fit(cfg, refs, val, tmp_path / "teacher")
    rows = read_metrics(tmp_path / "teacher")
    assert len(rows) == 2 and int(rows[0]["labeled"]) + int(rows[0]["unlabeled"]) == 6
    assert int(rows[0]["unlabeled"]) > 0 and float(rows[-1]["train_loss"]) > 0


def test_labels_resample_to_a_coarser_grid_by_the_nearest_border():
    depths = np.array([5.0, 3.0, 15.0, 15.0, 2.0, 9.0])
    cats = np.array([1, 4, 0, 0, 3, 2], np.uint8)
    coarse, coarse_cats = resample_directions(depths, 3, cats)
    np.testing.assert_array_equal(coarse, [3.0, 15.0, 2.0])
    np.testing.assert_array_equal(coarse_cats, [4, 0, 3])
    with pytest.raises(ValueError, match="cannot be resampled"):
        resample_directions(depths, 4)


def test_an_auto_labels_unsure_directions_do_not_teach(tmp_path):
    from cad_train.data.kitti import Sequence
    from cad_train.data.labels import write_confidence
    from cad_train.data.samples import CADDataset, SampleRef
    from cad_train.training.losses import semi_supervised_loss

    folder = tiny_dataset(tmp_path, frames=3)  # labels at 64 directions
    confidence = np.linspace(0.0, 1.0, 64)  # unsure on the first half, sure on the second
    write_confidence(folder / "cad" / "000001.confidence", confidence)
    sequence = Sequence(folder)
    cfg = tiny_config()
    coarse = GridSpec(radius=cfg.grid.radius, num_radial=cfg.grid.num_radial, num_directions=32)
    dataset = CADDataset([SampleRef(sequence, 1, True), SampleRef(sequence, 2, True)], coarse, 1)
    weight = dataset[0]["weight"].numpy()
    np.testing.assert_array_equal(weight, (confidence.reshape(32, 2).min(1) >= 0.5).astype(np.float32))
    assert dataset[1]["weight"].numpy().tolist() == [1.0] * 32  # an exact label: every direction counts
    # what the loss then does: an unsure direction's error costs nothing
    logits = torch.zeros(1, 32, coarse.num_radial + 1, requires_grad=True)
    labels = torch.zeros(1, 32, dtype=torch.long)
    weight_t = torch.from_numpy(weight)[None]
    semi_supervised_loss(logits, labels, torch.tensor([True]), 0.0, cfg.loss, "cadloss", direction_weight=weight_t
                         ).backward()  # fmt: skip
    assert (logits.grad[0, weight == 0] == 0).all() and (logits.grad[0, weight == 1] != 0).any()


def test_cli_fit_with_an_unlabelled_bag_then_export(data, tmp_path):
    bag = tmp_path / "unlabelled.bag"
    tiny_dataset(tmp_path / "bagdata", frames=5, scenario="street", seed=4, bag=bag)
    config = write_config(tmp_path / "tiny.yaml", tiny_config(train={"epochs": 1}))
    run = subprocess.run(
        [
            *CLI,
            "fit",
            "--data",
            str(data),
            "--unlabeled",
            str(bag),
            "--config",
            str(config),
            "--out",
            str(tmp_path / "run"),
        ],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    cached = find_sequences(tmp_path / "run" / "cache" / "unlabelled")[0]
    assert len(cached) == 5
    np.testing.assert_allclose(cached.poses, find_sequences(tmp_path / "bagdata")[0].poses, atol=1e-6)
    assert json.loads((tmp_path / "run" / "data.json").read_text())["train_samples"] > 16
    run = subprocess.run(
        [*CLI, "export", str(tmp_path / "run" / "checkpoints" / "best.pt"), "--out", str(tmp_path / "m.pt")],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    assert CADModel.load(tmp_path / "m.pt").num_frames == 3


def test_cli_errors_are_clear(tmp_path):
    run = subprocess.run(
        [*CLI, "fit", "--data", str(tmp_path / "nothing"), "--out", str(tmp_path / "r")], capture_output=True, text=True
    )
    assert run.returncode == 2 and "no sequences" in run.stderr
    bad = tmp_path / "bad.yaml"
    bad.write_text("grid: {num_radial: 12}\n")
    run = subprocess.run(
        [*CLI, "fit", "--data", str(tmp_path), "--out", str(tmp_path / "r"), "--config", str(bad)],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 2 and "multiples of 8" in run.stderr
    run = subprocess.run([*CLI, "export", str(tmp_path / "none.pt")], capture_output=True, text=True)
    assert run.returncode == 2 and "no checkpoint" in run.stderr


def test_torchrun_trains_with_two_cpu_processes(data, tmp_path):
    config = write_config(tmp_path / "tiny.yaml", tiny_config(train={"epochs": 1}))
    env = dict(os.environ, OMP_NUM_THREADS="1")
    log = tmp_path / "torchrun.log"
    with log.open("w") as out:  # a file, not a pipe: torchrun's helpers can hold pipes open after exit
        run = subprocess.run(
            [
                sys.executable,
                "-m",
                "torch.distributed.run",
                "--nproc_per_node",
                "2",
                "--master_port",
                str(free_port()),
                "-m",
                "cad_train",
                "fit",
                "--data",
                str(data),
                "--config",
                str(config),
                "--out",
                str(tmp_path / "ddp"),
            ],
            stdout=out,
            stderr=subprocess.STDOUT,
            env=env,
            timeout=300,
        )
    assert run.returncode == 0, log.read_text()[-3000:]
    rows = read_metrics(tmp_path / "ddp")
    assert len(rows) == 1 and int(rows[0]["labeled"]) >= 14  # both ranks' samples counted
    assert (tmp_path / "ddp" / "checkpoints" / "best.pt").exists()


def test_cli_evaluate_scores_a_split_of_a_benchmark_set(trained, tmp_path):
    from cad_train.sim.benchmark_set import BenchmarkSet, generate_benchmark_set

    _, best = trained
    spec = BenchmarkSet(
        name="tiny",
        sequences=[
            {
                "sequence": "t1",
                "scenario": "indoor_corridor",
                "seed": 9,
                "frames": 4,
                "split": "test",
                "radius": 8.0,
                "num_directions": 64,
            },
            {
                "sequence": "v1",
                "scenario": "stair_hall",
                "seed": 9,
                "frames": 3,
                "split": "val",
                "radius": 8.0,
                "num_directions": 64,
            },
        ],
    )
    generate_benchmark_set(spec, tmp_path)
    run = subprocess.run(
        [*CLI, "evaluate", str(best), "--data", str(tmp_path), "--split", "test"], capture_output=True, text=True
    )
    assert run.returncode == 0, run.stderr
    assert "4 frames of split test" in run.stdout and "| total | 128 |" in run.stdout


def test_benchmark_set_splits_and_its_unlabelled_sequences(tmp_path):
    from cad_train.sim.benchmark_set import BenchmarkSet, generate_benchmark_set

    small = {"scenario": "indoor_corridor", "frames": 3, "radius": 8.0, "num_directions": 64}
    spec = BenchmarkSet(
        name="tiny",
        sequences=[
            {"sequence": "tr", "seed": 1, "split": "train", **small},
            {"sequence": "un", "seed": 2, "split": "train", "labeled": False, **small},
            {"sequence": "va", "seed": 3, "split": "val", **small},
            {"sequence": "te", "seed": 4, "split": "test", **small},
        ],
    )
    generate_benchmark_set(spec, tmp_path)
    train, val = select([tmp_path], [])
    assert sorted({(r.sequence.name, r.labeled) for r in train}) == [("tr", True), ("un", False)]
    assert {r.sequence.name for r in val} == {"va"}
    labelled_only, _ = select([tmp_path], [], include_unlabeled=False)
    assert {r.sequence.name for r in labelled_only} == {"tr"}


def test_fit_can_start_from_another_checkpoints_weights(tmp_path):
    data = tiny_dataset(tmp_path / "data", frames=6)
    cfg = tiny_config(train={"epochs": 1})
    first = fit(cfg, *select([data.parent.parent], []), tmp_path / "a")
    frozen = tiny_config(train={"epochs": 1, "lr": 1e-12})  # so small that the weights stay put
    second = fit(frozen, *select([data.parent.parent], []), tmp_path / "b", init=first)
    a, b = torch.load(first, weights_only=False)["model"], torch.load(second, weights_only=False)["model"]
    assert all(
        torch.allclose(a[k].float(), b[k].float(), atol=1e-6)
        for k in a
        if "running_" not in k and "num_batches" not in k
    )
    assert torch.load(second, weights_only=False)["data"]["init"] == first.name
    other = tiny_config(model={"unet_channels": 8})
    with pytest.raises(ValueError, match="not a checkpoint of this model configuration"):
        fit(other, *select([data.parent.parent], []), tmp_path / "c", init=first)


def test_an_exported_model_gives_the_same_initial_weights_as_its_checkpoint(tmp_path):
    from cad_train.training.checkpoint import initial_weights
    from cad_train.training.model import CADNet

    data = tiny_dataset(tmp_path / "data", frames=4)
    cfg = tiny_config(train={"epochs": 1})
    checkpoint = fit(cfg, *select([data.parent.parent], []), tmp_path / "a")
    exported = export(checkpoint, tmp_path / "model.pt")
    net = CADNet(cfg.grid, cfg.model)
    from_checkpoint, from_model = initial_weights(checkpoint, net), initial_weights(exported, net)
    assert from_checkpoint.keys() == from_model.keys() == net.state_dict().keys()
    assert all(torch.equal(from_checkpoint[k], from_model[k]) for k in from_model)
    with pytest.raises(FileNotFoundError):
        initial_weights(tmp_path / "missing.pt", net)


def test_a_blend_is_the_weighted_mean_of_the_fine_tune_and_its_init(trained, tmp_path):
    from cad_train.training.blend import blend_checkpoint

    out, _ = trained
    tuned_path = out / "checkpoints" / "last.pt"
    tuned = torch.load(tuned_path, weights_only=False)
    init = dict(tuned, model={k: v + 1.0 if v.is_floating_point() else v + 7 for k, v in tuned["model"].items()})
    torch.save(init, tmp_path / "init.pt")

    blended = torch.load(
        blend_checkpoint(tuned_path, tmp_path / "init.pt", 0.25, tmp_path / "b.pt"), weights_only=False
    )
    for name, weight in tuned["model"].items():
        if weight.is_floating_point():  # 0.25 * w + 0.75 * (w + 1) = w + 0.75
            assert torch.allclose(blended["model"][name], weight + 0.75, atol=1e-5), name
        else:  # counters are the fine-tune's
            assert torch.equal(blended["model"][name], weight), name
    assert "optimizer" not in blended and blended["data"]["blend"] == {
        "fine_tuned": "last.pt",
        "init": "init.pt",
        "keep": 0.25,
    }
    model = CADModel.load(export(tmp_path / "b.pt", tmp_path / "b_model.pt"))
    depths, _ = model.infer([np.zeros((0, 4), np.float32)], [np.eye(4)], Mount(0.8))
    assert np.all(np.isfinite(depths))

    with pytest.raises(ValueError, match="keep must be within"):
        blend_checkpoint(tuned_path, tmp_path / "init.pt", 1.5, tmp_path / "c.pt")
    other = dict(tuned, model={k: v for k, v in list(tuned["model"].items())[1:]})
    torch.save(other, tmp_path / "other.pt")
    with pytest.raises(ValueError, match="different parameters"):
        blend_checkpoint(tuned_path, tmp_path / "other.pt", 0.5, tmp_path / "c.pt")
    result = subprocess.run([*CLI, "blend", str(tuned_path), "--init", str(tmp_path / "none.pt")],
                            capture_output=True, text=True)  # fmt: skip
    assert result.returncode != 0 and "no checkpoint or model at" in result.stderr + result.stdout
    assert not (tmp_path / "c.pt").exists()


def test_a_soup_is_the_weighted_mean_of_its_checkpoints(trained, tmp_path):
    from cad_train.training.blend import soup_checkpoints

    out, _ = trained
    first_path = out / "checkpoints" / "last.pt"
    first = torch.load(first_path, weights_only=False)
    paths = [first_path]
    for k in (1, 2):  # the same weights plus 1 and plus 2; counters plus 7 and 14
        weights = {n: v + k if v.is_floating_point() else v + 7 * k for n, v in first["model"].items()}
        shifted = dict(first, model=weights)
        torch.save(shifted, tmp_path / f"s{k}.pt")
        paths.append(tmp_path / f"s{k}.pt")

    plain = torch.load(soup_checkpoints(paths, tmp_path / "plain.pt"), weights_only=False)
    weighted = torch.load(soup_checkpoints(paths, tmp_path / "w.pt", [2.0, 1.0, 1.0]), weights_only=False)
    for name, weight in first["model"].items():
        if weight.is_floating_point():  # (w + w+1 + w+2) / 3 = w + 1; (2w + w+1 + w+2) / 4 = w + 0.75
            assert torch.allclose(plain["model"][name], weight + 1.0, atol=1e-5), name
            assert torch.allclose(weighted["model"][name], weight + 0.75, atol=1e-5), name
        else:  # counters are the first checkpoint's
            assert torch.equal(plain["model"][name], weight), name
    assert "optimizer" not in plain
    assert [entry["share"] for entry in weighted["data"]["soup"]] == [0.5, 0.25, 0.25]
    assert [entry["checkpoint"] for entry in weighted["data"]["soup"]] == ["last.pt", "s1.pt", "s2.pt"]
    assert weighted["data"]["soup"][0]["samples"] == first.get("data", {}).get("samples")
    model = CADModel.load(export(tmp_path / "plain.pt", tmp_path / "plain_model.pt"))
    depths, _ = model.infer([np.zeros((0, 4), np.float32)], [np.eye(4)], Mount(0.8))
    assert np.all(np.isfinite(depths))

    with pytest.raises(ValueError, match="two checkpoints or more"):
        soup_checkpoints(paths[:1], tmp_path / "c.pt")
    with pytest.raises(ValueError, match="2 shares for 3 checkpoints"):
        soup_checkpoints(paths, tmp_path / "c.pt", [1.0, 1.0])
    other = dict(first, model={k: v for k, v in list(first["model"].items())[1:]})
    torch.save(other, tmp_path / "other.pt")
    with pytest.raises(ValueError, match="do not fit its own configuration"):
        soup_checkpoints([first_path, tmp_path / "other.pt"], tmp_path / "c.pt")
    wider = dict(first, config=dict(first["config"], name="another"))
    torch.save(wider, tmp_path / "another.pt")
    with pytest.raises(ValueError, match="configuration"):
        soup_checkpoints([first_path, tmp_path / "another.pt"], tmp_path / "c.pt")
    result = subprocess.run([*CLI, "soup", str(first_path), str(tmp_path / "s1.pt"), "--share", "3", "--share", "1",
                             "--out", str(tmp_path / "cli.pt")], capture_output=True, text=True)  # fmt: skip
    assert result.returncode == 0, result.stderr
    cli = torch.load(tmp_path / "cli.pt", weights_only=False)
    name = next(n for n, v in first["model"].items() if v.is_floating_point())
    assert torch.allclose(cli["model"][name], first["model"][name] + 0.25, atol=1e-5)
    result = subprocess.run([*CLI, "soup", str(first_path), str(tmp_path / "none.pt"), "--out", str(tmp_path / "c.pt")],
                            capture_output=True, text=True)  # fmt: skip
    assert result.returncode != 0 and "no checkpoint at" in result.stderr + result.stdout
    assert not (tmp_path / "c.pt").exists()


def test_training_killed_mid_epoch_resumes_from_an_intact_checkpoint(data, tmp_path):
    """kill -9 while it trains: the checkpoint it left loads, --resume goes on from the next epoch."""
    import signal
    import time

    config = write_config(tmp_path / "tiny.yaml", tiny_config(train={"epochs": 40, "workers": 0}))
    command = [*CLI, "fit", "--data", str(data), "--config", str(config), "--out", str(tmp_path / "run")]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    metrics = tmp_path / "run" / "metrics.csv"
    deadline = time.monotonic() + 120
    while (not metrics.exists() or len(read_metrics(tmp_path / "run")) < 2) and time.monotonic() < deadline:
        assert process.poll() is None, "training ended before it could be killed"
        time.sleep(0.05)
    process.send_signal(signal.SIGKILL)
    process.wait(timeout=30)
    done = len(read_metrics(tmp_path / "run"))
    assert 2 <= done < 40
    state = torch.load(tmp_path / "run" / "checkpoints" / "last.pt", weights_only=False)  # whole, loadable
    assert state["epoch"] in (done - 2, done - 1)  # an epoch's row is logged just before its checkpoint
    # a kill during a write may leave its temporary file (never a half-written last.pt); resume removes it
    more = [*command, "--resume", "--epochs", str(state["epoch"] + 2)]
    resumed = subprocess.run(more, capture_output=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr.decode()[-2000:]
    assert not list((tmp_path / "run" / "checkpoints").glob(".*.tmp"))
    epochs = [int(r["epoch"]) for r in read_metrics(tmp_path / "run")]
    assert epochs == list(range(state["epoch"] + 2))  # one more epoch after the checkpoint, none twice


def test_a_full_disk_at_a_checkpoint_keeps_the_last_one_and_says_so(trained, tmp_path, monkeypatch):
    import errno

    from cad_train.training.checkpoint import write_checkpoint

    path = tmp_path / "last.pt"
    write_checkpoint({"epoch": 1}, path)

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", full)
    with pytest.raises(OSError, match="No space left"):
        write_checkpoint({"epoch": 2}, path)
    assert torch.load(path, weights_only=False) == {"epoch": 1}
    assert not list(tmp_path.glob(".*.tmp"))


def test_max_samples_caps_an_epoch_the_sampler_draws(data):
    """--max-samples shortens an epoch drawn by labeled_share / samples_per_epoch (the adapt recipe)
    to that many samples, keeping every training sample to draw from."""
    from cad_train.training.config import CADConfig
    from cad_train.training.fit import prepare_data

    train, val = select([data], [], stride=1)
    drawn = {"labeled_share": 0.5, "samples_per_epoch": 640}
    capped = CADConfig(train={**drawn, "max_samples_per_epoch": 8})
    prepared = prepare_data(capped, train, val, rank=0, world=1)
    assert len(prepared.sampler) == 8 and len(prepared.train_refs) == len(train)
    assert len(prepare_data(CADConfig(train=drawn), train, val, 0, 1).sampler) == 640
    plain = prepare_data(CADConfig(train={"max_samples_per_epoch": 3}), train, val, 0, 1)
    assert len(plain.train_refs) == 3  # without a sampler the cap keeps that many samples
