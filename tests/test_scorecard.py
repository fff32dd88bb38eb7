"""The scorecard's ship rule on known gate values, and the geometric reading of a SemanticKITTI scan
on an analytic street."""

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from cad_layer import GridSpec
from cad_layer.grid import ray_angles
from cad_train.cli.eval import app
from cad_train.common.profiles import CAR
from cad_train.data.semantickitti import first_objects
from cad_train.reports.scorecard import GATES, PAPER_GRID, ship_verdict, table

REFERENCE = {g.key: (80.0 if g.higher_is_better else 10.0) if g.unit == "%" else 20.0 for g in GATES} | {
    "ms_vlp16": 10.0
}


def moved(by_noise: float, only: str | None = None) -> dict:
    """REFERENCE with every gate (or one) better by `by_noise` noise units (negative: worse)."""
    out = dict(REFERENCE)
    for gate in GATES:
        if only in (None, gate.key):
            step = by_noise * gate.noise
            out[gate.key] += step if gate.higher_is_better else -step
    return out


def test_a_candidate_better_everywhere_at_the_papers_grid_and_fast_enough_ships():
    verdict = ship_verdict(moved(2.0), REFERENCE, PAPER_GRID)
    assert verdict["ship"] and verdict["total"] == pytest.approx(2.0 * len(GATES)) and not verdict["reasons"]


def test_one_gate_beyond_its_noise_stops_it_even_when_the_total_improves():
    candidate = moved(2.0) | {"real_blocked": REFERENCE["real_blocked"] + 1.5}  # 1.5 noise units worse
    verdict = ship_verdict(candidate, REFERENCE, PAPER_GRID)
    assert not verdict["ship"] and verdict["total"] > 0
    assert verdict["reasons"] == ["regresses beyond its noise: real_blocked"]


def test_a_change_within_the_noise_is_no_regression_but_the_total_must_improve():
    within = ship_verdict(moved(-0.9, "v2_total"), REFERENCE, PAPER_GRID)
    assert within["reasons"] == ["the total does not improve (-0.9 noise units)"]
    assert ship_verdict(moved(0.0), REFERENCE, PAPER_GRID)["reasons"] == [
        "the total does not improve (+0.0 noise units)"
    ]


def test_the_grid_and_the_speed_targets_are_conditions_of_their_own():
    slow = moved(2.0) | {"ms_hdl64": 30.0}
    assert "slower than the speed target: hdl64" in ship_verdict(slow, REFERENCE, PAPER_GRID)["reasons"]
    coarse = ship_verdict(moved(2.0), REFERENCE, (64, 192, 15.0))
    assert coarse["reasons"] == ["grid 64 x 192 (R 15 m), not the paper's 128 x 384"]


def test_a_gate_missing_on_either_side_is_left_out_and_shown_as_a_dash():
    candidate = {k: v for k, v in moved(1.0).items() if k != "kitti_road"}
    verdict = ship_verdict(candidate, REFERENCE, PAPER_GRID)
    assert "kitti_road" not in verdict["changes"] and verdict["ship"]
    text = table(candidate, REFERENCE, ("candidate.pt", "shipped.pt"))
    row = next(line for line in text.splitlines() if line.startswith("| SemanticKITTI: accuracy where"))
    assert row.split("|")[2].strip() == "-" and row.split("|")[5].strip() == "-"
    assert text.count("\n") == len(GATES) + 1


N = 64
ANGLES = ray_angles(N)


def _points(rays, ranges, z):
    a = ANGLES[np.asarray(rays)]
    r = np.asarray(ranges, float)
    return np.stack([r * np.cos(a), r * np.sin(a), np.full(len(a), z)], axis=1)


