"""Readers report damaged files in one sentence, but a bug (TypeError, AttributeError ...) in
the code around them keeps its traceback instead of being called "a damaged file"."""

from __future__ import annotations

import struct

import pytest

from lidarenh.errors import LidarEnhError
from tests.conftest import shared_path

CITY_BAG = "bags/os1-128-city-3scans.bag"
PCAP = "ouster/OS-0-32-U1_v2.2.0_1024x10.pcap"


def raises(exc: BaseException):
    def broken(*args, **kwargs):
        raise exc
    return broken


def test_bug_while_opening_a_bag_is_not_a_damaged_bag(monkeypatch):
    from rosbags.highlevel import AnyReader

    from lidarenh.io.bags.anyreader import bag_reader

    monkeypatch.setattr(AnyReader, "open", raises(AttributeError("'NoneType' has no 'x'")))
    with pytest.raises(AttributeError):
        bag_reader(shared_path(CITY_BAG))


def test_reader_error_while_opening_a_bag_is_one_sentence(monkeypatch):
    from rosbags.highlevel import AnyReader
    from rosbags.rosbag1 import ReaderError

    from lidarenh.io.bags.anyreader import bag_reader

    monkeypatch.setattr(AnyReader, "open", raises(ReaderError("Chunk is corrupt")))
    path = shared_path(CITY_BAG)
    with pytest.raises(LidarEnhError, match=r"damaged or unreadable bag \(Chunk is corrupt\)"):
        bag_reader(path)


def test_read_errors_converts_decoder_errors_only(tmp_path):
    from lidarenh.io.bags.anyreader import read_errors

    with pytest.raises(LidarEnhError, match="x.bag: expected a readable scan 0, found a damaged"):
        with read_errors(tmp_path / "x.bag", "scan 0"):
            struct.unpack("<I", b"\x00")
    with pytest.raises(TypeError):
        with read_errors(tmp_path / "x.bag", "scan 0"):
            len(5)


def test_bug_around_ouster_sdk_is_not_a_damaged_pcap(monkeypatch):
    import ouster.sdk

    from lidarenh.io.ouster.pcap_osf import open_ouster

    path = shared_path(PCAP)
    monkeypatch.setattr(ouster.sdk, "open_source", raises(TypeError("unexpected keyword")))
    with pytest.raises(TypeError):
        open_ouster(path)
    monkeypatch.setattr(ouster.sdk, "open_source", raises(RuntimeError("bad packet")))
    with pytest.raises(LidarEnhError, match="a file ouster-sdk cannot read"):
        open_ouster(path)


def test_bug_around_onnxruntime_is_not_a_damaged_model(tmp_path, monkeypatch):
    import onnxruntime

    from lidarenh.runtime import Backend

    damaged = tmp_path / "model.onnx"
    damaged.write_bytes(b"\x08\x07\x12\x04junk" * 40)
    with pytest.raises(LidarEnhError, match="expected a loadable onnx model, found a damaged"):
        Backend("onnx", damaged)
    monkeypatch.setattr(onnxruntime, "InferenceSession", raises(AttributeError("no 'run'")))
    with pytest.raises(AttributeError):
        Backend("onnx", damaged)
