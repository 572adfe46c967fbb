"""Which layout a recording's point clouds have, and the geometry that goes with it.

Decided once, from the first cloud: organized Ouster clouds are staggered ("tiers",
ouster_example 2.x) or destaggered ("ouster-ros"); clouds whose columns are not Ouster
measurement columns, and 1 x N clouds, are "unorganized" and go through the spherical
projection. Without metadata the geometry is estimated (:mod:`lidarenh.sensor.estimate`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from lidarenh.errors import ConfigError, fail
from lidarenh.io.clouds.to_frame import (
    TIME_FIELDS,
    cloud_xyz,
    find_field,
    range_field_m,
    returns_mask,
    times_s,
    unorganized_frame,
)
from lidarenh.sensor.estimate import estimate_geometry, looks_staggered
from lidarenh.sensor.geometry import SensorGeometry

LAYOUTS = {"ouster-ros": "ouster-ros", "ouster_ros": "ouster-ros", "tiers": "tiers",
           "ouster_example": "tiers", "ouster-example": "tiers", "unorganized": "unorganized"}

# (H, W) -> (the driver's destaggered range image of the first scan or None, its topic)
RangeImageLookup = Callable[[tuple[int, int]], tuple[np.ndarray | None, str]]


@dataclass
class Layout:
    """The layout of a recording's clouds.

    Attributes:
        name: "ouster-ros", "tiers" or "unorganized".
        geometry: the sensor geometry the frames use.
        stagger_method: how the per-row shift was found (for `lidarenh info`).
        geometry_source: where the geometry came from.
        notes: sentences worth telling the user.
    """

    name: str
    geometry: SensorGeometry
    stagger_method: str
    geometry_source: str
    notes: list[str] = field(default_factory=list)

    @property
    def staggered(self) -> bool:
        return self.name == "tiers"


def layout_name(layout: str | None, where: object = "cloud") -> str | None:
    """Canonical layout name; raises ConfigError for an unknown one."""
    if layout is None:
        return None
    if layout not in LAYOUTS:
        raise ConfigError(f"{where}: expected layout ouster-ros, tiers or unorganized, "
                          f"found {layout!r}")
    return LAYOUTS[layout]


def choose_layout(
    cloud: np.ndarray,
    *,
    where: object,
    layout: str | None = None,
    geometry: SensorGeometry | None = None,
    geometry_source: str = "",
    columns: int = 1024,
    range_image: RangeImageLookup | None = None,
) -> Layout:
    """Layout and geometry of a recording from its first cloud.

    Args:
        cloud: (H, W) structured first cloud (H = 1 for unorganized ones).
        where: the recording, for messages.
        layout: forced layout, or None to decide from the data.
        geometry: from metadata, if the recording has it (then nothing is estimated).
        geometry_source: where `geometry` came from.
        columns: image width for unorganized clouds.
        range_image: looks up the driver's range image (used to find the stagger exactly).

    Raises:
        LidarEnhError: a forced layout the cloud does not have, or metadata of another size.
    """
    layout = layout_name(layout, where)
    h, w = cloud.shape
    if h == 1 and layout in ("tiers", "ouster-ros"):
        raise fail(where, f"an organized cloud for layout {layout}", f"1 x {w} points")
    if layout == "unorganized" or h == 1:
        return _projected(cloud, geometry, columns, where, [])
    xyz = cloud_xyz(cloud, str(where))
    valid = returns_mask(xyz, range_field_m(cloud))
    time_name = find_field(cloud.dtype.names or (), TIME_FIELDS)
    t = None if time_name is None else times_s(cloud[time_name])
    staggered = {"tiers": True, "ouster-ros": False}.get(layout)
    if staggered is None:
        staggered = looks_staggered(xyz, valid, t)
    if staggered is None:
        if layout is not None:
            raise fail(where, f"an Ouster cloud for layout {layout}",
                       "columns that are not Ouster measurement columns")
        return _projected(cloud, geometry, columns, where,
                          ["organized cloud without Ouster columns: projected spherically"])
    name = "tiers" if staggered else "ouster-ros"
    if geometry is not None:
        if (geometry.H, geometry.W) != (h, w):
            raise fail(where, f"clouds of {geometry.H} x {geometry.W} points as its metadata "
                       "says", f"{h} x {w}")
        return Layout(name, geometry, "from metadata", geometry_source)
    image, image_topic = (None, "")
    if staggered and range_image is not None and "range" in (cloud.dtype.names or ()):
        image, image_topic = range_image((h, w))
    est = estimate_geometry(
        xyz, valid, staggered=staggered, t=t,
        range_field=cloud["range"] if image is not None else None,
        range_image=image, image_name=image_topic,
    )
    if not est.ouster_like:
        if layout is not None:
            raise fail(where, f"an Ouster cloud for layout {layout}",
                       "columns that are not Ouster measurement columns")
        return _projected(cloud, None, columns, where,
                          ["organized cloud without Ouster columns: projected spherically"])
    return Layout(name, est.geometry, f"estimated from {est.shift_method}",
                  est.geometry.source, list(est.notes))


def _projected(cloud, geometry, columns, where, notes) -> Layout:
    """Unorganized layout: the projection of the first cloud fixes the image grid."""
    frame = unorganized_frame(cloud.reshape(-1), geometry=geometry, columns=columns,
                              stamp_ns=0, source=str(where))
    return Layout("unorganized", frame.geometry, "unorganized cloud, no stagger",
                  frame.geometry.source, notes)
