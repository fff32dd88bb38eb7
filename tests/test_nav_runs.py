"""Closed-loop runs and cad-nav on a small seed set: outcomes that follow from the worlds' geometry
and the methods' semantics, and clear refusals of runs that cannot start."""

import hashlib
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from cad_train.cli.nav import app
from cad_train.common.profiles import UGV
from cad_train.nav.loop import run
from cad_train.nav.perception import make_perception
from cad_train.nav.scenarios import build_scenario
from cad_train.nav.terrain import FREE, STEP, VOID, Terrain


def cad_nav(*args):
    result = CliRunner().invoke(app, [str(a) for a in args])
    return result.exit_code, result.output


def test_unknown_scenarios_modes_and_seeds_are_refused():
    for args, message in (
        (("nowhere", "static", 0), "unknown navigation scenario"),
        (("corridor", "rush", 0), "unknown mode"),
        (("corridor", "static", -1), "seed must be"),
    ):
        with pytest.raises(ValueError, match=message):
            build_scenario(*args)


def test_the_stair_hall_route_runs_over_the_stairwell_and_its_goal_is_reachable_around_it():
    built = build_scenario("stairhall", "static", 0)
    terrain = Terrain.of(built.world, built.vehicle, around=built.route)
    along = np.linspace(built.route[0], built.route[-1], 400)
    kinds = {int(terrain.kind[terrain.cell(p)]) for p in along}
    assert {STEP, VOID} & kinds and FREE in kinds
    assert terrain.reachable(built.start, built.goal)
    assert 20.0 <= built.route_length <= 40.0


def test_every_scenario_builds_a_reachable_route_of_the_papers_length_with_pedestrians_when_dynamic():
    for name in ("driveway", "sidewalk", "corridor", "stairhall"):
        static, dynamic = build_scenario(name, "static", 3), build_scenario(name, "dynamic", 3)
        assert 20.0 <= static.route_length <= 40.0
        walkers = [o for o in dynamic.world.objects if o.name == "pedestrian"]
        assert not [o for o in static.world.objects if o.name == "pedestrian"] and len(walkers) >= 3


def test_the_height_band_drives_down_the_stairs_it_cannot_see():
    result = run(build_scenario("stairhall", "static", 0), make_perception("height-band"))
    assert result.outcome == "collision" and result.contact.kind == "negative", result.summary()
    assert 0.5 < result.contact.x < 7.0 and abs(result.contact.y) < 2.1  # in the stairwell


def test_patchwork_sees_no_drop_either():
    result = run(build_scenario("stairhall", "static", 0), make_perception("patchwork++"))
    assert result.outcome == "collision" and result.contact.kind == "negative", result.summary()


class _BusyClock:
    """cad_train.nav.loop's clock on a busy machine: each reading 50-200 ms after the last, so a
    scan's perception seems to take that long, past the 100 ms between scans or not."""

    def __init__(self, seed: int):
        self.now, self.rng = 0.0, np.random.default_rng(seed)

    def perf_counter(self) -> float:
        self.now += self.rng.uniform(0.05, 0.2)
        return self.now


def test_a_fixed_latency_makes_a_run_repeat_whatever_the_machine_does(monkeypatch):
    """The scorecard's runs: each costmap NAV_LATENCY_S late instead of after the method's wall
    time, which moved the same weights' counts by two runs on a busy machine."""
    from cad_train.nav import loop
    from cad_train.reports.scorecard import NAV_LATENCY_S

    built = build_scenario("sidewalk", "static", 1)  # a barrier on the route: the timing matters

    def drive(seed: int, latency_s: float | None):
        monkeypatch.setattr(loop, "time", _BusyClock(seed))
        return run(built, make_perception("height-band"), latency_s=latency_s)

    measured = [drive(seed, None) for seed in (1, 2)]
    assert not np.array_equal(measured[0].trajectory, measured[1].trajectory)
    fixed = [drive(seed, NAV_LATENCY_S) for seed in (1, 2)]
    assert fixed[0].outcome == fixed[1].outcome and fixed[0].time == fixed[1].time
    np.testing.assert_array_equal(fixed[0].trajectory, fixed[1].trajectory)
    assert np.median(fixed[0].compute_ms) >= 50  # the wall time is still measured and reported
    with pytest.raises(ValueError, match="latency_s"):
        run(built, make_perception("height-band"), latency_s=-0.1)


