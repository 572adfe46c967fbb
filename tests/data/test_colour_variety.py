"""ColourPairs / ColourDataModule variety: L augmentations (gain, gamma, noise, the fallback
luminance) change the input only, and several simulated sequences join the real scans."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from lidarenh.data.colour_pairs import ColourDataModule, ColourPairs, LuminanceAugment
from lidarenh.data.store import PreparedStore, ScanRef, prepare_store
from lidarenh.preprocess.colour import luminance_image
from tests.conftest import shared_path

LAB = "bags/os0-128-lab-2scans"


@pytest.fixture(scope="module")
def lab_store(tmp_path_factory):
    from lidarenh.io.sources import open_recording

    root = tmp_path_factory.mktemp("colour_variety")
    prepare_store([open_recording(shared_path(LAB))], root / "store", progress=False)
    return PreparedStore(root / "store")


def _pairs(store, augment):
    rec = store.recordings[0]
    scans = [(0, ScanRef(rec.id, i)) for i in range(rec.shape[0])]
    return ColourPairs([store], scans, "lab2", augment=augment)


def test_augment_changes_the_input_only(lab_store):
    plain = _pairs(lab_store, None)[0]
    torch.manual_seed(3)
    aug = LuminanceAugment(gain=(1.3, 1.3), gamma=(0.7, 0.7), noise=(0.02, 0.02))
    changed = _pairs(lab_store, aug)[0]
    assert torch.equal(plain["chroma"], changed["chroma"])
    assert torch.equal(plain["mask"], changed["mask"])
    mask = plain["mask"]
    lum, new = plain["luminance"][mask], changed["luminance"][mask]
    assert (changed["luminance"][~mask] == 0).all()
    assert 0 <= new.min() and new.max() <= 1
    expected = torch.clamp(lum * 1.3, 0, 1) ** 0.7
    residual = new - expected
    inside = (expected > 0.1) & (expected < 0.9)  # away from the clipping at 0 and 1
    assert float(residual[inside].std()) == pytest.approx(0.02, rel=0.1)  # the noise
    assert abs(float(residual[inside].mean())) < 0.002


def test_fallback_rate_shows_reflectivity_as_l(lab_store):
    sample = _pairs(lab_store, LuminanceAugment(gain=(1, 1), gamma=(1, 1), noise=(0, 0),
                                                fallback_rate=1.0))[1]
    ref = ScanRef(lab_store.recordings[0].id, 1)
    valid = np.asarray(lab_store.image(ref, "range")) > 0
    refl = np.asarray(lab_store.image(ref, "reflectivity"), np.float32)
    expected = luminance_image(refl, valid, "lab2")
    assert np.allclose(sample["luminance"][0].numpy(), expected, atol=1e-6)
    signal = _pairs(lab_store, None)[1]["luminance"]
    assert not torch.allclose(signal, sample["luminance"], atol=0.05)


def test_several_simulations_join_the_sources(tmp_path):
    dm = ColourDataModule(
        sources=[str(shared_path(LAB))], store_dir=str(tmp_path), num_workers=0,
        simulations=[{"scene": "forest", "scans": 1, "sensor": "os2-32", "columns": 512},
                     {"scene": "lab-easy", "scans": 1, "sensor": "os0-32", "columns": 512}],
        holdout=["forest-1scans-columns512-sensoros2-32"], val_fraction=0.0, crop=(16, 64),
        augment=True,
    )
    dm.setup("fit")
    names = sorted(name for store in dm.stores for rec in store.recordings
                   for name in rec.names if "-" in name and not name[:2].isdigit())
    assert "forest-1scans-columns512-sensoros2-32" in names
    assert "lab-easy-1scans-columns512-sensoros0-32" in names
    assert len(dm.scans("val")) == 1 and len(dm.scans("train")) == 3  # lab 2 + simulated 1
    assert isinstance(dm.make_dataset("train").augment, LuminanceAugment)
    assert dm.make_dataset("val").augment is None
    batch = next(iter(dm.train_dataloader()))
    assert batch["luminance"].shape[1:] == (1, 16, 64)
