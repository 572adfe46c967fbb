"""Every command replaces its output through lidarenh.io.atomic: a run SIGKILLed mid-write
leaves the previous output byte for byte, and the next run leaves no staging leftovers.

Each test runs the command once for real, then again in a child process that is paused by a
patched writer function (tests/io/test_atomic.py: kill_mid_write) after part of the new
output is written and SIGKILLed there, then once more to completion.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from lidarenh.cli import main
from lidarenh.errors import ConfigError
from lidarenh.sim.sequence import tum_path
from tests.conftest import shared_path, tool
from tests.io.test_atomic import kill_at_marker, kill_mid_write

LAB_BAG = "bags/os0-128-lab-2scans"  # ROS2, 2 scans of 128 x 1024, signal, no poses
CITY_BAG = "bags/os1-128-city-3scans.bag"  # ROS1, 3 scans with ground-truth poses
STALE = re.compile(r"\.(tmp|old)-\d+-")  # the names atomic.py gives staging / moved-aside copies


def snapshot(*paths: Path) -> dict[str, bytes]:
    """Every file at or under `paths`: path -> bytes."""
    files = {}
    for path in paths:
        for f in [path] if path.is_file() else sorted(path.rglob("*")):
            if f.is_file():
                files[str(f)] = f.read_bytes()
    return files


def stale(folder: Path) -> list[str]:
    """Staging or moved-aside copies (``NAME.tmp-<pid>-*``, ``NAME.old-<pid>-*``) in `folder`."""
    return sorted(p.name for p in folder.iterdir() if STALE.search(p.name))


def cli_in_child(argv: list[str]) -> str:
    """Child-process code that runs `lidarenh ARGV`."""
    return f"from lidarenh.cli import main\nmain({argv!r})\n"


def check_killed_run(tmp_path: Path, outputs: list[Path], target: str, code: str, rerun) -> dict:
    """Kill `code` mid-write (paused after `target`'s first call): `outputs` stay byte-identical
    and a staging folder is left; `rerun()` completes and leaves none. Returns the old bytes."""
    before = snapshot(*outputs)
    assert before, "the first run wrote nothing"
    kill_mid_write(target, code, tmp_path / "marker")
    assert snapshot(*outputs) == before  # the old output, byte for byte
    assert stale(tmp_path), "the kill should have left its staging folder"
    rerun()
    assert stale(tmp_path) == []
    return before


def simulate_argv(out: Path) -> list[str]:
    """A small `lidarenh simulate` (2 scans of 32 x 512) writing `out`."""
    return ["simulate", "--scene", "corridor", "--scans", "2", "--sensor", "os0-32",
            "--columns", "512", "--workers", "1", "--out", str(out)]


# ROS2 folder (ouster-ros) and ROS1 file (tiers)
LAYOUTS = ["seq", pytest.param("seq.bag", marks=pytest.mark.slow)]


@pytest.mark.parametrize("name", LAYOUTS)
def test_killed_simulate_keeps_the_old_sequence(tmp_path, name):
    out = tmp_path / name
    argv = simulate_argv(out)
    assert main(argv) == 0
    again = [*argv, "--seed", "1", "--overwrite"]
    before = check_killed_run(tmp_path, [out, tum_path(out)],
                              "lidarenh.io.bags.write:BagWriter.write_scan", cli_in_child(again),
                              lambda: main(again))
    after = snapshot(out, tum_path(out))
    assert after.keys() == before.keys() and after != before  # seed 1: a new sequence
    assert not (tmp_path / f".{name}.partial").exists()  # the old staging name is gone too


# Pauses the child just before the new output is renamed onto OUT (os.rename / os.replace):
# the instant at which a writer that deletes the old output first has already lost it.
BEFORE_SWAP = """
import os, sys, time
from pathlib import Path
def pausing(real):
    def call(src, dst, *args, **kwargs):
        if Path(dst) == Path({out!r}):
            Path(sys.argv[1]).write_text("mid-swap")
            time.sleep(600)
        return real(src, dst, *args, **kwargs)
    return call
os.rename, os.replace = pausing(os.rename), pausing(os.replace)
"""


@pytest.mark.parametrize("name", LAYOUTS)
def test_simulate_killed_in_the_swap_gets_its_old_sequence_back(tmp_path, name, capsys):
    """Killed with the old bag moved aside and the new one not yet in place: the next run
    puts the old bag back (and so refuses to replace it without --overwrite). The TUM file,
    swapped just before the bag, is whole: the old one or the new one."""
    out = tmp_path / name
    argv = simulate_argv(out)
    assert main(argv) == 0
    before = snapshot(out)
    old_tum = tum_path(out).read_bytes()
    again = [*argv, "--seed", "1", "--overwrite"]
    kill_at_marker(BEFORE_SWAP.format(out=str(out)) + cli_in_child(again), tmp_path / "marker")
    assert main(argv) == 2  # the old bag is back: no --overwrite, no replacing it
    assert "pass overwrite / --overwrite" in capsys.readouterr().err
    assert snapshot(out) == before and stale(tmp_path) == []
    tum_after_kill = tum_path(out).read_bytes()
    assert main(again) == 0
    assert tum_after_kill in (old_tum, tum_path(out).read_bytes())


@pytest.fixture(scope="module")
def range_ckpts(tmp_path_factory) -> list[Path]:
    """Two small CARN x2 range checkpoints, seeds 0 and 1 (random weights: the writes are
    under test, and the two give different bytes)."""
    from tests.export.models import sr_checkpoint

    root = tmp_path_factory.mktemp("sr")
    return [sr_checkpoint(root / f"range{i}.ckpt", features=4, seed=i) for i in (0, 1)]


@pytest.mark.slow
@pytest.mark.parametrize(("fmt", "target"), [
    ("npy", "lidarenh.cli.upsample:write_png16"),
    ("pcd", "lidarenh.io.upsampled:write_pcd_scan"),
])
def test_killed_upsample_keeps_the_old_output(tmp_path, range_ckpts, fmt, target):
    bag = shared_path(LAB_BAG)
    out = tmp_path / "sr"
    args = [str(bag), "--out", str(out), "--format", fmt]
    assert main(["upsample", str(range_ckpts[0]), *args, "--scan", "0"]) == 0
    both = ["upsample", str(range_ckpts[1]), *args]  # both scans: killed after the first
    check_killed_run(tmp_path, [out], target, cli_in_child(both), lambda: main(both))
    manifest = (out / "upsample.json").read_text()
    if fmt == "npy":
        assert sorted(p.suffix for p in out.iterdir()) == [".json", ".npy", ".npy", ".png", ".png"]
        assert '"scans": [\n    "os0-128-lab-2scans_00000_range_x2",' in manifest
    else:
        clouds = out / "os0-128-lab-2scans_range_x2_pcd"
        assert len(list(clouds.glob("*.pcd"))) == 2
        assert str(tmp_path) in manifest and ".tmp-" not in manifest  # the final path


def test_upsample_refuses_a_folder_of_other_files(tmp_path, range_ckpts, capsys):
    out = tmp_path / "photos"
    out.mkdir()
    (out / "holiday.jpg").write_bytes(b"not ours")
    argv = ["upsample", str(range_ckpts[0]), str(shared_path(LAB_BAG)), "--out", str(out)]
    assert main([*argv, "--scan", "0"]) == 2
    err = capsys.readouterr().err
    assert "found a folder of other files" in err and err.count("\n") == 1
    assert [p.name for p in out.iterdir()] == ["holiday.jpg"] and stale(tmp_path) == []


def signal_images(folder: Path, count: int) -> Path:
    """`count` float32 (32, 64) signal images in sensor units, as ``lidarenh upsample``
    writes them."""
    folder.mkdir()
    rng = np.random.default_rng(0)
    for i in range(count):
        np.save(folder / f"scan{i}.npy", rng.uniform(10, 3000, (32, 64)).astype(np.float32))
    return folder


@pytest.mark.slow
def test_killed_colorize_keeps_the_old_output(tmp_path):
    from tests.export.models import colorize_checkpoint

    ckpts = [colorize_checkpoint(tmp_path / f"colour{i}.ckpt", seed=i) for i in (0, 1)]
    args = [str(signal_images(tmp_path / "in", 3)), "--out", str(tmp_path / "colour")]
    out = tmp_path / "colour"
    assert main(["colorize", str(ckpts[0]), *args]) == 0
    again = ["colorize", str(ckpts[1]), *args, "--side-by-side"]  # other colours, panels
    check_killed_run(tmp_path, [out], "lidarenh.cli.colorize:_write_rgb", cli_in_child(again),
                     lambda: main(again))
    assert len(list(out.glob("*_panel.png"))) == 3 and len(list(out.glob("*_colour.png"))) == 3


@pytest.mark.slow
def test_view_png_is_replaced_whole(tmp_path):
    out = tmp_path / "view.png"
    argv = ["view", str(shared_path(LAB_BAG)), "--out", str(out)]
    assert main(argv) == 0
    again = [*argv, "--scan", "1"]
    before = check_killed_run(tmp_path, [out], "cv2:imwrite", cli_in_child(again),
                              lambda: main(again))
    assert snapshot(out) != before  # scan 1 now


def eval_in_child(module: str, argv: list[str]) -> str:
    """Child-process code that runs the cli_main of lidarenh.tools `module` with `argv`."""
    return f"from lidarenh.tools.{module} import cli_main\ncli_main({argv!r})\n"


@pytest.mark.slow
def test_killed_odometry_eval_keeps_the_old_results(tmp_path):
    city = shared_path(CITY_BAG)
    out = tmp_path / "results"
    argv = [f"--recordings=[{{path: {city}, name: city, signal_channel: reflectivity}}]",
            f"--out={out}", "--prior_work=[]", "--baselines=[voxel]", "--combos=[rng_only]"]
    cli = tool("odometry").cli_main
    assert cli(argv) == 0
    again = [*argv, "--baselines=[voxel, raw]"]
    check_killed_run(tmp_path, [out], "lidarenh.odometry.judge:plot_recording",
                     eval_in_child("odometry", again), lambda: cli(again))
    assert (out / "city" / "baselines" / "raw.tum").is_file()  # the rerun's results
    assert f"out: {out}\n" in (out / "config.yaml").read_text()  # the final path, not staging
    (out / "config.yaml").unlink()
    (out / "mine.txt").write_text("a folder that is no longer a results folder")
    from lidarenh.odometry.evaluate import evaluate_odometry
    from lidarenh.odometry.pipeline import RecordingSpec

    with pytest.raises(ConfigError, match="found a folder of other files"):
        evaluate_odometry([RecordingSpec(path=str(city))], out=str(out))


@pytest.mark.slow
def test_killed_repeatability_eval_keeps_the_old_results(tmp_path, monkeypatch):
    city = shared_path(CITY_BAG)
    out = tmp_path / "rep"
    argv = [f"--recordings=[{{path: {city}, name: city, signal_channel: reflectivity}}]",
            "--detectors=[orb]", "--max_keypoints=200", f"--out={out}"]
    from lidarenh.tools import repeatability

    assert repeatability.cli_main(argv) == 0
    again = [*argv, "--threshold_px=2"]
    code = eval_in_child("repeatability", again)
    before = check_killed_run(tmp_path, [out], "lidarenh.odometry.report:write_grid", code,
                              lambda: repeatability.cli_main(again))
    assert sorted(p.name for p in out.iterdir()) == [
        "config.yaml", "repeatability_detectors.csv", "repeatability_detectors.md"]
    assert snapshot(out) != before and "threshold_px: 2" in (out / "config.yaml").read_text()


@pytest.mark.slow
def test_killed_osf_indexing_leaves_no_copy_that_passes_for_indexed(tmp_path, monkeypatch):
    """An unindexed OSF is indexed in a copy in the cache; killed while copying, the next
    opening removes the half copy and makes a whole one."""
    import hashlib

    from lidarenh.io.ouster import osf_index
    from lidarenh.io.sources import open_recording

    osf = shared_path("ouster/OS-1-128_v2.3.0_1024x10_lb_n3.osf")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    code = ("from lidarenh.io.ouster import osf_index\n"
            "osf_index.is_indexed = lambda path: False  # as an OSF of an older SDK\n"
            "from lidarenh.io.sources import open_recording\n"
            f"open_recording({str(osf)!r})[0]\n")
    kill_mid_write("shutil:copyfile", code, tmp_path / "marker")
    cache = tmp_path / "cache" / "lidarenh" / "osf-index"
    indexed = cache / f"{hashlib.sha256(osf.read_bytes()).hexdigest()}.osf"
    assert stale(cache) and not indexed.exists()  # the half copy is not under the final name
    monkeypatch.setattr(osf_index, "is_indexed", lambda path: False)
    expected = open_recording(osf)[1].range  # read from the shared file's own index
    np.testing.assert_array_equal(open_recording(osf)[1].range, expected)
    assert [p.name for p in cache.iterdir()] == [indexed.name]
