"""Manifest of a prepared store: what each recording folder holds and where it came from."""

from __future__ import annotations

from dataclasses import dataclass, field

from lidarenh.sensor.geometry import SensorGeometry

STORE_FORMAT = 1
MANIFEST = "manifest.json"


@dataclass(frozen=True)
class ScanRef:
    """One scan of a prepared store: recording id and scan index."""

    recording: str
    index: int


@dataclass
class StoredRecording:
    """Manifest entry of one recording.

    Attributes:
        id: folder name inside the store, e.g. ``"00-os1-128-city-3scans"``.
        source: absolute path the frames were read from.
        names: names a hold-out may use (file name, stem, id).
        shape: (N, H, W).
        channels: channels stored, canonical order; `absent` the ones the recording lacks.
        split: per-scan ``"train"`` / ``"val"``.
        stamps_ns: per-scan stamps.
        empty: scans without a single return, or whose files do not read, kept as
            all-invalid so scan numbers stay those of the recording, and left out of both
            splits (their split label is "empty").
        geometry: plain dict of the SensorGeometry (see :meth:`SensorGeometry.to_dict`).
    """

    id: str
    source: str
    names: list[str]
    shape: tuple[int, int, int]
    channels: list[str]
    absent: list[str]
    split: list[str]
    stamps_ns: list[int]
    geometry: dict
    fingerprint: dict
    empty: list[int] = field(default_factory=list)

    @property
    def sensor(self) -> SensorGeometry:
        return SensorGeometry.from_dict(self.geometry)

    def to_dict(self) -> dict:
        return {**self.__dict__, "shape": list(self.shape)}

    @classmethod
    def from_dict(cls, d: dict) -> StoredRecording:
        return cls(**{**d, "shape": tuple(d["shape"])})
