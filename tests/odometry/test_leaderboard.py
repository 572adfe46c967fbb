"""The leaderboard ranks model sets by rmse relative to each recording's baseline."""

from __future__ import annotations

import math

from lidarenh.odometry.report import leaderboard


def _row(model, method, group, rmse):
    return {"model": model, "method": method, "group": group, "ape_trans_rmse": rmse}


def _recording(voxel, a, b):
    return {"repeatability": {}, "rows": [
        _row("baselines", "voxel", "baseline", voxel), _row("baselines", "raw", "baseline", 1e3),
        _row("A", "comb_0", "combo", a), _row("A", "comb_1", "combo", 2 * a),
        _row("B", "comb_0", "combo", b), _row("B", "4_7", "prior", b / 100),  # not a combo
    ]}


def test_a_large_recording_does_not_decide_the_ranking(tmp_path):
    # metres favour B (mean 4.10 m vs 4.51 m) only because the road recording is large;
    # relative to voxel A is better on the room (0.2 vs 2.0) and a little worse on the road
    results = [_recording(10.0, 9.0, 8.0), _recording(0.1, 0.02, 0.2)]
    text = leaderboard(results, tmp_path)
    rows = [line.split("|")[1:-1] for line in text.splitlines() if line.startswith("| ")][1:]
    assert [r[1].strip() for r in rows] == ["A", "B"]
    assert float(rows[0][2]) == round(math.sqrt(0.9 * 0.2), 3)
    assert float(rows[1][2]) == round(math.sqrt(0.8 * 2.0), 3)
    assert float(rows[0][3]) == 4.51 and float(rows[1][3]) == 4.1
    assert (tmp_path / "leaderboard.md").read_text() == text


def test_without_ground_truth_the_table_says_so(tmp_path):
    text = leaderboard([{"repeatability": {}, "rows": [{"model": "A", "method": "comb_0",
                                                        "group": "combo"}]}], tmp_path)
    assert "no recording with ground truth" in text
