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

A training run (:class:`lidarenh.data.datamodule.LidarImageDataModule`) applies a hold-out
only to the recordings it has (:func:`present_names`: a config's hold-out of a recording the
run lacks is left out, with one line), and when the hold-out and ``val_fraction`` leave it no
validation scan it holds out the last ones of each recording itself (:func:`tail_holdout`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Sequence

from lidarenh.errors import ConfigError

# recording name -> scan indices, or None for every scan
Holdout = dict[str, list[int] | None]
_BLOCK = re.compile(r"^\s*(\d+)\s*-\s*(\d+)\s*$")  # "250-299": first and last scan
# scans a run without validation data holds out of each recording (its last usable ones)
AUTO_VAL_SCANS = 2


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


def present_names(
    mapping: dict, recordings: Sequence[Iterable[str]], what: str = "hold-out"
) -> tuple[dict, str]:
    """(the entries of `mapping`, keyed by recording name, that name one of `recordings`
    (each a set of names), one line naming the keys left out or "" when none is).

    For a shipped config run on the user's own recording: its hold-out (or source weights,
    `what`) of recordings the run does not have are left out, not an error."""
    named = [set(names) for names in recordings]
    kept = {k: v for k, v in mapping.items() if any(k in names for names in named)}
    absent = [repr(k) for k in mapping if k not in kept]
    if not absent:
        return kept, ""
    have = ", ".join(sorted(short_name(names) for names in recordings))
    return kept, f"{what} {', '.join(absent)} left out: not among this run's recordings ({have})"


def tail_holdout(recordings: Sequence[tuple[Iterable[str], list[str], Iterable[int]]]) -> str:
    """Validation scans for a split that has none; "" when it has some.

    `recordings`: (names, per-scan labels, empty scans) each. Without a "val" label on a
    non-empty scan, the last ``min(AUTO_VAL_SCANS, usable // 2)`` usable (non-empty) scans of
    each recording are labelled "val" in place (never more than half of a recording, none of
    one with a single usable scan), and the line returned names them; when no recording has
    two usable scans, the line says that the run has no validation and how to give it some.

    The last scans, as with ``val_fraction``: a contiguous tail leaks less than a random
    pick, though the scans next to it still train (hold out a block or a whole recording for
    a score on scans far from every training one).
    """
    recs = [(list(names), labels, set(empty)) for names, labels, empty in recordings]
    if any(label == "val" for _, labels, empty in recs for i, label in enumerate(labels)
           if i not in empty):
        return ""
    chosen = []
    for names, labels, empty in recs:
        usable = [i for i in range(len(labels)) if i not in empty]
        picks = usable[len(usable) - min(AUTO_VAL_SCANS, len(usable) // 2):]
        for i in picks:
            labels[i] = "val"
        if picks:
            chosen.append(f"{short_name(names)}:{','.join(map(str, picks))}")
    if not chosen:
        return ("no validation scans: no recording has two usable scans, so this run trains "
                "without validation (no val/* metrics, no best checkpoint); hold out a whole "
                "recording with --data.holdout='[NAME]' or add a recording")
    return (f"no validation scans in the hold-out or val_fraction: holding out "
            f"{' '.join(chosen)} (the last of each recording; --data.holdout chooses others)")


def short_name(names: Iterable[str]) -> str:
    """The shortest name of a recording (its stem, ``os1-128-city-3scans``), for messages."""
    return min(names, key=len)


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
        held = {name: holdout[name] for name in sorted(names) if name in holdout}
        if any(h is None for h in held.values()):
            splits.append(["val"] * n)
            continue
        for name, indices in held.items():  # the name as the hold-out wrote it
            for i in indices:
                if not -n <= i < n:
                    raise ConfigError(f"hold-out {name}:{i}: the recording has {n} scans")
                labels[i] = "val"
        tail = math.floor(val_fraction * n + 0.5)  # rounded half up
        for i in range(n - tail, n):
            labels[i] = "val"
        splits.append(labels)
    return splits
