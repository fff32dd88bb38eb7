"""Writes requirements/lock.txt: every Python package `make setup` installs, at one exact version, with
the reason it is there ("# via"). Resolved by pip-tools (pip's own resolver, with this machine's pip
configuration: torch's CPU build comes from its wheel folder). Run it after changing a range in
pyproject.toml or requirements/tools.in, and commit both:

    make lock              keep every pin that still fits, resolve only what changed
    make lock UPGRADE=1    take the newest versions the ranges allow

ROS 1's own Python packages come from Debian (tools/setup.sh), not from the lock: PyPI's rospkg does
not find Debian's ROS packages (`rosversion roslaunch` fails, and roscore with it). They, and what
only they need, are left out and named in the lock's header. tests/test_lock.py (make check-lock)
fails while the lock and pyproject.toml disagree.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LOCK = ROOT / "requirements" / "lock.txt"
FROM_DEBIAN = ("rospkg", "catkin-pkg")  # python3-rospkg, python3-catkin-pkg
HEADER = "# from Debian with ROS 1, not locked: "
PIN = re.compile(r"^([A-Za-z0-9][A-Za-z0-9._-]*)==")


def blocks(text: str) -> tuple[list[str], list[tuple[str, list[str], list[str]]]]:
    """(the header lines, [(name, its lines, its reasons)]) of a pip-compile output."""
    header, entries = [], []
    for line in text.splitlines():
        match = PIN.match(line)
        if match:
            entries.append((match[1].lower(), [line], []))
        elif entries and line.startswith("    #"):
            entries[-1][1].append(line)
            reason = line.strip().lstrip("#").strip().removeprefix("via").strip().lstrip("-").strip()
            if reason:
                entries[-1][2].append(reason)
        elif not entries:
            header.append(line)
        else:  # a comment of pip-compile's own between entries ("unsafe packages")
            entries.append(("", [line], []))
    return header, entries


def without(text: str, dropped: tuple[str, ...]) -> str:
    """The lock without `dropped` and what only they (or other dropped packages) need."""
    header, entries = blocks(text)
    gone = set(dropped)
    changed = True
    while changed:
        changed = False
        for name, _, reasons in entries:
            if name and name not in gone and reasons and all(r in gone for r in reasons):
                gone.add(name)
                changed = True
    kept = []
    for name, lines, reasons in entries:
        if name in gone:
            continue
        left = [r for r in reasons if r not in gone]
        if name and left != reasons:  # rewrite the reasons without the dropped ones
            lines = [lines[0]] + (
                [f"    # via {left[0]}"] if len(left) == 1 else ["    # via", *(f"    #   {r}" for r in left)]
            )
        kept += lines
    note = [f"{HEADER}{', '.join(sorted(gone))}"]
    return "\n".join(header[:-1] + note + header[-1:] + kept) + "\n"


def main() -> int:
    python = Path(os.environ.get("PY", ROOT / "build/venv/bin/python"))
    if not python.exists():
        print(f"lock: no {python}; run make setup first", file=sys.stderr)
        return 1
    upgrade = ["--upgrade"] if os.environ.get("UPGRADE") == "1" else []
    # The extras one by one: [all] names the project itself, which must not be pinned as a local path.
    extras = [arg for extra in ("fast", "sim", "label", "train", "test") for arg in ("--extra", extra)]
    command = [str(python), "-m", "piptools", "compile", "--quiet", *upgrade, *extras, "--strip-extras",
               "--allow-unsafe", "--no-emit-index-url", "--no-emit-find-links", "--no-emit-trusted-host",
               "--output-file", str(LOCK.relative_to(ROOT)), "pyproject.toml", "requirements/tools.in"]  # fmt: skip
    subprocess.run(command, cwd=ROOT, check=True)  # it keeps the pins of the lock it overwrites
    LOCK.write_text(without(LOCK.read_text(), FROM_DEBIAN))
    print(f"lock: {LOCK.relative_to(ROOT)} ({LOCK.read_text().count('==')} pins)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
