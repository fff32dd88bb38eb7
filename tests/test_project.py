"""The project as a user meets it: one version, a ROS package that rospack finds, a venv rosrun can skip."""

import re
import subprocess
from importlib.metadata import version
from pathlib import Path

import pytest

import cad_layer
import cad_train
from cad_layer.model import SHIPPED_MODEL, CADModel

ROOT = Path(__file__).resolve().parents[1]


def test_one_version_everywhere():
    in_package_xml = re.search(r"<version>([^<]+)</version>", (ROOT / "package.xml").read_text()).group(1)
    assert cad_layer.__version__ == in_package_xml  # compiled into the native module by CMake
    assert version("cad-obstacle-layer") == in_package_xml  # written into the wheel metadata
    assert cad_train.__version__ == in_package_xml


@pytest.mark.ros
def test_rospack_finds_the_package_through_env_sh():
    found = subprocess.run(
        ["bash", "-c", ". ./env.sh && rospack find cad_layer"], cwd=ROOT, capture_output=True, text=True, check=True
    )
    assert Path(found.stdout.strip()) == ROOT


def test_env_sh_is_idempotent_and_puts_the_venv_first():
    out = subprocess.run(
        ["bash", "-c", ". ./env.sh && . ./env.sh && echo $ROS_PACKAGE_PATH && command -v python"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    assert out[0].split(":").count(str(ROOT)) == 1
    assert Path(out[1]) == ROOT / "build" / "venv" / "bin" / "python"


# Packages only the tools' extras bring (pyproject.toml); onnxruntime and openvino ([fast]) are
# optional for the runtime: a missing one is skipped when backends are timed.
EXTRAS_ONLY = {"typer", "tqdm", "matplotlib", "scipy", "rosbags", "onnx", "selenium", "cad_train"}
BLOCK = """
import importlib.abc, sys
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in {blocked!r}:
            raise ImportError(f"{{name}} is not installed (blocked: not in this install)")
sys.meta_path.insert(0, Block())
"""


def run_without(blocked: set[str], code: str) -> str:
    out = subprocess.run([str(ROOT / "build/venv/bin/python"), "-c", BLOCK.format(blocked=blocked) + code],
                         capture_output=True, text=True, cwd=ROOT)  # fmt: skip
    assert out.returncode == 0, out.stderr[-2000:]
    return out.stdout


def test_the_runtime_runs_without_the_tools_extras():
    """`pip install .` alone: the node's modules import, and the shipped model predicts."""
    code = (
        "import numpy as np, rospy, tf2_ros, cad_layer.ros.node\n"
        "from cad_layer import Mount\nfrom cad_layer.model import CADModel, SHIPPED_MODEL\n"
        "m = CADModel.load(SHIPPED_MODEL, backend='torchscript')\n"
        "points = np.array([[5, 0, -0.8, 0], [5, 0.1, 0.2, 0]], np.float32)\n"
        "print(m.infer([points], [np.eye(4)], Mount(0.8))[0].shape)"
    )
    rays = CADModel.load(SHIPPED_MODEL, backend="torchscript").grid.num_directions
    assert run_without(EXTRAS_ONLY, code).strip() == f"({rays},)"


TOOL_EXTRA = EXTRAS_ONLY - {"typer", "tqdm", "matplotlib", "rosbags", "cad_train"}  # [sim] and [label] bring these


def test_cad_sim_runs_with_its_extra_alone(tmp_path):
    code = (
        "import sys\nfrom cad_train.cli.sim import app\n"
        f"sys.argv = ['cad-sim', 'generate', '--scenario', 'street', '--frames', '2', '--out', {str(tmp_path)!r}]\n"
        "app()"
    )
    assert "wrote 2 frames" in run_without(TOOL_EXTRA, code)


def test_cad_label_imports_with_its_extra_alone():
    code = "import cad_train.cli.label, cad_train.label.frames, cad_train.label.server\nprint('ok')"
    assert run_without(TOOL_EXTRA, code).strip() == "ok"


# Every native function has one typed wrapper, and only it calls the function. The runtime's module
# holds no ray caster; the simulator's holds nothing else.
NATIVE_WRAPPERS = {
    "_native": {
        "_pillarize": "cad_layer/pillarize.py",
        "_pillar_stats": "cad_layer/pillarize.py",
        "_parse_pointcloud2": "cad_layer/pointcloud2.py",
        "_Grid": "cad_layer/grid.py",
    },
    "_raycast": {"_cast_rays": "cad_train/sim/raycast.py", "_HeightField": "cad_train/sim/raycast.py"},
}


@pytest.mark.parametrize("module", sorted(NATIVE_WRAPPERS))
def test_native_functions_are_called_only_from_their_wrappers(module):
    import cad_layer._native
    import cad_train.sim._raycast

    native = {"_native": cad_layer._native, "_raycast": cad_train.sim._raycast}[module]
    wrappers = NATIVE_WRAPPERS[module]
    assert {n for n in dir(native) if n.startswith("_") and not n.startswith("__")} == set(wrappers)
    for folder in ("cad_layer", "cad_train", "tests", "benchmarks", "tools"):
        for path in (ROOT / folder).rglob("*.py"):
            for name in re.findall(rf"{module}\.(_(?!_)\w+)", path.read_text()):
                assert str(path.relative_to(ROOT)) == wrappers[name], f"{path}: calls {module}.{name}"
