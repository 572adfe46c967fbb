"""`evaluate_odometry`: recordings x model sets x combinations x baselines -> a results folder.

This typed function IS the config schema of ``eval/odometry.py`` (jsonargparse builds the CLI
and the YAML format from its signature; see configs/eval/*.yaml). Results folder::

    out/config.yaml                resolved configuration (rerun with --config out/config.yaml)
    out/results.csv, results.json  every trajectory x baseline comparison, for programs
                                   (lidarenh.odometry.results_files; docs/evaluation.md)
    out/judged.md, leaderboard.md  intervals and paired verdicts (ties marked), for people
    out/metrics.json               every row (recording x model x method), notes, repeatability
    out/errors.md|csv points.md|csv percent_of_raw.* rpe.* time.* repeatability.*
    out/<recording>_trajectory.png  XY ground truth vs methods;  <recording>_error.png APE(t)
    out/<recording>_budgets.png    APE against points per frame (budget sweep, keypoint sets)
    out/<recording>/<model>/<method>.tum|.kitti   trajectories
    out/partials/unit-*.json       each unit's rows (lidarenh.odometry.shards)
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict
from multiprocessing import get_context
from pathlib import Path

from lidarenh.errors import ConfigError
from lidarenh.io.atomic import AtomicOutput, check_replaceable
from lidarenh.io.frame import CHANNELS
from lidarenh.odometry.bootstrap import BootstrapSettings
from lidarenh.odometry.budgets import SAMPLERS, parse_budget
from lidarenh.odometry.detectors import detector_settings, merge_results, tag_detector
from lidarenh.odometry.equal_budget import BudgetPlan
from lidarenh.odometry.judge import write_results
from lidarenh.odometry.method_scores import safe_name
from lidarenh.odometry.pipeline import (
    ModelSpec,
    OdometrySettings,
    RecordingSpec,
    SamplingSettings,
    build_enhancer,
    evaluate_recording,
)
from lidarenh.odometry.shards import (
    copy_trajectories,
    parse_shard,
    read_shards,
    units,
    write_partial,
)
from lidarenh.sampling.combos import combos_from_mapping, load_combos, paper_combos
from lidarenh.sampling.neighbourhood import PAPER_PRIOR_WORK, PriorWork


def evaluate_odometry(
    recordings: list[RecordingSpec] | None = None,
    out: str = "results/odometry",
    models: list[ModelSpec] | None = None,
    combos: str | list[str] | dict | None = None,
    baselines: list[str] = ("raw", "voxel"),
    prior_work: list[str] = PAPER_PRIOR_WORK,
    sampling: SamplingSettings | None = None,
    odometry: OdometrySettings | None = None,
    workers: int = 1,
    detectors: list[dict] | None = None,
    equal_budget: list[str] = SAMPLERS,
    budgets: list[int | str] = (),
    bootstrap: BootstrapSettings | None = None,
    timings: bool = False,
    shard: str | None = None,
    merge: list[str] | None = None,
    device: str = "auto",
) -> dict:
    """Score keypoint sampling for KISS-ICP odometry on every recording (Algorithm 1).

    Args:
        recordings: recordings with (or without) ground truth.
        out: results folder, built beside it and swapped in when complete; replaces an
            earlier results folder whole; a folder of other files is refused.
        models: SR / colorization checkpoint sets; none = native images only.
        combos: names of built-in combinations, a mapping name -> image kinds or a YAML file
            of one (default: all built-in ones, lidarenh.sampling.combos).
        baselines: any of "raw" (all points, KISS-ICP as shipped) and "voxel".
        prior_work: k_j neighbourhood settings "sig_rng" (paper: 4_7, 5_5, 7_5).
        sampling: detector and preprocessing settings.
        odometry: KISS-ICP settings shared by every method.
        workers: units (recording x detector x model set) scored in parallel processes.
        detectors: overrides of `sampling`, one run of Algorithm 1 per entry, e.g. ORB and
            ALIKED (lidarenh.odometry.detectors); none = `sampling` alone.
        equal_budget: subsamplers ("voxel", "random", "fps") keeping as many raw points as
            each keypoint method kept, frame by frame (lidarenh.odometry.budgets).
        budgets: the budget sweep: points per frame (500) or percent of raw ("2%") at which
            every `equal_budget` subsampler also runs, for the error-against-points plots.
        bootstrap: block length, draws, seed (also of the random subsamples), level.
        timings: write measured ms per frame into results.csv (then no longer the same
            bytes from run to run).
        shard: "K/N": score the K-th of N shards of the units (lidarenh.odometry.shards).
        merge: results folders of the shards of one config: build the tables from their
            partial results (every other option but `out` is read from them).
        device: where the models run: cpu, cuda or auto (CUDA when present).

    Returns:
        {"rows": [...], "notes": [...], "out": path}.
    """
    if merge:
        return merge_shards(list(merge), out)
    models, bootstrap = list(models or [ModelSpec()]), bootstrap or BootstrapSettings()
    sampling, odometry = sampling or SamplingSettings(), odometry or OdometrySettings()
    _check_options(recordings, sampling, baselines, equal_budget, budgets)
    combo_list = _combo_list(combos)
    priors = [PriorWork.parse(p) for p in prior_work]
    samplings = detector_settings(sampling, detectors)
    mine = units(len(recordings), len(samplings), len(models), parse_shard(shard))
    # loaded here, so a checkpoint of the wrong kind stops the run (exit 2) before any work
    enhancers = [(m.name, build_enhancer(m, sampling, 1, device)) for m in models]
    plan = BudgetPlan(list(equal_budget), list(budgets), bootstrap.seed)
    out_dir = Path(out)
    check_replaceable(out_dir, "config.yaml", "odometry results folder")  # before any work
    # built beside `out`, swapped in when complete (lidarenh.io.atomic)
    with AtomicOutput(out_dir, overwrite=True, what="odometry results folder") as staged:
        staged.mkdir()
        extra = {"equal_budget": list(equal_budget), "budgets": list(budgets),
                 "bootstrap": asdict(bootstrap), "timings": timings, "shard": shard,
                 "device": device}
        config = _write_config(staged, recordings, models, combo_list, baselines, prior_work,
                               sampling, odometry, workers, detectors, out_dir, extra)
        job = (recordings, models, combo_list, list(baselines), priors, samplings, odometry,
               plan, staged, device)
        found = _score_units(job, enhancers, mine, workers)
        summary = {"rows": [], "notes": []} if shard else write_results(
            _by_recording(found, len(recordings), len(samplings), len(models)), staged, config)
    print(f"results in {out_dir}" if shard is None else f"partial results of shard {shard} "
          f"({len(mine)} units) in {out_dir}; merge the shards with --merge")
    return {**summary, "out": str(out_dir)}


def _combo_list(combos) -> list:
    """The combinations a run scores: built-in names, a mapping or a YAML file (None: all)."""
    if combos is None:
        return paper_combos()
    if isinstance(combos, (dict, list)):
        return combos_from_mapping(combos)
    return load_combos(combos)


def _check_options(recordings, sampling, baselines, equal_budget, budgets) -> None:
    """ConfigError (one sentence) for a signal channel, baseline, subsampler or budget that
    cannot be."""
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
    unknown = [s for s in equal_budget if s not in SAMPLERS]
    if unknown:
        raise ConfigError(f"equal_budget: expected some of {', '.join(SAMPLERS)}, found {unknown}")
    if budgets and not equal_budget:
        raise ConfigError("budgets: expected equal_budget samplers to sweep, found none")
    for entry in budgets:
        parse_budget(entry, 100)


def merge_shards(folders: list[str], out: str) -> dict:
    """Tables, plots and results files of a run from its shards' partial results."""
    config, found = read_shards(folders)
    out_dir = Path(out)
    check_replaceable(out_dir, "config.yaml", "odometry results folder")
    with AtomicOutput(out_dir, overwrite=True, what="odometry results folder") as staged:
        staged.mkdir()
        full = {**config, "out": str(out_dir), "merged_from": [str(f) for f in folders]}
        import yaml

        (staged / "config.yaml").write_text(yaml.safe_dump(full, sort_keys=False))
        copy_trajectories(folders, staged)
        for unit, result in sorted(found.items()):
            write_partial(staged, unit, result)
        detectors = len(config.get("detectors") or [None])
        summary = write_results(_by_recording(found, len(config["recordings"]), detectors,
                                              len(config["models"])), staged, full)
    print(f"results in {out_dir} (merged from {len(folders)} shards)")
    return {**summary, "out": str(out_dir)}


