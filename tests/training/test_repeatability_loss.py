"""The downstream-aware objective's parts on a simulated pair with known pose: correspondences
against the judge's reprojection and against the 3-D points themselves, the pair dataset's crop
bookkeeping, finite gradients, and weight 0 = the old loss."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from lidarenh.data.correspondence import pixel_correspondence
from lidarenh.data.frame_pairs import FramePairs, recording_poses
from lidarenh.data.store import ScanRef
from lidarenh.nets.carn import CARN, CARNM
from lidarenh.nets.edge_sr import EdgeSR
from lidarenh.nets.fast_sr import FastSR
from lidarenh.odometry.repeatability import reproject
from lidarenh.training.repeatability_loss import RepeatabilityObjective
from lidarenh.training.sr import SRModule


def _relative(rec, i):
    poses = rec.ground_truth.at([rec[i].stamp_ns, rec[i + 1].stamp_ns])
    return np.linalg.inv(poses[0]) @ poses[1]


def test_correspondence_is_the_judges_reprojection_and_moves_the_points(hall):
    rec, _ = hall
    a, b = rec[0], rec[1]
    a_to_b = _relative(rec, 0)
    xy, valid = pixel_correspondence(a.range, b.range, a.geometry, a_to_b)
    assert valid.mean() > 0.5 * a.valid.mean()  # most returns are seen again
    rows, cols = np.nonzero(a.valid)
    proj, vis = reproject(np.stack([cols, rows], 1).astype(float), a, b, a_to_b)
    assert np.array_equal(valid[rows, cols], vis)
    assert np.allclose(xy[rows, cols][vis], proj[vis], atol=1e-3)
    # a matched pixel's 3-D point, moved by the pose, is B's point at the mapped pixel
    r, c = rows[vis], cols[vis]
    p_a = a.xyz[r, c].astype(float)
    inv = np.linalg.inv(a_to_b)
    p_in_b = p_a @ inv[:3, :3].T + inv[:3, 3]
    cb = np.rint(xy[r, c, 0]).astype(int) % a.shape[1]
    rb = xy[r, c, 1].astype(int)
    gap = np.linalg.norm(p_in_b - b.xyz[rb, cb], axis=1)
    assert np.median(gap) < 0.05 * np.median(a.range[r, c])
    # the identity pose is wrong for a moving sensor: its matches disagree more
    _, still = pixel_correspondence(a.range, b.range, a.geometry, np.eye(4))
    assert np.linalg.norm(a_to_b[:3, 3]) > 0.02 and still.sum() < valid.sum()


def test_pairs_map_crop_pixels_onto_the_next_crop(hall):
    rec, store = hall
    stored = store.recordings[0]
    poses, where = recording_poses(stored)
    assert "ground truth" in where and poses.shape == (3, 4, 4)
    scans = [(0, ScanRef(stored.id, i)) for i in range(3)]
    full = FramePairs([store], scans, {(0, stored.id): poses}, "range")
    assert len(full) == 2  # (0, 1) and (1, 2)
    torch.manual_seed(0)
    cropped = FramePairs([store], scans, {(0, stored.id): poses}, "range", crop=(16, 128),
                         flip=True, repeats=8)
    xy_full, ok_full = pixel_correspondence(stored_range(store, stored, 0),
                                            stored_range(store, stored, 1), stored.sensor,
                                            np.linalg.inv(poses[0]) @ poses[1])
    for item in range(0, 16, 2):  # first scan 0 each time; random crops and flips
        s = cropped[item]
        ok = s["match_valid"][0].numpy()
        assert ok.any() and s["hr_next"].shape == s["hr"].shape == (1, 16, 128)
        # the range at t + 1 at the mapped crop pixel is what the full-frame map points at
        x, y = s["match_xy"][0].numpy()[ok], s["match_xy"][1].numpy()[ok]
        seen = s["hr_next"][0].numpy()[y.astype(int), np.rint(x).astype(int)]
        expected = cropped.norm(torch.from_numpy(stored_range(store, stored, 1)))[
            xy_full[..., 1].astype(int), np.rint(xy_full[..., 0]).astype(int) % 512][ok_full]
        assert set(np.round(seen, 5)) <= set(np.round(expected.numpy(), 5))


def stored_range(store, stored, i):
    return np.array(store.image(ScanRef(stored.id, i), "range"))


def _batch(store, stored):
    poses, _ = recording_poses(stored)
    torch.manual_seed(1)
    ds = FramePairs([store], [(0, ScanRef(stored.id, i)) for i in range(3)],
                    {(0, stored.id): poses}, "signal", crop=(16, 128), repeats=2)
    return torch.utils.data.default_collate([ds[i] for i in range(4)])


def test_objective_gradient_is_finite_and_zero_weight_is_the_old_loss(hall):
    _, store = hall
    batch = _batch(store, store.recordings[0])
    torch.manual_seed(0)
    net = FastSR(features=8, blocks=2, groups=2, skip="bilinear")
    old = SRModule(net, channel="signal")
    same = SRModule(net, channel="signal", repeatability_weight=0.0, descriptor_weight=0.0)
    on = SRModule(net, channel="signal", repeatability_weight=1.0, descriptor_weight=0.5)
    for m in (old, same, on):
        m.log = lambda *a, **k: None
    assert torch.equal(old.training_step(batch, 0), same.training_step(batch, 0))
    loss = on.training_step(batch, 0)
    assert loss > old.training_step(batch, 0)
    loss.backward()
    grads = [p.grad for p in net.parameters()]
    assert all(g is not None and torch.isfinite(g).all() for g in grads)
    assert sum(float(g.abs().sum()) for g in grads) > 0


@pytest.mark.parametrize("make", [
    lambda: CARN(features=8, scale=2), lambda: CARNM(features=8, scale=2, groups=4),
    lambda: EdgeSR(features=8), lambda: FastSR(features=8, blocks=1, groups=2, combine="gate"),
], ids=["carn", "carn_m", "edge_sr", "fast_sr_gate"])
def test_objective_trains_every_sr_network(hall, make):
    _, store = hall
    batch = _batch(store, store.recordings[0])
    torch.manual_seed(0)
    net = make()
    module = SRModule(net, channel="signal", repeatability_weight=1.0, descriptor_weight=0.5)
    plain = SRModule(net, channel="signal")
    for m in (module, plain):
        m.log = lambda *a, **k: None
    loss = module.training_step(batch, 0)
    assert loss > plain.training_step(batch, 0)  # the objective's terms are in the loss
    loss.backward()
    grads = [p.grad for p in net.parameters() if p.requires_grad]
    assert torch.isfinite(loss) and all(g is not None and torch.isfinite(g).all() for g in grads)
    assert sum(float(g.abs().sum()) for g in grads) > 0


def test_agreement_is_zero_for_identical_images_and_grows_with_misalignment():
    torch.manual_seed(0)
    img = (torch.rand(1, 1, 24, 64) > 0.97).float()  # sparse blobs
    img = torch.nn.functional.avg_pool2d(img, 3, 1, 1)
    mask = torch.ones_like(img, dtype=torch.bool)
    ys, xs = torch.meshgrid(torch.arange(24.0), torch.arange(64.0), indexing="ij")
    ident = torch.stack([xs, ys])[None]
    objective = RepeatabilityObjective(samples=64)
    same = objective(img, img, mask, mask, ident, mask)
    def shifted(dx):
        return objective(img, img, mask, mask, ident + torch.tensor([dx, 0.0]).view(1, 2, 1, 1),
                         mask & (xs < 64 - dx)[None, None])

    assert same["repeatability"] < 1e-6
    assert shifted(2.0)["repeatability"] < 1e-6  # within the judge's 3 px: found again
    assert shifted(8.0)["repeatability"] > 0.05
    assert same["descriptor"] < shifted(1.0)["descriptor"] < shifted(8.0)["descriptor"]
    with pytest.raises(ValueError, match="odd"):
        RepeatabilityObjective(patch=4)
