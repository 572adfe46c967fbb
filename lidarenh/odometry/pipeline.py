"""The downstream score of one recording: Algorithm 1 for every combination, plus the baselines.

For each model set (SR / colorization checkpoints, or none), every frame is preprocessed and
enhanced, keypoints are detected and MNN-tracked per image kind, and each combination's tracked
points go to KISS-ICP with its voxelization off (lidarenh.odometry.kiss). The baselines run in
the same call: ``raw`` (all valid points, KISS-ICP as shipped, i.e. with its own voxelization),
``voxel`` (the sampler is a voxel grid of KISS-ICP's voxel size, one point per voxel, then
registered like the keypoint samples, without further voxelization) and the prior work's k_j
neighbourhoods (first model set only; they use native rng/sig keypoints).
Trajectories are scored with evo against the recording's ground truth when it has one.

Steps, one module each: scans.py (open, check, notes), keypoint_samples.py (sample every
frame), registration.py (KISS-ICP per method and baseline), method_scores.py (rows, plots).
"""

from __future__ import annotations

from pathlib import Path

from lidarenh.io.clouds.quality import ring_check_note
from lidarenh.odometry.equal_budget import BudgetPlan, register_equal_budgets
from lidarenh.odometry.keypoint_samples import sample_recording
from lidarenh.odometry.method_scores import safe_name, score_methods, write_trajectories
from lidarenh.odometry.registration import (  # noqa: F401 - re-exported for callers
    MethodRun,
    register,
    register_baselines,
    register_runs,
    voxel_sample,
)
from lidarenh.odometry.scans import note_skipped, open_for_odometry, with_signal_channel
from lidarenh.odometry.settings import (  # noqa: F401 - re-exported for callers
    ModelSpec,
    OdometrySettings,
    RecordingSpec,
    SamplingSettings,
    build_enhancer,
)
from lidarenh.sampling.combos import Combination
from lidarenh.sampling.enhance import Enhancer
from lidarenh.sampling.neighbourhood import PriorWork
from lidarenh.sampling.units import check_judge_units


def evaluate_recording(
    spec: RecordingSpec,
    enhancers: list[tuple[str, Enhancer]],
    combos: list[Combination],
    baselines: list[str],
    prior_work: list[PriorWork],
    sampling: SamplingSettings,
    odometry: OdometrySettings,
    out: Path | None,
    position: int = 0,
    budgets: BudgetPlan | None = None,
    model_sets: int | None = None,
) -> dict:
    """Everything for one recording; writes its trajectories under ``out/<label>/`` (unless
    `out` is None). `enhancers`: (model-set name, Enhancer) pairs, see build_enhancer.
    `budgets`: equal-budget partners of every keypoint method and, when `baselines` run here,
    the budget sweep (lidarenh.odometry.equal_budget). `model_sets`: how many model sets the
    whole run scores (names combinations ``model/method`` in the plots when over 1).

    Returns a plain dict: label, frames, notes, rows (one per model x method), repeatability,
    plot data (ground truth and aligned positions, per-frame APE), stage seconds.
    """
    import torch  # deferred: reading configs and --help need no torch

    torch.set_num_threads(1)  # recordings run one per worker process; tables reproducible
    rec = open_for_odometry(spec, odometry.deskew)  # scans, ground-truth overlap, notes
    enhancers = with_signal_channel(rec, enhancers)  # the recording's own signal image
    rec.notes += check_judge_units(rec.label, rec.first, enhancers, spec.allow_unit_mismatch)
    note_skipped(rec, enhancers, combos, prior_work)  # combinations that cannot run here
    gt_at = rec.pose_at if rec.ground_truth is not None else None
    samples = sample_recording(rec.frames(), enhancers, combos, prior_work, sampling, gt_at,
                               f"{rec.label} sample", position, rec.scans)  # kept points
    rec.notes += filter(None, [ring_check_note(rec.source, rec.label)])  # rows, kept, steps
    results = register_runs(samples.runs.values(), odometry)  # KISS-ICP per method
    results += register_equal_budgets(rec, list(samples.runs.values()), budgets or BudgetPlan(),
                                      odometry, bool(baselines), position)  # same-k partners
    results += register_baselines(rec, baselines, odometry, position)  # raw, voxel
    if out is not None:
        write_trajectories(out / safe_name(rec.label), samples.stamps_ns, results)  # TUM/KITTI
    gt_rel = rec.relative_ground_truth(samples.stamps_ns)  # (N, 4, 4) from the first, or None
    rows, plot = score_methods(rec.label, results, samples.stamps_ns, samples.raw_points,
                               gt_rel, model_sets or len(enhancers))  # evo APE/RPE, points, ms
    return {
        "recording": rec.label,
        "path": spec.path,
        "frames": rec.scans,
        "notes": rec.notes,
        "rows": rows,
        "repeatability": samples.mean_repeatability(),
        "plot": plot,
        "channels": rec.first.channels_present(),
        "stage_seconds": samples.stage_seconds,
    }
