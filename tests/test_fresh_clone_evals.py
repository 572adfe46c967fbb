"""configs/eval/real.yaml and configs/eval/verdict.yaml run from a fresh clone: every model is
a committed file in checkpoints/reference/ (or a ../shared/weights file), every recording is
under ../shared/data or simulated into outputs/sim by a command in the config's header, and
each model set loads as the kind its entry says."""

from __future__ import annotations

import re
import subprocess

import pytest

from lidarenh.odometry.settings import build_enhancer
from tests.conftest import ROOT, SHARED
from tests.test_configs import load_eval_config

CONFIGS = [ROOT / "configs/eval/real.yaml", ROOT / "configs/eval/verdict.yaml"]
IDS = [c.name for c in CONFIGS]


def model_paths(init) -> list[str]:
    return [p for m in init.models for p in [*m.sr, *([m.colorizer] if m.colorizer else [])]]


def committed(path: str) -> bool:
    """True when git tracks `path` (a file, or a folder with tracked files)."""
    out = subprocess.run(["git", "ls-files", "--", path], cwd=ROOT, capture_output=True,
                         text=True, check=False)
    return out.returncode == 0 and bool(out.stdout.strip())


@pytest.mark.parametrize("config", CONFIGS, ids=IDS)
def test_models_are_committed_reference_files(config):
    init = load_eval_config([config])
    paths = model_paths(init)
    assert paths, f"{config.name}: expected at least one model set with models"
    for path in paths:
        if path.startswith("../shared/"):
            assert (ROOT / path).resolve().is_relative_to(SHARED / "weights"), path
            continue
        assert path.startswith("checkpoints/reference/"), f"{config.name}: {path} not shipped"
        assert (ROOT / path).exists(), f"{config.name}: {path} is missing"
        assert committed(path), f"{config.name}: {path} is not committed"


@pytest.mark.parametrize("config", CONFIGS, ids=IDS)
def test_recordings_are_shared_or_simulated_by_the_header(config):
    init = load_eval_config([config])
    header = " ".join(line for line in config.read_text().splitlines() if line.startswith("#"))
    simulated = set(re.findall(r"lidarenh simulate .*? --out (\S+)", header))
    for spec in init.recordings:
        if spec.path.startswith("../shared/"):
            continue
        assert spec.path in simulated, f"{config.name}: {spec.path} has no simulate command"
        assert spec.path.startswith("outputs/sim/")


@pytest.mark.slow  # loads torch checkpoints and ONNX sessions: ~30 s on 2 busy cores
@pytest.mark.parametrize("config", CONFIGS, ids=IDS)
def test_model_sets_load_as_their_kind(config):
    init = load_eval_config([config])
    for path in model_paths(init):
        if not (ROOT / path).exists():
            pytest.skip(f"{path} is absent (../shared/weights or a reference model)")
    for model in init.models:
        enhancer = build_enhancer(model, init.sampling, threads=1)
        expected = {"sr": len(model.sr), "colorizer": model.colorizer is not None}
        assert len(enhancer.super_resolvers) == expected["sr"], model.name
        assert (enhancer.colorizer is not None) == expected["colorizer"], model.name


def test_verdict_compares_camera_and_lidar_models_at_equal_budgets():
    init = load_eval_config([ROOT / "configs/eval/verdict.yaml"])
    names = [m.name for m in init.models]
    assert names[0] == "native" and not init.models[0].sr and not init.models[0].colorizer
    assert {"camera-carn-m", "lidar-trained"} <= set(names), names
    camera = next(m for m in init.models if m.name == "camera-carn-m")
    card = (ROOT / camera.sr[0] / "model.json").read_text()
    assert "carn_m-div2k.pth" in card and '"channel": "signal"' in card
    lidar = next(m for m in init.models if m.name == "lidar-trained")
    assert all(p.startswith("checkpoints/reference/") for p in lidar.sr)
    assert {"voxel", "random", "fps"} <= set(init.equal_budget) and init.budgets
    whole = [s for s in init.recordings if s.label == "balm-0-69"]
    assert whole and whole[0].first_scan == 0 and whole[0].max_scans is None  # all 70 scans
    labels = {spec.label for spec in init.recordings}
    assert {"balm-52-69", "city", "hall", "corridor"} <= labels, labels
