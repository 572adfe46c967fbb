"""Several keypoint detectors in one downstream-score run: Algorithm 1 once per detector.

``detectors`` of eval/odometry.py lists overrides of the run's ``sampling`` settings, e.g. ORB
and the paper's ALIKE(D) (configs/eval/aliked.yaml)::

    detectors:
      - {}                                   # the run's sampling settings (ORB)
      - {detector: aliked, weights: ../shared/weights/aliked-n16.pth, max_keypoints: 1500,
         detection_threshold: 0.2, min_similarity: 0.8}

Each detector's rows get ``detector`` and a model-set name suffixed ``[name]`` (so the tables
and the leaderboard give every detector its own rows); its repeatability and plotted
trajectories are tagged the same way. The baselines (raw, voxel) do not depend on the detector
and run with the first only. Trajectories of the second and later detectors are written under
``out/<detector>/<recording>/``.
"""

from __future__ import annotations

from dataclasses import fields, replace
from pathlib import Path

from lidarenh.errors import ConfigError
from lidarenh.odometry.method_scores import safe_name
from lidarenh.odometry.pipeline import evaluate_recording
from lidarenh.odometry.settings import SamplingSettings


def detector_settings(sampling: SamplingSettings, detectors: list[dict] | None):
    """The sampling settings of each detector: `sampling` with each entry's overrides
    (`detectors` None or empty: `sampling` alone). Unknown keys or two entries with the same
    detector name -> ConfigError."""
    if not detectors:
        return [sampling]
    known = [f.name for f in fields(SamplingSettings)]
    out = []
    for i, overrides in enumerate(detectors):
        unknown = sorted(set(overrides or {}) - set(known))
        if not isinstance(overrides, dict) or unknown:
            raise ConfigError(f"detectors[{i}]: expected keys of sampling ({', '.join(known)}), "
                              f"found {unknown or overrides!r}")
        out.append(replace(sampling, **overrides))
    names = [s.name for s in out]
    if len(set(names)) < len(names):
        raise ConfigError(f"detectors: expected each detector (or label) once, found {names}; "
                          "give entries of one detector a label each")
    return out


def evaluate_detectors(spec, enhancers, combos, baselines, priors, samplings, odometry, out,
                       position: int = 0) -> dict:
    """:func:`~lidarenh.odometry.pipeline.evaluate_recording` for each sampling setting in
    `samplings`, merged into one result; with a single setting it is that call unchanged."""
    if len(samplings) == 1:
        return evaluate_recording(spec, enhancers, combos, baselines, priors, samplings[0],
                                  odometry, out, position)
    results = []
    for i, sampling in enumerate(samplings):
        where = out if i == 0 or out is None else Path(out) / safe_name(sampling.name)
        res = evaluate_recording(spec, enhancers, combos, baselines if i == 0 else [], priors,
                                 sampling, odometry, where, position)
        results.append(tag_detector(res, sampling.name))
    return merge_results(results)


def tag_detector(result: dict, detector: str) -> dict:
    """Rows, repeatability and plot curves of one recording's result, tagged with `detector`
    (baselines keep their names: they do not depend on it)."""
    rows = []
    for row in result["rows"]:
        row = dict(row)
        if row["group"] not in ("baseline", "sweep"):
            row["detector"] = detector
            row["model"] = f"{row['model']} [{detector}]"
        rows.append(row)
    repeatability = {}
    for key, value in result["repeatability"].items():
        model, _, kind = key.partition("/")
        repeatability[f"{model} [{detector}]/{kind}"] = value
    plot = dict(result["plot"])
    for part in ("methods", "errors"):
        plot[part] = {(name if name in _baselines(result) else f"{name} [{detector}]"): v
                      for name, v in result["plot"].get(part, {}).items()}
    return {**result, "rows": rows, "repeatability": repeatability, "plot": plot}


def _baselines(result: dict) -> set[str]:
    return {r["method"] for r in result["rows"] if r["group"] in ("baseline", "sweep")}


def merge_results(results: list[dict]) -> dict:
    """One recording's result from its per-detector results (the first one's frames, notes
    and ground truth; rows, repeatability, curves and stage seconds of all)."""
    first = results[0]
    plot = dict(first["plot"])
    for part in ("methods", "errors"):
        plot[part] = {k: v for res in results for k, v in res["plot"].get(part, {}).items()}
    plot["alignment"] = sorted({a for res in results for a in res["plot"].get("alignment", [])})
    stages: dict = {}
    for res in results:
        for stage, sec in res["stage_seconds"].items():
            stages[stage] = stages.get(stage, 0.0) + sec
    return {
        **first,
        "notes": list(dict.fromkeys(n for res in results for n in res["notes"])),
        "rows": [row for res in results for row in res["rows"]],
        "repeatability": {k: v for res in results for k, v in res["repeatability"].items()},
        "plot": plot,
        "stage_seconds": stages,
    }
