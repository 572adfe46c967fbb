"""The thin layer over ouster-sdk (>= 1.0) that :mod:`lidarenh.io.ouster.pcap_osf` uses.

Everything that touches ouster-sdk's API lives here, imported only when a pcap/osf is opened,
so lidarenh imports without the ``ouster`` extra.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lidarenh.errors import InputFileError, fail
from lidarenh.io.ouster.osf_index import readable_osf
from lidarenh.sensor.geometry import SensorGeometry


def import_sdk(path: Path):
    """The ``ouster.sdk`` package, or a LidarEnhError saying how to install it."""
    try:
        import ouster.sdk as sdk
        import ouster.sdk.core  # noqa: F401 - makes sdk.core available
    except ImportError:
        raise InputFileError(
            f"{path}: reading Ouster .pcap/.osf files needs ouster-sdk, which is not installed "
            f'(pip install "lidarenh[ouster]")'
        ) from None
    version = str(getattr(sdk, "__version__", "1"))
    if int(version.split(".")[0]) < 1:  # frame sets, sensor_idx and complete() came with 1.0
        raise InputFileError(
            f"{path}: reading Ouster .pcap/.osf files needs ouster-sdk >= 1.0, found {version} "
            f'(pip install -U "lidarenh[ouster]")'
        )
    return sdk


def sdk_errors(sdk) -> tuple[type[BaseException], ...]:
    """What ouster-sdk raises for an unreadable file: SourceURLException from open_source (it
    wraps every failure of its readers), RuntimeError from its C++ core (header checks, mmap,
    decode), ValueError/OSError for bad metadata or files. Nothing of lidarenh's own."""
    return (sdk.SourceURLException, RuntimeError, ValueError, OSError)


def open_frame_source(sdk, path: Path, metadata: Path | None):
    """A random-access, single-sensor ouster-sdk frame source for `path`; `path` is never
    written (a pcap is indexed in memory; an unindexed OSF is read through an indexed copy,
    see :mod:`lidarenh.io.ouster.osf_index`)."""
    pcap = path.suffix.lower() == ".pcap"
    options = {"meta": [str(metadata)]} if metadata is not None and pcap else {}
    try:
        source = path if pcap else readable_osf(sdk, path)
        # index=True on an OSF would rewrite it in place; readable_osf made sure it needs none
        return sdk.open_source(str(source), collate=False, sensor_idx=0, index=pcap, **options)
    except sdk_errors(sdk) as exc:
        detail = str(exc).split("more details:")[-1].strip().rstrip(".") or type(exc).__name__
        kind = "an Ouster pcap with matching metadata" if pcap else "an OSF file"
        raise fail(path, kind, f"a file ouster-sdk cannot read ({detail})") from None


def embedded_osf_metadata(path: Path) -> str:
    """The sensor metadata JSON text an OSF file carries (first sensor)."""
    from ouster.sdk import osf

    try:
        entries = osf.Reader(str(path)).meta_store.items()
    except sdk_errors(import_sdk(path)) as exc:
        found = f"a file ouster-sdk cannot read ({str(exc).rstrip('.')})"
        raise fail(path, "an OSF file", found) from None
    for _, entry in entries:
        if isinstance(entry, osf.LidarSensor):
            return entry.metadata
    # OSF keeps its metadata at the end of the file: a cut-off file has none
    raise fail(path, "an OSF file with sensor metadata", "none (the file is truncated)")


def scan_stamp_ns(scan) -> int:
    """Earliest valid column timestamp of a scan, ns (sensor clock)."""
    ts = np.asarray(scan.timestamp, dtype=np.int64)
    valid = (np.asarray(scan.status) & 1).astype(bool) & (ts > 0)
    return int(ts[valid].min()) if valid.any() else int(ts.max())


def column_seconds(scan, stamp_ns: int, geo: SensorGeometry) -> np.ndarray:
    """(W,) float64 seconds from `stamp_ns` per measurement column.

    Columns without a timestamp (outside the azimuth window) get the nominal time of their
    column, one revolution spread evenly over W columns.
    """
    ts = np.asarray(scan.timestamp, dtype=np.int64)
    valid = (np.asarray(scan.status) & 1).astype(bool) & (ts > 0)
    period = 1.0 / (geo.frequency_hz * geo.W)
    first = int(np.argmax(valid))
    out = (np.arange(geo.W) - first) * period
    out[valid] = (ts[valid] - stamp_ns) * 1e-9
    return out
