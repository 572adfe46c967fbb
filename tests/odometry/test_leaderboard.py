"""The leaderboard ranks model sets by rmse relative to each recording's baseline, each on the
combinations that use its models."""

from __future__ import annotations

import math

from lidarenh.odometry.report import NATIVE, leaderboard

SR = {"rng": 10.0, "rng_2r": 20.0}  # points per kind of a combination that uses an SR model
PLAIN = {"rng": 10.0, "sig": 10.0}


def _row(model, method, group, rmse, kinds=None):
    return {"model": model, "method": method, "group": group, "ape_trans_rmse": rmse,
            "points_per_kind": kinds or {}}


def _recording(voxel, a, b, native):
    return {"repeatability": {"A/rng": 0.5, "A/rng_2r": 0.9, "B/rng_2r": 0.7}, "rows": [
        _row("baselines", "voxel", "baseline", voxel), _row("baselines", "raw", "baseline", 1e3),
        # native combinations run once, under the first model set's name
        _row("A", "rng_sig", "combo", native, PLAIN),
        _row("A", "comb_0", "combo", a, SR), _row("A", "comb_1", "combo", 2 * a, SR),
        _row("B", "comb_0", "combo", b, SR), _row("B", "4_7", "prior", b / 100, PLAIN),
    ]}


def _ranked(text):
    return [line.split("|")[1:-1] for line in text.splitlines() if line.startswith("| ")][1:]


def test_a_large_recording_does_not_decide_the_ranking(tmp_path):
    # metres favour B (mean 4.10 m vs 4.51 m) only because the road recording is large;
    # relative to voxel A is better on the room (0.2 vs 2.0) and a little worse on the road
    results = [_recording(10.0, 9.0, 8.0, 50.0), _recording(0.1, 0.02, 0.2, 0.5)]
    text = leaderboard(results, tmp_path)
    rows = _ranked(text)
    assert [r[1].strip() for r in rows] == ["A", "B", NATIVE]
    assert float(rows[0][2]) == round(math.sqrt(0.9 * 0.2), 3)
    assert float(rows[1][2]) == round(math.sqrt(0.8 * 2.0), 3)
    assert float(rows[0][3]) == 4.51 and float(rows[1][3]) == 4.1
    assert float(rows[0][5]) == 0.9 and float(rows[2][5]) == 0.5  # rng_2r for A, rng native
    assert (tmp_path / "leaderboard.md").read_text() == text


def test_native_combinations_are_not_credited_to_the_first_model_set(tmp_path):
    # the native rng_sig beats every SR combination: it must not lift A above B
    results = [_recording(1.0, 0.8, 0.6, 0.1)]
    rows = _ranked(leaderboard(results, tmp_path))
    assert [r[1].strip() for r in rows] == [NATIVE, "B", "A"]
    assert float(rows[2][2]) == 0.8


def test_without_ground_truth_the_table_says_so(tmp_path):
    text = leaderboard([{"repeatability": {}, "rows": [_row("A", "comb_0", "combo", 1.0)]}],
                       tmp_path)
    assert "no recording with ground truth" not in text
    text = leaderboard([{"repeatability": {}, "rows": [{"model": "A", "method": "comb_0",
                                                        "group": "combo"}]}], tmp_path)
    assert "no recording with ground truth" in text
