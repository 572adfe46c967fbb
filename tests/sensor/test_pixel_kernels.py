"""The fast path of unorganized clouds (lidarenh.sensor.pixel_kernels, project_returns) gives
exactly the images of the general projection, on a real BALM scan with non-returns added."""

from __future__ import annotations

import numpy as np

from lidarenh.io.clouds.files import read_cloud
from lidarenh.io.clouds.folder import open_cloud_folder
from lidarenh.sensor import kernels, pixel_kernels
from lidarenh.sensor.layers import project_returns
from lidarenh.sensor.projection import plain_elevation, project_unorganized
from tests.conftest import shared_path

BALM = "real/balm-os0-64-70scans"


def _scan_with_holes(folder):
    """A real scan with NaN, inf and origin points, and its fields as float64 (a cast)."""
    cloud = read_cloud(sorted((folder / "clouds").glob("*.pcd"))[10]).copy()
    cloud["x"][::97] = np.nan
    cloud["z"][5::101] = np.inf
    for name in "xyz":
        cloud[name][7::89] = 0.0
    return cloud


def test_split_returns_are_the_returns_of_cloud_points():
    folder = shared_path(BALM)
    cloud = _scan_with_holes(folder)
    fields = [cloud[n].astype(np.float64) for n in "xyz"]
    points, keep = pixel_kernels.cloud_points(*fields)
    x, y, z, slope, ranges, values, index = pixel_kernels.split_returns(*fields,
                                                                        cloud["intensity"])
    valid = np.flatnonzero(keep)
    assert 0 < valid.size < len(cloud)
    np.testing.assert_array_equal(index, np.append(valid, -1))
    for axis, got in enumerate((x, y, z)):
        assert got.dtype == np.float32 and got.flags.c_contiguous
        np.testing.assert_array_equal(got, np.append(points[valid, axis], 0))
    _, _, want_slope, want_range = kernels.slopes(np.ascontiguousarray(points[valid]))
    np.testing.assert_array_equal(slope[:-1], want_slope)
    np.testing.assert_array_equal(ranges, np.append(want_range, 0))
    np.testing.assert_array_equal(values, np.append(cloud["intensity"][valid], 0))
    whole = read_cloud(sorted((folder / "clouds").glob("*.pcd"))[10])  # every point a return
    returns = pixel_kernels.split_returns(whole["x"], whole["y"], whole["z"], np.empty(0))
    assert returns[6].size == 0 and returns[5].size == 0 and returns[0].size == len(whole) + 1


def test_project_returns_equals_project_unorganized():
    folder = shared_path(BALM)
    geometry = open_cloud_folder(folder).geometry
    assert plain_elevation(geometry)
    for cloud in (_scan_with_holes(folder),
                  read_cloud(sorted((folder / "clouds").glob("*.pcd"))[30])):
        points, keep = pixel_kernels.cloud_points(cloud["x"], cloud["y"], cloud["z"])
        general = project_unorganized(points, geometry=geometry, intensity=cloud["intensity"],
                                      returns=keep)
        returns = pixel_kernels.split_returns(cloud["x"], cloud["y"], cloud["z"],
                                              cloud["intensity"])
        fast = project_returns(geometry, returns)
        assert (fast.point_index >= 0).sum() > 0.9 * keep.sum()
        for name in ("point_index", "range", "xyz", "signal"):
            a, b = getattr(fast, name), getattr(general, name)
            assert a.dtype == b.dtype and a.shape == b.shape
            assert a.tobytes() == b.tobytes(), name


def test_nearest_per_pixel_keeps_the_nearest_first_point():
    """Against a sort: the nearest point of each pixel, ties to the first in the cloud."""
    rng = np.random.default_rng(3)
    n, h, w = 5000, 8, 64
    rows = rng.integers(0, h, n)
    cols = rng.integers(0, w, n).astype(np.float32) + rng.choice([-0.4, 0.0, 0.5], n)
    cols[cols < 0] += w  # column w - 0.4 rounds to w: wraps to 0
    ranges = rng.choice(np.float32([1.0, 2.0, 3.0]), n)  # many ties
    source = np.arange(n) * 2
    xyz = rng.normal(size=(2 * n, 3)).astype(np.float32)
    point_index, image, points = pixel_kernels.nearest_per_pixel(
        rows, cols, ranges, source, xyz, w, h * w)
    pixel = rows * w + np.rint(cols).astype(np.int64) % w
    order = np.lexsort((np.arange(n), ranges, pixel))
    first = order[np.r_[True, pixel[order][1:] != pixel[order][:-1]]]
    expect = np.full(h * w, -1)
    expect[pixel[first]] = source[first]
    np.testing.assert_array_equal(point_index, expect)
    hit = expect >= 0
    np.testing.assert_array_equal(image[hit], ranges[expect[hit] // 2])
    np.testing.assert_array_equal(points[hit], xyz[expect[hit]])
    assert not image[~hit].any() and not points[~hit].any()


def test_wrap_is_pythons_modulo():
    """The tilt fit's sector index without a division gives Python's k % n everywhere."""
    for n in (1, 7, 32):
        assert [kernels._wrap(k, n) for k in range(-3 * n, 3 * n + 1)] == \
            [k % n for k in range(-3 * n, 3 * n + 1)]
