"""The long-lived run: drawn worlds (seeded, disjoint from the benchmarks, cars built as cars), their
samples and the pool, and a run that checkpoints, resumes where it stopped and refuses another grid."""

import copy
import csv
import math
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml
from typer.testing import CliRunner

from cad_layer import STAT_NAMES, GridSpec
from cad_train.cli.train import app
from cad_train.data.kitti import resample_directions
from cad_train.data.observability import observable_directions
from cad_train.sim.draw import STILL_SPEED, WORLD_SEED_BASE, car_body, drawn_world
from cad_train.sim.generate import frame_stream
from cad_train.sim.lidar import _ego_body_returns
from cad_train.training.export import export
from cad_train.training.long_run import run as run_module
from cad_train.training.long_run.run import LongRun, RunSettings, SessionLimits, open_run, train
from cad_train.training.long_run.stream import (
    MOUNT_ERROR_STREAM,
    MountError,
    SamplePool,
    StreamSpec,
    StreetVariety,
    as_training_sample,
    repeat_history,
)

ROOT = Path(__file__).resolve().parents[1]
GRID = GridSpec(radius=15.0, num_radial=32, num_directions=64)


def test_worlds_are_seeded_distinct_and_never_benchmark_worlds():
    first = [drawn_world(3, i) for i in range(30)]
    assert first == [drawn_world(3, i) for i in range(30)]  # the same run seed, the same worlds
    assert len({(c.scenario, c.seed) for c in first}) == 30
    assert {c.scenario for c in first} >= {"street", "park", "indoor_corridor"}
    assert all(c.seed >= WORLD_SEED_BASE and 12 <= c.frames <= 20 for c in first)
    assert drawn_world(3, 0) != drawn_world(4, 0) and drawn_world(3, 0) != drawn_world(3, 0, stream=1)
    with pytest.raises(ValueError, match=">= 0"):
        drawn_world(0, -1)


def test_a_family_added_to_cad_sim_joins_no_run_until_amended():
    """The loading dock is a cad-sim family (the unseen family of the auto-label study) and no
    training world's: run seed 0's first worlds keep the families they had with seven (known
    answers from before the dock was added)."""
    from cad_train.sim.draw import FAMILY_NAMES
    from cad_train.sim.scenarios import FAMILIES

    assert "loading_dock" in FAMILIES and "loading_dock" not in FAMILY_NAMES and len(FAMILY_NAMES) == 7
    assert [drawn_world(0, i).scenario for i in range(12)] == [
        "indoor_corridor", "stair_hall", "indoor_corridor", "trail", "park", "parking_lot",
        "canal", "trail", "stair_hall", "trail", "canal", "canal",
    ]  # fmt: skip


def _nearest_road_return_ahead(height: float, boxes) -> float:
    """Distance ahead at which the first beam of a VLS-128 fan (-25..+15 deg) reaches the road past the
    car's body, on flat ground `height` below the sensor."""
    elevations = np.deg2rad(np.linspace(-25.0, -0.5, 400))
    directions = np.stack([np.cos(elevations), np.zeros_like(elevations), np.sin(elevations)], axis=1)
    ranges = height / -directions[:, 2]
    kind = np.ones(len(ranges), np.uint8)  # ground hits
    for box in boxes:
        _ego_body_returns(directions, ranges, kind, box)
    ground = kind == 1
    return float((ranges[ground] * np.cos(elevations[ground])).min())


def test_a_drawn_car_body_lets_the_road_be_seen_from_a_few_metres():
    # issue 28: one box from 2.18 m behind to 2.73 m ahead, its top 0.35 m below a sensor 2.05 m up,
    # hid the road out to about 15 m ahead
    old = _nearest_road_return_ahead(2.05, [(2.73, 2.18, 0.85, 0.85, 0.35)])
    assert old > 14.0
    rng = np.random.default_rng(0)
    for _ in range(20):
        roof, hood = car_body(2.05, rng)
        assert hood[4] >= roof[4] + 0.2 and hood[0] > roof[0]  # the hood lies lower and reaches further
        # a ray over the roof's front edge (roof[0] ahead, roof[4] down) then over the hood's front edge
        over_roof = roof[0] * 2.05 / roof[4]
        over_hood = hood[0] * 2.05 / hood[4]
        lowest_beam = 2.05 / math.tan(math.radians(25.0))
        seen = _nearest_road_return_ahead(2.05, [roof, hood])
        assert seen == pytest.approx(max(over_roof, over_hood, lowest_beam), rel=0.05)
        assert seen < 0.6 * old


def test_a_worlds_samples_hold_its_frames_labels_and_statistics():
    spec = StreamSpec(run_seed=0, grid=GRID, num_history=2, frames=(6, 6), frame_stride=2)
    samples = spec.world_samples(5)
    config = drawn_world(0, 5, (6, 6))
    truth = [(d, c) for *_, d, c in frame_stream(config)]
    assert [s.world for s in samples] == [5, 5, 5]
    for k, sample in zip((0, 2, 4), samples, strict=True):
        depths, categories = resample_directions(truth[k][0], GRID.num_directions, truth[k][1])
        np.testing.assert_allclose(sample.depths, np.minimum(depths, GRID.radius), atol=1e-5)
        np.testing.assert_array_equal(sample.categories, categories)
        assert sample.stats.dtype == np.float16 and sample.stats.shape[:3] == (3, 32, 64)
        assert np.isfinite(sample.stats.astype(np.float32)).all() and sample.stats.any()
        window = [max(k - h, 0) for h in range(3)]
        frames = [(pose, scan) for _, _, pose, scan, _, _ in frame_stream(config)]
        expected = observable_directions(
            [frames[j][1].points for j in window], [frames[j][0] for j in window], sample.depths.astype(np.float64),
            GRID.radius, config.mount().model_frame(), (GRID.z_min, GRID.z_max),
        )  # fmt: skip
        np.testing.assert_array_equal(sample.observable, expected)
    assert 0 < np.mean([s.observable.mean() for s in samples]) <= 1