def test_the_first_physical_object_and_a_way_that_is_all_road():
    grid = GridSpec(radius=15.0, num_radial=8, num_directions=N)
    car = CAR.with_sensor_height(1.73)
    ground = -1.73
    rays_a, rays_b = np.arange(0, 8), np.arange(20, 28)
    parts = [
        (_points(np.repeat(rays_a, 3), np.tile([2.0, 3.5, 5.0], 8), ground), 40),  # road up to a car at 6 m
        (_points(rays_a, np.full(8, 6.0), ground + 0.8), 10),
        (_points(np.repeat(rays_b, 2), np.tile([2.0, 3.0], 8), ground), 40),  # road, sidewalk, a pole at 8 m
        (_points(rays_b, np.full(8, 5.0), ground + 0.12), 48),
        (_points(rays_b, np.full(8, 8.0), ground + 1.0), 80),
        (_points(np.arange(40, 48), np.full(8, 7.0), ground + 3.0), 70),  # a canopy above the band
        (_points(np.arange(40, 48), np.full(8, 4.0), ground), 40),
    ]
    points = np.concatenate([p for p, _ in parts])
    classes = np.concatenate([np.full(len(p), c) for p, c in parts])
    first, road = first_objects(points, classes, grid, car)
    np.testing.assert_allclose(first[rays_a], 6.0)
    np.testing.assert_allclose(first[rays_b], 8.0)
    assert (first[40:48] == 15.0).all()  # canopy over the road: nothing in the band
    assert road[rays_a].all() and not road[rays_b].any() and not road[40:48].any()  # no object: no gate


def test_the_cli_names_a_missing_model_in_one_line(tmp_path):
    result = CliRunner().invoke(app, ["scorecard", str(tmp_path / "nope.pt"), "--data", str(tmp_path)])
    assert result.exit_code == 2 and "no model at" in result.output


def test_the_nav_gates_count_successes_collisions_and_drops_over_every_scenario_and_mode(monkeypatch):
    from types import SimpleNamespace

    from cad_train.reports import scorecard

    outcomes = iter(["success", "collision", "collision", "timeout"] * 8)

    def fake_run(built, perception, latency_s=None):
        assert latency_s == scorecard.NAV_LATENCY_S  # the runs repeat whatever the machine's load
        outcome = next(outcomes)
        kind = "negative" if outcome == "collision" and built.mode == "static" else "obstacle"
        return SimpleNamespace(outcome=outcome, contact=SimpleNamespace(kind=kind))

    monkeypatch.setattr(scorecard, "run", fake_run)
    monkeypatch.setattr(scorecard, "build_scenario", lambda s, m, seed: SimpleNamespace(mode=m))
    monkeypatch.setattr(scorecard, "make_perception", lambda name, model: None)
    gates = scorecard.nav_gates(Path("model.pt"), seeds=2)
    assert gates == {"nav_success": 4.0, "nav_collisions": 8.0, "nav_drops": 4.0, "nav_runs": 16.0}
    assert scorecard.nav_gates(Path("model.pt"), seeds=0) == {}


def test_the_robot_gates_give_nothing_to_a_model_that_calls_everything_free():
    """A model that says "free to R" everywhere: from 3 m the stairwell fills the forward sector
    (0%), from 5 m a few of its directions pass beside it; on the mount street it is right only where
    the truth is free."""
    from cad_train.reports.scorecard import robot_gates

    class AllFree:
        grid, num_frames = GridSpec(radius=15.0, num_radial=128, num_directions=96), 2

        def infer(self, frames, poses, mount):
            n = self.grid.num_directions
            return np.full(n, self.grid.radius), np.full(n, 0.5)

    gates = robot_gates(AllFree(), seeds=(999, 998))
    assert gates["stairwell_3m"] == 0.0 and gates["stairwell_5m"] <= 15.0
    assert 0.0 < gates["mount_worst"] < 100.0
    assert gates["facing"] == 0.0  # every bar and table passed


def test_the_score_cache_finds_a_model_only_with_the_same_bytes_and_inputs(tmp_path):
    from cad_train.reports.score_cache import ScoreCache, fingerprint

    model, data = tmp_path / "m.pt", tmp_path / "real.bin"
    model.write_bytes(b"weights")
    data.write_bytes(b"scan")
    before = fingerprint([data, tmp_path / "absent.bin"], {"nav_seeds": 2})
    assert before == fingerprint([data, tmp_path / "absent.bin"], {"nav_seeds": 2})
    assert before != fingerprint([data, tmp_path / "absent.bin"], {"nav_seeds": 1})
    cache = ScoreCache(tmp_path / "scores", before)
    assert cache.get(model) is None
    cache.put(model, {"v2_total": 87.5})
    assert cache.get(model) == {"v2_total": 87.5}
    data.write_bytes(b"another scan")  # an input changed: another fingerprint, no entry
    assert ScoreCache(tmp_path / "scores", fingerprint([data], {"nav_seeds": 2})).get(model) is None
    model.write_bytes(b"other weights")
    assert cache.get(model) is None
    cache.put(model, {"v2_total": 80.0})
    (entry,) = [p for p in (tmp_path / "scores").iterdir() if "80.0" in p.read_text()]
    entry.write_text("{not json")  # a damaged entry is scored again, not read
    assert cache.get(model) is None


