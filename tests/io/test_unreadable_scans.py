"""A scan whose file is corrupt where its size and header cannot show it (a bad LZF block of a
compressed PCD) is skipped with one warning naming it and the reason when the recording is
read by index: preparing a training store, opening it for the judge, `lidarenh info`
(issue 30), on real nuScenes sweeps."""

from __future__ import annotations

import json
import re
import shutil
import warnings

import pytest

from lidarenh.errors import LidarEnhError
from lidarenh.io.clouds.files import cloud_problem, read_cloud
from lidarenh.io.clouds.pcd import write_pcd
from lidarenh.io.sources import open_recording
from tests.conftest import shared_path


@pytest.fixture
def folder(tmp_path):
    """4 nuScenes sweeps; 2.pcd binary_compressed with 64 bytes of its LZF block overwritten
    (size and header whole)."""
    folder = tmp_path / "sweeps"
    folder.mkdir()
    clouds = sorted((shared_path("spinning/nuscenes") / "clouds").glob("*.pcd"),
                    key=lambda p: int(p.stem))[:4]
    for i, src in enumerate(clouds):
        if i == 2:
            write_pcd(folder / "2.pcd", read_cloud(src), data="binary_compressed")
        else:
            shutil.copy(src, folder / f"{i}.pcd")
    blob = bytearray((folder / "2.pcd").read_bytes())
    blob[len(blob) // 2:len(blob) // 2 + 64] = b"\xff" * 64
    (folder / "2.pcd").write_bytes(bytes(blob))
    assert cloud_problem(folder / "2.pcd") is None  # nothing short of decoding shows it
    with pytest.raises(LidarEnhError, match="LZF"):
        read_cloud(folder / "2.pcd")
    return folder


def _said(seen, name: str = "2.pcd") -> list[str]:
    return [str(w.message) for w in seen if name in str(w.message)]


def test_the_training_store_keeps_a_corrupt_scan_out_with_one_warning(folder, tmp_path):
    from lidarenh.data.store import prepare_store

    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        rec = open_recording(folder, fit_on="0-1")  # the ring fit does not read it
        assert len(rec) == 4 and not rec.skipped
        with pytest.raises(LidarEnhError, match="LZF"):
            rec[2]  # indexed access itself still says why
        out = prepare_store([rec], tmp_path / "store", progress=False)
    said = _said(seen)
    assert len(said) == 1 and re.search(r"2\.pcd: scan skipped \(.*corrupt", said[0])
    stored = json.loads((out / "manifest.json").read_text())["recordings"][0]
    assert stored["empty"] == [2] and stored["shape"][0] == 4  # numbering kept, no data
    assert stored["split"][2] == "empty" and stored["split"].count("train") == 3
    assert [f.name for f, _ in rec.skipped] == ["2.pcd"]


def test_the_judge_and_info_leave_a_corrupt_scan_out_with_one_warning(folder, capsys):
    from lidarenh.cli import main
    from lidarenh.odometry.scans import open_for_odometry
    from lidarenh.odometry.settings import RecordingSpec

    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        odo = open_for_odometry(RecordingSpec(path=str(folder), options={"fit_on": "0-1"}),
                                deskew=False)
        stamps = [frame.stamp_ns for frame in odo.frames()]
    said = _said(seen)
    assert len(said) == 1 and "scan skipped" in said[0] and "LZF" in said[0]
    assert odo.scans == 3 and [f.name for f in odo.source.files] == ["0.pcd", "1.pcd", "3.pcd"]
    assert len(set(stamps)) == 3
    # lidarenh info: the scan is counted (here the ring fit over every scan finds it)
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        assert main(["info", str(folder)]) == 0
    out = capsys.readouterr().out
    assert len(_said(seen)) == 1 and "1 unreadable scan(s): 2.pcd" in out
    assert re.search(r"^scans: +3$", out, re.MULTILINE)
    # describe() reads the files whose damage hides, when nothing read them before
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        facts = open_recording(folder, fit_on="0-1").describe()
    assert len(_said(seen)) == 1 and facts["scans"] == 3 and "2.pcd" in facts["skipped"]
