"""results.csv / results.json of eval/odometry.py on real recordings: the contract, the
equal-budget partners, determinism (run to run, workers 1 and 2, shards merged)."""

from __future__ import annotations

import csv
import json

import pytest

from lidarenh.odometry.results_files import COLUMNS
from tests.conftest import shared_path, tool

PCAP = "ouster/OS-1-128_v2.3.0_1024x10_lb_n3.pcap"
LAB = "bags/os0-128-lab-2scans"
VERDICTS = {"better", "worse", "tie"}


def _run(out, *extra, recordings=None):
    recordings = recordings or f"[{{path: {shared_path(PCAP)}, name: city}}]"
    rc = tool("odometry").cli_main([
        f"--recordings={recordings}", f"--out={out}", "--combos=[rng_only]", "--prior_work=[]",
        "--sampling.signal_channel=reflectivity", "--bootstrap.min_frames=2",
        "--bootstrap.draws=200", *extra,
    ])
    assert rc == 0
    path = out / "results.csv"
    return path.read_bytes() if path.exists() else None


def _rows(out):
    with open(out / "results.csv", newline="") as fh:
        reader = csv.DictReader(fh)
        assert reader.fieldnames[: len(COLUMNS)] == COLUMNS
        return list(reader)


@pytest.mark.realdata
def test_results_csv_follows_the_contract_with_equal_budget_partners(tmp_path):
    out = tmp_path / "res"
    _run(out, '--budgets=[200, "1%"]')
    rows = _rows(out)
    key = [r for r in rows if r["method"] == "rng_only" and r["budget"] == "own"]
    assert {r["baseline"] for r in key} == {"raw", "voxel", "voxel_eq", "random_eq", "fps_eq"}
    for r in key:
        assert r["verdict"] in VERDICTS and r["model"] == "native" and r["detector"] == "orb"
        lo, diff, hi = float(r["diff_lo"]), float(r["diff_ape_rmse_m"]), float(r["diff_hi"])
        assert lo <= diff <= hi
        assert r["verdict"] == ("better" if hi < 0 else "worse" if lo > 0 else "tie")
        assert float(r["ape_rmse_lo"]) <= float(r["ape_rmse_m"]) <= float(r["ape_rmse_hi"])
        assert float(r["seg_trans_pct"]) > 0 and float(r["seg_rot_deg_per_m"]) >= 0
        assert r["ms_per_frame"] == ""  # measured time only with timings: true
    partners = [r for r in rows if r["budget"] == "match:rng_only"]
    assert sorted(r["method"] for r in partners) == ["fps", "random", "voxel"]
    assert {r["points_per_frame"] for r in partners} == {key[0]["points_per_frame"]}
    sweep = {(r["method"], r["budget"]) for r in rows if r["group"] == "sweep"}
    assert sweep == {(k, b) for k in ("voxel", "random", "fps") for b in ("200", "1%")}
    assert [r["baseline"] for r in rows if r["method"] == "raw"] == [""]
    doc = json.loads((out / "results.json").read_text())
    assert doc["config"]["budgets"] == [200, "1%"] and "kiss-icp" in doc["versions"]
    assert doc["git_commit"]
    (rec,) = doc["recordings"]
    own = next(r for r in rec["rows"] if r["method"] == "rng_only" and r["budget"] == "own")
    assert len(own["points"]) == 3 and sum(own["points"]) / 3 == pytest.approx(
        float(key[0]["points_per_frame"]), abs=0.05)
    assert (out / "city_budgets.png").stat().st_size > 10_000
    assert "too short" not in (out / "leaderboard.md").read_text()


@pytest.mark.realdata
def test_a_recording_too_short_to_rank_says_so(tmp_path):
    out = tmp_path / "res"
    _run(out, "--equal_budget=[fps]", "--bootstrap.min_frames=10")
    assert {r["verdict"] for r in _rows(out) if r["baseline"]} == {"tie"}
    assert "city**: too short to rank (3 frames < 10)" in (out / "leaderboard.md").read_text()


@pytest.mark.slow
@pytest.mark.realdata
def test_runs_workers_and_merged_shards_write_the_same_results_csv(tmp_path):
    both = (f"[{{path: {shared_path(PCAP)}, name: city}}, "
            f"{{path: {shared_path(LAB)}, name: lab, signal_channel: signal}}]")
    first = _run(tmp_path / "a", recordings=both)
    assert first == _run(tmp_path / "b", recordings=both)
    assert first == _run(tmp_path / "c", "--workers=2", recordings=both)
    for k in (1, 2):
        assert _run(tmp_path / f"part{k}", f"--shard={k}/2", recordings=both) is None
    rc = tool("odometry").cli_main(
        ["--merge", str(tmp_path / "part1"), str(tmp_path / "part2"), f"--out={tmp_path / 'm'}"])
    assert rc == 0 and (tmp_path / "m" / "results.csv").read_bytes() == first
    assert (tmp_path / "m" / "lab" / "native" / "rng_only.tum").is_file()


@pytest.mark.realdata
def test_merging_an_incomplete_set_of_shards_is_one_sentence(tmp_path, capsys):
    both = (f"[{{path: {shared_path(PCAP)}, name: city}}, "
            f"{{path: {shared_path(LAB)}, name: lab, signal_channel: signal}}]")
    _run(tmp_path / "part1", "--shard=1/2", "--equal_budget=[]", recordings=both)
    rc = tool("odometry").cli_main(
        ["--merge", str(tmp_path / "part1"), f"--out={tmp_path / 'm'}"])
    assert rc == 2 and not (tmp_path / "m").exists()
    assert "missing (recording, detector, model set) [(1, 0, 0)]" in capsys.readouterr().err


@pytest.mark.realdata
def test_one_detector_at_two_caps_gives_a_keypoint_curve(tmp_path):
    out = tmp_path / "res"
    _run(out, "--equal_budget=[fps]", "--budgets=[300]", "--detectors=[{label: orb-100, "
         "max_keypoints: 100}, {label: orb-400, max_keypoints: 400}]")
    own = {r["detector"]: float(r["points_per_frame"]) for r in _rows(out)
           if r["method"] == "rng_only" and r["baseline"] == "fps_eq"}
    assert set(own) == {"orb-100", "orb-400"} and own["orb-100"] < own["orb-400"]
    from lidarenh.odometry.bootstrap import BootstrapSettings
    from lidarenh.odometry.budget_plot import _keypoint_curves
    from lidarenh.odometry.results import score_recording

    rows = json.loads((out / "metrics.json").read_text())["rows"]
    assert all("series" not in r for r in rows)  # metrics.json stays small
    parts = [json.loads(p.read_text())["result"] for p in sorted((out / "partials").iterdir())]
    scored = score_recording([r for p in parts for r in p["rows"]], BootstrapSettings(), "orb")
    (curve,) = _keypoint_curves([s for s in scored if s.row["group"] == "combo"])
    assert curve.shape == (2, 2) and curve[0, 0] < curve[1, 0]


def test_two_entries_of_one_detector_need_labels():
    from lidarenh.errors import ConfigError
    from lidarenh.odometry.detectors import detector_settings
    from lidarenh.odometry.settings import SamplingSettings

    with pytest.raises(ConfigError, match="give entries of one detector a label each"):
        detector_settings(SamplingSettings(), [{"max_keypoints": 100}, {"max_keypoints": 400}])
    two = detector_settings(SamplingSettings(), [{"label": "a"}, {"label": "b"}])
    assert [s.name for s in two] == ["a", "b"]