def test_score_pair_scores_a_model_once_and_times_both_every_time(tmp_path, monkeypatch):
    from cad_train.reports import scorecard

    scored, timed = [], []
    monkeypatch.setattr(scorecard, "quality_scores", lambda path, *a: scored.append(path.name) or {"v2_total": 1.0})
    monkeypatch.setattr(scorecard.CADModel, "load", staticmethod(lambda path: path.name))
    monkeypatch.setattr(
        scorecard,
        "speed_gates",
        lambda models, v2: timed.append(sorted(models.values())) or {p: {"ms_vlp16": 9.0} for p in models},
    )
    candidate, reference = tmp_path / "cand.pt", tmp_path / "ref.pt"
    candidate.write_bytes(b"a")
    reference.write_bytes(b"b")
    splits = scorecard.TestSplits(tmp_path, tmp_path, tmp_path)
    args = dict(splits=splits, cache_folder=tmp_path / "scores", real=tmp_path / "real", kitti=tmp_path / "k.bin")
    scores, cached = scorecard.score_pair(candidate, reference, **args)
    assert scored == ["cand.pt", "ref.pt"] and cached == []
    assert scores[candidate] == {"v2_total": 1.0, "ms_vlp16": 9.0}
    candidate.write_bytes(b"a newer checkpoint")
    scores, cached = scorecard.score_pair(candidate, reference, **args)
    assert scored == ["cand.pt", "ref.pt", "cand.pt"] and cached == [reference]  # the reference is not scored again
    assert timed == [["cand.pt", "ref.pt"]] * 2 and scores[reference]["ms_vlp16"] == 9.0


def test_the_speed_gates_time_the_models_in_turns(monkeypatch):
    from types import SimpleNamespace

    from cad_train.reports import scorecard

    calls = []

    class Model:
        def __init__(self, name):
            self.name = name

        def infer(self, frames, poses, mount):
            calls.append(self.name)

    sequence = SimpleNamespace(scan=lambda i: i, poses=list(range(5)), mount=None)
    monkeypatch.setattr(scorecard, "find_sequences", lambda folder: [sequence])
    out = scorecard.speed_gates({"a": Model("a"), "b": Model("b")}, Path("v2"), repeats=3)
    assert set(out) == {"a", "b"} and set(out["a"]) == {"ms_hdl64", "ms_vlp16"}
    per_sensor = ["a", "b"] + ["a", "b"] * 3  # the warm-ups, then rounds that each time both
    assert calls == per_sensor * 2


def test_the_score_fingerprint_reads_the_test_splits_configs_and_not_the_training_presets():
    """Amending the long-lived run's config or adding an adaptation preset keeps the reference's
    kept scores; the benchmark sets whose test splits are scored do not."""
    from cad_train.common.resources import config_file
    from cad_train.reports.score_cache import TEST_SPLITS, _package_files

    files = set(_package_files())
    assert {config_file(name) for name in TEST_SPLITS.values()} <= files
    configs = config_file(".")
    assert not [p for p in files if p.is_relative_to(configs) and p.name not in TEST_SPLITS.values()]
    assert config_file("runs/cpu_rt_half.yaml").is_file() and config_file("adapt.yaml").is_file()


def test_the_parts_left_out_of_the_score_fingerprint_are_not_imported_by_the_scorecard():
    import subprocess
    import sys

    from cad_train.reports.score_cache import NOT_SCORING

    code = (
        "import sys, cad_train.reports.scorecard, cad_train.reports.score_cache; "
        "print('\\n'.join(m for m in sys.modules if m.startswith('cad_train.')))"
    )
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert "cad_train.sim.generate" in loaded  # the check sees what the scorecard imports
    for part in NOT_SCORING:
        prefix = "cad_train." + part.replace("/", ".")
        assert not [m for m in loaded if m == prefix or m.startswith(prefix + ".")], part


