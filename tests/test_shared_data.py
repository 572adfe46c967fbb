"""Under CI=true a missing ../shared fails the whole run in one sentence instead of skipping."""

from __future__ import annotations

import os
import subprocess
import sys

from tests.conftest import ROOT


def run_pytest_without_shared(tmp_path, ci: str) -> subprocess.CompletedProcess:
    """This file's own pytest run, collection only, with the data root pointed at an empty dir."""
    env = dict(os.environ, CI=ci, LIDARENH_SHARED=str(tmp_path))
    return subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:randomly", "--co", __file__],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=120,
    )


def test_ci_without_shared_fails_in_one_sentence(tmp_path):
    run = run_pytest_without_shared(tmp_path, "true")
    assert run.returncode != 0
    lines = [line for line in (run.stdout + run.stderr).splitlines() if "CI=true" in line]
    assert len(lines) == 1 and str(tmp_path / "data") in lines[0], run.stdout + run.stderr


def test_without_ci_a_missing_shared_only_skips(tmp_path):
    run = run_pytest_without_shared(tmp_path, "")
    assert run.returncode == 0, run.stdout + run.stderr
