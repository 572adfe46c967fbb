"""Parse Ouster sensor metadata JSON without ouster-sdk into a :class:`SensorGeometry`.

Two layouts exist and both are read (:mod:`lidarenh.sensor.ouster_json`, which sits below
the geometry and does the reading):

* current, nested (firmware >= 2.4, ouster-sdk >= 0.8, OSF files, ouster-ros' ``/ouster/metadata``):
  ``beam_intrinsics``, ``lidar_intrinsics``, ``lidar_data_format``, ``config_params``,
  ``sensor_info`` blocks;
* legacy, flat (firmware <= 2.3 ``.json`` files): the same keys at the top level, the data
  format under ``data_format`` (absent before firmware 2.0).

Missing fields get the values ouster-sdk gives them, so the xyz matches its XYZLut: the
lidar-to-sensor transform defaults to Ouster's standard one (z 36.18 mm, x and y flipped) and
the beam origin to the product line's value. One deliberate difference: without a data format
block ouster-sdk assumes the 64-beam Gen1 shifts (18, 12, 6, 0 at 1024 columns) for every
sensor, while here the per-row shift is derived from the beam azimuths (it lines up beams that
point the same way), which is within a column of those on Gen1 units and right on the others.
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