def test_the_pool_keeps_the_newest_samples_and_turns_labels_with_the_input():
    spec = StreamSpec(run_seed=0, grid=GRID, num_history=1, frames=(4, 4), frame_stride=1)
    samples = spec.world_samples(2)
    pool = SamplePool(3, GRID, 1, seed=0)
    pool.add(samples)
    assert len(pool) == 3 and pool.items == [samples[3], samples[1], samples[2]]
    turned = as_training_sample(samples[0], GRID, mirror=True, shift=5)
    plain = as_training_sample(samples[0], GRID)
    np.testing.assert_array_equal(turned["depths"].numpy(), np.roll(plain["depths"].numpy()[::-1], 5))
    np.testing.assert_array_equal(turned["stats"].numpy(), np.roll(plain["stats"].numpy()[:, :, ::-1], 5, axis=2))
    np.testing.assert_array_equal(turned["observable"].numpy(), np.roll(plain["observable"].numpy()[::-1], 5))
    batch = pool.batch(4)
    assert batch["stats"].shape == (4, 2, 32, 64, plain["stats"].shape[-1]) and batch["labeled"].all()
    assert batch["observable"].shape == (4, 64) and batch["observable"].dtype == torch.bool


def test_a_repeated_history_is_what_the_runtime_feeds_at_a_start():
    stats = np.arange(5 * 2 * 3 * 1, dtype=np.float32).reshape(5, 2, 3, 1)  # frame k holds its own values
    np.testing.assert_array_equal(repeat_history(stats, 0), np.repeat(stats[:1], 5, axis=0))  # the first cloud
    kept = repeat_history(stats, 2)  # the third cloud: itself, two before it, the oldest repeated
    np.testing.assert_array_equal(kept[:3], stats[:3])
    np.testing.assert_array_equal(kept[3:], np.repeat(stats[2:3], 2, axis=0))
    np.testing.assert_array_equal(repeat_history(stats, 4), stats)


def test_the_pool_repeats_history_in_the_share_it_is_given():
    spec = StreamSpec(run_seed=0, grid=GRID, num_history=2, frames=(6, 6), frame_stride=1)
    samples = [s for s in spec.world_samples(3) if not np.array_equal(s.stats[1], s.stats[2])]
    pool = SamplePool(16, GRID, 2, seed=0, history_repeat=0.5)
    pool.add(samples)
    batch = pool.batch(400)["stats"].numpy()
    repeated = np.array([np.array_equal(b[1], b[2]) for b in batch])
    assert 0.4 < repeated.mean() < 0.6  # each repeated draw keeps 0 or 1 of the 2 history frames
    plain = SamplePool(16, GRID, 2, seed=0)
    plain.add(samples)
    assert not any(np.array_equal(b[1], b[2]) for b in plain.batch(50)["stats"].numpy())
    with pytest.raises(ValueError, match="share in"):
        SamplePool(4, GRID, 2, seed=0, history_repeat=1.5)


def test_an_amended_resume_takes_the_new_settings_and_records_when(tmp_path):
    root = tmp_path / "training"
    train("tiny", _settings(tmp_path, _grid_dict(GRID)), SessionLimits(hours=4 / 3600, threads=1), root)
    seen = int(torch.load(root / "tiny" / "state.pt", weights_only=False)["counters"]["samples"])
    changed = _settings(tmp_path, _grid_dict(GRID), history_repeat=0.25, pool=24)
    _, unchanged, _ = open_run("tiny", changed, root)  # without --amend a config is only checked
    assert unchanged.history_repeat == 0.0
    _, settings, resuming = open_run("tiny", changed, root, amend_settings=True)
    assert resuming and settings.history_repeat == 0.25 and settings.pool == 24
    (record,) = settings.amended
    assert record["samples"] == seen and record["changes"] == {"pool": [16, 24], "history_repeat": [0.0, 0.25]}
    stored = RunSettings(**yaml.safe_load((root / "tiny" / "run.yaml").read_text()))
    assert stored == settings
    _, again, _ = open_run("tiny", changed, root, amend_settings=True)  # nothing more to change: no new record
    assert len(again.amended) == 1
    with pytest.raises(ValueError, match="started with grid"):
        open_run("tiny", _settings(tmp_path, _grid_dict(GridSpec(radius=15.0, num_radial=32, num_directions=128))),
                 root, amend_settings=True)  # fmt: skip
    with pytest.raises(ValueError, match="needs unobservable_weight 1"):
        RunSettings(**(stored.model_dump() | {"unobservable_weight": 0.5}))


def test_the_candidate_is_the_average_or_the_raw_weights(tmp_path):
    root = tmp_path / "training"
    train("tiny", _settings(tmp_path, _grid_dict(GRID)), SessionLimits(hours=4 / 3600, threads=1), root)
    folder, settings, _ = open_run("tiny", None, root)
    held = LongRun(folder, settings, torch.device("cpu"))
    held.load()
    for weights, source in (("average", held.ema), ("raw", held.model)):
        written = torch.load(held.candidate(tmp_path / f"{weights}.pt", weights), weights_only=False)
        assert written["data"]["weights"] == weights
        for name, value in source.state_dict().items():
            assert torch.equal(written["model"][name], value), name
    with pytest.raises(ValueError, match="average, raw or soup"):
        held.candidate(tmp_path / "x.pt", "best")