def test_the_stairwell_rows_are_the_means_over_the_scans_noise_seeds():
    """A model that puts each forward border at its nearest return beyond 4.5 m: what it reads moves
    with the scans' noise, and the rows over two seeds are the means of each seed's rows."""
    from cad_train.nav.blind_zone import blind_zone_rows
    from cad_train.reports.scorecard import STAIRWELL_SEEDS

    class NearestReturn:
        grid, num_frames = GridSpec(radius=15.0, num_radial=128, num_directions=96), 2

        def infer(self, frames, poses, mount):
            p = frames[0]
            r, a = np.hypot(p[:, 0], p[:, 1]), np.arctan2(p[:, 1], p[:, 0])
            k = r > 4.5
            n = self.grid.num_directions
            j = np.clip(((a[k] + np.pi) / (2 * np.pi) * n).astype(int), 0, n - 1)
            depths = np.full(n, self.grid.radius)
            np.minimum.at(depths, j, r[k])
            return depths, np.full(n, 0.5)

    model = NearestReturn()
    one, two = (blind_zone_rows(model, (5.0, 3.0), seeds=(s,)) for s in (0, 1))
    both = blind_zone_rows(model, (5.0, 3.0), seeds=(0, 1))
    for a, b, mean in zip(one, two, both, strict=True):
        assert mean.within == pytest.approx((a.within + b.within) / 2)
        assert mean.model_median == pytest.approx((a.model_median + b.model_median) / 2)
        assert mean.truth_median == pytest.approx(a.truth_median)  # the scene does not move
    assert any(a.model_median != b.model_median for a, b in zip(one, two, strict=True))
    assert len(STAIRWELL_SEEDS) >= 4


def test_the_v2_gates_read_the_split_with_its_errata_and_report_it_as_first_drawn(monkeypatch, tmp_path):
    from types import SimpleNamespace

    from cad_train.reports import scorecard

    def evaluate(method, selection):  # each folder scores its own known accuracy
        value = {"errata": 0.9, "drawn": 0.8, "v1": 0.7}[selection]
        groups = {"sensor/vlp16": {"observable_accuracy": value - 0.1, "total_accuracy": 0.0},
                  "scenario/trail": {"total_accuracy": value - 0.2}}  # fmt: skip
        scores = {"total_accuracy": value, "observable_accuracy": value + 0.05, "observable_share": 0.5}
        return SimpleNamespace(scores=scores, breakdown=groups)

    monkeypatch.setattr(scorecard, "evaluate", evaluate)
    monkeypatch.setattr(scorecard, "dataset_selection", lambda folder, *a: folder.name)
    splits = scorecard.TestSplits(tmp_path / "errata", tmp_path / "drawn", tmp_path / "v1")
    rows = scorecard.benchmark_gates(None, splits)
    assert rows["v2_total"] == pytest.approx(90.0) and rows["v2_observable"] == pytest.approx(95.0)
    assert rows["v2_worst_sensor"] == pytest.approx(80.0) and rows["v2_worst_scene"] == pytest.approx(70.0)
    assert rows["v2_as_drawn_total"] == pytest.approx(80.0) and rows["v2_as_drawn_worst_scene"] == pytest.approx(60.0)
    assert rows["v1_total"] == pytest.approx(70.0)
    assert {k for k in rows if k.startswith("v2_as_drawn")} <= set(scorecard.REPORTED)  # never a gate
    assert not {g.key for g in GATES} & set(scorecard.REPORTED)


def test_the_v2_errata_change_only_the_effects_of_the_same_sequences():
    from cad_train.common.resources import config_file
    from cad_train.reports.scorecard import V2_ERRATA
    from cad_train.sim.benchmark_set import load_benchmark_set

    drawn = load_benchmark_set(config_file("benchmark_v2.yaml")).subset(split="test")
    fixed = drawn.with_effects(**V2_ERRATA)
    assert [s.sequence for s in fixed.sequences] == [s.sequence for s in drawn.sequences]
    for a, b in zip(drawn.sequences, fixed.sequences, strict=True):
        assert a.model_dump(exclude={"effects"}) == b.model_dump(exclude={"effects"})
        assert b.effects.grass_on_its_ground and not a.effects.grass_on_its_ground  # v2 was drawn without it
        assert a.effects.model_dump(exclude=set(V2_ERRATA)) == b.effects.model_dump(exclude=set(V2_ERRATA))
    with pytest.raises(ValueError, match="no sensor effect grass_everywhere"):
        drawn.with_effects(grass_everywhere=True)
