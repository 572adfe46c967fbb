"""Replace an output (a file or a folder) atomically: build it beside the target, rename it on.

Every command that writes an output goes through here (the prepared store, sampled clouds,
exported models). A run killed at any point leaves the target either as it was before or
complete, never torn and never deleted first; :func:`clean_stale` (called by the next run on
the same target) removes the leftovers of killed runs, named ``NAME.tmp-<pid>-XXXX`` (being
built) and ``NAME.old-<pid>-XXXX`` (the previous output, moved aside for the instant of a
folder swap; put back when its replacement never arrived).

Use :class:`AtomicOutput` for a file or folder that is written under its own name (ROS bags
name their files after their folder), or :func:`staging_dir` + :func:`swap_into_place` for a
folder that is filled directly.
"""

from __future__ import annotations

import glob
import os
import shutil
import tempfile
from pathlib import Path

from lidarenh.errors import ConfigError


def staging_dir(out: Path) -> Path:
    """A new empty ``NAME.tmp-<pid>-XXXX`` folder beside `out` (same file system as `out`)."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    return Path(tempfile.mkdtemp(prefix=f"{out.name}.tmp-{os.getpid()}-", dir=out.parent))


def swap_into_place(new: Path, out: Path) -> None:
    """Rename the finished `new` (file or folder) onto `out`.

    A file replacing a file is one ``os.replace``. Otherwise the old `out` is first renamed
    aside to ``NAME.old-<pid>-XXXX`` (a folder cannot be renamed over a non-empty one) and
    deleted after the swap; a kill in that instant leaves it for :func:`clean_stale` to put
    back, so the previous output is never lost.
    """
    new, out = Path(new), Path(out)
    if new.is_file() and out.is_file() and not out.is_symlink():
        os.replace(new, out)
        return
    if not (new.exists() or new.is_symlink()):
        raise FileNotFoundError(f"{new}: nothing was written to put in place of {out}")
    old = None
    if out.exists() or out.is_symlink():
        old = out.with_name(f"{out.name}.old-{os.getpid()}-{os.urandom(4).hex()}")
        os.rename(out, old)
    try:
        os.rename(new, out)
    except OSError:
        if old is not None:
            os.rename(old, out)  # the previous output stays where it was
        raise
    if old is not None:
        remove(old)


def clean_stale(out: Path, keep_marker: str | None = None) -> None:
    """Tidy up after killed runs (``NAME.tmp-<pid>-*`` / ``NAME.old-<pid>-*`` whose pid is gone).

    A half-built tmp is deleted. An old output whose replacement never got renamed into place
    (`out` is absent) is put back as `out`; with `keep_marker` (e.g. a manifest file name) only
    an old folder holding it counts as complete.
    """
    out = Path(out)
    if not out.parent.is_dir():
        return
    for p in sorted(out.parent.glob(f"{glob.escape(out.name)}.*-*-*")):
        kind, _, rest = p.name[len(out.name) + 1 :].partition("-")
        pid = rest.split("-", 1)[0]
        if kind not in ("tmp", "old") or not pid.isdigit() or alive(int(pid)):
            continue
        complete = keep_marker is None or (p / keep_marker).exists()
        if kind == "old" and not (out.exists() or out.is_symlink()) and complete:
            os.rename(p, out)
        else:
            remove(p)


def check_replaceable(out: Path, marker: str, what: str) -> None:
    """Raise ConfigError unless `out` is absent, an empty folder, or a folder holding `marker`.

    For commands whose ``--out`` folder is replaced whole by each run (`marker`: the manifest
    the command writes, e.g. ``upsample.json``): a rerun replaces its own output, never a file
    or a folder of someone else's files that happens to be named.
    """
    out = Path(out)
    clean_stale(out)  # an output left aside by a killed swap is put back first
    if not (out.exists() or out.is_symlink()):
        return
    if not out.is_dir():
        raise ConfigError(f"{out}: expected a folder for the {what}, found a file")
    if (out / marker).is_file() or not any(out.iterdir()):
        return
    raise ConfigError(f"{out}: expected a new or empty folder or one holding a {marker} "
                      f"(a previous {what}), found a folder of other files")


def remove(path: Path) -> None:
    """Delete a file, link or folder tree; nothing when it is already gone."""
    path = Path(path)
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        path.unlink(missing_ok=True)


def alive(pid: int) -> bool:
    """True when process `pid` exists (signal 0 probes without signalling)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class AtomicOutput:
    """Context manager: a path to write `final` at (file or folder), renamed to `final` on success.

    On entry the leftovers of killed runs on `final` are cleaned up and a staging folder
    ``NAME.tmp-<pid>-XXXX`` is made beside `final`; the path given out is
    ``<staging>/NAME``, so whatever is written keeps its final name. On success it is swapped
    onto `final` (:func:`swap_into_place`); on an error `final` is untouched. The staging
    folder is removed either way (a SIGKILL leaves it to the next run's :func:`clean_stale`).

    Raises:
        ConfigError: `final` exists and `overwrite` is False.
    """

    def __init__(self, final: str | Path, overwrite: bool, what: str = "output"):
        self.final = Path(final)
        clean_stale(self.final)
        if (self.final.exists() or self.final.is_symlink()) and not overwrite:
            raise ConfigError(f"{self.final}: {what} exists; pass --overwrite to replace it")

    def __enter__(self) -> Path:
        self.tmp = staging_dir(self.final)
        return self.tmp / self.final.name

    def __exit__(self, exc_type, *exc) -> None:
        try:
            if exc_type is None:
                swap_into_place(self.tmp / self.final.name, self.final)
        finally:
            remove(self.tmp)
