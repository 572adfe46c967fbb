"""One atomic writer for every output: killed runs keep the old output, the next run tidies up."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from lidarenh.errors import ConfigError
from lidarenh.io.atomic import AtomicOutput, clean_stale, swap_into_place
from tests.conftest import shared_path

ROOT = Path(__file__).resolve().parents[2]
LAB_BAG = "bags/os0-128-lab-2scans"


def dead_pid() -> int:
    """The pid of a process that has exited (reaped, so nothing answers to it now)."""
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def leftovers(out: Path) -> list[str]:
    """Names beside `out` that carry its name (staging or moved-aside copies), `out` aside."""
    return sorted(p.name for p in out.parent.iterdir() if out.name in p.name and p != out)


def test_file_and_folder_swaps_replace_the_old_output_whole(tmp_path):
    out = tmp_path / "out.bag"
    for content in ("old", "new"):
        with AtomicOutput(out, overwrite=True) as path:
            path.write_text(content)
        assert out.read_text() == content
    folder = tmp_path / "folder"
    for name in ("a", "b"):
        with AtomicOutput(folder, overwrite=True) as path:
            path.mkdir()
            (path / name).write_text(name)
        assert [p.name for p in folder.iterdir()] == [name]  # the old files are gone too
    assert leftovers(out) == [] and leftovers(folder) == []
    with pytest.raises(ConfigError, match="exists; pass --overwrite"):
        AtomicOutput(folder, overwrite=False)


def test_error_while_writing_keeps_the_old_output(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "old").write_text("old")
    with pytest.raises(RuntimeError), AtomicOutput(out, overwrite=True) as path:
        path.mkdir()
        (path / "half").write_text("half")
        raise RuntimeError("writer failed")
    assert [p.name for p in out.iterdir()] == ["old"] and leftovers(out) == []


def test_clean_stale_removes_dead_runs_and_restores_an_old_output_left_aside(tmp_path):
    out, pid = tmp_path / "out", dead_pid()
    (tmp_path / f"out.tmp-{pid}-abcd").mkdir()  # killed while building
    (tmp_path / f"out.old-{pid}-ef01").write_text("previous")  # killed mid-swap: out absent
    mine = tmp_path / f"out.tmp-{os.getpid()}-live"  # a running writer's: left alone
    mine.mkdir()
    (tmp_path / f"out.bag.tmp-{pid}-x").mkdir()  # another output's leftovers: not out's
    clean_stale(out)
    assert out.read_text() == "previous"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", f"out.bag.tmp-{pid}-x", mine.name]


def test_names_with_glob_characters_are_cleaned_too(tmp_path):
    out, pid = tmp_path / "run[1]", dead_pid()
    (tmp_path / f"run[1].tmp-{pid}-abcd").mkdir()
    with AtomicOutput(out, overwrite=False) as path:
        path.write_text("new")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run[1]"]


def test_swap_of_nothing_leaves_the_old_output(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    with pytest.raises(FileNotFoundError):
        swap_into_place(tmp_path / "never-written", out)
    assert out.is_dir() and leftovers(out) == []


# The killed runs: a child process writes through the real code path, a patched writer
# function announces (a marker file) that it is mid-write and then hangs; the test SIGKILLs it.
PAUSE = """
import importlib, sys, time
from pathlib import Path
owner = importlib.import_module({module!r})
for part in {owner!r}:
    owner = getattr(owner, part)
original = getattr(owner, {name!r})
def paused(*args, **kwargs):
    result = original(*args, **kwargs)
    Path(sys.argv[1]).write_text("mid-write")
    time.sleep(600)
    return result
setattr(owner, {name!r}, paused)
"""


def kill_mid_write(target: str, run: str, marker: Path) -> None:
    """Run `run` in a child with `target` ("module:Class.function" or "module:function")
    pausing after its first call; SIGKILL the child then."""
    module, _, attrs = target.partition(":")
    *owner, name = attrs.split(".")
    kill_at_marker(PAUSE.format(module=module, owner=owner, name=name) + run, marker)


def kill_at_marker(code: str, marker: Path) -> None:
    """Run `code` in a child (argv[1] = `marker`); SIGKILL it once it has written `marker`."""
    env = dict(os.environ, OMP_NUM_THREADS="1")
    with subprocess.Popen([sys.executable, "-c", code, str(marker)], cwd=ROOT, env=env,
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True) as proc:
        deadline = time.monotonic() + 120
        while not marker.exists():  # event-driven: waits for the child, not for a time
            if proc.poll() is not None or time.monotonic() > deadline:
                proc.kill()
                pytest.fail(f"the child never paused: {proc.communicate()[0][-2000:]}")
            time.sleep(0.05)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)  # leaving the block closes its output pipe


@pytest.mark.parametrize("fmt, patched", [
    ("bag", "lidarenh.io.sampled:SampledBagWriter.write_scan"),
    ("npz", "lidarenh.sampling.runner:write_npz_scan"),
])
def test_killed_sample_run_keeps_the_old_output_and_the_rerun_cleans_up(tmp_path, fmt, patched):
    from lidarenh.cli import main

    bag = shared_path(LAB_BAG)
    out = tmp_path / ("lab.bag" if fmt == "bag" else "lab-npz")
    argv = ["sample", str(bag), "--combo", "rng_only", "--out", str(out), "--format", fmt]
    assert main(argv) == 0
    before = {p: p.read_bytes() for p in ([out] if out.is_file() else sorted(out.iterdir()))}
    run = f"from lidarenh.cli import main\nmain({[*argv, '--overwrite']!r})\n"
    kill_mid_write(patched, run, tmp_path / "marker")
    assert {p: p.read_bytes() for p in before} == before  # the old output, byte for byte
    assert [n for n in leftovers(out) if ".tmp-" in n], "the kill should have left a tmp"
    assert main([*argv, "--overwrite"]) == 0
    assert leftovers(out) == []
    assert out.exists()


@pytest.mark.slow
def test_killed_export_keeps_the_old_folder_and_the_rerun_cleans_up(tmp_path):
    from lidarenh.export import export_checkpoint
    from tests.export.models import sr_checkpoint

    ckpt = sr_checkpoint(tmp_path / "sr.ckpt", features=4)
    out = tmp_path / "exported"
    export_checkpoint(ckpt, "torchscript", out)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    run = (f"from lidarenh.export import export_checkpoint\n"
           f"export_checkpoint({str(ckpt)!r}, 'onnx', {str(out)!r}, overwrite=True)\n")
    kill_mid_write("lidarenh.export:_write_model", run, tmp_path / "marker")
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert [n for n in leftovers(out) if ".tmp-" in n]
    result = export_checkpoint(ckpt, "onnx", out, overwrite=True)
    assert leftovers(out) == []
    assert sorted(p.name for p in out.iterdir()) == ["model.json", "model.onnx"]
    assert result.card["backend"] == "onnx"
