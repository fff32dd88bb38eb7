"""The project as a user meets it: one version, a ROS package that rospack finds, a venv rosrun can skip."""

import re
import subprocess
from importlib.metadata import version
from pathlib import Path

import pytest

import cad_layer
import cad_train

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


def test_rospy_and_torch_import_together_in_the_venv():
    code = "import rospy, rosbag, tf2_ros, torch, numpy, cad_layer; print(torch.__version__)"
    out = subprocess.run([str(ROOT / "build/venv/bin/python"), "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.startswith("2.")
