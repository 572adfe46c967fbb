"""Checkpoints and their exports, made once per test session (each export takes seconds)."""

from __future__ import annotations

import pytest

from tests.conftest import DATA, shared_path
from tests.export.models import colorize_checkpoint, sr_checkpoint

LAB_BAG = DATA / "bags" / "os0-128-lab-2scans"
CITY_BAG = DATA / "bags" / "os1-128-city-3scans.bag"


@pytest.fixture(scope="session")
def lab():
    """The real lab bag (OS0-128, 2 scans), opened once; skips without ../shared."""
    from lidarenh.io.sources import open_recording

    return open_recording(shared_path("bags/os0-128-lab-2scans"))


@pytest.fixture(scope="session")
def checkpoints(tmp_path_factory):
    """{"sr": CARN x2 for signal (features 8), "colorize": tiny Colorizer} checkpoint paths."""
    root = tmp_path_factory.mktemp("ckpt")
    return {"sr": sr_checkpoint(root / "sr.ckpt", channel="signal", features=8, seed=1),
            "colorize": colorize_checkpoint(root / "colorize.ckpt", seed=2)}


@pytest.fixture(scope="session")
def exported(checkpoints, tmp_path_factory):
    """(kind, format) -> ExportResult of every checkpoint in both formats, the parity check
    run on the real lab bag's scan 0 (a simulated scan when ../shared is absent)."""
    from lidarenh.export import export_checkpoint

    root = tmp_path_factory.mktemp("exported")
    check_on = LAB_BAG if LAB_BAG.exists() else None
    return {
        (kind, fmt): export_checkpoint(path, fmt, root / f"{kind}-{fmt}", check_on=check_on)
        for kind, path in checkpoints.items()
        for fmt in ("onnx", "torchscript")
    }
