"""Small SR and colorization checkpoints in the format the LightningModules write.

The networks are untrained (seeded random weights): export parity, dynamic shapes and the
runtime do not depend on what a network has learnt, and a random network is a harder parity
case than a trained one (no smooth output to hide differences in).
"""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

import torch

from lidarenh.checkpoint import inference_spec

RANGE_NORM = {"channel": "range", "transform": "linear", "scale": 100.0}
SIGNAL_NORM = {"channel": "signal", "transform": "log1p", "scale": 8192.0}


def save_checkpoint(net: torch.nn.Module, info: dict, path: Path) -> Path:
    """Write {"state_dict": {"net." + k: v}, "lidarenh": info} (what SRModule saves)."""
    state = {f"net.{k}": v for k, v in net.state_dict().items()}
    # what Lightning's ModelCheckpoint remembers when it monitors the downstream score
    monitor = "downstream/ape_trans_rmse"
    callbacks = {f"ModelCheckpoint{{'monitor': '{monitor}', 'mode': 'min'}}": {
        "monitor": monitor, "best_model_score": torch.tensor(0.125),
        "current_score": torch.tensor(0.25)}}
    torch.save({"state_dict": state, "lidarenh": info, "epoch": 3, "global_step": 120,
                "callbacks": callbacks}, path)
    return path


def sr_checkpoint(path: Path, *, channel: str = "range", features: int = 8, seed: int = 0,
                  skip: str = "bicubic") -> Path:
    """A CARN x2 checkpoint for `channel` (random weights, seeded)."""
    from lidarenh.nets.carn import CARN

    torch.manual_seed(seed)
    net = CARN(in_channels=1, features=features, scale=2, skip=skip)
    norm = RANGE_NORM if channel == "range" else {**SIGNAL_NORM, "channel": channel}
    info = inference_spec("sr", net, "net.", channel=channel, scale=2, scales=[2],
                          normalization=norm, degradation="area",
                          data={"sources": ["simulated"], "crop": [64, 256]})
    return save_checkpoint(net, info, path)


def colorize_checkpoint(path: Path, *, seed: int = 0, spec: str = "lab") -> Path:
    """A tiny-preset Colorizer checkpoint (spectral norm on, random weights, seeded) of the
    colour spec `spec` ("lab3-range": the network sees the range-rank input)."""
    from lidarenh.nets.colorizer import Colorizer
    from lidarenh.preprocess.colour import resolve_spec

    torch.manual_seed(seed)
    net = Colorizer.from_preset("tiny")
    with torch.no_grad():  # a few power iterations, so spectral norm holds a settled estimate
        net.train()
        for _ in range(3):
            net(torch.rand(1, 1, 32, 64))
    net.eval()
    info = inference_spec("colorize", net, "net.", spec=asdict(resolve_spec(spec)),
                          mean_chroma=[0.0, 0.0], phases=[{"name": "generator", "epochs": 1}])
    return save_checkpoint(net, info, path)
