"""`evaluate_odometry`: recordings x model sets x combinations x baselines -> a results folder.

This typed function IS the config schema of ``eval/odometry.py`` (jsonargparse builds the CLI
and the YAML format from its signature; see configs/eval/*.yaml). Results folder::

    out/config.yaml                resolved configuration (rerun with --config out/config.yaml)
    out/metrics.json               every row (recording x model x method), notes, repeatability
    out/errors.md|csv points.md|csv percent_of_raw.* rpe.* time.* repeatability.* leaderboard.md
    out/<recording>_trajectory.png  XY ground truth vs methods;  <recording>_error.png APE(t)
    out/<recording>/<model>/<method>.tum|.kitti   trajectories
"""

from __future__ import annotations

import json
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict
from multiprocessing import get_context
from pathlib import Path

from lidarenh.data.atomic import AtomicOutput, check_replaceable
from lidarenh.errors import ConfigError
from lidarenh.io.frame import CHANNELS
from lidarenh.odometry.detectors import detector_settings, evaluate_detectors
from lidarenh.odometry.pipeline import (
    ModelSpec,
    OdometrySettings,
    RecordingSpec,
    SamplingSettings,
    build_enhancer,
)
from lidarenh.odometry.report import TABLES, leaderboard, plot_recording, write_repeatability
from lidarenh.odometry.report import write_table as _write_table
from lidarenh.sampling.combos import combos_from_mapping, load_combos, paper_combos
from lidarenh.sampling.neighbourhood import PAPER_PRIOR_WORK, PriorWork


def evaluate_odometry(
    recordings: list[RecordingSpec],
    out: str = "results/odometry",
    models: list[ModelSpec] | None = None,
    combos: str | list[str] | dict | None = None,
    baselines: list[str] = ("raw", "voxel"),
    prior_work: list[str] = PAPER_PRIOR_WORK,
    sampling: SamplingSettings | None = None,
    odometry: OdometrySettings | None = None,
    workers: int = 1,
    detectors: list[dict] | None = None,
) -> dict:
    """Score keypoint sampling for KISS-ICP odometry on every recording (Algorithm 1).

    Args:
        recordings: recordings with (or without) ground truth.
        out: results folder, built beside its name and swapped in when complete (a killed
            run leaves the previous results); replaces an earlier results folder (one
            holding config.yaml) whole; a folder of other files is refused.
        models: SR / colorization checkpoint sets; none = native images only.
        combos: names of built-in combinations, a mapping name -> image kinds or a YAML file
            of one (default: all built-in ones, lidarenh.sampling.combos).
        baselines: any of "raw" (all points, KISS-ICP as shipped) and "voxel".
        prior_work: k_j neighbourhood settings "sig_rng" (paper: 4_7, 5_5, 7_5).
        sampling: detector and preprocessing settings.
        odometry: KISS-ICP settings shared by every method.
        workers: recordings evaluated in parallel (processes).
        detectors: overrides of `sampling`, one run of Algorithm 1 per entry, e.g. ORB and
            ALIKED (lidarenh.odometry.detectors); none = `sampling` alone.

    Returns:
        {"rows": [...], "notes": [...], "out": path}.
    """
    models = list(models) if models else [ModelSpec()]
    sampling = sampling or SamplingSettings()
    odometry = odometry or OdometrySettings()
    if not recordings:
        raise ConfigError("evaluate_odometry: expected at least one recording, found none")
    intensity = [c for c in CHANNELS if c != "range"]
    for where, channel in [("sampling", sampling.signal_channel)] + [
        (spec.path, spec.signal_channel) for spec in recordings if spec.signal_channel
    ]:
        if channel not in intensity:
            raise ConfigError(
                f"{where}: signal_channel: expected {', '.join(intensity)}, found {channel!r}"
            )
    unknown = [b for b in baselines if b not in ("raw", "voxel")]
    if unknown:
        raise ConfigError(f"baselines: expected raw and/or voxel, found {unknown}")
    if combos is None:
        combo_list = paper_combos()
    elif isinstance(combos, (dict, list)):
        combo_list = combos_from_mapping(combos)
    else:
        combo_list = load_combos(combos)
    priors = [PriorWork.parse(p) for p in prior_work]
    samplings = detector_settings(sampling, detectors)
    # loaded here, so a checkpoint of the wrong kind stops the run (exit 2) before any work
    enhancers = [(model.name, build_enhancer(model, sampling, threads=1)) for model in models]
    out_dir = Path(out)
    check_replaceable(out_dir, "config.yaml", "odometry results folder")  # before any work
    # the results folder is built beside `out` and swapped in when complete: a killed run
    # leaves the previous results as they were (lidarenh.data.atomic)
    with AtomicOutput(out_dir, overwrite=True, what="odometry results folder") as staged:
        staged.mkdir()
        _write_config(
            staged, recordings, models, combo_list, baselines, prior_work, sampling, odometry,
            workers, detectors, shown=out_dir,
        )
        rest = (combo_list, list(baselines), priors, samplings, odometry, staged)
        results = _score_recordings(recordings, models, enhancers, rest, workers)
        summary = write_results(results, staged)
    print(f"results in {out_dir}")
    return {**summary, "out": str(out_dir)}


