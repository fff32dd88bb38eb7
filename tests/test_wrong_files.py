"""Every command refuses a wrong file in one line with exit status 2, naming the file and what it
expected: not a bag, a damaged bag, not a model, a checkpoint where a model is needed, a model
where a checkpoint is needed, a truncated file."""

import shutil
import subprocess
import sys

import pytest
import torch

from cad_layer.model import SHIPPED_MODEL
from tests.tiny import tiny_dataset

BIN = f"{sys.prefix}/bin"


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    root = tmp_path_factory.mktemp("wrong")
    folder = tiny_dataset(root / "data", frames=3, bag=root / "run.bag")
    (root / "notes.bag").write_text("these are my notes, not a recording\n")
    cut = (root / "run.bag").read_bytes()
    (root / "cut.bag").write_bytes(cut[: len(cut) // 2])
    (root / "fake.pt").write_bytes(b"PK\x03\x04 not really a zip")
    torch.save({"model": {}, "config": {}, "epoch": 0}, root / "checkpoint.pt")
    shutil.copyfile(SHIPPED_MODEL, root / "model.pt")
    return root, folder


def refused(args: list[str], expected: str) -> str:
    out = subprocess.run([f"{BIN}/{args[0]}", *args[1:]], capture_output=True, text=True, timeout=300)
    lines = out.stderr.strip().splitlines()
    assert out.returncode == 2, out.stderr[-2000:]
    assert "Traceback" not in out.stderr and len(lines) == 1, out.stderr[-2000:]
    assert expected in lines[0], lines[0]
    return lines[0]


@pytest.mark.parametrize(
    "command, bag, expected",
    [
        ("cad-label", "notes.bag", "not a ROS 1 bag"),
        ("cad-label", "cut.bag", "damaged ROS 1 bag"),
        ("cad-eval", "notes.bag", "not a ROS 1 bag"),
        ("cad-train", "notes.bag", "not a ROS 1 bag"),
    ],
)
def test_a_file_that_is_not_a_good_bag(files, tmp_path, command, bag, expected):
    root, _ = files
    path = str(root / bag)
    args = {
        "cad-label": ["cad-label", path, "--no-browser", "--port", "0"],
        "cad-eval": ["cad-eval", "bag", path, "--method", "height-band"],
        "cad-train": ["cad-train", "autolabel", path, "--out", str(tmp_path / "auto")],
    }[command]
    assert path in refused(args, expected)


def test_a_checkpoint_where_a_model_is_needed_says_how_to_export_it(files):
    root, folder = files
    line = refused(["cad-eval", "dataset", str(folder), "--method", str(root / "checkpoint.pt")], "export it first")
    assert "cad-train export" in line and "checkpoint.pt" in line


@pytest.mark.parametrize(
    "name, expected",
    [
        ("model.pt", "is an exported model, not a cad-train checkpoint"),
        ("fake.pt", "is not a cad-train checkpoint"),
        ("missing.pt", "no checkpoint at"),
    ],
)
def test_export_takes_only_a_training_checkpoint(files, tmp_path, name, expected):
    root, _ = files
    refused(["cad-train", "export", str(root / name), "--out", str(tmp_path / "out.pt")], expected)


def test_a_truncated_model_is_named(files):
    root, folder = files
    refused(["cad-eval", "dataset", str(folder), "--method", str(root / "fake.pt")], "is not a TorchScript CAD model")
