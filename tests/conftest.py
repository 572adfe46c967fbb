"""Shared test fixtures: where the real recordings are, and an isolated HOME for evo."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED = (ROOT / ".." / "shared").resolve()
DATA = SHARED / "data"
WEIGHTS = SHARED / "weights"


def shared_path(relative: str) -> Path:
    """Path under ../shared/data, skipping the calling test when it is absent."""
    path = DATA / relative
    if not path.exists():
        pytest.skip(f"real data {relative} not found under {DATA} (../shared is absent)")
    return path


@pytest.fixture
def data_path():
    """Function fixture: data_path('bags/os1-128-city-3scans.bag') -> Path or skip."""
    return shared_path


@pytest.fixture(autouse=True, scope="session")
def _isolated_home(tmp_path_factory):
    """evo writes ~/.evo on import of some modules: keep it out of the real HOME."""
    home = tmp_path_factory.mktemp("home")
    old = os.environ.get("HOME")
    os.environ["HOME"] = str(home)
    os.environ.setdefault("MPLBACKEND", "Agg")
    yield
    if old is not None:
        os.environ["HOME"] = old


def load_script(relative: str):
    """Import an entry-point script (e.g. ``"train/sr.py"``) as a module, to call its cli_main."""
    import importlib.util

    path = ROOT / relative
    spec = importlib.util.spec_from_file_location(f"{path.parent.name}_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
