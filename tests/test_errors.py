"""Entry points: bad input is one sentence and status 2; LIDARENH_DEBUG=1 shows the traceback."""

from __future__ import annotations

import pytest
from torch.utils.data import DataLoader, Dataset

from lidarenh.cli import main
from lidarenh.errors import LidarEnhError, exit_status, fail, user_sentence
from tests.conftest import shared_path
from tests.export.models import sr_checkpoint


class BrokenScans(Dataset):
    """A dataset whose every item is a damaged file, as a reader in a worker would report."""

    def __len__(self) -> int:
        return 4

    def __getitem__(self, index: int):
        raise fail("scan.bag", "a ROS1 .bag file", "random bytes")


def iterate_in_worker() -> None:
    for _ in DataLoader(BrokenScans(), num_workers=1):
        pass


def test_worker_error_is_the_original_sentence(capsys, monkeypatch):
    monkeypatch.delenv("LIDARENH_DEBUG", raising=False)
    assert exit_status("train/sr.py", iterate_in_worker) == 2
    err = capsys.readouterr().err
    assert err == "train/sr.py: error: scan.bag: expected a ROS1 .bag file, found random bytes\n"


def test_user_sentence_leaves_a_plain_error_alone():
    exc = LidarEnhError("a.pcd: expected FIELDS, found none: the header ends early")
    assert user_sentence(exc) == str(exc)


def test_debug_env_reraises_with_traceback(monkeypatch, capsys):
    def run():
        raise fail("scan.bag", "a ROS1 .bag file", "random bytes")

    monkeypatch.setenv("LIDARENH_DEBUG", "1")
    with pytest.raises(LidarEnhError, match="random bytes"):
        exit_status("train/sr.py", run)
    monkeypatch.setenv("LIDARENH_DEBUG", "0")  # 0 or empty: the sentence again
    assert exit_status("train/sr.py", run) == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_debug_env_reraises_in_lidarenh_cli(tmp_path, monkeypatch, capsys):
    missing = tmp_path / "missing.bag"
    monkeypatch.delenv("LIDARENH_DEBUG", raising=False)
    assert main(["info", str(missing)]) == 2
    assert capsys.readouterr().err.count("\n") == 1
    monkeypatch.setenv("LIDARENH_DEBUG", "1")
    with pytest.raises(LidarEnhError, match="missing.bag"):
        main(["info", str(missing)])


@pytest.mark.parametrize(("flag", "value"), [("--margin", "-1"), ("--tile-columns", "-5")])
def test_upsample_negative_tiling_is_one_sentence(tmp_path, capsys, flag, value):
    ckpt = sr_checkpoint(tmp_path / "sr.ckpt")
    pcap = shared_path("ouster/OS-0-32-U1_v2.2.0_1024x10.pcap")
    out = tmp_path / "out"
    status = main(["upsample", str(ckpt), str(pcap), "--out", str(out), "--scan", "0", flag, value])
    err = capsys.readouterr().err
    assert status == 2
    assert err.startswith(f"lidarenh upsample: error: {flag}: expected ") and err.count("\n") == 1
    assert value in err
    assert not out.exists()  # nothing half-written
