"""The downstream-aware objective does what it is for: the same FastSR trained with it finds more
repeatable keypoints on held-out simulated frames than without it, by more than the spread
between training seeds (at a PSNR cost the report gives).

Training: a simulated road sequence (OS0-64, 512 columns, seed 0), consecutive-scan pairs posed
by the simulator's ground truth, 32 x 256 crops. Held out: another road sequence (seed 11, a
different layout and noise). Repeatability is the judge's (lidarenh.odometry.repeatability:
3 px, reprojection with range and ground-truth pose, occlusion-checked) of GFTT keypoints
(500 per frame) on the sampler's sig_2r images (lidarenh.sampling.enhance), pairs of
consecutive held-out frames.
"""

from __future__ import annotations

import lightning as L
import numpy as np
import pytest
import torch

from lidarenh.data.datamodule import LidarImageDataModule
from lidarenh.io.sources import open_recording
from lidarenh.nets.fast_sr import FastSR
from lidarenh.odometry.repeatability import sequence_repeatability
from lidarenh.preprocess.degrade import degrade
from lidarenh.preprocess.normalize import ChannelNorm
from lidarenh.sampling.enhance import Enhancer, SuperResolver
from lidarenh.sampling.keypoints import make_detector
from lidarenh.sim import simulate_sequence
from lidarenh.training.metrics import masked_psnr
from lidarenh.training.sr import SRModule

SENSOR = {"sensor": "os0-64", "columns": 512, "workers": 1}
STEPS = 150
# the config's weights; the objective on the outputs of the degraded crops ("training" scale),
# a quarter of the config's "sampler" cost, so the test takes ~2 minutes (the report measures
# both scales: GFTT gains alike, ORB only at "sampler")
WEIGHTS = {"repeatability_weight": 1.0, "descriptor_weight": 0.5, "objective_scale": "training"}
SEEDS = (0, 1)


def train(datamodule, seed: int, **weights) -> SRModule:
    """FastSR nano on signal, `STEPS` AdamW steps from `seed`."""
    L.seed_everything(seed, verbose=False)
    net = FastSR(features=8, blocks=2, groups=2, skip="bilinear")
    module = SRModule(net, channel="signal",
                      optimizer=lambda p: torch.optim.AdamW(p, lr=3e-3, weight_decay=1e-4),
                      **weights)
    trainer = L.Trainer(max_steps=STEPS, logger=False, enable_checkpointing=False,
                        enable_progress_bar=False, enable_model_summary=False,
                        limit_val_batches=0, num_sanity_val_steps=0, accelerator="cpu")
    trainer.fit(module, datamodule=datamodule)
    return module.eval()


def held_out_scores(module: SRModule, frames, poses) -> dict[str, float]:
    """GFTT (and ORB) repeatability on sig_2r, and the masked PSNR of x2 SR of the degraded
    frames (normalised units)."""
    sr = SuperResolver(module.net, {"channel": "signal", "scale": 2,
                                    "normalization": module.hparams.normalization})
    enhancer = Enhancer({"signal": sr})
    rep = {name: sequence_repeatability(frames, poses, lambda f: enhancer(f, ["sig_2r"]),
                                        make_detector(name, max_keypoints=500))["sig_2r"]
           for name in ("gftt", "orb")}
    norm, psnr = ChannelNorm.for_channel("signal"), []
    for f in frames:
        hr = torch.from_numpy(f.signal.astype(np.float32))[None]  # (1, H, W)
        mask = torch.from_numpy(f.valid | (f.signal > 0))[None]
        lr, lr_mask = degrade(hr, mask, 2, "area")
        with torch.no_grad():
            pred = module.net(norm(lr, lr_mask)[None])
        psnr.append(float(masked_psnr(pred, norm(hr, mask)[None], mask[None])))
    return {"repeatability": rep["gftt"], "orb": rep["orb"], "psnr": float(np.mean(psnr))}


@pytest.mark.slow
def test_objective_makes_keypoints_more_repeatable_on_held_out_frames(tmp_path_factory):
    root = tmp_path_factory.mktemp("objective")
    dm = LidarImageDataModule(
        channel="signal", simulate={"scene": "road", "scans": 10, **SENSOR},
        store_dir=str(root / "train"), crop=(32, 256), batch_size=8, num_workers=0,
        pairs=True, val_fraction=0.0, crops_per_scan=8,
    )
    held = open_recording(simulate_sequence("road", 8, out=root / "held", seed=11, **SENSOR))
    frames = [held[i] for i in range(len(held))]
    poses = held.ground_truth.at([f.stamp_ns for f in frames])
    plain = [held_out_scores(train(dm, s), frames, poses) for s in SEEDS]
    aware = [held_out_scores(train(dm, s, **WEIGHTS), frames, poses) for s in SEEDS]
    rep_plain = [r["repeatability"] for r in plain]
    rep_aware = [r["repeatability"] for r in aware]
    summary = f"repeatability without {rep_plain}, with {rep_aware}; psnr {plain} {aware}"
    print(summary)
    # every seed with the objective beats every seed without it: the margin exceeds the spread
    assert min(rep_aware) > max(rep_plain), summary
    margin = np.mean(rep_aware) - np.mean(rep_plain)
    spread = max(np.ptp(rep_aware), np.ptp(rep_plain))
    assert margin > spread, summary
    # not asserted, reported (docs/reports/2026-12-24-downstream-objective.md): the PSNR it
    # costs at these weights (about 10 dB) and ORB's repeatability, whose seed spread is larger
