"""The one progress-bar helper: tqdm on a terminal, quiet lines in logs and CI."""

from __future__ import annotations

import sys
from collections.abc import Iterable, Iterator
from typing import TypeVar

from tqdm import tqdm

T = TypeVar("T")


def progress(items: Iterable[T], description: str, total: int | None = None) -> Iterator[T]:
    return iter(
        tqdm(
            items,
            desc=description,
            total=total,
            unit="frame",
            dynamic_ncols=True,
            disable=None if sys.stderr.isatty() else True,
        )
    )
