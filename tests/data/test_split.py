"""Hold-out parsing, per-scan split, names of absent recordings, the split of last resort."""

import pytest

from lidarenh.data.split import assign_split, parse_holdout, present_names, tail_holdout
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


def test_present_names_keeps_what_names_a_recording():
    names = [names for names, _ in RECS]
    kept, line = present_names(parse_holdout(["kitti:0", "os0-128-lab-2scans:1", "hilti"]), names)
    assert kept == {"os0-128-lab-2scans": [1]}
    assert line == ("hold-out 'kitti', 'hilti' left out: not among this run's recordings "
                    "(os0-128-lab-2scans, os1-128-city-3scans, road-20scans)")
    assert present_names({"road-20scans": 2}, names, "source_weights") == ({"road-20scans": 2}, "")


def test_tail_holdout_takes_the_last_usable_scans_only_without_validation():
    labels = [["train"] * 5, ["train"] * 3, ["train"]]
    line = tail_holdout([(["a.bag", "a"], labels[0], [4]), (["b"], labels[1], []),
                         (["c"], labels[2], [])])
    assert labels == [["train", "train", "val", "val", "train"],  # scan 4 is empty
                      ["train", "train", "val"],  # never more than half
                      ["train"]]  # a single scan trains
    assert "holding out a:2,3 b:2 (" in line
    held = [["train", "val"]]
    assert tail_holdout([(["a"], held[0], [])]) == "" and held == [["train", "val"]]
    empty_val = ["train", "train", "val"]  # a "val" label on an empty scan is no validation
    assert "holding out a:1 (" in tail_holdout([(["a"], empty_val, [2])])


def test_tail_holdout_says_when_it_can_hold_out_nothing():
    labels = [["train"], ["train", "train"]]
    line = tail_holdout([(["a"], labels[0], []), (["b"], labels[1], [0])])
    assert labels == [["train"], ["train", "train"]]
    assert line.startswith("no validation scans: no recording has two usable scans")
