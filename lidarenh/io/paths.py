"""File-name ordering shared by the folder readers: 2.pcd before 10.pcd."""

from __future__ import annotations

import re
from pathlib import Path

_DIGITS = re.compile(r"(\d+)")


def natural_key(path: str | Path) -> tuple:
    """Sort key that orders embedded numbers by value: ``0, 1, 2, ..., 10`` not ``0, 1, 10, 2``."""
    name = Path(path).name
    return tuple(int(part) if part.isdigit() else part.lower() for part in _DIGITS.split(name))


def natural_sorted(paths) -> list[Path]:
    """`paths` as a list of Path, naturally sorted by file name."""
    return sorted((Path(p) for p in paths), key=natural_key)
