"""A wheel installed outside the repository, as a robot installs it, runs from any folder: its
commands find the presets, benchmark configs and shipped model inside the package, and the node
runs without catkin (`cad-costmap-node`)."""

import os
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from cad_train.common.ros_processes import handled_every_cloud, node, play, roscore, wait_for_diagnostics

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> Path:
    """A fresh virtual environment with the wheel in it. The locked dependencies come from this
    environment's site-packages through a .pth line, which (unlike a site folder) runs none of the
    .pth files there: the editable install's hook, which maps the packages to this checkout, stays out."""
    root = tmp_path_factory.mktemp("wheel")
    build = [sys.executable, "-m", "pip", "wheel", str(ROOT), "--no-deps", "--no-build-isolation", "-q",
             "-w", str(root / "wheels")]  # fmt: skip
    subprocess.run(build, check=True, timeout=1200, capture_output=True)
    (wheel,) = (root / "wheels").glob("cad_obstacle_layer-*.whl")
    env = root / "env"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", "--system-site-packages", str(env)], check=True)
    python = env / "bin" / "python"
    site = subprocess.run([python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                          check=True, capture_output=True, text=True).stdout.strip()  # fmt: skip
    Path(site, "locked_dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    subprocess.run([python, "-m", "pip", "install", "--no-deps", "-q", str(wheel)], check=True, timeout=300,
                   capture_output=True)  # fmt: skip
    return env


def without_checkout(env: dict) -> dict:
    """`env` with no PYTHONPATH entry that points into this checkout."""
    paths = [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p and not Path(p).resolve().is_relative_to(ROOT)]
    return dict(env, PYTHONPATH=os.pathsep.join(paths))


def run_from(env: Path, folder: Path, *command: str, timeout: float = 600) -> str:
    folder.mkdir(exist_ok=True)
    out = subprocess.run([str(env / "bin" / command[0]), *command[1:]], cwd=folder, capture_output=True, text=True,
                         timeout=timeout, env=without_checkout(os.environ))  # fmt: skip
    assert out.returncode == 0, f"{' '.join(command)}: {out.stderr[-3000:]}"
    return out.stdout


def test_the_wheel_is_what_runs(installed, tmp_path):
    code = "import cad_layer, cad_train.sim._raycast as r; from cad_layer.model import SHIPPED_MODEL as m; print("
    where = run_from(installed, tmp_path, "python", "-c", code + "cad_layer.__file__, r.__file__, m)")
    for path in where.split():
        assert path.startswith(str(installed)), path


def test_the_commands_run_from_any_folder_with_their_package_data(installed, tmp_path):
    elsewhere = tmp_path / "somewhere_else"
    run_from(installed, elsewhere, "cad-sim", "benchmark", "--out", "data", "--only", "train_street_1", "--max-frames",
             "6")  # fmt: skip
    assert len(list((elsewhere / "data/sequences/train_street_1/velodyne").glob("*.bin"))) == 6
    # the cpu preset (the default --config) from the package, one short epoch
    run_from(installed, elsewhere, "cad-train", "fit", "--data", "data", "--out", "run", "--epochs", "1",
             "--max-samples", "2")  # fmt: skip
    assert (elsewhere / "run/checkpoints/last.pt").is_file()
    run_from(installed, elsewhere, "cad-train", "export", "run/checkpoints/last.pt", "--out", "mine.pt")
    assert (elsewhere / "mine.pt").is_file()
    assert not (ROOT / "somewhere_else").exists() and list(elsewhere.iterdir())  # wrote where it ran, nowhere else


@pytest.mark.ros
def test_the_installed_node_serves_the_shipped_model(installed, tmp_path):
    run_from(installed, tmp_path, "cad-sim", "benchmark", "--out", "data", "--only", "val_street", "--max-frames",
             "8", "--bags")  # fmt: skip
    with roscore() as env:
        env = without_checkout(env)  # rospy from Debian's site folder, the rest from the wheel
        subprocess.run(["rosparam", "set", "use_sim_time", "true"], env=env, check=True)
        with node(env, tmp_path / "node.log", command=(str(installed / "bin" / "cad-costmap-node"),)):
            play(env, tmp_path / "data/bags/val_street.bag", rate=0.5)
            done = lambda m, v: int(v.get("received", 0)) >= 1 and handled_every_cloud(m, v)  # noqa: E731
            values = wait_for_diagnostics(env, done, 60, "every cloud handled")
    log = (tmp_path / "node.log").read_text()
    assert int(values["published"]) >= 1, log[-2000:]
    assert f"model {installed}" in log, log[-2000:]  # the shipped model inside the installed package
