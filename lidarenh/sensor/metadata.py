"""Parse Ouster sensor metadata JSON without ouster-sdk into a :class:`SensorGeometry`.

The reading (both the nested and the legacy flat layout, ouster-sdk's defaults for missing
fields) lives in :mod:`lidarenh.sensor.ouster_json`, below the geometry; this module turns
its fields into a geometry.
"""

from __future__ import annotations

from lidarenh.sensor.geometry import SensorGeometry
from lidarenh.sensor.ouster_json import (  # noqa: F401 - this module's public names
    DEFAULT_BEAM_ORIGIN_MM,
    DEFAULT_LIDAR_TO_SENSOR_MM,
    FALLBACK_BEAM_ORIGIN_MM,
    load_metadata_dict,
    shifts_from_azimuth,
)


def parse_metadata(source: object) -> SensorGeometry:
    """SensorGeometry from Ouster metadata; see :meth:`SensorGeometry.from_metadata`."""
    return SensorGeometry.from_metadata(source)
