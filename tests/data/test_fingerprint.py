"""Source fingerprints: stable when untouched, changed by edits, additions and side files."""

import os

from lidarenh.data.fingerprint import fingerprint


def test_folder_fingerprint(tmp_path):
    bag = tmp_path / "lab"
    bag.mkdir()
    meta = "rosbag2_bagfile_information: {}\n"
    (bag / "metadata.yaml").write_text(meta)
    (bag / "lab_0.db3").write_bytes(b"\0" * 4096)
    first = fingerprint(bag)
    assert first == fingerprint(bag)
    assert first["files"] == 2 and first["bytes"] == 4096 + len(meta)
    (bag / "metadata.yaml").write_text("rosbag2_bagfile_information: {x}\n")
    os.utime(bag / "metadata.yaml", ns=(1, 1))
    second = fingerprint(bag)
    assert second["sha256"] != first["sha256"]
    (bag / "extra.txt").write_text("x")
    assert fingerprint(bag)["sha256"] != second["sha256"]


def test_pcap_includes_its_metadata_json(tmp_path):
    pcap = tmp_path / "drive.pcap"
    pcap.write_bytes(b"\xd4\xc3\xb2\xa1" + b"\0" * 20)
    without = fingerprint(pcap)
    (tmp_path / "drive.json").write_text('{"beam_intrinsics": {}}')
    with_json = fingerprint(pcap)
    assert with_json["files"] == 2 and with_json["sha256"] != without["sha256"]
    (tmp_path / "drive.json").write_text('{"beam_intrinsics": {"x": 1}}')
    assert fingerprint(pcap)["sha256"] != with_json["sha256"]
