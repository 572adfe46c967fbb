"""Equal-budget partners of every keypoint method, and the budget sweep, registered by KISS-ICP.

For each keypoint method (a combination or a prior-work setting) and each frame, every
sampler of :mod:`lidarenh.odometry.budgets` keeps exactly as many of the frame's raw points as
the method kept on that frame; these clouds are registered like the method's own (KISS-ICP's
voxelization off), so a keypoint row and its partners differ only in which points they keep.
The sweep (``budgets: [300, 1000, "2%"]``) runs the same samplers at fixed budgets, for the
error-against-points curves. One pass over the recording serves both.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from lidarenh.odometry.budgets import BudgetSampler, budget_label, parse_budget
from lidarenh.odometry.progress import progress
from lidarenh.odometry.registration import (
    MethodRun,
    Registered,
    kiss_times,
    pixel_points,
    register_runs,
)
from lidarenh.odometry.settings import OdometrySettings


@dataclass
class BudgetPlan:
    """What to run: `samplers` for every keypoint method's budget, `sweep` entries (points
    per frame or "x%" of raw) for each of `samplers`, and the seed of the random draws."""

    samplers: list[str] = field(default_factory=list)
    sweep: list = field(default_factory=list)
    seed: int = 0

    def __bool__(self) -> bool:
        return bool(self.samplers)


def window_points(frame, odometry: OdometrySettings) -> tuple[np.ndarray, np.ndarray]:
    """(xyz (N, 3), t (N,)) of the frame's returns inside KISS-ICP's range window."""
    xyz, t = pixel_points(frame)  # the raw baseline's points
    r = np.linalg.norm(xyz, axis=1)
    keep = (r <= odometry.max_range) & (r >= odometry.min_range)
    return xyz[keep], t[keep]


def register_equal_budgets(
    recording, keypoint_runs: list[MethodRun], plan: BudgetPlan, odometry: OdometrySettings,
    sweep: bool = True, position: int = 0,
) -> list[Registered]:
    """KISS-ICP over every keypoint run's equal-budget partners and (`sweep`) the sweep.

    `keypoint_runs` must hold their per-frame point counts (``points``); their clouds may be
    freed already. Partner runs are named after their sampler (``voxel``, ``random``,
    ``fps``), carry the keypoint run's model and ``budget="match:<method>"``; sweep runs have
    model ``baselines`` and the sweep entry as budget.
    """
    if not plan:
        return []
    runs: dict[tuple, MethodRun] = {}
    for i in progress(range(recording.scans), recording.scans, f"{recording.label} budgets",
                      position):
        frame = recording.frame(i)
        xyz, t = window_points(frame, odometry)
        sampler = BudgetSampler(xyz, i, plan.seed)
        wanted = [((r.model, r.method, kind), MethodRun(kind, "equal_budget", r.model,
                                                        budget=f"match:{r.method}"), r.points[i])
                  for r in keypoint_runs for kind in plan.samplers]
        if sweep:
            wanted += [(("baselines", budget_label(e), kind),
                        MethodRun(kind, "sweep", "baselines", budget=budget_label(e)),
                        parse_budget(e, len(xyz))) for e in plan.sweep for kind in plan.samplers]
        for key, new, k in wanted:
            run = runs.setdefault(key, new)
            t0 = time.perf_counter()
            keep = sampler.sample(run.method, k)
            run.seconds += time.perf_counter() - t0
            run.clouds.append((xyz[keep], kiss_times(frame, t[keep])))
            run.points.append(len(keep))
    return register_runs(runs.values(), odometry)