def test_the_soup_is_the_sample_weighted_mean_of_the_checkpoints_averages_and_goes_on_across_sessions(
    tmp_path, monkeypatch
):
    root = tmp_path / "training"
    seen = []  # (samples, running average) at every checkpoint, as the run saves it
    save = LongRun.save
    monkeypatch.setattr(
        LongRun, "save",
        lambda self: seen.append((self.counters["samples"], copy.deepcopy(self.ema.state_dict()))) or save(self),
    )  # fmt: skip
    config = _settings(tmp_path, _grid_dict(GRID), soup_from=4)
    train("tiny", config, SessionLimits(hours=7 / 3600, threads=1), root)
    train("tiny", None, SessionLimits(hours=7 / 3600, threads=1), root)  # a second session adds to the same soup
    folder, settings, _ = open_run("tiny", None, root)
    held = LongRun(folder, settings, torch.device("cpu"))
    held.load()
    joined = [(n, ema) for n, ema in seen if n >= 4]
    assert len(joined) >= 3 and held.soup["count"] == len(joined) and held.soup["last"] == joined[-1][0]
    weights = np.diff([4] + [n for n, _ in joined]).astype(float)
    name = next(k for k, v in held.ema.state_dict().items() if v.dtype.is_floating_point and v.numel() > 8)
    expected = sum(w * ema[name].double() for w, (_, ema) in zip(weights, joined, strict=True)) / weights.sum()
    written = torch.load(held.candidate(tmp_path / "soup.pt", "soup"), weights_only=False)
    assert torch.allclose(written["model"][name].double(), expected, atol=1e-6)
    assert not torch.allclose(written["model"][name].double(), joined[-1][1][name].double(), atol=1e-6)
    assert written["data"]["soup_checkpoints"] == len(joined) and written["data"]["soup_from"] == 4
    restart, before = held.counters["samples"], len(seen)
    amended = _settings(tmp_path, _grid_dict(GRID), soup_from=restart)
    train("tiny", amended, SessionLimits(hours=4 / 3600, threads=1), root, amend_settings=True)
    held.load()  # another soup_from: a new soup of this session's checkpoints only
    assert held.soup["from"] == restart and held.soup["count"] == len(seen) - before
    no_soup = _settings(tmp_path, _grid_dict(GRID))
    train("bare", no_soup, SessionLimits(hours=4 / 3600, threads=1), root)
    bare_folder, bare_settings, _ = open_run("bare", None, root)
    bare = LongRun(bare_folder, bare_settings, torch.device("cpu"))
    bare.load()
    with pytest.raises(ValueError, match="keeps no soup: set soup_from"):
        bare.candidate(tmp_path / "x.pt", "soup")


def test_a_cooldown_trains_a_branch_at_a_rate_falling_to_zero_and_leaves_the_run_as_it_was(tmp_path, monkeypatch):
    from cad_train.training.long_run import cooldown as cooling
    from cad_train.training.long_run.cooldown import cooldown, cooldown_rate

    root = tmp_path / "training"
    train("tiny", _settings(tmp_path, _grid_dict(GRID)), SessionLimits(hours=4 / 3600, threads=1), root)
    state = (root / "tiny" / "state.pt").read_bytes()
    folder, settings, _ = open_run("tiny", None, root)
    held = LongRun(folder, settings, torch.device("cpu"))
    held.load()
    rates, pools = [], []
    step, batch = LongRun.step, cooling.next_batch
    monkeypatch.setattr(LongRun, "step", lambda self, b, lr=None: rates.append(lr) or step(self, b, lr))
    monkeypatch.setattr(cooling, "next_batch", lambda pool, *a: pools.append(len(pool)) or batch(pool, *a))
    scores = cooldown("tiny", 10, tmp_path / "cool.pt", SessionLimits(threads=1), root)
    base = settings.preset.train.lr
    assert rates == pytest.approx([base * (1 - k / 5) for k in range(5)])  # 10 samples, batches of 2
    assert cooldown_rate(base, 0, 4) == base and cooldown_rate(base, 2, 4) == base / 2
    assert pools[0] == settings.pool  # the first step draws from a full pool, not from start_pool's few
    assert (root / "tiny" / "state.pt").read_bytes() == state  # the run goes on from where it was
    written = torch.load(tmp_path / "cool.pt", weights_only=False)
    assert written["data"]["cooldown_samples"] == 10 and written["data"]["weights"] == "average"
    assert written["data"]["cooldown_from_samples"] == held.counters["samples"]
    assert written["data"]["samples"] == held.counters["samples"] + 10
    assert any(not torch.equal(written["model"][k], v) for k, v in held.ema.state_dict().items())
    assert 0.0 <= scores["total_accuracy"] <= 1.0
    cooldown("tiny", 10, tmp_path / "raw.pt", SessionLimits(threads=1), root, weights="raw")
    raw, average = (torch.load(tmp_path / f, weights_only=False) for f in ("raw.pt", "cool.pt"))
    assert raw["data"]["weights"] == "raw"
    # five steps move the average (decay 0.999) a little way from the run's; the raw weights are the model's
    run_average = held.ema.state_dict()
    nearer = [(average["model"][k] - run_average[k]).abs().sum() < (raw["model"][k] - run_average[k]).abs().sum()
              for k, _ in held.model.named_parameters()]  # fmt: skip
    assert sum(nearer) > len(nearer) / 2
    with pytest.raises(ValueError, match="average or raw"):
        cooldown("tiny", 10, tmp_path / "x.pt", SessionLimits(threads=1), root, weights="best")
    with pytest.raises(FileNotFoundError, match="no state.pt"):
        (root / "empty").mkdir()
        (root / "empty" / "run.yaml").write_text((root / "tiny" / "run.yaml").read_text())
        cooldown("empty", 10, tmp_path / "x.pt", SessionLimits(threads=1), root)


def _settings(tmp_path, grid: dict, **overrides):
    """A run config like the shipped run's, shrunk to seconds: a small grid and network, tiny worlds."""
    preset = yaml.safe_load((ROOT / "config/runs/cpu_rt_worlds.yaml").read_text())["preset"]
    preset["grid"] = grid
    preset["model"] |= {"deep_channels": [8, 8, 8], "deep_blocks": [1, 1, 1], "pillar_channels": 8, "unet_channels": 8}
    preset["train"]["batch_size"] = 2
    values = {"preset": preset, "frames": [4, 5], "val_worlds": 1, "start_pool": 2, "pool": 16,
              "checkpoint_minutes": 0.05, "warmup_steps": 2} | overrides  # fmt: skip
    path = tmp_path / f"run_{len(list(tmp_path.glob('run_*.yaml')))}.yaml"
    path.write_text(yaml.safe_dump(values))
    return path


