"""The README runs as printed: its Python example on the committed real scan; and its links and
the docs' lead to files and headings that exist."""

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
    from cad_layer.model import SHIPPED_MODEL, CADModel

    rays = CADModel.load(SHIPPED_MODEL, backend="torchscript").grid.num_directions  # 384 at the paper's grid
    assert re.fullmatch(rf"{rays} directions, median border \d+\.\d m, \d+% within 2 m", first), first
    assert re.fullmatch(r"\(\d+, 8\) \(\d+,\)", second), second


def _slug(heading: str) -> str:
    """GitHub's anchor of a markdown heading: lower case, punctuation dropped, spaces to hyphens."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def test_every_link_between_the_docs_leads_to_a_file_and_a_heading_there():
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    headings = {p: {_slug(h) for h in re.findall(r"^#+\s+(.*)$", p.read_text(), re.M)} for p in pages}
    broken = []
    for page in pages:
        for target, anchor in re.findall(r"\]\(([^)#\s]*?\.md)?(?:#([^)\s]+))?\)", page.read_text()):
            if not target and not anchor:
                continue
            path = (page.parent / target).resolve() if target else page
            if not path.exists():
                broken.append(f"{page.name}: {target}")
            elif anchor and path in headings and anchor not in headings[path]:
                broken.append(f"{page.name}: {target}#{anchor}")
    assert not broken, broken
