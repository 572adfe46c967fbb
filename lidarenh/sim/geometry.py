"""The sensor geometry the simulator scans with: exactly what a reader of its bag rebuilds."""

from __future__ import annotations

from lidarenh.io.bags.write import ouster_metadata
from lidarenh.sensor.geometry import SensorGeometry
from lidarenh.sensor.metadata import parse_metadata


def sim_geometry(sensor: str, columns: int, frequency_hz: float) -> SensorGeometry:
    """The nominal geometry of `sensor`, passed through its own metadata JSON.

    The round trip makes the simulator use exactly the numbers a reader of the bag's
    ``/ouster/metadata`` reconstructs (millimetre <-> metre conversions included).
    """
    nominal = SensorGeometry.from_model(sensor, columns=columns, frequency_hz=frequency_hz)
    geometry = parse_metadata(ouster_metadata(nominal))
    geometry.source = f"simulated {nominal.model}"
    return geometry