def _grid_dict(grid: GridSpec) -> dict:
    return {"radius": grid.radius, "num_radial": grid.num_radial, "num_directions": grid.num_directions,
            "z_min": grid.z_min, "z_max": grid.z_max, "min_radius": grid.min_radius}  # fmt: skip


def test_a_run_checkpoints_resumes_where_it_stopped_and_refuses_another_grid(tmp_path):
    config = _settings(tmp_path, _grid_dict(GRID), unobservable_weight=0.5)
    root = tmp_path / "training"
    first = train("tiny", config, SessionLimits(hours=8 / 3600, threads=1), root)
    folder = root / "tiny"
    assert (folder / "state.pt").exists() and (folder / "run.yaml").exists()
    assert first["steps"] > 0 and first["worlds"] >= 1 and math.isfinite(first["val_mae"])
    assert 0.0 <= first["val_observable_accuracy"] <= 1.0 and 0.0 <= first["val_start_accuracy"] <= 1.0
    second = train("tiny", None, SessionLimits(hours=8 / 3600, threads=1), root)  # resumes from run.yaml + state.pt
    assert second["steps"] > first["steps"] and second["samples"] > first["samples"]
    assert second["worlds"] >= first["worlds"] and second["hours"] > first["hours"]
    with open(folder / "metrics.csv") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["steps"]) for r in rows] == sorted(int(r["steps"]) for r in rows) and len(rows) >= 2
    other = _settings(tmp_path, _grid_dict(GridSpec(radius=15.0, num_radial=32, num_directions=128)))
    with pytest.raises(ValueError, match="started with grid"):
        open_run("tiny", other, root)
    with pytest.raises(FileNotFoundError, match="start it with --config"):
        open_run("new", None, root)
    settings = RunSettings(**yaml.safe_load((folder / "run.yaml").read_text()))
    assert settings.preset.grid == GRID


