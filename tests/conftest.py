"""Shared test fixtures: where the real recordings are, an isolated HOME for evo, info lines."""

from __future__ import annotations

import logging
import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# LIDARENH_SHARED moves the real-data root (e.g. to check the CI=true failure without ../shared)
SHARED = Path(os.environ.get("LIDARENH_SHARED", ROOT / ".." / "shared")).resolve()
DATA = SHARED / "data"
WEIGHTS = SHARED / "weights"
# The one config that rebuilds each shipped model (for a staged model its last stage; the headers
# give the sequence). The files themselves name the config stacks they were trained by before
# those were flattened into configs/models/ (docs/model_zoo.md maps the old names).
REFERENCE_CONFIGS = {
    f"{name}.ckpt": ROOT / "configs" / "models" / f"{name}.yaml"
    for name in ("sr-range-x2", "sr-range-beams-x4", "sr-signal-x2", "sr-range-x2-fast",
                 "sr-signal-x2-fast", "sr-signal-x2-fast-downstream", "colorize",
                 "colorize-fast")
}


def in_ci() -> bool:
    """True under CI=true (as CI services set it): missing real data is then an error."""
    return os.environ.get("CI", "").lower() in ("true", "1")


def pytest_sessionstart(session):
    """Under CI a missing ../shared fails the whole run with one sentence instead of skipping
    a third of the suite."""
    if in_ci() and not DATA.is_dir():
        raise pytest.UsageError(f"CI=true but the real recordings are missing: expected a "
                                f"folder {DATA} (provide ../shared or set LIDARENH_SHARED).")


def shared_path(relative: str, root: Path = DATA) -> Path:
    """Path under ../shared/data (or `root`, e.g. WEIGHTS), skipping the calling test when it
    is absent; the one skip helper for real data (under CI a missing root already failed)."""
    path = root / relative
    if not path.exists():
        if in_ci():
            pytest.fail(f"real data {relative} not found under {root} although CI=true")
        pytest.skip(f"real data {relative} not found under {root} (../shared is absent)")
    return path


@pytest.fixture
def data_path():
    """Function fixture: data_path('bags/os1-128-city-3scans.bag') -> Path or skip."""
    return shared_path


@pytest.fixture(autouse=True, scope="session")
def _program_argv():
    """Entry points run in-process (``cli_main(args)``, also in module fixtures) see only their
    own arguments, as from a shell, not pytest's (LightningCLI warns when given both)."""
    argv = sys.argv
    sys.argv = argv[:1]
    yield
    sys.argv = argv


@pytest.fixture
def info_lines():
    """The lines Lightning's rank-zero info logger (``rank_zero_info``) writes in the test,
    whether or not Lightning's own handler prints them."""
    lines: list[str] = []
    handler = logging.Handler(logging.INFO)
    handler.emit = lambda record: lines.append(record.getMessage())
    logger = logging.getLogger("lightning.pytorch.utilities.rank_zero")
    logger.addHandler(handler)
    yield lines
    logger.removeHandler(handler)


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


def script_module(script: str) -> str:
    """The lidarenh.tools module behind an entry-point script (``"train/sr.py"`` ->
    ``"train_sr"``, ``"eval/studies/x.py"`` -> ``"studies.x"``, ``"eval/x.py"`` -> ``"x"``)."""
    path = Path(script)
    if path.parts[0] == "train" and path.stem in ("sr", "colorize"):
        return f"train_{path.stem}"
    return f"studies.{path.stem}" if "studies" in path.parts else path.stem


def tool(name: str):
    """The module of an entry-point script, from the package: ``tool("sr_quality")`` is
    lidarenh.tools.sr_quality; a script path (``"train/sr.py"``) names its module too."""
    import importlib

    module = script_module(name) if name.endswith(".py") else name
    return importlib.import_module(f"lidarenh.tools.{module}")
