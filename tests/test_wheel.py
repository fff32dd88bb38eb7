"""A wheel installed outside the repository (as a robot installs it) finds its own shipped model
and presets: package data, not paths into a checkout."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# The editable install's import hook maps the packages to this checkout: drop it, then import the wheel's.
FROM_WHEEL = """
import sys
sys.meta_path[:] = [f for f in sys.meta_path if type(f).__name__ != "ScikitBuildRedirectingFinder"]
sys.path.insert(0, {site!r})
from cad_layer.model import SHIPPED_MODEL, CADModel
from cad_train.common.resources import config_file
from cad_train.sim.benchmark_set import load_benchmark_set
from cad_train.training.config import CADConfig
import cad_layer, cad_train.sim._raycast
for path in (cad_layer.__file__, cad_train.sim._raycast.__file__, SHIPPED_MODEL, config_file("benchmark.yaml")):
    assert str(path).startswith({site!r}), path
model = CADModel.load(SHIPPED_MODEL, backend="torchscript")
print(model.grid.num_directions, len(load_benchmark_set(config_file("benchmark.yaml")).sequences),
      CADConfig.load(config_file("cpu.yaml")).model.arch)
"""


def test_an_installed_wheel_finds_its_model_and_presets_from_any_folder(tmp_path):
    wheels, site = tmp_path / "wheels", tmp_path / "site"
    build = [
        sys.executable,
        "-m",
        "pip",
        "wheel",
        str(ROOT),
        "--no-deps",
        "--no-build-isolation",
        "-q",
        "-w",
        str(wheels),
    ]
    subprocess.run(build, check=True, timeout=1200, capture_output=True)
    (wheel,) = wheels.glob("cad_obstacle_layer-*.whl")
    install = [sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(site), str(wheel)]
    subprocess.run(install, check=True, timeout=300, capture_output=True)
    elsewhere = tmp_path / "somewhere_else"
    elsewhere.mkdir()
    out = subprocess.run([sys.executable, "-c", FROM_WHEEL.format(site=str(site))], cwd=elsewhere,
                         capture_output=True, text=True, timeout=300)  # fmt: skip
    assert out.returncode == 0, out.stderr[-3000:]
    directions, sequences, arch = out.stdout.split()
    assert directions == "192" and int(sequences) > 10 and arch in ("paper", "cpu")
