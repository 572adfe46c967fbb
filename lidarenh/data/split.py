"""Train / validation split of prepared scans: explicit hold-outs plus a tail fraction.

A hold-out names a recording and, optionally, scans of it:

* ``"os1-128-city-3scans.bag:2"`` — scan 2 of that recording;
* ``"os0-128-lab-2scans:0,1"`` — scans 0 and 1 (a bare number continues the previous name);
  the dict form ``{"os0-128-lab-2scans": [0, 1]}`` says the same;
* ``"tiers-os0-128-signal-png:250-299"`` — a contiguous block, scans 250 to 299 inclusive
  (``{"tiers-os0-128-signal-png": "250-299"}`` in the dict form);
* ``"nuscenes"`` — the whole recording (split by recording).

A recording is named by its file or folder name, with or without suffix, or by its id in the
store. ``val_fraction`` then moves the LAST ``fraction * N`` scans (rounded half up) of every
recording that is not entirely held out into validation: neighbouring scans are
near-duplicates, so a contiguous tail leaks less than a random pick.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Sequence

from lidarenh.errors import ConfigError

# recording name -> scan indices, or None for every scan
Holdout = dict[str, list[int] | None]
_BLOCK = re.compile(r"^\s*(\d+)\s*-\s*(\d+)\s*$")  # "250-299": first and last scan


def parse_holdout(spec: str | Sequence[str] | dict | None) -> Holdout:
    """Normalise a hold-out: ``"a:1,b:2"``, ``["a:1", "b"]`` or ``{"a": [1], "b": None}``."""
    if spec is None or spec == "" or spec == [] or spec == {}:
        return {}
    if isinstance(spec, dict):
        out: Holdout = {}
        for name, idx in spec.items():
            if idx is None or idx == "all":
                out[str(name)] = None
            elif isinstance(idx, int):
                out[str(name)] = [idx]
            elif isinstance(idx, str):
                out[str(name)] = _indices(name, idx)
            else:
                out[str(name)] = sorted({i for v in idx for i in _indices(name, v)})
        return out
    items = spec.split(",") if isinstance(spec, str) else list(spec)
    out = {}
    previous = ""
    for item in items:
        item = str(item).strip()
        name, sep, idx = item.rpartition(":")
        if not sep and (item.isdigit() or _BLOCK.match(item)) and previous:
            name, idx = previous, item
        elif not sep or not (idx.strip().lstrip("-").isdigit() or _BLOCK.match(idx)):
            name, idx = item, ""
        previous = name
        if not name:
            raise ConfigError(f"hold-out {item!r}: expected NAME or NAME:INDEX")
        if idx == "":
            out[name] = None
        elif out.get(name, []) is not None:
            out[name] = sorted({*out.get(name, []), *_indices(name, idx)})
    return out


def _indices(name: object, value: object) -> list[int]:
    """Scan indices of one hold-out value: an integer, or a block ``"250-299"`` (inclusive)."""
    block = _BLOCK.match(str(value))
    if block is None:
        return [_index(name, value)]
    first, last = int(block[1]), int(block[2])
    if last < first:
        raise ConfigError(f"hold-out {name}:{value}: expected FIRST-LAST with FIRST <= LAST")
    return list(range(first, last + 1))


def _index(name: object, value: object) -> int:
    try:
        return int(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ConfigError(f"hold-out {name}: scan index {value!r} is not an integer") from None


def check_names(
    holdout: Holdout | dict, recordings: Sequence[Iterable[str]], what: str = "hold-out"
) -> None:
    """Raise ConfigError when a key of `holdout` (or of another mapping keyed by recording
    name, `what` in the message) names none of the `recordings` (each a set of names)."""
    named = [set(names) for names in recordings]
    known = sorted({name for names in named for name in names})
    for name in holdout:
        if not any(name in names for names in named):
            raise ConfigError(f"{what} {name!r} names no recording; known: {', '.join(known)}")


def assign_split(
    recordings: Sequence[tuple[Iterable[str], int]],
    holdout: Holdout,
    val_fraction: float = 0.0,
) -> list[list[str]]:
    """Per-scan ``"train"`` / ``"val"`` labels.

    Args:
        recordings: for each recording, (names it answers to, number of scans).
        holdout: from :func:`parse_holdout`.
        val_fraction: in [0, 1): tail fraction of each remaining recording for validation.

    Returns:
        One list of labels per recording, one label per scan.

    Raises:
        ConfigError: a hold-out names no recording, or a scan index out of range.
    """
    if not 0.0 <= val_fraction < 1.0:
        raise ConfigError(f"val_fraction must be in [0, 1), found {val_fraction}")
    named = [(set(names), n) for names, n in recordings]
    check_names(holdout, [names for names, _ in named])
    splits = []
    for names, n in named:
        labels = ["train"] * n
        held = [holdout[name] for name in names if name in holdout]
        if any(h is None for h in held):
            splits.append(["val"] * n)
            continue
        for indices in held:
            for i in indices:
                if not -n <= i < n:
                    raise ConfigError(
                        f"hold-out {sorted(names)[0]}:{i}: the recording has {n} scans"
                    )
                labels[i] = "val"
        tail = math.floor(val_fraction * n + 0.5)  # rounded half up
        for i in range(n - tail, n):
            labels[i] = "val"
        splits.append(labels)
    return splits
