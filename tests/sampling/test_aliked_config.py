"""ALIKE(D) as in the paper: cosine mutual-NN matching above 0.8, configs/eval/aliked.yaml next
to ORB, and per-detector rows in the downstream tables."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from lidarenh.errors import ConfigError
from lidarenh.odometry.detectors import detector_settings
from lidarenh.odometry.settings import SamplingSettings
from lidarenh.sampling.matching import cosine_similarities, match_features, mnn_match
from tests.conftest import WEIGHTS, shared_path, tool

ROOT = Path(__file__).resolve().parents[2]
CONFIG = ROOT / "configs" / "eval" / "aliked.yaml"
PCAP = "ouster/OS-1-128_v2.3.0_1024x10_lb_n3.pcap"


def _unit(x: np.ndarray) -> np.ndarray:
    return (x / np.linalg.norm(x, axis=1, keepdims=True)).astype(np.float32)


def test_cosine_mnn_keeps_mutual_best_above_the_bound():
    rng = np.random.default_rng(0)
    a = _unit(rng.normal(size=(50, 128)))
    perm = rng.permutation(50)
    b = _unit(a[perm] + rng.normal(scale=0.03, size=a.shape))
    b[:10] = _unit(rng.normal(size=(10, 128)))  # ten keypoints of B seen nowhere in A
    pairs = mnn_match(a, b, min_similarity=0.8)
    sim = cosine_similarities(a, b)
    assert len(pairs) == 40 and np.all(sim[pairs[:, 0], pairs[:, 1]] > 0.8)
    assert np.array_equal(perm[pairs[:, 1]], pairs[:, 0])
    swapped = mnn_match(b, a, min_similarity=0.8)
    assert {tuple(p) for p in pairs} == {(j, i) for i, j in swapped}
    # the bound is what drops a mutual best: without it the unrelated ten can pair up
    assert len(mnn_match(a, b)) >= len(pairs)
    assert len(mnn_match(a, b, min_similarity=0.999)) == 0


def test_cosine_rule_leaves_binary_descriptors_to_hamming():
    rng = np.random.default_rng(1)
    desc = rng.integers(0, 256, (30, 32), dtype=np.uint8)
    prev = {"descriptors": desc, "plane": np.zeros(30, np.int64)}
    cur = {"descriptors": desc[::-1].copy(), "plane": np.zeros(30, np.int64)}
    assert np.array_equal(match_features(prev, cur, min_similarity=0.8),
                          match_features(prev, cur))
    with pytest.raises(ValueError, match="float descriptors"):
        mnn_match(desc, desc, min_similarity=0.8)


def test_detector_settings_from_overrides():
    base = SamplingSettings(detector="orb", max_keypoints=500, signal_channel="reflectivity")
    orb, aliked = detector_settings(base, yaml.safe_load(CONFIG.read_text())["detectors"])
    assert orb == base
    assert (aliked.detector, aliked.max_keypoints, aliked.min_similarity) == ("aliked", 1500, 0.8)
    assert aliked.detection_threshold == 0.2 and aliked.signal_channel == "reflectivity"
    assert Path(aliked.weights).name == "aliked-n16.pth"
    assert detector_settings(base, None) == [base]
    with pytest.raises(ConfigError, match="detectors\\[1\\]"):
        detector_settings(base, [{}, {"detektor": "aliked"}])
    with pytest.raises(ConfigError, match=r"each detector \(or label\) once"):
        detector_settings(base, [{}, {"max_keypoints": 10}])


@pytest.mark.slow
def test_aliked_cosine_tracking_on_consecutive_real_scans():
    """The paper's ALIKED settings on two consecutive city scans: tracked pairs are mutual
    best by cosine similarity and all above 0.8; fewer than without the bound."""
    from lidarenh.io.sources import open_recording
    from lidarenh.preprocess.paper import preprocess_range
    from lidarenh.sampling.keypoints import make_detector

    weights = shared_path("aliked-n16.pth", WEIGHTS)
    recording = open_recording(shared_path(PCAP))
    detector = make_detector("aliked", max_keypoints=1500, weights=str(weights),
                             detection_threshold=0.2)
    feats = [detector({"image": preprocess_range(recording[i].range)}) for i in (0, 1)]
    assert all(0 < len(f["keypoints"]) <= 1500 for f in feats)
    cosine = match_features(feats[0], feats[1], min_similarity=0.8)
    plain = match_features(feats[0], feats[1])
    sim = cosine_similarities(feats[0]["descriptors"], feats[1]["descriptors"])
    assert len(cosine) > 50 and np.all(sim[cosine[:, 0], cosine[:, 1]] > 0.8)
    assert len(cosine) < len(plain)


@pytest.mark.slow
def test_quick_config_with_aliked_runs_both_detectors(tmp_path):
    shared_path(PCAP)
    shared_path("aliked-n16.pth", WEIGHTS)
    out = tmp_path / "quick"
    rc = tool("odometry").cli_main([
        "--config", str(ROOT / "configs" / "eval" / "quick.yaml"),
        "--config", str(CONFIG), f"--out={out}"])
    assert rc == 0
    rows = json.loads((out / "metrics.json").read_text())["rows"]
    by = {(r.get("detector"), r["method"]): r for r in rows}
    for detector in ("orb", "aliked"):
        row = by[(detector, "rng_sig")]
        assert row["model"] == f"native [{detector}]" and np.isfinite(row["ape_trans_rmse"])
        assert 0 < row["points_per_kind"]["rng"] / 3 <= 1500  # 3 scans, at most 1500 each
    assert (None, "voxel") in by and (None, "raw") in by  # baselines once, untagged
    errors = (out / "errors.md").read_text()
    assert "native [aliked]/rng_sig" in errors and "native [orb]/rng_sig" in errors
    assert "4_7 [aliked]" in errors
    board = (out / "leaderboard.md").read_text()
    assert "native images (no model) [aliked]" in board and "[orb]" in board
    assert (out / "aliked" / "city" / "native" / "rng_sig.tum").is_file()
    assert yaml.safe_load((out / "config.yaml").read_text())["detectors"][1]["detector"] == \
        "aliked"


@pytest.mark.slow
def test_lidarenh_sample_with_the_papers_aliked_settings(tmp_path):
    """`lidarenh sample` takes the same ALIKED settings; the cosine bound tracks fewer
    keypoints on the second scan than plain MNN, and sampler.json records it."""
    from lidarenh.cli import main

    pcap = shared_path(PCAP)
    weights = shared_path("aliked-n16.pth", WEIGHTS)
    common = [str(pcap), "--combo", "rng_sig", "--detector", "aliked", "--weights", str(weights),
              "--max-keypoints", "1500", "--detection-threshold", "0.2",
              "--signal-channel", "reflectivity", "--scans", "2", "--format", "npz"]
    assert main(["sample", *common, "--min-similarity", "0.8", "--out", str(tmp_path / "cos")]) == 0
    assert main(["sample", *common, "--out", str(tmp_path / "plain")]) == 0
    info = json.loads((tmp_path / "cos" / "sampler.json").read_text())
    assert info["detector"] == "aliked" and info["min_similarity"] == 0.8
    kept = {name: len(np.load(tmp_path / name / "000001.npz")["indices"])
            for name in ("cos", "plain")}
    assert 0 < kept["cos"] < kept["plain"]
