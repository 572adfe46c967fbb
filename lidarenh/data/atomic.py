"""Replace a directory atomically: build it beside the target, rename it on when complete.

A run killed at any point leaves the target either absent or as it was before, never torn;
:func:`clean_stale` (called by the next run) removes the leftovers of killed runs, named
``DIR.tmp-<pid>-XXXX`` (being built) and ``DIR.old-<pid>-XXXX`` (the previous one, moved
aside for the instant of the swap).
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path


def staging_dir(out: Path) -> Path:
    """A new empty ``DIR.tmp-<pid>-XXXX`` folder beside `out` to build the replacement in."""
    out.parent.mkdir(parents=True, exist_ok=True)
    return Path(tempfile.mkdtemp(prefix=f"{out.name}.tmp-{os.getpid()}-", dir=out.parent))


def swap_into_place(tmp: Path, out: Path) -> None:
    """Rename the finished `tmp` onto `out`; a crash in between leaves `out` absent, not torn."""
    old = None
    if out.exists():
        old = out.with_name(f"{out.name}.old-{os.getpid()}-{tmp.name.rsplit('-', 1)[-1]}")
        os.rename(out, old)
    os.rename(tmp, out)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def clean_stale(out: Path, keep_marker: str) -> None:
    """Tidy up after killed runs (``DIR.tmp-<pid>-*`` / ``DIR.old-<pid>-*`` whose pid is gone).

    A half-built tmp folder is deleted; an old folder (holding `keep_marker`, e.g. its
    manifest) whose replacement never got renamed into place is put back as DIR.
    """
    if not out.parent.is_dir():
        return
    for p in out.parent.glob(f"{out.name}.*-*-*"):
        kind, _, rest = p.name[len(out.name) + 1 :].partition("-")
        pid = rest.split("-", 1)[0]
        if kind not in ("tmp", "old") or not pid.isdigit() or alive(int(pid)):
            continue
        if kind == "old" and not out.exists() and (p / keep_marker).exists():
            os.rename(p, out)
        else:
            shutil.rmtree(p, ignore_errors=True)


def alive(pid: int) -> bool:
    """True when process `pid` exists (signal 0 probes without signalling)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