def _by_recording(found: dict, recordings: int, detectors: int, models: int) -> list[dict]:
    """One result per recording: each detector's model-set units merged, then its detectors."""
    out = []
    for r in range(recordings):
        parts = [merge_results([found[(r, d, m)] for m in range(models)]) if models > 1
                 else found[(r, d, 0)] for d in range(detectors)]
        out.append(parts[0] if detectors == 1 else merge_results(parts))
    return out


def _score_units(job: tuple, enhancers, mine: list[tuple], workers: int) -> dict:
    """unit -> result (as written to and read back from its partial file) of every unit in
    `mine`, in `workers` processes when there are several."""
    staged = job[-2]
    if workers > 1 and len(mine) > 1:
        # networks with parametrizations (spectral norm) do not pickle: workers load the
        # checkpoints themselves from the model specs
        with ProcessPoolExecutor(min(workers, len(mine)), mp_context=get_context("spawn")) as pool:
            results = list(pool.map(_evaluate_unit, [(job, None, u, i) for i, u in
                                                     enumerate(mine)]))
    else:
        results = [_evaluate_unit((job, enhancers, u, i)) for i, u in enumerate(mine)]
    return {u: write_partial(staged, u, res) for u, res in zip(mine, results, strict=True)}


def _evaluate_unit(args: tuple) -> dict:
    """One (recording, detector, model set) unit; loads its model set when `enhancers` is
    None (a worker process). The first model set's unit also runs the native combinations and
    the prior work, and with the first detector the baselines and the budget sweep."""
    job, enhancers, (r, d, m), position = args
    recordings, models, combos, baselines, priors, samplings, odometry, plan, staged, dev = job
    enhancer = (enhancers[m] if enhancers is not None
                else (models[m].name, build_enhancer(models[m], samplings[0], 1, dev)))
    mine = combos if m == 0 else [c for c in combos if c.needs_sr or c.needs_colour]
    where = staged if d == 0 else staged / safe_name(samplings[d].name)
    res = evaluate_recording(recordings[r], [enhancer], mine,
                             baselines if d == m == 0 else [], priors if m == 0 else [],
                             samplings[d], odometry, where, position, plan, len(models))
    return res if len(samplings) == 1 else tag_detector(res, samplings[d].name)


def _write_config(
    out_dir: Path, recordings, models, combos, baselines, prior_work, sampling, odometry, workers,
    detectors=None, shown: Path | None = None, extra: dict | None = None,
) -> dict:
    """out_dir/config.yaml: the resolved run; its ``out`` is `shown` (the final folder) when
    out_dir is the staging folder being built. Returns the config as written."""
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
        **(extra or {}),
    }
    (out_dir / "config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
    return config
