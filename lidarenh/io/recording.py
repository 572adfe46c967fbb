"""The `Recording` protocol every reader implements: `len(rec)`, `rec[i] -> LidarFrame`."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Protocol, runtime_checkable

from lidarenh.errors import LidarEnhError
from lidarenh.io.frame import LidarFrame
from lidarenh.io.trajectory import Trajectory
from lidarenh.sensor.geometry import SensorGeometry


@runtime_checkable
class Recording(Protocol):
    """A sequence of scans from one source.

    Attributes:
        path: the file or folder it was opened from.
        geometry: the sensor geometry (from metadata, model table or estimated).
        ground_truth: poses of the sensor, or None when the source has none.
    """

    path: Path
    geometry: SensorGeometry
    ground_truth: Trajectory | None

    def __len__(self) -> int: ...

    def __getitem__(self, index: int) -> LidarFrame: ...

    def __iter__(self) -> Iterator[LidarFrame]: ...

    def describe(self) -> dict:
        """Facts for `lidarenh info`: format, layout, topics, channels present/absent, stagger."""
        ...


def read_or_skip(rec, index: int):
    """``rec[index]``, or None when the scan does not read or cannot become an image and the
    recording can leave scans out (a folder of clouds: one warning naming the file and the
    reason, the scan listed in ``rec.skipped``); other recordings raise as before."""
    try:
        return rec[index]
    except LidarEnhError as exc:
        if not callable(getattr(rec, "skip", None)):
            raise
        rec.skip(index, str(exc))
        return None