def test_the_cli_says_in_one_line_that_a_new_run_needs_a_config(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(app, ["run", "nothing_here", "--hours", "0"])
    assert result.exit_code == 2 and "start it with --config" in result.output


def test_the_curve_goes_into_its_marked_section_of_a_document(tmp_path):
    folder = tmp_path / "training" / "r"
    folder.mkdir(parents=True)
    (folder / "metrics.csv").write_text(
        "utc,hours,steps,samples,worlds,train_loss,samples_per_s,device,val_accuracy,val_mae,val_confidence\n"
        "2026-12-17T11:15:26Z,0.167,173,1384,113,0.0927,2.3,cpu,0.4322,5.0986,0.0084\n"
    )
    doc = tmp_path / "training.md"
    doc.write_text("# Training\n\ntext\n\n<!-- run-curve-r:begin -->\nold\n<!-- run-curve-r:end -->\n\nmore\n")
    result = CliRunner().invoke(app, ["run", "r", "--root", str(tmp_path / "training"), "--curve-into", str(doc)])
    assert result.exit_code == 0, result.output
    text = doc.read_text()
    assert (
        "old" not in text
        and "| 2026-12-17T11:15:26Z | 0.17 | 1,384 | 113 | 0.0927 | 2.3 | cpu | 43.2% | - | - | 5.10 |" in text
    )
    assert text.startswith("# Training\n\ntext\n") and text.endswith("\n\nmore\n")


def test_a_stream_of_a_few_distinct_worlds_cycles_through_them():
    spec = StreamSpec(run_seed=0, grid=GRID, num_history=1, frames=(3, 3), frame_stride=2, distinct_worlds=2)
    again = spec.world_samples(2)  # world 2 of a 2-world stream is world 0
    first = spec.world_samples(0)
    assert [s.world for s in again] == [0, 0]
    for a, b in zip(again, first, strict=True):
        np.testing.assert_array_equal(a.stats, b.stats)
        np.testing.assert_array_equal(a.depths, b.depths)
    validation = spec.world_samples(2, stream=1)  # the validation stream does not wrap
    assert validation[0].world == 2


def test_a_run_stops_at_its_sample_budget_and_reports_its_distinct_worlds(tmp_path):
    config = _settings(tmp_path, _grid_dict(GRID), distinct_worlds=1, checkpoint_minutes=5.0)
    row = train("budget", config, SessionLimits(hours=1.0, threads=1, max_samples=6), tmp_path / "training")
    assert 6 <= row["samples"] <= 8 and row["worlds"] == 1  # batches of 2: it stops at the first past 6


def test_a_share_of_worlds_waits_in_place_and_the_others_stay_as_they_were():
    """still_share draws egos that wait (their history is the scene from where they stand); every
    other world is the world a run without it draws, so older runs keep their worlds."""
    plain = [drawn_world(3, i) for i in range(40)]
    mixed = [drawn_world(3, i, still_share=0.5) for i in range(40)]
    still = [m for m in mixed if m.params.get("ego_speed") == STILL_SPEED]
    assert 8 <= len(still) <= 32
    assert all(m == p for m, p in zip(mixed, plain, strict=True) if m not in still)
    world = still[0].model_copy(update={"frames": 4})
    positions = np.array([pose[:3, 3] for _, _, pose, *_ in frame_stream(world)])
    assert np.linalg.norm(positions - positions[0], axis=1).max() < 0.05
    with pytest.raises(ValueError, match="still_share"):
        drawn_world(3, 0, still_share=1.5)


def test_a_new_run_starts_from_another_runs_matching_tensors_and_says_which(tmp_path):
    """warm_start seeds every tensor of the same name and shape from the other run's running
    average, records what it took in run.yaml, and a resume keeps its own weights."""
    root = tmp_path / "training"
    train("old", _settings(tmp_path, _grid_dict(GRID)), SessionLimits(hours=4 / 3600, threads=1), root)
    config = _settings(tmp_path, _grid_dict(GRID), warm_start="old", still_share=0.2)
    preset = yaml.safe_load(config.read_text())
    preset["preset"]["model"]["stem"] = "half"
    config.write_text(yaml.safe_dump(preset))
    folder, settings, _ = open_run("new", config, root)
    held = LongRun(folder, settings, torch.device("cpu"))
    record = held.warm_start(root / "old")
    old = torch.load(root / "old" / "state.pt", weights_only=False)["ema"]
    mine = held.model.state_dict()
    same = [k for k in mine if k in old and old[k].shape == mine[k].shape]
    assert record["run"] == "old" and record["tensors"] == f"{len(same)} of {len(mine)}"
    assert 0 < len(same) < len(mine) and all(torch.equal(mine[k], old[k]) for k in same)
    assert all(torch.equal(held.ema.state_dict()[k], mine[k]) for k in mine)
    train("new", config, SessionLimits(hours=4 / 3600, threads=1), root)
    stored = RunSettings(**yaml.safe_load((root / "new" / "run.yaml").read_text()))
    assert stored.warm_started is not None and stored.warm_started["tensors"] == record["tensors"]
    preset["still_share"] = 0.0
    config.write_text(yaml.safe_dump(preset))
    with pytest.raises(ValueError, match="started with still_share 0.2; the config asks for 0.0"):
        open_run("new", config, root)
    with pytest.raises(FileNotFoundError, match="holds no run state"):
        held.warm_start(root / "missing")


def test_a_branch_starts_from_a_model_files_weights_on_unseen_worlds_and_goes_on_with_its_schedule(
    tmp_path, monkeypatch
):
    """warm_start may name a model file (a checkpoint or an export): every weight comes from it; the
    branch draws worlds from first_world on, reports the worlds it saw itself, and its loss
    schedule counts schedule_from samples before its first."""
    root = tmp_path / "training"
    source_config = _settings(tmp_path, _grid_dict(GRID))
    train("source", source_config, SessionLimits(hours=3 / 3600, threads=1), root)
    folder, settings, _ = open_run("source", None, root)
    source = LongRun(folder, settings, torch.device("cpu"))
    source.load()
    checkpoint = source.candidate(tmp_path / "source.pt")
    exported = export(checkpoint, tmp_path / "source_model.pt")
    for name, path in (("from_checkpoint", checkpoint), ("from_export", exported)):
        config = _settings(tmp_path, _grid_dict(GRID), warm_start=str(path), first_world=500, schedule_from=24000)
        folder, settings, _ = open_run(name, config, root)
        held = LongRun(folder, settings, torch.device("cpu"))
        record = held.warm_start(path)
        mine, theirs = held.model.state_dict(), source.ema.state_dict()
        assert record["model"] == str(path) and record["tensors"] == f"{len(mine)} of {len(mine)}"
        assert all(torch.allclose(mine[k].float(), theirs[k].float()) for k in mine)
    epochs = []
    real_loss = run_module.semi_supervised_loss
    monkeypatch.setattr(run_module, "semi_supervised_loss",
                        lambda output, labels, labeled, epoch, *a, **k: epochs.append(epoch) or real_loss(
                            output, labels, labeled, epoch, *a, **k))  # fmt: skip
    # two batches whatever the machine's load (a 3 s session trained one beside a training run)
    row = train("from_export", config, SessionLimits(hours=1.0, threads=1, max_samples=4), root)
    state = torch.load(root / "from_export" / "state.pt", weights_only=False)
    assert state["counters"]["cursor"] > 500 and row["worlds"] == state["counters"]["cursor"] - 500
    assert epochs[:2] == pytest.approx([24000 / 2400, (24000 + 2) / 2400])  # 24,000 before, then a batch of 2
    stored = RunSettings(**yaml.safe_load((root / "from_export" / "run.yaml").read_text()))
    assert stored.warm_started["model"] == str(exported)
    values = yaml.safe_load(config.read_text()) | {"first_world": 0}
    config.write_text(yaml.safe_dump(values))
    with pytest.raises(ValueError, match="started with first_world 500; the config asks for 0"):
        open_run("from_export", config, root)
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"not a model")
    with pytest.raises(ValueError, match="neither a cad-train checkpoint nor an exported model"):
        held.warm_start(junk)
    with pytest.raises(FileNotFoundError, match="no checkpoint or model"):
        held.warm_start(tmp_path / "missing.pt")


def test_a_mount_error_moves_the_training_statistics_and_nothing_else():
    """mount_error: each training world's recorded mount is off (uniformly within the bounds, drawn
    from its own stream): its statistics move as the mount does (here a height error lifts every
    point by it), its labels and observable flags stay, and validation worlds keep their true mounts."""
    plain = StreamSpec(run_seed=0, grid=GRID, num_history=1, frames=(4, 4), frame_stride=2)
    off = StreamSpec(run_seed=0, grid=GRID, num_history=1, frames=(4, 4), frame_stride=2,
                     mount_error=MountError(tilt_deg=0.0, height_m=0.15))  # fmt: skip
    mount = drawn_world(0, 3, (4, 4)).mount()
    lifted = MountError(0.0, 0.15).recorded(mount, np.random.default_rng([0, 3, MOUNT_ERROR_STREAM]))
    rise = lifted.height - mount.height
    assert 0 < abs(rise) <= 0.15 and (lifted.roll_deg, lifted.pitch_deg) == (mount.roll_deg, mount.pitch_deg)
    heights = [STAT_NAMES.index(n) for n in ("z_max", "z_min", "z_mean")]
    for a, b in zip(plain.world_samples(3), off.world_samples(3), strict=True):
        z = a.stats.astype(np.float64)
        occupied = z[..., STAT_NAMES.index("log_count")] > 0
        # pillars clear of the grid's height band, which a point crosses as it moves
        occupied &= (z[..., heights[1]] > GRID.z_min + 0.2) & (z[..., heights[0]] < GRID.z_max - 0.2)
        shift = (b.stats.astype(np.float64) - a.stats.astype(np.float64))[..., heights][occupied]
        np.testing.assert_allclose(shift, rise, atol=4e-3)  # float16 over a few metres
        np.testing.assert_array_equal(a.depths, b.depths)
        np.testing.assert_array_equal(a.observable, b.observable)
    for a, b in zip(plain.world_samples(3, stream=1), off.world_samples(3, stream=1), strict=True):
        np.testing.assert_array_equal(a.stats, b.stats)
    tilted = MountError(3.0, 0.15)
    drawn = [tilted.recorded(mount, np.random.default_rng(k)) for k in range(200)]
    for name, bound in (("roll_deg", 3.0), ("pitch_deg", 3.0), ("height", 0.15)):
        change = np.array([getattr(m, name) - getattr(mount, name) for m in drawn])
        assert np.abs(change).max() <= bound and np.abs(change).max() > 0.8 * bound


