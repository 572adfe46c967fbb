"""Hold-out parsing and per-scan split."""

import pytest

from lidarenh.data.split import assign_split, parse_holdout
from lidarenh.errors import ConfigError

RECS = [
    (["os1-128-city-3scans.bag", "os1-128-city-3scans", "00-os1-128-city-3scans"], 3),
    (["os0-128-lab-2scans", "01-os0-128-lab-2scans"], 2),
    (["road-20scans", "02-road-20scans"], 20),
]


def test_parse_forms_agree():
    as_str = parse_holdout("os1-128-city-3scans.bag:2,os0-128-lab-2scans:0,1")
    as_list = parse_holdout(
        ["os1-128-city-3scans.bag:2", "os0-128-lab-2scans:0", "os0-128-lab-2scans:1"]
    )
    as_dict = parse_holdout({"os1-128-city-3scans.bag": 2, "os0-128-lab-2scans": [1, 0]})
    assert as_str == as_list == as_dict == {
        "os1-128-city-3scans.bag": [2],
        "os0-128-lab-2scans": [0, 1],
    }
    assert parse_holdout(["nuscenes"]) == {"nuscenes": None}
    assert parse_holdout(None) == {}


def test_issue_holdout_split():
    holdout = parse_holdout(["os1-128-city-3scans.bag:2", "os0-128-lab-2scans:1"])
    split = assign_split(RECS, holdout, val_fraction=0.1)
    assert split[0] == ["train", "train", "val"]
    assert split[1] == ["train", "val"]
    assert split[2] == ["train"] * 18 + ["val"] * 2  # tail 10 % of the other recording


def test_whole_recording_and_stem_names():
    split = assign_split(RECS, parse_holdout("os1-128-city-3scans"), 0.0)
    assert split[0] == ["val"] * 3 and "val" not in split[1] + split[2]


def test_bad_holdouts():
    with pytest.raises(ConfigError, match="names no recording"):
        assign_split(RECS, parse_holdout("kitti:0"), 0.0)
    with pytest.raises(ConfigError, match="has 2 scans"):
        assign_split(RECS, parse_holdout("os0-128-lab-2scans:5"), 0.0)
    with pytest.raises(ConfigError):
        assign_split(RECS, {}, 1.0)