@pytest.mark.realtime  # the costmap waits for the model's real compute time: no test may run beside it
def test_the_shipped_model_reaches_the_goal_of_a_clear_driveway():
    built = build_scenario("driveway", "static", 0)
    result = run(built, make_perception("cad"))
    assert result.outcome == "success", result.summary()
    assert np.linalg.norm(result.trajectory[-1, 1:3] - built.goal) <= 0.5
    assert result.speed > 0.5 and len(result.compute_ms) > 100


def test_a_run_whose_method_raises_is_reported_as_crashed():
    class Broken:
        name, num_frames = "broken", 1

        def process(self, *args):
            raise RuntimeError("model exploded")

    result = run(build_scenario("corridor", "static", 0), Broken())
    assert result.outcome == "crashed" and "model exploded" in result.error
    assert result.summary()["error"] == "RuntimeError: model exploded"


def test_cad_nav_refuses_what_cannot_run(tmp_path):
    code, out = cad_nav("run", "--method", "laser-eyes", "--out", tmp_path)
    assert code == 2 and "unknown navigation method" in out
    code, out = cad_nav("run", "--model", tmp_path / "missing.pt", "--out", tmp_path)
    assert code == 2 and "no CAD model" in out
    code, out = cad_nav("table", "--seeds", "x", "--out", tmp_path)
    assert code == 2 and "seeds" in out
    code, out = cad_nav("record", "--out", tmp_path, "--methods", "truth,laser-eyes")
    assert code == 2 and "unknown method laser-eyes" in out and not (tmp_path / "sequences").exists()


def test_cad_nav_table_writes_its_section_and_resumes(tmp_path):
    results = tmp_path / "results.md"
    results.write_text("# Results\n\nother text\n")
    args = ("table", "--seeds", "0", "--scenarios", "corridor", "--methods", "height-band",
            "--out", tmp_path / "runs", "--results", results,
            "--figures", tmp_path / "fig", "--no-animate")  # fmt: skip
    code, out = cad_nav(*args)
    assert code == 0, out
    run_files = sorted((tmp_path / "runs" / "runs").glob("*.json"))
    assert len(run_files) == 2  # 1 seed x 2 modes x 1 method (the full table: docs/navigation.md)
    text = results.read_text()
    assert text.startswith("# Results\n\nother text\n") and "<!-- navigation:begin -->" in text
    assert "| corridor | height band into an ObstacleLayer |" in text and "| corridor | STVL | 100%" in text
    assert (tmp_path / "fig" / "corridor_static.png").stat().st_size > 10_000
    before = {p: p.stat().st_mtime_ns for p in run_files}
    code, out = cad_nav(*args)
    assert code == 0, out
    assert {p: p.stat().st_mtime_ns for p in run_files} == before  # resumed: nothing ran again
    assert results.read_text().count("<!-- navigation:begin -->") == 1
    summary = json.loads(run_files[0].read_text())
    assert summary["outcome"] in ("success", "collision", "stuck", "timeout")
    code, out = cad_nav(*args[:7], "--out", tmp_path / "runs", "--no-animate")  # no --results, no --figures
    assert code == 0, out
    assert (tmp_path / "runs" / "figures" / "corridor_static.png").is_file()  # beside the runs, not in docs/


def test_the_oracle_goes_round_the_stairwell_its_route_crosses():
    """Perfect CAD (the world's exact geometry) through the same layer and planner: the planner's
    ceiling. The route runs over the stairwell; a perception that sees it must lead round it."""
    built = build_scenario("stairhall", "static", 0)
    result = run(built, make_perception("truth"))
    assert result.outcome == "success", result.summary()
    terrain = Terrain.of(built.world, built.vehicle, around=built.route)
    assert all(terrain.kind[terrain.cell(p)] == FREE for p in result.trajectory[:, 1:3])


def test_the_oracle_refuses_to_answer_without_a_world():
    with pytest.raises(RuntimeError, match="bound WorldSim"):
        make_perception("truth").truth()


