"""The `Recording` protocol every reader implements: `len(rec)`, `rec[i] -> LidarFrame`."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Protocol, runtime_checkable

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
