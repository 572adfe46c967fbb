"""`Trajectory`: timestamped 4x4 poses, associated to scans by nearest stamp with slerp."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from lidarenh.errors import LidarEnhError


@dataclass
class Trajectory:
    """Poses of the sensor in a fixed world frame.

    Attributes:
        stamps_ns: (N,) int64 nanoseconds, strictly increasing.
        poses: (N, 4, 4) float64 homogeneous transforms world <- sensor, metres.
        frame: free-text name of what the poses describe (e.g. the topic they came from).
    """

    stamps_ns: np.ndarray
    poses: np.ndarray
    frame: str = ""

    def __post_init__(self) -> None:
        self.stamps_ns = np.asarray(self.stamps_ns, dtype=np.int64).reshape(-1)
        self.poses = np.asarray(self.poses, dtype=np.float64).reshape(-1, 4, 4)
        if len(self.stamps_ns) != len(self.poses):
            raise LidarEnhError(
                f"trajectory {self.frame!r}: {len(self.stamps_ns)} stamps but {len(self.poses)} poses"
            )
        if len(self.stamps_ns) > 1 and np.any(np.diff(self.stamps_ns) < 0):
            order = np.argsort(self.stamps_ns, kind="stable")
            self.stamps_ns, self.poses = self.stamps_ns[order], self.poses[order]

    def __len__(self) -> int:
        return len(self.stamps_ns)

    @property
    def positions(self) -> np.ndarray:
        """(N, 3) translations in metres."""
        return self.poses[:, :3, 3]

    def at(self, stamps_ns: np.ndarray | list[int], tolerance_s: float = 0.05) -> np.ndarray:
        """Poses at `stamps_ns`, interpolated (linear translation, slerp rotation).

        A stamp inside the trajectory's span is interpolated between its neighbours; a stamp
        outside it is given the nearest pose when that is within `tolerance_s`. Raises
        LidarEnhError if any stamp is farther than `tolerance_s` from the trajectory.

        Returns:
            (M, 4, 4) float64 poses.
        """
        query = np.asarray(stamps_ns, dtype=np.int64).reshape(-1)
        if len(self) == 0:
            raise LidarEnhError(f"trajectory {self.frame!r} has no poses")
        tol = int(round(tolerance_s * 1e9))
        nearest = self._nearest_gap(query)
        inside = (query >= self.stamps_ns[0]) & (query <= self.stamps_ns[-1])
        bad = (~inside) & (nearest > tol)
        if bad.any():
            first = int(query[bad][0])
            raise LidarEnhError(
                f"ground truth {self.frame!r} spans {self.stamps_ns[0] * 1e-9:.3f}-"
                f"{self.stamps_ns[-1] * 1e-9:.3f} s but scan stamp {first * 1e-9:.3f} s is "
                f"{nearest[bad][0] * 1e-9:.3f} s from it (tolerance {tolerance_s} s)"
            )
        out = np.empty((len(query), 4, 4))
        clipped = np.clip(query, self.stamps_ns[0], self.stamps_ns[-1])
        if len(self) == 1:
            out[:] = self.poses[0]
            return out
        t = (self.stamps_ns - self.stamps_ns[0]).astype(np.float64)
        q = (clipped - self.stamps_ns[0]).astype(np.float64)
        slerp = Slerp(t, Rotation.from_matrix(self.poses[:, :3, :3]))
        out[:] = np.eye(4)
        out[:, :3, :3] = slerp(q).as_matrix()
        for axis in range(3):
            out[:, axis, 3] = np.interp(q, t, self.poses[:, axis, 3])
        return out

    def _nearest_gap(self, query: np.ndarray) -> np.ndarray:
        """(M,) int64 ns from each query stamp to the nearest trajectory stamp."""
        pos = np.searchsorted(self.stamps_ns, query)
        lo = np.clip(pos - 1, 0, len(self) - 1)
        hi = np.clip(pos, 0, len(self) - 1)
        return np.minimum(np.abs(query - self.stamps_ns[lo]), np.abs(self.stamps_ns[hi] - query))

    def relative(self, i: int, j: int) -> np.ndarray:
        """(4, 4) pose of scan j in the frame of scan i: inv(T_i) @ T_j."""
        return np.linalg.inv(self.poses[i]) @ self.poses[j]
