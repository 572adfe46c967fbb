"""The judge's grid in units, shards of it, and partial results merged into one run.

A *unit* is one recording scored with one detector and one model set: its combinations and
their equal-budget partners share the unit's pass over the scans; the first model set's unit
also runs the native combinations and the prior work, and with the first detector the
baselines and the budget sweep. Unit i of a run's units (recordings in config order, then
detectors, then model sets) belongs to shard ``K/N`` when ``i % N == K - 1``. Each unit's
result is written as ``partials/unit-<recording>-<detector>-<model>.json``; a whole run
writes all of them and merges them itself, a shard writes its own, and ``--merge DIR...`` merges the
partials of every shard of one config (all units, each once) into the tables and plots.
Partials keep exact floats (JSON ``repr``), so merged shards give the bytes of a whole run.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np

from lidarenh.errors import ConfigError, LidarEnhError

PARTIALS = "partials"
# config keys that may differ between the shards of one run
SHARD_KEYS = ("out", "shard", "workers", "merge", "device")


def parse_shard(shard: str | None) -> tuple[int, int] | None:
    """(K, N) of ``"K/N"`` (1 <= K <= N), or None for the whole grid."""
    if shard is None:
        return None
    try:
        k, n = (int(part) for part in str(shard).split("/"))
    except ValueError:
        k, n = 0, 0
    if not 1 <= k <= n:
        raise ConfigError(f"shard: expected K/N with 1 <= K <= N (e.g. 2/8), found {shard!r}")
    return k, n


def units(recordings: int, detectors: int, models: int,
          shard: tuple[int, int] | None) -> list[tuple[int, int, int]]:
    """(recording, detector, model set) indices of the units this run scores."""
    grid = [(r, d, m) for r in range(recordings) for d in range(detectors) for m in range(models)]
    if shard is None:
        return grid
    k, n = shard
    return [unit for i, unit in enumerate(grid) if i % n == k - 1]


def _plain(value):
    """numpy scalars and arrays as JSON values."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def write_partial(folder: Path, unit: tuple[int, int, int], result: dict) -> dict:
    """Write one unit's result under folder/partials/ and return it as read back (the exact
    values a merge of shards sees, so a whole run and merged shards agree)."""
    path = folder / PARTIALS / f"unit-{unit[0]:04d}-{unit[1]:02d}-{unit[2]:02d}.json"
    path.parent.mkdir(exist_ok=True)
    text = json.dumps({"unit": list(unit), "result": result}, default=_plain)
    path.write_text(text)
    return json.loads(text)["result"]


def job_config(config: dict) -> dict:
    """The part of a run's config that every shard of it shares."""
    return {k: v for k, v in config.items() if k not in SHARD_KEYS}


def read_shards(folders: list[str]) -> tuple[dict, dict[tuple[int, int, int], dict]]:
    """(the shards' shared config, unit -> result) of the partial results in `folders`.

    Raises LidarEnhError (one sentence) when a folder is not a results folder, the folders
    come from different configs, a unit appears twice or the grid is not complete.
    """
    import yaml

    config, found = None, {}
    for folder in map(Path, folders):
        if not (folder / "config.yaml").is_file() or not (folder / PARTIALS).is_dir():
            raise LidarEnhError(f"{folder}: expected a results folder of eval/odometry.py with "
                                f"config.yaml and {PARTIALS}/, found none")
        mine = yaml.safe_load((folder / "config.yaml").read_text())
        if config is None:
            config = mine
        elif job_config(mine) != job_config(config):
            raise LidarEnhError(f"{folder}: expected the config of the other shards (only "
                                f"{', '.join(SHARD_KEYS)} may differ), found another one")
        for path in sorted((folder / PARTIALS).glob("unit-*.json")):
            doc = json.loads(path.read_text())
            unit = tuple(doc["unit"])
            if unit in found:
                raise LidarEnhError(f"{path}: unit {unit} is also in another shard")
            found[unit] = doc["result"]
    detectors = len(config.get("detectors") or [None])
    want = units(len(config["recordings"]), detectors, len(config["models"]), None)
    missing = [u for u in want if u not in found]
    if missing:
        raise LidarEnhError(f"{', '.join(folders)}: expected every unit of the grid, missing "
                            f"(recording, detector, model set) {missing}")
    return job_config(config), found


def copy_trajectories(folders: list[str], into: Path) -> None:
    """Each shard's trajectory folders copied into the merged results folder."""
    for folder in map(Path, folders):
        for item in sorted(folder.iterdir()):
            if item.is_dir() and item.name != PARTIALS:
                shutil.copytree(item, into / item.name, dirs_exist_ok=True)
