"""The README's Python example runs as printed, from the repository root, on the committed real scan."""

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_the_readme_python_example_runs_and_prints_the_border():
    text = (ROOT / "README.md").read_text()
    examples = re.findall(r"```python\n(.*?)```", text, re.S)
    example = next(e for e in examples if "CADModel.load" in e)
    out = subprocess.run([sys.executable, "-c", example], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    first, second = out.stdout.strip().splitlines()
    assert re.fullmatch(r"192 directions, median border \d+\.\d m, \d+% within 2 m", first), first
    assert re.fullmatch(r"\(\d+, 8\) \(\d+,\)", second), second
