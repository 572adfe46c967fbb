"""Fixtures shared by the training tests."""

from __future__ import annotations

import pytest

from lidarenh.data.store import PreparedStore, prepare_store
from lidarenh.io.sources import open_recording
from lidarenh.sim import simulate_sequence


@pytest.fixture(scope="session")
def hall(tmp_path_factory):
    """Three simulated OS0-32 hall scans (512 columns) with ground truth: the recording and its
    prepared store (frame pairs for the downstream-aware objective)."""
    root = tmp_path_factory.mktemp("hall")
    bag = simulate_sequence("hall", 3, sensor="os0-32", columns=512, out=root / "hall",
                            workers=1, seed=3)
    store = PreparedStore(prepare_store([bag], root / "store", progress=False))
    return open_recording(bag), store
