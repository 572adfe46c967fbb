"""`lidarenh info` and `lidarenh view` on real recordings, and their answers to bad input."""

from __future__ import annotations

import shutil
import subprocess
import sys

import numpy as np

from lidarenh.cli import main
from tests.conftest import ROOT, shared_path

CITY_BAG = "bags/os1-128-city-3scans.bag"
CITY_PCAP = "ouster/OS-1-128_v2.3.0_1024x10_lb_n3.pcap"


def one_sentence_error(capsys, argv):
    """Run the CLI; assert exit 2 and a single line with no traceback; return the message."""
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err
    assert len(err.splitlines()) == 1, err
    assert err.startswith(f"lidarenh {argv[0]}: error: ")
    return err


def test_info_on_a_cloud_folder(capsys):
    assert main(["info", str(shared_path("spinning/hilti"))]) == 0
    out = capsys.readouterr().out
    assert "32 x 2048" in out and "scans:" in out and " 30\n" in out
    assert "present range; absent signal, near_ir, reflectivity" in out
    assert "ground truth:  30 poses" in out


def test_info_on_the_staggered_city_bag(capsys):
    assert main(["info", str(shared_path(CITY_BAG))]) == 0
    out = capsys.readouterr().out
    assert "128 x 1024" in out
    assert "present range, near_ir, reflectivity; absent signal" in out
    assert "24,16,8,0" in out
    assert "3 poses" in out and "/os_cloud_node/points" in out


def test_view_writes_the_four_labelled_channels(tmp_path, capsys):
    import cv2

    out = tmp_path / "kitti.png"
    assert main(["view", str(shared_path("spinning/kitti-raw-intensity")), "--scan", "3",
                 "--out", str(out)]) == 0
    image = cv2.imread(str(out), cv2.IMREAD_GRAYSCALE)
    # 64 rows repeated twice to 128 per panel, plus a 22-pixel label band, four times
    assert image.shape == (4 * (22 + 128), 2176)  # the HDL-64E's ~2140 firings a turn
    panels = [image[i * 150 + 22 : (i + 1) * 150] for i in range(4)]
    range_panel, signal_panel, near_ir_panel, reflectivity_panel = panels
    assert range_panel.std() > 20 and signal_panel.std() > 20
    # absent channels are flat grey but for their "absent" label
    for panel in (near_ir_panel, reflectivity_panel):
        assert np.mean(panel == 72) > 0.95 and panel.max() == 255


def test_view_rejects_a_scan_out_of_range(tmp_path, capsys):
    err = one_sentence_error(capsys, ["view", str(shared_path("spinning/hilti")), "--scan", "30",
                                      "--out", str(tmp_path / "x.png")])
    assert "0..29" in err


def test_bad_paths_give_one_sentence_and_exit_code_2(tmp_path, capsys):
    assert "no such file" in one_sentence_error(capsys, ["info", str(tmp_path / "missing.bag")])
    (tmp_path / "empty").mkdir()
    assert "empty folder" in one_sentence_error(capsys, ["info", str(tmp_path / "empty")])
    random_bag = tmp_path / "random.bag"
    random_bag.write_bytes(np.random.default_rng(0).bytes(8192))
    err = one_sentence_error(capsys, ["view", str(random_bag), "--out", str(tmp_path / "v.png")])
    assert "random.bag" in err and "#ROSBAG V2.0" in err


def test_a_pcap_without_its_metadata_json(tmp_path, capsys):
    pcap = tmp_path / "lonely.pcap"
    shutil.copy(shared_path(CITY_PCAP), pcap)
    err = one_sentence_error(capsys, ["info", str(pcap)])
    assert "lonely.pcap" in err and "metadata" in err


def test_the_console_script_exits_2_without_a_traceback(tmp_path):
    result = subprocess.run([sys.executable, "-m", "lidarenh", "info", str(tmp_path / "nope")],
                            capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    assert result.stderr.strip().splitlines() == [
        f"lidarenh info: error: {tmp_path / 'nope'}: expected a recording (ROS1 .bag, ROS2 bag "
        "folder, Ouster .pcap/.osf, or point cloud files), found no such file or folder"
    ]


def test_info_json_is_the_readers_description(capsys):
    import json

    assert main(["info", str(shared_path("spinning/nuscenes")), "--json"]) == 0
    facts = json.loads(capsys.readouterr().out)
    assert facts["scans"] == 39 and facts["shape"] == [32, 1088]
    assert facts["channels_absent"] == ["signal", "near_ir", "reflectivity"]
