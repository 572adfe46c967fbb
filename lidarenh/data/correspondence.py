"""Pixel correspondences between two lidar frames from range, sensor geometry and relative pose.

Each pixel of frame A with a return is lifted to 3D (``geometry.xyz`` of A's range), moved into
frame B's sensor frame by the relative pose and projected with B's geometry
(``geometry.project``). It has a correspondence when B has a return at the projected pixel whose
range agrees with the predicted range within ``max(abs_tol_m, rel_tol * range)``: otherwise it
is occluded, outside the field of view, or on a surface B did not see. :func:`land_in` is that
rule, and the judge's keypoint repeatability (lidarenh.odometry.repeatability.reproject) calls
it too, so the training objective rewards what the judge scores. Motion within a scan is
ignored there and here alike: each frame is taken at its scan-start pose.
"""

from __future__ import annotations

import numpy as np

from lidarenh.sensor.geometry import SensorGeometry

ABS_TOL_M = 0.2  # range agreement: metres, or REL_TOL of the range, whichever is larger
REL_TOL = 0.05


def pixel_correspondence(
    range_a: np.ndarray,
    range_b: np.ndarray,
    geometry: SensorGeometry,
    a_to_b: np.ndarray,
    abs_tol_m: float = ABS_TOL_M,
    rel_tol: float = REL_TOL,
) -> tuple[np.ndarray, np.ndarray]:
    """Where each pixel of frame A lies in frame B.

    Args:
        range_a, range_b: (H, W) float range images of A and B, metres, 0 = no return.
        geometry: the sensor geometry of both frames (H x W).
        a_to_b: (4, 4) pose of B in A's sensor frame (``inv(T_a) @ T_b``, world <- sensor
            poses), metres.

    Returns:
        xy (H, W, 2) float32: B's destaggered column (float, in [0, W)) and row (a beam, whole
        number) of each pixel of A; valid (H, W) bool: A has a return there and B sees the
        same surface at xy (range agreement). xy is 0 where not valid.
    """
    range_a = np.asarray(range_a, np.float32)
    range_b = np.asarray(range_b, np.float32)
    h, w = range_a.shape
    has_a = range_a > 0
    p_a = geometry.xyz(range_a)[has_a].astype(np.float64)  # (N, 3) in A
    cols, rows, agree = land_in(p_a, a_to_b, range_b, geometry, abs_tol_m, rel_tol)
    xy = np.zeros((h, w, 2), np.float32)
    valid = np.zeros((h, w), bool)
    where = np.flatnonzero(has_a.ravel())[agree]
    xy.reshape(-1, 2)[where] = np.stack([cols[agree], rows[agree]], axis=1)
    valid.ravel()[where] = True
    return xy, valid


def land_in(
    points_a: np.ndarray,
    a_to_b: np.ndarray,
    range_b: np.ndarray,
    geometry_b: SensorGeometry,
    abs_tol_m: float = ABS_TOL_M,
    rel_tol: float = REL_TOL,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where points of frame A land in frame B, and whether B sees them there.

    Args:
        points_a: (N, 3) float64 points in A's sensor frame, metres.
        a_to_b: (4, 4) pose of B in A's sensor frame, metres.
        range_b: (H, W) range image of B, metres, 0 = no return.
        geometry_b: B's sensor geometry.

    Returns:
        cols (N,) float destaggered columns of B, rows (N,) int beams of B, and seen (N,) bool:
        B has a return at the pixel whose range agrees with the point's, within
        ``max(abs_tol_m, rel_tol * range)``.
    """
    inv = np.linalg.inv(np.asarray(a_to_b, np.float64))
    p_b = points_a @ inv[:3, :3].T + inv[:3, 3]  # (N, 3) in B
    rows, cols, ranges = geometry_b.project(p_b)
    h, w = range_b.shape
    cb = np.rint(cols).astype(np.int64) % w
    rb = np.clip(rows, 0, h - 1)
    seen = range_b[rb, cb].astype(np.float64)
    agree = (seen > 0) & (np.abs(seen - ranges) <= np.maximum(abs_tol_m, rel_tol * ranges))
    return cols, rows, agree
