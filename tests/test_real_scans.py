"""cad-eval real on the committed real scans (Ouster OS1-128 / OS1-32, Velodyne VLS-128) and, where
../shared has it, the labelled SemanticKITTI scan."""

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from cad_train.cli.eval import app

REAL = Path(__file__).parent / "data" / "real"
STREETS = ["ouster_os1_128_street", "ouster_os1_32", "velodyne_vls128"]
KITTI = Path(__file__).parents[1] / ".." / "shared" / "data" / "semantickitti_sample" / "000000.bin"


def cad_eval(*args):
    result = CliRunner().invoke(app, [str(a) for a in args])
    return result.exit_code, result.output


def band_blocked(points: np.ndarray, height: float, n: int = 192) -> float:
    """Share of n directions with a point 0.3-1.7 m above the flat ground nearer than 2 m (the
    height band's parameters: min_height 0.3, the car's vehicle height 1.7)."""
    r = np.hypot(points[:, 0], points[:, 1])
    z = points[:, 2] + height
    k = (z >= 0.3) & (z <= 1.7) & (r < 2.0)
    j = np.floor((np.arctan2(points[k, 1], points[k, 0]) + np.pi) / (2 * np.pi) * n).astype(int) % n
    return len(np.unique(j)) / n


def test_real_reports_the_blocked_share_with_top_views(tmp_path):
    code, out = cad_eval("real", *(REAL / s for s in STREETS), "--method", "height-band",
                         "--plots", tmp_path, "--json", tmp_path / "real.json")  # fmt: skip
    assert code == 0, out
    rows = json.loads((tmp_path / "real.json").read_text())
    names = ["ouster_os1_128_street_000002", "ouster_os1_32_000000", "velodyne_vls128_000000"]
    assert [r["scan"] for r in rows] == names
    for row, street in zip(rows, STREETS, strict=True):
        scan = sorted((REAL / street).glob("*.bin"))[-1]
        points = np.fromfile(scan, "<f4").reshape(-1, 4)
        assert row["blocked_2m"] == pytest.approx(band_blocked(points, row["sensor_height"]), abs=1e-9)
    # the VLS-128 sees its own car within 2 m: a height band blocks a third of the circle there
    assert rows[2]["blocked_2m"] > 0.2 and rows[0]["blocked_2m"] < 0.05
    assert (tmp_path / "real_velodyne_vls128_000000.png").read_bytes()[:4] == b"\x89PNG"
    # each scan's ground against its mount: the OS1-128 street's 2.1 m puts its ground 0.15 m high
    assert out.count("mount check:") == 3
    assert 0.1 < rows[0]["ground_fit"]["height_m"] < 0.2 and "the mount looks off" in out.split("\n")[1]


def test_real_needs_a_sensor_height(tmp_path):
    scan = tmp_path / "scan" / "000000.bin"
    scan.parent.mkdir()
    np.zeros((10, 4), "<f4").tofile(scan)
    code, out = cad_eval("real", scan, "--method", "height-band")
    assert code != 0 and "no sensor height" in out
    code, out = cad_eval("real", scan, "--method", "height-band", "--sensor-height", "1.2")
    assert code == 0, out
    assert "mount check: too little ground seen" in out
    code, out = cad_eval("real", REAL / "SOURCE.txt", "--method", "height-band")
    assert code != 0 and "not a .bin scan" in out


@pytest.mark.skipif(not KITTI.exists(), reason="../shared/data/semantickitti_sample is not here")
def test_a_labelled_real_scan_is_scored(tmp_path):
    code, out = cad_eval("real", KITTI, "--sensor-height", "1.73", "--method", "height-band",
                         "--json", tmp_path / "k.json")  # fmt: skip
    assert code == 0, out
    (row,) = json.loads((tmp_path / "k.json").read_text())
    assert 0.05 < row["accuracy"] < 0.5  # the height band on the road-border labels: about 15%


def test_marked_sections_are_replaced_in_place_and_kept_by_the_report(tmp_path):
    from cad_train.common.doc_sections import keep_sections, kept_section, markers, replace_section

    begin, end = markers("real-sensors")
    text = f"{begin}\nnew\n{end}"
    assert replace_section("# Results\nbody\n", "real-sensors", text) == f"# Results\n\n{text}\nbody\n"
    document = f"# Results\n\n{begin}\nold\n{end}\nbody\n"
    assert replace_section(document, "real-sensors", text) == f"# Results\n\n{text}\nbody\n"
    nav_begin, nav_end = markers("navigation")
    nav = f"{nav_begin}\ntable\n{nav_end}"
    assert replace_section(document, "navigation", nav, at_end=True) == f"{document.rstrip()}\n\n{nav}\n"
    (tmp_path / "results.md").write_text(replace_section(document, "navigation", nav, at_end=True))
    assert kept_section(tmp_path / "results.md", "real-sensors") == f"{begin}\nold\n{end}"
    assert kept_section(tmp_path / "missing.md", "real-sensors") is None
    # cad-eval report rewrites the rest and puts both sections back: the first after the title.
    rewritten = keep_sections("# Results\nfresh body\n", tmp_path / "results.md")
    assert rewritten == f"# Results\n\n{begin}\nold\n{end}\nfresh body\n\n{nav}\n"


def test_the_real_sensor_rows_score_every_committed_scan(tmp_path):
    from cad_layer.model import SHIPPED_MODEL
    from cad_train.reports.real_section import real_rows

    lines, pictures = real_rows(SHIPPED_MODEL, tmp_path)
    assert len(lines) == 2 + len(pictures) and len(pictures) >= 3
    assert all(p.read_bytes()[:4] == b"\x89PNG" for p in pictures)
    assert "velodyne_vls128_000000 | 2.00 |" in "\n".join(lines)
