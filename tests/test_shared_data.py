"""Under CI=true a missing ../shared fails the whole run in one sentence instead of skipping."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from tests.conftest import ROOT, shared_path


def run_pytest_without_shared(tmp_path, ci: str, *select: str) -> subprocess.CompletedProcess:
    """This file's own tests in a child pytest (collection only unless `select`ed) with the
    real-data root pointed at `tmp_path`."""
    env = dict(os.environ, CI=ci, LIDARENH_SHARED=str(tmp_path), LIDARENH_CHILD_PYTEST="1")
    return subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:randomly", *(select or ["--co"]),
         __file__],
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


@pytest.mark.skipif(os.environ.get("LIDARENH_CHILD_PYTEST") != "1",
                    reason="a probe for the child pytest of the test below, whose data root "
                           "lacks the file (here it could only pass)")
def test_real_data_lookup():
    assert shared_path("bags/os0-128-lab-2scans").is_dir()


def test_ci_with_a_recording_missing_fails_that_test(tmp_path):
    (tmp_path / "data").mkdir()  # a data root without the lab bag
    run = run_pytest_without_shared(tmp_path, "true", "-k", "test_real_data_lookup")
    assert run.returncode == 1, run.stdout + run.stderr
    assert "bags/os0-128-lab-2scans not found" in run.stdout and "CI=true" in run.stdout
    quiet = run_pytest_without_shared(tmp_path, "", "-k", "test_real_data_lookup")
    assert quiet.returncode == 0 and "1 skipped" in quiet.stdout, quiet.stdout
