"""Damaged copies of a model file, as a partial copy or a bad disk leaves them."""

import zipfile
from pathlib import Path


def damaged_copy(model: Path, out: Path, how: str) -> tuple[Path, str]:
    """`how`: truncated (the first half), damaged (64 bytes of the largest tensor overwritten with
    0xff, NaN as float32: torch.jit.load alone accepts it) or empty. Returns the file and, for
    damaged, the name of the entry that was hit."""
    data = bytearray(model.read_bytes())
    entry = ""
    if how == "truncated":
        data = data[: len(data) // 2]
    elif how == "empty":
        data = bytearray()
    elif how == "damaged":
        with zipfile.ZipFile(model) as archive:
            weights = max(archive.infolist(), key=lambda info: info.file_size)
        middle = weights.header_offset + 100 + weights.file_size // 2  # inside its bytes, past the local header
        data[middle : middle + 64] = b"\xff" * 64
        entry = weights.filename
    else:
        raise ValueError(f"how must be truncated, damaged or empty, got {how!r}")
    out.write_bytes(bytes(data))
    return out, entry
