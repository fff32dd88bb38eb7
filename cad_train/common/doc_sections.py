"""Sections of docs/results.md that one command each writes, between two HTML comment markers.

`cad-eval report` rewrites the rest of the file and keeps every marked section; `cad-eval
report-real`, `cad-nav table` and tools/semi_adaptation.py replace only their own.
"""

from __future__ import annotations

import re
from pathlib import Path

SECTIONS = ("real-sensors", "navigation", "adaptation")  # in the order a fresh document gets them


def markers(name: str) -> tuple[str, str]:
    return f"<!-- {name}:begin -->", f"<!-- {name}:end -->"


def _pattern(name: str) -> re.Pattern:
    begin, end = markers(name)
    return re.compile(re.escape(begin) + r".*?" + re.escape(end), re.S)


def replace_section(document: str, name: str, text: str, at_end: bool = False) -> str:
    """The document with section `name` replaced by `text` (markers included); where it has none,
    `text` goes after the title, or at the end with `at_end`."""
    pattern = _pattern(name)
    if pattern.search(document):
        return pattern.sub(lambda _: text, document)
    if at_end:
        return f"{document.rstrip()}\n\n{text}\n"
    title, _, rest = document.partition("\n")
    return f"{title}\n\n{text}\n{rest}"


def kept_section(path: Path, name: str) -> str | None:
    """Section `name` of an existing file, markers included."""
    if not path.exists():
        return None
    found = _pattern(name).search(path.read_text())
    return found.group(0) if found else None


def keep_sections(text: str, old: Path) -> str:
    """`text` with every marked section of the old file put back."""
    for name in SECTIONS:
        kept = kept_section(old, name)
        if kept:
            text = replace_section(text, name, kept, at_end=name != SECTIONS[0])
    return text