def test_foliage_depth_scatters_a_training_worlds_plants_and_keeps_its_labels():
    plain = StreamSpec(run_seed=0, grid=GRID, num_history=1, frames=(4, 4), frame_stride=2)
    porous = StreamSpec(run_seed=0, grid=GRID, num_history=1, frames=(4, 4), frame_stride=2, foliage_depth_m=0.4)
    for a, b in zip(plain.world_samples(4), porous.world_samples(4), strict=True):  # a park: bushes and trees
        assert not np.array_equal(a.stats, b.stats)
        np.testing.assert_array_equal(a.depths, b.depths)
        np.testing.assert_array_equal(a.categories, b.categories)
    for a, b in zip(plain.world_samples(0), porous.world_samples(0), strict=True):  # a corridor: no plants
        np.testing.assert_array_equal(a.stats, b.stats)
    for a, b in zip(plain.world_samples(4, stream=1), porous.world_samples(4, stream=1), strict=True):
        np.testing.assert_array_equal(a.stats, b.stats)
    gappy = StreamSpec(run_seed=0, grid=GRID, num_history=1, frames=(4, 4), frame_stride=2, foliage_depth_m=0.4,
                       foliage_gaps=0.3)  # fmt: skip
    for a, b in zip(porous.world_samples(4), gappy.world_samples(4), strict=True):  # the same depth, and gaps
        assert not np.array_equal(a.stats, b.stats)
        np.testing.assert_array_equal(a.depths, b.depths)
    for a, b in zip(plain.world_samples(4, stream=1), gappy.world_samples(4, stream=1), strict=True):
        np.testing.assert_array_equal(a.stats, b.stats)


def test_kerb_variety_lowers_curbs_and_slopes_sidewalks_of_curbed_worlds_only():
    street = drawn_world(0, 15, (4, 4))
    assert street.scenario == "street"
    varied = StreetVariety(low_share=1.0, max_cross_slope=0.05).apply(street, np.random.default_rng(0))
    low, high = varied.params["curb_height"]
    assert low == high and 0.04 <= low <= 0.11 and 0.0 <= varied.params["sidewalk_cross_slope"] <= 0.05
    assert {k: v for k, v in varied.params.items() if k not in ("curb_height", "sidewalk_cross_slope")} == {
        k: v for k, v in street.params.items() if k not in ("curb_height", "sidewalk_cross_slope")}  # fmt: skip
    assert StreetVariety(0.0, 0.0).apply(street, np.random.default_rng(0)).params == street.params
    hedged = StreetVariety(1.0, 0.05, max_hedges=0.8).apply(street, np.random.default_rng(0))
    assert 0.0 <= hedged.params["hedges"] <= 0.8 and "hedges" not in varied.params
    assert {k: v for k, v in hedged.params.items() if k != "hedges"} == varied.params  # the kerb draws come first
    corridor = drawn_world(0, 0, (4, 4))
    assert corridor.scenario == "indoor_corridor"
    assert StreetVariety(1.0, 0.05).apply(corridor, np.random.default_rng(0)) == corridor
    plain = StreamSpec(run_seed=0, grid=GRID, num_history=1, frames=(4, 4), frame_stride=2)
    kerbed = StreamSpec(run_seed=0, grid=GRID, num_history=1, frames=(4, 4), frame_stride=2,
                        streets=StreetVariety(1.0, 0.05))  # fmt: skip
    a, b = plain.world_samples(15)[0], kerbed.world_samples(15)[0]
    assert not np.array_equal(a.stats, b.stats)
    np.testing.assert_array_equal(
        plain.world_samples(15, stream=1)[0].stats, kerbed.world_samples(15, stream=1)[0].stats
    )


def test_low_curb_heights_are_drawn_within_the_runs_range_and_a_bad_range_is_refused():
    street = drawn_world(0, 15, (4, 4))
    for seed in range(20):  # every draw lands in the range; the same draws decide which worlds are low
        default = StreetVariety(1.0, 0.0).apply(street, np.random.default_rng(seed)).params["curb_height"]
        blocking = StreetVariety(1.0, 0.0, low_heights=(0.085, 0.11)).apply(street, np.random.default_rng(seed))
        low, high = blocking.params["curb_height"]
        assert low == high and 0.085 <= low <= 0.11
        assert 0.04 <= default[0] <= 0.11
    stored = yaml.safe_load((ROOT / "config/runs/cpu_rt_half_ft_kerbs.yaml").read_text())
    assert RunSettings(**stored).streets().low_heights == (0.04, 0.11)  # an older run keeps its kerbs
    with pytest.raises(ValueError, match="low_curb_heights_m"):
        RunSettings(**(stored | {"low_curb_heights_m": [0.11, 0.085]}))