def test_a_recorded_run_is_a_training_sequence_with_the_worlds_exact_labels(tmp_path):
    from cad_layer import GridSpec
    from cad_layer.ground import Mount
    from cad_train.data.kitti import find_sequences
    from cad_train.data.selection import select
    from cad_train.nav.record import Recording, record_run, write_index
    from cad_train.sim.ground_truth import accessible_depth

    summary = record_run("stairhall", "static", 0, "height-band", tmp_path, Recording(limit_s=2.0))
    assert summary["outcome"] == "timeout" and summary["frames"] == 20  # 10 Hz for 2 s
    (sequence,) = find_sequences(tmp_path)
    assert len(sequence) == 20 and sequence.mount.height == pytest.approx(0.8)
    np.testing.assert_allclose(sequence.model_frame, Mount(0.8).model_frame())
    poses = sequence.poses
    assert np.all(np.diff(poses[:, 0, 3]) >= 0) and poses[-1, 0, 3] - poses[0, 0, 3] > 0.3  # it drove forward
    world = build_scenario("stairhall", "static", 0).world  # static: the same primitives at every t
    angles = GridSpec(radius=15.0, num_directions=384).direction_angles()
    for index in (0, 19):
        expected, _ = accessible_depth(world.ground, world.primitives_at(0.0), poses[index], angles, UGV, 15.0)
        np.testing.assert_allclose(sequence.depths(index), expected, atol=1e-6)
        points = sequence.scan(index)
        assert len(points) > 1000 and np.median(points[:, 2]) < 0  # sensor frame: the floor 0.8 m below
    write_index(tmp_path, [summary], stride=4)  # cad-train thins it; the history stays consecutive
    train, val = select([tmp_path], [], stride=2)
    assert [r.index for r in train] == [0, 8, 16] and not val


def test_a_run_recorded_with_another_lidar_keeps_its_mount_and_sensor(tmp_path):
    from cad_train.data.kitti import find_sequences
    from cad_train.nav.record import Recording, drawn_mount, record_run
    from cad_train.sim.sensors import sensor_model

    summary = record_run(
        "corridor", "static", 0, "truth", tmp_path, Recording(limit_s=1.0, sensor="os1-32", sensor_height=2.1)
    )
    assert summary["sequence"].endswith("_os1-32") and summary["frames"] == 10
    (sequence,) = find_sequences(tmp_path)
    assert sequence.mount.height == pytest.approx(2.1) and sequence.meta["sensor"]["name"] == "os1-32"
    assert sequence.poses[0][2, 3] == pytest.approx(2.1, abs=0.05)  # the sensor 2.1 m over the corridor floor
    points = sequence.scan(0)
    floor = np.abs(points[:, 2] + 2.1) < 0.1  # the corridor's floor, 2.1 m below the sensor (no drops there)
    assert floor.mean() > 0.05 and points[:, 2].min() > -2.3
    elevation = np.rad2deg(np.arctan2(points[:, 2], np.hypot(points[:, 0], points[:, 1])))
    lowest = min(sensor_model("os1-32").elevations_deg)
    assert lowest < -16 and elevation.min() < -16 and elevation.min() > lowest - 1  # not the VLP-16's -15 deg
    with pytest.raises(ValueError, match="unknown sensor"):
        record_run("corridor", "static", 0, "truth", tmp_path, Recording(sensor="laser-eyes"))
    assert drawn_mount("stairhall", "static", 3, "cad") == drawn_mount("stairhall", "static", 3, "cad")
    assert len({drawn_mount("stairhall", "static", k, "cad") for k in range(6)}) == 6


def test_a_continued_table_reruns_cad_runs_driven_by_another_model_only(tmp_path, monkeypatch):
    import cad_train.nav.table as table

    driven = []

    class Result:
        trajectory = np.zeros((1, 4))

        def __init__(self, method):
            self.method = method

        def summary(self):
            return {"scenario": "corridor", "mode": "static", "seed": 0, "method": self.method}

    monkeypatch.setattr(table, "make_perception", lambda method, model: method)
    monkeypatch.setattr(table, "build_scenario", lambda *args: None)
    monkeypatch.setattr(table, "run", lambda scenario, method: driven.append(method) or Result(method))
    first, second = tmp_path / "a.pt", tmp_path / "b.pt"
    first.write_bytes(b"one model")
    second.write_bytes(b"another model")

    def table_with(model):
        driven.clear()
        table.run_all(tmp_path / "nav", ["corridor"], ["cad", "height-band"], [0], model)
        return sorted(driven)

    assert table_with(first) == ["cad", "cad", "height-band", "height-band"]  # both modes
    assert table_with(first) == []
    assert table_with(second) == ["cad", "cad"]
    summary = json.loads(table.run_file(tmp_path / "nav", "corridor", "static", "cad", 0).read_text())
    assert summary["model_sha256"] == hashlib.sha256(b"another model").hexdigest()
