"""The progress bar of the downstream score's per-frame loops (one line per worker)."""

from __future__ import annotations

from collections.abc import Iterable

from tqdm.auto import tqdm


def progress(iterable: Iterable, total: int | None, desc: str, position: int) -> Iterable:
    """`iterable` wrapped in a bar that clears itself; `position` is the worker's line."""
    return tqdm(
        iterable, total=total, desc=desc, position=position, leave=False, dynamic_ncols=True
    )