def test_head_on_worlds_drive_at_a_border_and_tall_mounts_lift_robots_only():
    plain = StreamSpec(run_seed=0, grid=GRID, num_history=1, frames=(6, 6), frame_stride=5)
    amended = StreamSpec(run_seed=0, grid=GRID, num_history=1, frames=(6, 6), frame_stride=5, head_on=1.0,
                         tall_mounts=1.0)  # fmt: skip
    ahead = GRID.num_directions // 2  # the direction centred nearest straight ahead
    for index in (1, 5):  # a stair hall and a parking lot, robots both
        config = drawn_world(0, index, (6, 6))
        lifted = amended._tall_mount(config, index)
        assert config.vehicle == "ugv" and 1.2 <= lifted.sensor_height <= 2.2 and config.sensor_height <= 1.2
        world = amended._head_on_world(lifted, index)
        assert world is not None and len(world.ego_path.waypoints) == 2
        first, last = amended.world_samples(index)  # frames 0 and 5, 0.5 s apart
        # the border ahead comes nearer by the distance driven, and the sequence ends 0.3-7 m before it
        driven = np.linalg.norm(np.subtract(*world.ego_path.waypoints)) - 0.05
        assert 0.3 <= last.depths[ahead] <= 7.5 and last.depths[ahead] < GRID.radius
        assert first.depths[ahead] - last.depths[ahead] == pytest.approx(driven, abs=0.5)
        for a, b in zip(plain.world_samples(index, stream=1), amended.world_samples(index, stream=1), strict=True):
            np.testing.assert_array_equal(a.stats, b.stats)  # validation worlds keep their paths and mounts
    car = next(i for i in range(40) if drawn_world(0, i, (6, 6)).vehicle == "car")
    assert amended._tall_mount(drawn_world(0, car, (6, 6)), car) == drawn_world(0, car, (6, 6))
    assert lifted.vehicle_height is None  # the profile's 1 m, as the run drew them before tall_mounts_mast
    masts = StreamSpec(run_seed=0, grid=GRID, num_history=1, frames=(6, 6), frame_stride=5, tall_mounts=1.0,
                       tall_mounts_mast=True)  # fmt: skip
    on_a_mast = masts._tall_mount(config, index)
    assert on_a_mast.sensor_height == lifted.sensor_height  # the same draw, now as tall as its mast
    assert on_a_mast.resolved_vehicle().vehicle_height == pytest.approx(lifted.sensor_height + 0.1)
    assert plain._head_on_world(drawn_world(0, 1, (6, 6)), 1) is None


def test_tall_mount_streets_put_the_tall_robots_on_a_sidewalk_and_leave_the_others():
    spec = StreamSpec(run_seed=0, grid=GRID, num_history=1, frames=(6, 6), tall_mounts=1.0, tall_mounts_mast=True,
                      tall_mount_streets=1.0)  # fmt: skip
    before = StreamSpec(run_seed=0, grid=GRID, num_history=1, frames=(6, 6), tall_mounts=1.0, tall_mounts_mast=True)
    config = drawn_world(0, 1, (6, 6))  # a stair hall, a robot
    street = spec._tall_mount(config, 1)
    assert config.scenario == "stair_hall" and street.scenario == "street"
    assert street.params["ego_on"] == "sidewalk" and "ego_speed" not in street.params
    assert len(spec.world_samples(1)) == 3  # the street builds, its kerbs drawn, and drives (frames 0, 2, 4)
    lifted = before._tall_mount(config, 1)  # the same mount, seed and sensor as without the redraw
    assert (street.sensor_height, street.seed, street.sensor) == (lifted.sensor_height, config.seed, config.sensor)
    still = config.model_copy(update={"params": {"ego_speed": STILL_SPEED}})
    assert spec._tall_mount(still, 1).params["ego_speed"] == STILL_SPEED  # a robot that waits keeps waiting
    car = next(i for i in range(40) if drawn_world(0, i, (6, 6)).vehicle == "car")
    assert spec._tall_mount(drawn_world(0, car, (6, 6)), car) == drawn_world(0, car, (6, 6))
    drawn = [drawn_world(0, i, (6, 6)) for i in range(200)]
    share = StreamSpec(run_seed=0, grid=GRID, num_history=1, tall_mounts=0.4, tall_mount_streets=0.25)
    redrawn = sum(share._tall_mount(c, i).scenario != c.scenario for i, c in enumerate(drawn))
    robots = sum(c.vehicle == "ugv" and c.scenario != "street" for c in drawn)
    assert 0.5 * 0.1 * robots < redrawn < 2 * 0.1 * robots  # a quarter of the 40% tall ones


def test_still_head_on_worlds_wait_before_their_border():
    spec = StreamSpec(run_seed=0, grid=GRID, num_history=1, frames=(6, 6), frame_stride=5, head_on=1.0,
                      head_on_still=1.0)  # fmt: skip
    world = spec._head_on_world(drawn_world(0, 1, (6, 6)), 1)
    assert world.ego_path.speed == STILL_SPEED
    first, last = spec.world_samples(1)
    ahead = GRID.num_directions // 2
    assert 0.3 <= last.depths[ahead] <= 7.5 and abs(first.depths[ahead] - last.depths[ahead]) < 0.05


