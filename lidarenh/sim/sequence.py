"""`simulate_sequence`: a whole simulated recording written as a ROS bag plus a TUM file."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

from lidarenh.errors import ConfigError
from lidarenh.io.atomic import clean_stale, remove, staging_dir, swap_into_place
from lidarenh.io.bags.write import GT_NAME, LAYOUTS, BagWriter
from lidarenh.io.trajectory import Trajectory, write_tum
from lidarenh.sensor.geometry import SensorGeometry
from lidarenh.sim.geometry import sim_geometry
from lidarenh.sim.scan import SimScan
from lidarenh.sim.scenes import SCENES
from lidarenh.sim.stream import simulate_scans

GT_TOPIC = f"/vrpn_client_node/{GT_NAME}/pose"


def tum_path(out: Path) -> Path:
    """Where the TUM ground truth goes beside bag `out`: x.bag -> x.tum, folder -> folder.tum."""
    out = Path(out)
    return out.with_suffix(".tum") if out.suffix == ".bag" else out.parent / f"{out.name}.tum"


def layout_for(out: Path | str, layout: str | None) -> str:
    """`layout`, or when None the one the name asks for: a .bag file is ROS1 (tiers), else a
    ROS2 folder (ouster-ros)."""
    if layout is not None:
        return layout
    return "tiers" if Path(out).suffix == ".bag" else "ouster-ros"


def check_arguments(scene: str, scans: int, layout: str | None, out: Path, overwrite: bool,
                    near_field_m: float = 0.0) -> None:
    """Raise ConfigError (one sentence) for a bad scene, scan count, layout, near field or
    output path."""
    out = Path(out)
    layout = layout_for(out, layout)
    if scene not in SCENES:
        raise ConfigError(f"unknown scene {scene!r}: expected one of {', '.join(SCENES)}")
    if not isinstance(scans, (int, np.integer)) or scans <= 0:
        raise ConfigError(f"--scans: expected a positive number of scans, found {scans}")
    if not (np.isfinite(near_field_m) and near_field_m >= 0):
        raise ConfigError(f"--near-field-m: expected a range >= 0 m, found {near_field_m}")
    if layout not in LAYOUTS:
        raise ConfigError(f"unknown layout {layout!r}: expected one of {', '.join(LAYOUTS)}")
    if layout == "tiers" and out.suffix != ".bag":
        raise ConfigError(
            f"{out}: expected a .bag file name for the ROS1 tiers layout, found "
            f"suffix {out.suffix or 'none'}"
        )
    if layout == "ouster-ros" and out.suffix == ".bag":
        raise ConfigError(
            f"{out}: expected a folder name for the ROS2 ouster-ros layout, found a .bag file name"
        )
    for p in (out, tum_path(out)):
        clean_stale(p)  # leftovers of a killed run; an output it had moved aside comes back
    if not overwrite:
        for p in (out, tum_path(out)):
            if p.exists():
                raise ConfigError(
                    f"{p}: expected a new output path, found an existing one "
                    "(pass overwrite / --overwrite to replace it)"
                )


def simulate_sequence(
    scene: str,
    scans: int,
    *,
    sensor: str = "os0-128",
    out: Path | str,
    layout: str | None = "ouster-ros",
    seed: int = 0,
    columns: int = 1024,
    frequency_hz: float = 10.0,
    overwrite: bool = False,
    progress: Callable[[int, int], None] | None = None,
    workers: int | None = None,
    near_field_m: float = 0.0,
) -> Path:
    """Simulate `scans` sweeps of `sensor` moving through `scene` and write them as a bag.

    Args:
        scene: one of :data:`lidarenh.sim.scenes.SCENES`.
        scans: number of scans (> 0).
        sensor: Ouster model, e.g. ``"os0-128"``, ``"os1-64"``.
        out: the .bag file (layout ``"tiers"``, ROS1) or bag folder (``"ouster-ros"``, ROS2).
        layout: ``"ouster-ros"``, ``"tiers"``, or None to pick it from `out` (.bag -> tiers).
        seed: the scene layout and all sensor noise follow from it: same seed, same bytes.
        columns, frequency_hz: lidar mode (512/1024/2048 x 10/20).
        overwrite: replace an existing `out` (and its TUM file).
        progress: called as ``progress(done, total)`` after each scan.
        workers: processes simulating scans while this one writes the bag (None: two where
            there are two cores; the bytes do not depend on it).
        near_field_m: the signal stops growing as 1/range^2 closer than this (m; 0, the
            default: the inverse-square law at every range, as before).

    Returns:
        `out`. Ground truth (sensor pose at each scan's first column) is in the bag on
        ``/vrpn_client_node/lidarenh_sim/pose`` and in the TUM file :func:`tum_path` (out).
        Built in a ``NAME.tmp-<pid>-XXXX`` sibling and swapped in when complete
        (lidarenh.io.atomic): a killed run leaves the previous `out` and TUM file as they
        were, and the next run removes its leftovers.
    """
    out = Path(out)
    layout = layout_for(out, layout)
    check_arguments(scene, scans, layout, out, overwrite, near_field_m)
    geometry = sim_geometry(sensor, columns, frequency_hz)
    stream = simulate_scans(
        scene,
        scans,
        sensor=sensor,
        seed=seed,
        columns=columns,
        frequency_hz=frequency_hz,
        workers=workers,
        near_field_m=near_field_m,
    )
    staging = staging_dir(out)  # NAME.tmp-<pid>-XXXX: the next run removes it after a kill
    try:
        bag, tum = staging / out.name, staging / tum_path(out).name
        write_sequence(stream, bag, tum, layout, geometry, scans, progress)
        # each swap keeps the old output until the new one is whole; the bag goes last, so
        # a bag at `out` (the training cache's test for a finished sequence) has its TUM file
        swap_into_place(tum, tum_path(out))
        swap_into_place(bag, out)
    finally:
        stream.close()  # stops the worker processes if writing failed or was interrupted
        remove(staging)
    return out


def write_sequence(
    stream: Iterator[tuple[int, SimScan, SensorGeometry]],
    bag: Path,
    tum: Path,
    layout: str,
    geometry: SensorGeometry,
    scans: int,
    progress: Callable[[int, int], None] | None = None,
) -> None:
    """Write the scans of `stream` (:func:`simulate_scans`) as bag `bag` in `layout`, with
    their poses (sensor pose at each scan's first column, metres) in the bag and TUM `tum`."""
    stamps, poses = [], []
    with BagWriter(bag, layout, geometry) as writer:
        for i, (stamp, scan, _) in enumerate(stream):
            writer.write_scan(stamp, scan.as_fields(), scan.pose)
            stamps.append(stamp)
            poses.append(scan.pose)
            if progress is not None:
                progress(i + 1, scans)
    write_tum(Trajectory(np.array(stamps), np.array(poses), GT_TOPIC), tum)
