"""Smooth sensor trajectories for the simulator: a path in the plane plus a carrier's sway.

A pose is evaluated at any time, so a scan can give every measurement column its own pose
(rolling shutter: the sensor keeps moving during the 100 ms sweep). Everything is made of
sines and cosines, so positions, velocities and orientations are smooth (C-infinity) and the
same seed always gives the same trajectory.

Poses are world <- sensor transforms, metres and radians, z up, with the sensor's x axis along
the heading when ``yaw="heading"``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LoopPath:
    """Closed ellipse around `center` with semi-axes `radii` (m), one lap per `period_s`."""

    center: tuple[float, float]
    radii: tuple[float, float]
    period_s: float
    phase: float = 0.0

    def position(self, t: np.ndarray) -> np.ndarray:
        """(N,) seconds -> (N, 2) metres."""
        a = 2.0 * np.pi * t / self.period_s + self.phase
        return np.stack(
            [
                self.center[0] + self.radii[0] * np.cos(a),
                self.center[1] + self.radii[1] * np.sin(a),
            ],
            axis=-1,
        )


@dataclass(frozen=True)
class LinePath:
    """Drive along +x at `speed` (m/s) from `start`, weaving `amplitude` m every `wavelength` m."""

    start: tuple[float, float]
    speed: float
    amplitude: float = 0.0
    wavelength: float = 100.0

    def position(self, t: np.ndarray) -> np.ndarray:
        x = self.start[0] + self.speed * t
        y = self.start[1] + self.amplitude * np.sin(
            2.0 * np.pi * (x - self.start[0]) / self.wavelength
        )
        return np.stack([x, y], axis=-1)


@dataclass(frozen=True)
class ShuttlePath:
    """Back and forth along x: ``x = start + amplitude * (1 - cos(2 pi t / period))``.

    Speed varies smoothly between 0 and ``2 pi amplitude / period``; the small lateral `sway`
    (m, period `sway_period_s`) keeps it from being a perfectly straight line.
    """

    start: tuple[float, float]
    amplitude: float
    period_s: float
    sway: float = 0.0
    sway_period_s: float = 7.0

    def position(self, t: np.ndarray) -> np.ndarray:
        x = self.start[0] + self.amplitude * (1.0 - np.cos(2.0 * np.pi * t / self.period_s))
        y = self.start[1] + self.sway * np.sin(2.0 * np.pi * t / self.sway_period_s)
        return np.stack([x, y], axis=-1)


@dataclass(frozen=True)
class SensorMotion:
    """A path carried at `height` m with a yaw rule and a periodic wobble.

    Attributes:
        path: LoopPath, LinePath or ShuttlePath (anything with ``position(t) -> (N, 2)``).
        height: sensor height above z = 0, metres.
        yaw: ``"heading"`` (x axis along the direction of travel) or ``"fixed"``.
        yaw_offset: added to the yaw, radians.
        wobble_deg: (roll, pitch, yaw) amplitudes, degrees (a cart's or a walker's sway).
        wobble_hz: (roll, pitch, yaw) oscillation frequencies.
        bob: vertical oscillation amplitude (m) at `bob_hz` (walking gait).
    """

    path: object
    height: float
    yaw: str = "heading"
    yaw_offset: float = 0.0
    wobble_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    wobble_hz: tuple[float, float, float] = (0.31, 0.23, 0.17)
    bob: float = 0.0
    bob_hz: float = 1.8

    def poses(self, t: np.ndarray) -> np.ndarray:
        """Sensor poses at times `t`.

        Args:
            t: (N,) float64 seconds from the start of the sequence.

        Returns:
            (N, 4, 4) float64 world <- sensor transforms.
        """
        t = np.asarray(t, dtype=np.float64).reshape(-1)
        xy = self.path.position(t)  # (N, 2)
        z = self.height + self.bob * np.sin(2.0 * np.pi * self.bob_hz * t)
        wob = [
            np.deg2rad(a) * np.sin(2.0 * np.pi * f * t + k)
            for k, (a, f) in enumerate(zip(self.wobble_deg, self.wobble_hz, strict=True))
        ]
        yaw = np.full_like(t, self.yaw_offset) + wob[2]
        if self.yaw == "heading":
            # central difference of the analytic path: smooth wherever the path moves
            dt = 1e-3
            v = (self.path.position(t + dt) - self.path.position(t - dt)) / (2 * dt)
            yaw = yaw + np.arctan2(v[:, 1], v[:, 0])
        out = np.zeros((len(t), 4, 4))
        out[:, :3, :3] = euler_zyx(yaw, wob[1], wob[0])
        out[:, :3, 3] = np.column_stack([xy, z])
        out[:, 3, 3] = 1.0
        return out


def euler_zyx(yaw: np.ndarray, pitch: np.ndarray, roll: np.ndarray) -> np.ndarray:
    """(N,) angles in radians -> (N, 3, 3) rotations Rz(yaw) @ Ry(pitch) @ Rx(roll)."""
    cy, sy = np.cos(yaw), np.sin(yaw)
    cp, sp = np.cos(pitch), np.sin(pitch)
    cr, sr = np.cos(roll), np.sin(roll)
    r = np.empty((len(yaw), 3, 3))
    r[:, 0, 0] = cy * cp
    r[:, 0, 1] = cy * sp * sr - sy * cr
    r[:, 0, 2] = cy * sp * cr + sy * sr
    r[:, 1, 0] = sy * cp
    r[:, 1, 1] = sy * sp * sr + cy * cr
    r[:, 1, 2] = sy * sp * cr - cy * sr
    r[:, 2, 0] = -sp
    r[:, 2, 1] = cp * sr
    r[:, 2, 2] = cp * cr
    return r
