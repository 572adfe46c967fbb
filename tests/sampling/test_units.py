"""The unit check on real recordings: the reference signal model against BALM, the lab bag,
TIERS and KITTI-raw remission; the camera CARN-M (per-scan 8-bit) against all of them."""

from __future__ import annotations

from pathlib import Path

import pytest

from lidarenh.checkpoint import load_checkpoint
from lidarenh.data.store import channel_valid
from lidarenh.io.images import ImageFolder
from lidarenh.io.sources import open_recording
from lidarenh.runtime import read_card
from lidarenh.sampling.units import models_mismatch, unit_mismatch
from tests.conftest import shared_path

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = ROOT / "checkpoints" / "reference"
KITTI = "spinning/kitti-raw-intensity/clouds"


@pytest.fixture(scope="module")
def signal_info() -> dict:
    return load_checkpoint(REFERENCE / "sr-signal-x2.ckpt", expected_kind="sr")[1]


def _signal(path: Path, scan: int = 0):
    frame = open_recording(path)[scan]
    return frame.signal, channel_valid(frame, "signal")


@pytest.mark.parametrize("relative, scan", [("real/balm-os0-64-70scans", 0),
                                            ("real/balm-os0-64-70scans", 69),
                                            ("bags/os0-128-lab-2scans", 1)])
def test_reference_signal_model_accepts_its_sensors_signal(signal_info, relative, scan):
    image, valid = _signal(shared_path(relative), scan)
    assert unit_mismatch(signal_info, image, valid, recording=relative) is None


def test_reference_signal_model_accepts_tiers_photon_counts(signal_info):
    folder = shared_path("real/tiers-os0-128-signal-png")
    images = ImageFolder(f"{folder}?channel=signal&scale=256")
    for k in (0, 250):  # a training image and a test image
        assert unit_mismatch(signal_info, *images.image(k, "signal")) is None


def test_kitti_remission_is_one_sentence_naming_the_mismatch(signal_info):
    path = shared_path(KITTI)
    image, valid = _signal(path)
    assert 0 < image[valid].max() <= 1.0  # remission in [0, 1]
    text = unit_mismatch(signal_info, image, valid, recording=str(path),
                         model="sr-signal-x2.ckpt")
    assert text is not None and "\n" not in text
    for part in (str(path), "signal", "sr-signal-x2.ckpt", "p99 0.64", "386 to 6.528e+04",
                 "603 times below", "unit mismatch"):
        assert part in text, part


def test_the_exported_card_says_the_same_as_the_checkpoint(signal_info):
    card = read_card(REFERENCE / "sr-signal-x2")
    assert card["value_statistics"] == signal_info["value_statistics"]
    image, valid = _signal(shared_path(KITTI))
    assert unit_mismatch(card, image, valid) == unit_mismatch(signal_info, image, valid)


def test_camera_carn_m_rescales_every_scan_so_no_unit_is_a_mismatch():
    card = read_card(REFERENCE / "camera-carn-m-x2")
    stats = card["value_statistics"]
    assert stats["scale_invariant"] and stats["channels"]["signal"]["range"] == [0, 255]
    image, valid = _signal(shared_path(KITTI))
    assert unit_mismatch(card, image, valid) is None
    pth = load_checkpoint(shared_path("carn_m-div2k.pth", ROOT / ".." / "shared" / "weights"))[1]
    assert pth["value_statistics"] == stats


def test_a_model_without_statistics_is_not_judged(signal_info):
    image, valid = _signal(shared_path(KITTI))
    old = {k: v for k, v in signal_info.items() if k != "value_statistics"}
    assert unit_mismatch(old, image, valid) is None


def test_models_mismatch_reads_the_channel_used_as_signal(signal_info):
    class Model:  # what SuperResolver / ExportedSuperResolver expose to the check
        channel, info, path = "signal", signal_info, "sr-signal-x2.ckpt"

    frame = open_recording(shared_path(KITTI))[0]
    assert len(models_mismatch([Model()], frame, "kitti")) == 1
    # the range of the same scan read as the signal image: metres, p99 ~ 40, within 10x of 386
    assert models_mismatch([Model()], frame, "kitti", signal_channel="range") == []
