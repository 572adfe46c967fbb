"""Ouster ``.pcap`` (+ metadata JSON) and ``.osf`` recordings, decoded by ouster-sdk.

ouster-sdk (the ``ouster`` extra) only decodes packets into staggered channel images; the
destaggering, the xyz and the projection use lidarenh's own :class:`SensorGeometry`, built from
the same metadata JSON, so a frame read here agrees pixel for pixel with one read from a bag.

Rules a user can rely on:

* Metadata of a pcap: ``metadata=`` when given, else ``<stem>.json`` beside the pcap, else the
  longest ``<prefix>.json`` beside it whose name starts the pcap's name up to a ``_``, ``-`` or
  ``.`` (``OS-1-128_v2.3.0_1024x10.json`` for ``OS-1-128_v2.3.0_1024x10_lb_n3.pcap``). An
  ``.osf`` carries its own metadata; ``metadata=`` replaces it for the geometry.
* The "source cloud" of a pcap/osf scan is the destaggered H x W grid itself:
  ``point_index[r, c] = r * W + c`` where there is a return, i.e. an index into
  ``frame.xyz.reshape(-1, 3)``; ``frame.points`` is None.
* Incomplete scans (columns of the column window missing: a recording that starts or stops
  mid-revolution, dropped packets) are skipped; ``describe()`` says how many.
* Dual-return profiles: only the first (strongest) return is read.
* ``stamp_ns`` is the earliest column timestamp of the scan, in the sensor's clock (the stamp
  ouster drivers put on the scan's messages); ``timestamps[m]`` is column m's time after it.
* Ground truth: ``<stem>_poses_kitti.txt`` beside the recording, one KITTI 3x4 pose per
  complete scan, stamped with the scans' ``stamp_ns``.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np

from lidarenh.errors import fail
from lidarenh.io.frame import LidarFrame
from lidarenh.io.ouster.sdk import (
    column_seconds,
    embedded_osf_metadata,
    import_sdk,
    open_frame_source,
    scan_stamp_ns,
)
from lidarenh.io.trajectory import Trajectory, read_trajectory
from lidarenh.sensor.geometry import SensorGeometry
from lidarenh.sensor.metadata import parse_metadata

SUFFIXES = (".pcap", ".osf")
# lidarenh channel -> ouster-sdk field of the first return
CHANNEL_FIELDS = {"signal": "SIGNAL", "near_ir": "NEAR_IR", "reflectivity": "REFLECTIVITY"}
POSES_SUFFIX = "_poses_kitti.txt"


def open_ouster(path: str | Path, *, metadata: str | Path | None = None) -> OusterRecording:
    """Open an Ouster ``.pcap`` (with its metadata JSON) or ``.osf`` recording.

    Args:
        path: the .pcap or .osf file.
        metadata: the sensor metadata JSON file; for a pcap, found beside it when omitted (see
            the module docstring); for an osf, overrides the embedded metadata.

    Raises:
        LidarEnhError: ouster-sdk missing, no such file, no metadata for a pcap, a corrupt or
            truncated file, or no complete scan in it.
    """
    path = Path(path)
    if not path.is_file():
        raise fail(path, "an Ouster .pcap or .osf recording", "no such file")
    if path.suffix.lower() not in SUFFIXES:
        raise fail(path, "an Ouster recording ending in .pcap or .osf", f"'{path.suffix}'")
    sdk = import_sdk(path)
    meta_path = Path(metadata) if metadata is not None else None
    if meta_path is None and path.suffix.lower() == ".pcap":
        meta_path = find_metadata(path)
        if meta_path is None:
            raise fail(
                path,
                f"Ouster sensor metadata ({path.stem}.json beside it, or given with --metadata)",
                "no metadata JSON",
            )
    if meta_path is not None and not meta_path.is_file():
        raise fail(meta_path, "an Ouster metadata JSON file", "no such file")
    return OusterRecording(path, meta_path, sdk)


def find_metadata(pcap: Path) -> Path | None:
    """The metadata JSON beside `pcap` by the naming rule of the module docstring, or None."""
    exact = pcap.with_suffix(".json")
    if exact.is_file():
        return exact
    candidates = []
    for json_path in pcap.parent.glob("*.json"):
        stem = json_path.stem
        rest = pcap.stem[len(stem) :]
        if pcap.stem.startswith(stem) and rest[:1] in ("_", "-", "."):
            candidates.append(json_path)
    return max(candidates, key=lambda p: len(p.stem), default=None)


class OusterRecording:
    """Complete scans of an Ouster pcap/osf as :class:`LidarFrame` objects (implements Recording).

    Opening reads the file once to find the complete scans; ``rec[i]`` then decodes scan i.
    The recording pickles (for worker processes) by reopening the file on the other side.
    """

    def __init__(self, path: Path, metadata: Path | None, sdk) -> None:
        self.path = path
        self.metadata_path = metadata
        self.format = path.suffix.lower().lstrip(".")
        if metadata is not None:
            meta_text = metadata.read_text(errors="replace")
        else:
            meta_text = embedded_osf_metadata(path)
        self._source = open_frame_source(sdk, path, metadata)
        self.geometry: SensorGeometry = parse_metadata(meta_text)
        self.geometry.source = str(metadata or path)
        info = self._source.sensor_info[0]
        if (info.h, info.w) != (self.geometry.H, self.geometry.W):
            raise fail(
                metadata or path,
                f"metadata of the {info.h} x {info.w} sensor that recorded {path.name}",
                f"a {self.geometry.H} x {self.geometry.W} sensor",
            )
        self.udp_profile = str(info.format.udp_profile_lidar).split(".")[-1]
        self.serial = str(info.sn)
        self._complete, self.stamps_ns, self.frame_ids, self.skipped = self._index_scans()
        self.ground_truth: Trajectory | None = self._side_poses()

    # --- Recording protocol ----------------------------------------------------------------
    def __len__(self) -> int:
        return len(self._complete)

    def __getitem__(self, index: int) -> LidarFrame:
        if not -len(self) <= index < len(self):
            raise IndexError(f"{self.path.name} has {len(self)} complete scans, asked for {index}")
        index %= len(self)
        try:
            scan = self._source[self._complete[index]][0]
        except RuntimeError as exc:
            raise fail(
                self.path, "a readable Ouster recording", f"a decode error ({exc})"
            ) from None
        return self._to_frame(scan, index)

    def __iter__(self) -> Iterator[LidarFrame]:
        for i in range(len(self)):
            yield self[i]

    def describe(self) -> dict:
        """Facts for ``lidarenh info``."""
        first = self[0] if len(self) else None
        present = first.channels_present() if first is not None else []
        return {
            "format": f"Ouster {self.format}",
            "path": str(self.path),
            "sensor": self.geometry.model,
            "serial": self.serial,
            "shape": [self.geometry.H, self.geometry.W],
            "frequency_hz": self.geometry.frequency_hz,
            "udp_profile": self.udp_profile,
            "scans": len(self),
            "incomplete_scans_skipped": self.skipped,
            "channels_present": present,
            "channels_absent": [c for c in ("range", *CHANNEL_FIELDS) if c not in present],
            "stagger": f"from metadata, shifts {_shift_summary(self.geometry)}",
            "metadata": str(self.metadata_path or f"{self.path} (embedded)"),
            "ground_truth": (
                f"{self.ground_truth.frame} ({len(self.ground_truth)} poses)"
                if self.ground_truth is not None
                else None
            ),
        }

    def close(self) -> None:
        """Release the file."""
        self._source.close()

    def __getstate__(self) -> dict:
        # the ouster-sdk source cannot be pickled (worker processes): reopen it on unpickling
        return {k: v for k, v in self.__dict__.items() if k != "_source"}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._source = open_frame_source(import_sdk(self.path), self.path, self.metadata_path)

    # --- internals -------------------------------------------------------------------------
    def _index_scans(self) -> tuple[list[int], np.ndarray, np.ndarray, int]:
        """(source indices of complete scans, their stamps ns, their frame ids, #skipped)."""
        keep, stamps, ids, total = [], [], [], 0
        try:
            for i, frame_set in enumerate(self._source):
                scan = frame_set[0]
                if scan is None:
                    continue
                total += 1
                if scan.complete():
                    keep.append(i)
                    stamps.append(scan_stamp_ns(scan))
                    ids.append(int(scan.frame_id))
        except RuntimeError as exc:
            raise fail(
                self.path, "a readable Ouster recording", f"a decode error ({exc})"
            ) from None
        if not keep:
            if total:
                found = f"{total} scan{'s' if total > 1 else ''}, none complete"
            elif self.metadata_path is not None:
                found = (
                    f"no scan that decodes with {self.metadata_path.name} (metadata of another "
                    "sensor or mode, or a corrupt or truncated file)"
                )
            else:
                found = "no scans (a corrupt or truncated file)"
            raise fail(self.path, "at least one complete Ouster scan", found)
        return keep, np.asarray(stamps, np.int64), np.asarray(ids, np.int64), total - len(keep)

    def _to_frame(self, scan, index: int) -> LidarFrame:
        """Decode one ouster-sdk LidarFrame (staggered fields) into a destaggered LidarFrame."""
        geo = self.geometry
        range_mm = geo.destagger(scan.field("RANGE"))  # (H, W) uint32 millimetres
        range_m = (range_mm * 1e-3).astype(np.float32)
        channels = {
            name: geo.destagger(scan.field(field)).astype(np.float32)
            for name, field in CHANNEL_FIELDS.items()
            if scan.has_field(field)
        }
        stamp = int(self.stamps_ns[index])
        flat = np.arange(geo.H * geo.W, dtype=np.int64).reshape(geo.H, geo.W)
        return LidarFrame(
            range=range_m,
            xyz=geo.xyz(range_m),
            point_index=np.where(range_m > 0, flat, -1),
            timestamps=column_seconds(scan, stamp, geo),
            stamp_ns=stamp,
            geometry=geo,
            source=str(self.path),
            index=index,
            **channels,
        )

    def _side_poses(self) -> Trajectory | None:
        """Ground truth from ``<stem>_poses_kitti.txt`` beside the recording, if present."""
        side = self.path.with_name(self.path.stem + POSES_SUFFIX)
        if not side.is_file():
            return None
        # KITTI lines carry no stamps: pose k belongs to complete scan k
        return read_trajectory(side, "kitti", stamps_ns=self.stamps_ns)


def _shift_summary(geo: SensorGeometry) -> str:
    """Short text of the per-row shifts: the repeating pattern when there is one."""
    shifts = geo.pixel_shift_by_row.tolist()
    for period in (1, 2, 4, 8, 16):
        if len(shifts) % period == 0 and shifts == shifts[:period] * (len(shifts) // period):
            return ",".join(map(str, shifts[:period])) + (
                " repeating" if period < len(shifts) else ""
            )
    return f"{min(shifts)}..{max(shifts)} by row"
