"""Trajectory errors with evo (Grupp, github.com/MichaelGrupp/evo), as the paper reports them.

Only ``evo.core.*`` is imported: evo's tools and main modules write ``~/.evo`` on import.

APE after SE(3) (Umeyama, no scale) alignment of the estimate to the reference (first-pose
alignment when the path is too straight or too short for a well-posed Umeyama rotation,
reported as ``alignment``): translation
mean and RMSE in metres, rotation-angle mean in degrees. RPE between consecutive frames:
translation (m) and rotation (deg) RMSE, per frame of the sequence.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from lidarenh.errors import LidarEnhError


@dataclass
class TrajectoryErrors:
    """Errors of one estimated trajectory against its reference (all after SE(3) alignment)."""

    ape_trans_mean: float  # m
    ape_trans_rmse: float  # m
    ape_rot_mean: float  # deg
    ape_rot_rmse: float  # deg
    rpe_trans_rmse: float  # m per frame
    rpe_rot_rmse: float  # deg per frame
    frames: int
    alignment: str = "se3"  # "origin" when SE(3) alignment was degenerate

    def to_dict(self) -> dict:
        return asdict(self)


def _evo_trajectory(poses: np.ndarray, stamps_s: np.ndarray):
    from evo.core.trajectory import PoseTrajectory3D

    return PoseTrajectory3D(poses_se3=[p for p in poses], timestamps=np.asarray(stamps_s, float))


def trajectory_errors(
    estimate: np.ndarray, reference: np.ndarray, stamps_s: np.ndarray | None = None
) -> tuple[TrajectoryErrors, np.ndarray, np.ndarray]:
    """APE and RPE of `estimate` against `reference`, both (N, 4, 4), frame-by-frame associated.

    Returns:
        (errors, aligned estimate (N, 4, 4), per-frame APE translation error (N,) metres).
    """
    errors, aligned, series = error_series(estimate, reference, stamps_s)
    return errors, aligned, series["ape"]


def error_series(
    estimate: np.ndarray, reference: np.ndarray, stamps_s: np.ndarray | None = None
) -> tuple[TrajectoryErrors, np.ndarray, dict[str, np.ndarray]]:
    """:func:`trajectory_errors` with every per-unit error the statistics are means of.

    Returns:
        (errors, aligned estimate (N, 4, 4), series): ``ape`` (N,) APE translation (m) per
        frame, ``ape_rot`` (N,) deg, ``rpe`` / ``rpe_rot`` (N - 1,) m / deg per consecutive
        pair, indexed by the pair's first frame.
    """
    from evo.core import metrics
    from evo.core.geometry import GeometryException

    est, ref = np.asarray(estimate, float), np.asarray(reference, float)
    if est.shape != ref.shape or est.ndim != 3 or len(est) < 2:
        raise LidarEnhError(
            f"trajectory errors need two equally long lists of >= 2 poses, "
            f"found {est.shape} and {ref.shape}"
        )
    stamps = np.arange(len(est), dtype=float) if stamps_s is None else np.asarray(stamps_s, float)
    t_est, t_ref = _evo_trajectory(est, stamps), _evo_trajectory(ref, stamps)
    alignment = "se3"
    try:
        if not _spans_a_plane(ref[:, :3, 3]):
            raise GeometryException("path too straight for a well-posed SE(3) alignment")
        t_est.align(t_ref, correct_scale=False)
    except GeometryException:
        # Umeyama needs positions spanning >= 2 dimensions; on a (nearly) straight or static
        # path the rotation about the path is not determined and a tiny sideways wiggle would
        # pick it. Align the first poses instead, and say so in the result.
        alignment = "origin"
        t_est.align_origin(t_ref)
    values = {}
    for key, relation in (
        ("trans", metrics.PoseRelation.translation_part),
        ("rot", metrics.PoseRelation.rotation_angle_deg),
    ):
        ape = metrics.APE(relation)
        ape.process_data((t_ref, t_est))
        values[f"ape_{key}"] = ape
        rpe = metrics.RPE(relation, delta=1, delta_unit=metrics.Unit.frames, all_pairs=False)
        rpe.process_data((t_ref, t_est))
        values[f"rpe_{key}"] = rpe
    errors = TrajectoryErrors(
        ape_trans_mean=float(values["ape_trans"].get_statistic(metrics.StatisticsType.mean)),
        ape_trans_rmse=float(values["ape_trans"].get_statistic(metrics.StatisticsType.rmse)),
        ape_rot_mean=float(values["ape_rot"].get_statistic(metrics.StatisticsType.mean)),
        ape_rot_rmse=float(values["ape_rot"].get_statistic(metrics.StatisticsType.rmse)),
        rpe_trans_rmse=float(values["rpe_trans"].get_statistic(metrics.StatisticsType.rmse)),
        rpe_rot_rmse=float(values["rpe_rot"].get_statistic(metrics.StatisticsType.rmse)),
        frames=len(est),
        alignment=alignment,
    )
    series = {
        "ape": np.asarray(values["ape_trans"].error, float),
        "ape_rot": np.asarray(values["ape_rot"].error, float),
        "rpe": np.asarray(values["rpe_trans"].error, float),
        "rpe_rot": np.asarray(values["rpe_rot"].error, float),
    }
    return errors, np.stack(t_est.poses_se3), series


def _spans_a_plane(positions: np.ndarray, ratio: float = 0.05, min_extent_m: float = 0.2) -> bool:
    """True when the path's second principal extent (RMS, metres) is >= `ratio` of its first
    and >= `min_extent_m`: otherwise the alignment's rotation would be fitted to noise."""
    centred = positions - positions.mean(axis=0)
    rms = np.linalg.svd(centred, compute_uv=False) / np.sqrt(max(len(positions), 1))
    return bool(rms[0] > 0 and rms[1] >= ratio * rms[0] and rms[1] >= min_extent_m)
