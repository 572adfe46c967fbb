"""File names and contents shared by the readers: natural ordering (2.pcd before 10.pcd)
and the sha256 of a file's bytes."""

from __future__ import annotations

import hashlib
import re
from pathlib import Path

from lidarenh.errors import ConfigError

_DIGITS = re.compile(r"(\d+)")


def sha256_file(path: str | Path) -> str:
    """Hex sha256 of a file's bytes, read in 1 MiB blocks."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def natural_key(path: str | Path) -> tuple:
    """Sort key that orders embedded numbers by value: ``0, 1, 2, ..., 10`` not ``0, 1, 10, 2``."""
    name = Path(path).name
    return tuple(int(part) if part.isdigit() else part.lower() for part in _DIGITS.split(name))


def natural_sorted(paths) -> list[Path]:
    """`paths` as a list of Path, naturally sorted by file name."""
    return sorted((Path(p) for p in paths), key=natural_key)


def split_query(spec: str | Path) -> tuple[Path, dict[str, str]]:
    """``"dataset?seq=00"`` -> (Path("dataset"), {"seq": "00"}); a path without a query, or
    one that exists as written (a "?" in a real name), comes back with no options.

    The query form lets one string name a source and its reader options where only a path
    fits (a command-line argument, a ``data.sources`` entry): ``key=value`` pairs after the
    last ``?``, joined by ``&``.
    """
    text = str(spec)
    base, sep, query = text.rpartition("?")
    if not sep or Path(text).exists():
        return Path(text), {}
    options = {}
    for item in query.split("&"):
        key, eq, value = item.partition("=")
        if not eq or not key.strip():
            raise ConfigError(f"{text}: expected PATH?KEY=VALUE&KEY=VALUE, found {item!r}")
        options[key.strip()] = value.strip()
    return Path(base), options
