"""eval/projection_quality.py: per-scan rows, how found, points kept, ring order, spread and
fill on real recordings; a recording it cannot open is one sentence and exit 2."""

from __future__ import annotations

import pytest

from tests.conftest import shared_path, tool


def projection_quality():
    return tool("projection_quality")


@pytest.mark.slow  # ~8 s on 2 shared cores: fits 12 KITTI scans of 120 k points
def test_kitti_raw_lines_say_64_laser_rows_and_99_percent_kept(capsys):
    module = projection_quality()
    assert module.main([str(shared_path("spinning/kitti-raw-intensity")), "--scans", "2"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert "64 x 2176, rows from firing order, ring by ring" in lines[0]
    scans = [line.split() for line in lines[2:4]]
    assert [s[0] for s in scans] == ["0", "21"]
    for s in scans:
        assert s[1] == "64" and float(s[2]) >= 99.0 and s[4] == "yes"
    assert lines[-1].startswith("summary: rows 64 (firing order, ring by ring)")


def test_figures_of_one_frame_are_consistent():
    from lidarenh.io.clouds.folder import open_cloud_folder

    frame = open_cloud_folder(shared_path("spinning/hilti"))[29]
    q = projection_quality().scan_quality(frame)
    assert q["rows"] == 32 and q["ordered"] and q["level_ordered"]
    assert q["gap_ratio"] > 0.9  # Hesai XT32: 1 deg apart, evenly
    assert q["kept"] <= q["kept_distinct"] <= 100.0
    assert 0.0 <= q["fill_min"] <= q["fill_median"] <= 1.0
    assert q["steps_off"] < 0.1  # vertical neighbours one ring gap apart


def test_ring_steps_off_finds_a_row_holding_the_next_ring():
    import dataclasses

    from lidarenh.io.clouds.folder import open_cloud_folder

    frame = open_cloud_folder(shared_path("spinning/hilti"))[29]
    module = projection_quality()
    clean = module.ring_steps_off(frame)
    # over a quarter of the turn, row 10 holds ring 11 (and 11 ring 10): steps of 0 and 2 gaps
    cols = slice(0, frame.xyz.shape[1] // 4)
    arrays = {name: getattr(frame, name).copy() for name in ("xyz", "range", "point_index")}
    for a in arrays.values():
        a[[10, 11], cols] = a[[11, 10], cols]
    mixed = module.ring_steps_off(dataclasses.replace(frame, **arrays))
    far = (frame.point_index >= 0) & (frame.range > module.FAR_M)
    pairs = far[:-1] & far[1:]
    touched = 100.0 * pairs[9:12, cols].sum() / pairs.sum()  # pairs (9, 10), (10, 11), (11, 12)
    assert clean < 0.1 and touched > 1.0
    assert 0.9 * touched <= mixed - clean <= touched + 0.1  # each of them is flagged


def test_a_missing_recording_is_one_sentence_and_exit_2(tmp_path, capsys):
    assert projection_quality().main([str(tmp_path / "absent")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("projection_quality: error: ") and len(err.splitlines()) == 1


def test_broken_scans_are_flagged_in_one_warning_line_and_good_ones_are_not(capsys):
    module = projection_quality()
    hilti = str(shared_path("spinning/hilti"))
    assert module.main([hilti, "--scans", "2"]) == 0
    captured = capsys.readouterr()
    assert "warning" not in captured.err and "BROKEN" not in captured.out
    # 16 rows for 32 rings: two rings a row, points lost to collisions on every scan
    assert module.main([hilti, "--scans", "2", "--beams", "16"]) == 0
    captured = capsys.readouterr()
    assert sum(line.endswith("BROKEN") for line in captured.out.splitlines()) == 2
    flagged = [line for line in captured.err.splitlines() if "scans broken" in line]
    assert len(flagged) == 1 and "2 of 2 scans broken" in flagged[0] and "--beams" in flagged[0]