def test_van_bodies_hide_the_road_ahead_of_a_car_and_leave_every_other_world():
    spec = StreamSpec(run_seed=0, grid=GRID, num_history=1, frames=(6, 6), frame_stride=5, van_bodies=1.0)
    drawn = [drawn_world(0, i, (6, 6)) for i in range(60)]
    car = next(i for i, c in enumerate(drawn) if c.vehicle == "car" and c.effects.ego_body is not None)
    van = spec._van_body(drawn[car], car)
    roof, nose = van.effects.ego_body, van.effects.ego_hood
    assert 1.2 <= roof[0] <= 2.8 and 1.0 <= roof[1] <= 2.6 and 0.3 <= roof[4] <= 0.6 and nose[0] > roof[0]
    assert van.model_copy(update={"effects": drawn[car].effects}) == drawn[car]  # only the body changed
    for i, config in enumerate(drawn):  # robots and bare cars stay as drawn
        if config.vehicle != "car" or config.effects.ego_body is None:
            assert spec._van_body(config, i) == config
    # no ray over the roof's front edge (front, -top) meets anything lower than 0.3 m above the road
    # before front * (h - 0.3) / top ahead; the car's short roof lets the road be seen nearer
    from cad_train.sim.generate import frame_stream

    nearest = {}
    for body, config in (("car", drawn[car]), ("van", van)):
        _, _, _, scan, _, _ = next(iter(frame_stream(config)))
        p, h = scan.points, config.resolved_vehicle().sensor_height
        ahead = (p[:, 0] > 0.5) & (np.abs(np.arctan2(p[:, 1], p[:, 0])) < np.radians(10)) & (p[:, 2] < -h + 0.3)
        nearest[body] = float(p[ahead, 0].min())
    h = van.resolved_vehicle().sensor_height
    assert nearest["van"] >= roof[0] * (h - 0.3) / roof[4] > nearest["car"]
    share = StreamSpec(run_seed=0, grid=GRID, num_history=1, van_bodies=0.3)
    bodied = [i for i, c in enumerate(drawn) if c.vehicle == "car" and c.effects.ego_body is not None]
    vans = sum(share._van_body(drawn[i], i) != drawn[i] for i in bodied)
    assert 0 < vans < len(bodied)


def test_tilted_mounts_pitch_robot_lidars_down_and_keep_their_labels():
    plain = StreamSpec(run_seed=0, grid=GRID, num_history=1, frames=(6, 6), frame_stride=5)
    spec = StreamSpec(run_seed=0, grid=GRID, num_history=1, frames=(6, 6), frame_stride=5, tilted_mounts=1.0)
    drawn = [drawn_world(0, i, (6, 6)) for i in range(60)]
    robot = 5  # a parking lot, a robot
    tilted = spec._tilted_mount(drawn[robot], robot)
    assert drawn[robot].vehicle == "ugv" and 6.0 <= tilted.mount_tilt_deg[1] <= 20.0
    assert tilted.mount_tilt_deg[0] == drawn[robot].mount_tilt_deg[0]  # its roll as drawn
    assert tilted.effects.body_level  # the LiDAR tilts on the robot's body, not the body with it
    back = {"mount_tilt_deg": drawn[robot].mount_tilt_deg, "effects": drawn[robot].effects}
    assert tilted.model_copy(update=back) == drawn[robot]
    assert tilted.mount().pitch_deg == tilted.mount_tilt_deg[1]  # recorded, so the model frame is level
    for i, config in enumerate(drawn):
        if config.vehicle == "car":
            assert spec._tilted_mount(config, i) == config
    # the border is where it was, whatever the LiDAR's pitch; what the beams see is not
    for a, b in zip(plain.world_samples(robot), spec.world_samples(robot), strict=True):
        np.testing.assert_array_equal(a.depths, b.depths)
        assert not np.array_equal(a.stats, b.stats)
    share = StreamSpec(run_seed=0, grid=GRID, num_history=1, tilted_mounts=0.15)
    robots = [i for i, c in enumerate(drawn) if c.vehicle == "ugv"]
    pitched = sum(share._tilted_mount(drawn[i], i) != drawn[i] for i in robots)
    assert 0 < pitched < 0.4 * len(robots)


def test_a_tall_mount_keeps_its_robots_body_low_when_the_bodies_stay():
    """A robot's LiDAR lifted onto a mast: its body's top stays where randomise drew it above the
    ground, so the ground beside the robot is seen from where the lowest beam meets it; lifted with
    the LiDAR, the body is a column whose top hides the ground out to side x height / top."""
    column = StreamSpec(run_seed=0, grid=GRID, num_history=1, frames=(6, 6), tall_mounts=1.0)
    mast = StreamSpec(run_seed=0, grid=GRID, num_history=1, frames=(6, 6), tall_mounts=1.0, tall_mount_bodies_stay=True)
    drawn = [drawn_world(0, i, (6, 6)).model_copy(update={"sensor": "os0-128"}) for i in range(200)]  # 45 deg down

    def shadow(c):  # m to the side hidden by the body's top edge
        return c.effects.ego_body[2] * c.sensor_height / c.effects.ego_body[4]

    def lowest_beam(c):  # m to the side where the sensor's lowest beam meets level ground
        return c.sensor_height / math.tan(math.radians(-min(c.resolved_sensor().elevations_deg)))

    bodied = [i for i, c in enumerate(drawn) if c.vehicle == "ugv" and c.effects.ego_body is not None]
    bodied = [i for i in bodied if drawn[i].scenario == "parking_lot"]  # level ground on every side
    index = next(i for i in bodied if shadow(column._tall_mount(drawn[i], i)) > 2 * lowest_beam(drawn[i]))
    config = drawn[index]
    tall, low = column._tall_mount(config, index), mast._tall_mount(config, index)
    assert tall.sensor_height == low.sensor_height > config.sensor_height
    body, lifted, kept = config.effects.ego_body, tall.effects.ego_body, low.effects.ego_body
    assert lifted == body and kept[:4] == body[:4]
    assert low.sensor_height - kept[4] == pytest.approx(config.sensor_height - body[4], abs=1e-3)
    nearest = {}
    for name, c in (("column", tall), ("mast", low)):
        _, _, _, scan, _, _ = next(iter(frame_stream(c)))
        p = scan.points
        side = (np.abs(p[:, 0]) < 0.3) & (p[:, 1] > 0) & (p[:, 2] < -c.sensor_height + 0.1)  # ground to the left
        nearest[name] = float(p[side, 1].min(initial=np.inf))
    assert nearest["column"] > 0.8 * shadow(tall)
    assert nearest["mast"] < 1.3 * max(lowest_beam(low), shadow(low)) < 0.8 * shadow(tall)
    robots = [i for i, c in enumerate(drawn) if c.vehicle == "ugv" and c.effects.ego_body is None]
    assert all(mast._tall_mount(drawn[i], i) == column._tall_mount(drawn[i], i) for i in robots)  # no body: as before
