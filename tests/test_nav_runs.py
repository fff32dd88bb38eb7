"""Closed-loop runs and cad-nav on a small seed set: outcomes that follow from the worlds' geometry
and the methods' semantics, and clear refusals of runs that cannot start."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from cad_train.nav.cli import app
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


def test_cad_nav_table_writes_its_section_and_resumes(tmp_path):
    results = tmp_path / "results.md"
    results.write_text("# Results\n\nother text\n")
    args = ("table", "--seeds", "0", "--scenarios", "corridor", "--methods", "height-band,ground-fit",
            "--out", tmp_path / "runs", "--results", results,
            "--figures", tmp_path / "fig", "--no-animate")  # fmt: skip
    code, out = cad_nav(*args)
    assert code == 0, out
    run_files = sorted((tmp_path / "runs" / "runs").glob("*.json"))
    assert len(run_files) == 4  # 1 seed x 2 modes x 2 methods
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
