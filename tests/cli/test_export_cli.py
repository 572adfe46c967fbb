"""`lidarenh export` and `lidarenh sample`: real scans in, models / sampled bags out."""

from __future__ import annotations

import json
from contextlib import closing

import numpy as np
import pytest
import torch

from lidarenh.cli import main
from tests.conftest import shared_path
from tests.export.models import sr_checkpoint

LAB = "bags/os0-128-lab-2scans"


@pytest.fixture(scope="module")
def exported_sr(tmp_path_factory):
    """A signal SR checkpoint exported with the CLI (parity on the lab bag), and its stdout."""
    lab = shared_path(LAB)
    root = tmp_path_factory.mktemp("cli-export")
    ckpt = sr_checkpoint(root / "sr.ckpt", channel="signal", features=8, seed=3)
    out = root / "sr-onnx"
    import contextlib
    import io

    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        rc = main(["export", str(ckpt), "--format", "onnx", "--out", str(out),
                   "--check-on", str(lab), "--scan", "1"])
    assert rc == 0
    return ckpt, out, buffer.getvalue()


def _messages(path, topic):
    from lidarenh.io.bags.anyreader import bag_reader

    with closing(bag_reader(path)) as bag:
        conns = [c for c in bag.connections if c.topic == topic]
        return [bag.deserialize(raw, c.msgtype) for c, _, raw in bag.messages(connections=conns)]


def test_export_prints_parity_and_card(exported_sr):
    _, out, stdout = exported_sr
    card = json.loads((out / "model.json").read_text())
    assert f"{shared_path(LAB)}#1" in stdout and "max |eager - exported|" in stdout
    assert f"{card['parity']['max_abs_diff']:.2e}" in stdout
    assert f"model card: {out / 'model.json'}" in stdout
    assert card["parity"]["max_abs_diff"] <= 1e-4


def test_export_bad_input_is_one_sentence_and_exit_2(exported_sr, tmp_path, capsys):
    ckpt, out, _ = exported_sr
    assert main(["export", str(ckpt), "--format", "onnx", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "output folder exists" in err
    plain = tmp_path / "plain.ckpt"
    torch.save({"weights": torch.zeros(3)}, plain)
    rc = main(["export", str(plain), "--format", "torchscript", "--out", str(tmp_path / "o")])
    assert rc == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "expected a lidarenh checkpoint" in err
    assert not (tmp_path / "o").exists()


def test_sample_writes_unorganized_clouds_with_the_input_fields(exported_sr, tmp_path):
    """comb_0 (rng, sig, sig_2r) on the real lab bag: the written clouds are exactly the
    sampled source points with every original field, plus keypoints on /lidarenh/keypoints."""
    from lidarenh.io.bags.pointcloud2 import cloud_to_array
    from lidarenh.io.sources import open_recording
    from lidarenh.sampling.sampler import Sampler

    _, model, _ = exported_sr
    lab = shared_path(LAB)
    out = tmp_path / "lab-sampled"
    assert main(["sample", str(lab), "--models", str(model), "--combo", "comb_0",
                 "--out", str(out)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["lab-sampled"]  # no staging left
    rec = open_recording(lab)
    source = _messages(lab, "/ouster/points")
    written = _messages(out, "/ouster/points")
    keypoints = _messages(out, "/lidarenh/keypoints")
    info = json.loads(_messages(out, "/lidarenh/sampler")[0].data)
    assert info["combo"] == "comb_0" and info["kinds"] == ["rng", "sig", "sig_2r"]
    assert info["models"][0]["sha256"] == json.loads((model / "model.json").read_text())["sha256"]
    sampler = Sampler.from_exported(model, combo="comb_0")
    assert len(written) == len(keypoints) == len(rec) == 2
    for frame, src, msg, kp in zip(rec, source, written, keypoints, strict=True):
        indices = sampler(frame)
        assert msg.height == 1 and msg.width == len(indices) > 100
        assert [(f.name, f.offset, f.datatype) for f in msg.fields] == [
            (f.name, f.offset, f.datatype) for f in src.fields]
        assert msg.point_step == src.point_step
        assert msg.header.stamp == src.header.stamp
        cloud, chosen = cloud_to_array(msg).reshape(-1), cloud_to_array(src).reshape(-1)[indices]
        for name in chosen.dtype.names:  # every field's values (padding bytes mean nothing)
            assert np.array_equal(cloud[name], chosen[name]), name
        table = cloud_to_array(kp).reshape(-1)
        assert [f.name for f in kp.fields] == ["u", "v", "kind", "index"]
        assert len(table) >= len(indices) * 0.5 and set(np.unique(table["kind"])) == {0, 1, 2}
        assert (table["index"] >= 0).all() and (table["index"] < len(indices)).all()
        # a keypoint's point lies where the keypoint's native pixel is
        px = frame.point_index[np.rint(table["v"]).astype(int).clip(0, frame.shape[0] - 1),
                               np.rint(table["u"]).astype(int) % frame.shape[1]]
        assert np.mean(px == indices[table["index"]]) > 0.95


def test_sample_npz_and_pcap_input_with_ground_truth(tmp_path):
    """The city pcap has no source cloud: the xyz of the sampled pixels are written with the
    channels as fields; its KITTI side poses go out as the ground truth."""
    from lidarenh.io.sampled import read_sampled

    pcap = shared_path("ouster/OS-1-128_v2.3.0_1024x10_lb_n3.pcap")
    bag, npz = tmp_path / "city.bag", tmp_path / "city-npz"
    assert main(["sample", str(pcap), "--combo", "rng_only", "--out", str(bag)]) == 0
    assert main(["sample", str(pcap), "--combo", "rng_only", "--out", str(npz),
                 "--format", "npz"]) == 0
    msgs = _messages(bag, "/ouster/points")
    assert [f.name for f in msgs[0].fields] == ["x", "y", "z", "t", "ring", "range", "near_ir",
                                                "reflectivity"]
    poses = _messages(bag, "/lidarenh/ground_truth")
    assert len(poses) == 3
    assert abs(poses[2].pose.position.x - poses[0].pose.position.x) == pytest.approx(0.498, 0.01)
    files = sorted(p.name for p in npz.iterdir())
    assert files == ["000000.npz", "000001.npz", "000002.npz", "ground_truth.tum", "sampler.json"]
    from_bag, truth_bag, _ = read_sampled(bag)
    from_npz, truth_npz, _ = read_sampled(npz)
    for (s1, xyz1, t1), (s2, xyz2, t2) in zip(from_bag, from_npz, strict=True):
        assert s1 == s2 and len(xyz1) > 50 and np.array_equal(xyz1, xyz2)
        assert np.array_equal(t1, t2) and 0 <= t1.min() and t1.max() < 0.1
        r = np.linalg.norm(xyz1, axis=1)
        assert (r > 0.3).all()
    np.testing.assert_allclose(truth_bag.poses, truth_npz.poses, atol=1e-6)


def test_sample_refuses_a_damaged_model_in_one_sentence(exported_sr, tmp_path, capsys):
    import shutil

    _, model, _ = exported_sr
    broken = tmp_path / "broken"
    shutil.copytree(model, broken)
    data = bytearray((broken / "model.onnx").read_bytes())
    data[100] ^= 0x55
    (broken / "model.onnx").write_bytes(bytes(data))
    lab = shared_path(LAB)
    rc = main(["sample", str(lab), "--models", str(broken), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and err.count("\n") == 0 and "another checksum" in err
    assert not (tmp_path / "o").exists()