def _score_recordings(recordings, models, enhancers, rest: tuple, workers: int) -> list[dict]:
    """evaluate_detectors on each recording, in `workers` processes when there are several;
    `rest`: (combos, baselines, priors, samplings, odometry, folder written to)."""
    if workers > 1 and len(recordings) > 1:
        # networks with parametrizations (spectral norm) do not pickle: workers load the
        # checkpoints themselves from the model specs
        args = [(spec, models, *rest, i) for i, spec in enumerate(recordings)]
        with ProcessPoolExecutor(
            min(workers, len(recordings)), mp_context=get_context("spawn")
        ) as pool:
            return list(pool.map(_evaluate_one, args))
    return [evaluate_detectors(spec, enhancers, *rest, i) for i, spec in enumerate(recordings)]


def _evaluate_one(args: tuple) -> dict:
    """Worker: load the model sets, then score one recording."""
    spec, models, combos, baselines, priors, samplings, odometry, out_dir, position = args
    enhancers = [(model.name, build_enhancer(model, samplings[0], threads=1)) for model in models]
    return evaluate_detectors(
        spec, enhancers, combos, baselines, priors, samplings, odometry, out_dir, position
    )


def write_results(results: list[dict], out_dir: Path) -> dict:
    """metrics.json, every table, plots and the leaderboard; prints the tables."""
    rows = [row for res in results for row in res["rows"]]
    notes = [note for res in results for note in res["notes"]]
    metrics = {
        "rows": rows,
        "notes": notes,
        "recordings": [
            {
                k: res[k]
                for k in (
                    "recording",
                    "path",
                    "frames",
                    "channels",
                    "repeatability",
                    "stage_seconds",
                )
            }
            for res in results
        ],
    }
    (out_dir / "metrics.json").write_text(json.dumps(metrics, indent=1))
    texts = [_write_table(rows, name, out_dir) for name in TABLES]
    texts.append(write_repeatability(results, out_dir))
    texts.append(leaderboard(results, out_dir))
    for res in results:
        plot_recording(res, out_dir)
    print("\n".join(texts))
    if notes:
        print("Notes:\n" + "\n".join(f"- {n}" for n in notes))
    return {"rows": rows, "notes": notes, "out": str(out_dir)}


def _write_config(
    out_dir: Path, recordings, models, combos, baselines, prior_work, sampling, odometry, workers,
    detectors=None, shown: Path | None = None,
) -> None:
    """out_dir/config.yaml: the resolved run; its ``out`` is `shown` (the final folder) when
    out_dir is the staging folder being built."""
    import yaml

    config = {
        "recordings": [asdict(r) for r in recordings],
        "out": str(shown or out_dir),
        "models": [asdict(m) for m in models],
        "combos": {c.name: list(c.images) for c in combos},
        "baselines": list(baselines),
        "prior_work": list(prior_work),
        "sampling": asdict(sampling),
        "odometry": asdict(odometry),
        "workers": workers,
        "detectors": [dict(d) for d in detectors] if detectors else None,
    }
    (out_dir / "config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
