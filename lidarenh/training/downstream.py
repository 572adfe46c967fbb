"""`DownstreamScore`: score the model being trained by odometry, not only by PSNR.

Every `every_n_epochs` validation epochs the callback runs the downstream pipeline
(lidarenh.odometry.pipeline) on one validation recording with the network being trained and
logs ``downstream/ape_trans_rmse``, ``downstream/ape_trans_mean``, ``downstream/ape_rot_mean``,
``downstream/rpe_trans_rmse``, ``downstream/points_per_frame`` and ``downstream/repeatability``
(means over the combinations that ran). A ``ModelCheckpoint(monitor="downstream/ape_trans_rmse",
mode="min")`` then keeps the checkpoint that is best for odometry. On epochs it skips, it
re-logs the last score, so the monitored key never goes missing.

YAML (LightningCLI)::

    trainer:
      callbacks:
        - class_path: lidarenh.training.downstream.DownstreamScore
          init_args: {recording: ../shared/data/bags/os1-128-city-3scans.bag, every_n_epochs: 5}
"""

from __future__ import annotations

import copy

import numpy as np
from lightning.pytorch import Callback

from lidarenh.odometry.pipeline import (
    OdometrySettings,
    RecordingSpec,
    SamplingSettings,
    evaluate_recording,
)
from lidarenh.sampling.combos import combos_from_mapping, paper_combos
from lidarenh.sampling.enhance import (
    ColorizerModel,
    Enhancer,
    SuperResolver,
    load_colorizer,
    load_super_resolver,
)

KEYS = ("ape_trans_rmse", "ape_trans_mean", "ape_rot_mean", "rpe_trans_rmse")


class DownstreamScore(Callback):
    """Run Algorithm 1 with the module's network on a validation recording.

    Args:
        recording: path of a recording with ground truth (anything open_recording reads).
        every_n_epochs: score every n-th validation epoch.
        max_scans: first scans of the recording used (keeps the callback to seconds).
        ground_truth: side file of poses, if the recording has none of its own.
        combos: name -> image kinds; default: the paper's combinations, run where possible.
        sr: fixed SR checkpoints to use beside a colorization module being trained.
        colorizer: fixed colorization checkpoint to use beside an SR module being trained.
        sampling: detector settings (default ORB, 500 keypoints per plane).
        odometry: KISS-ICP settings.
    """

    def __init__(
        self,
        recording: str,
        every_n_epochs: int = 1,
        max_scans: int | None = 30,
        ground_truth: str | None = None,
        combos: dict | None = None,
        sr: list[str] | None = None,
        colorizer: str | None = None,
        sampling: SamplingSettings | None = None,
        odometry: OdometrySettings | None = None,
    ):
        super().__init__()
        self.spec = RecordingSpec(recording, ground_truth=ground_truth, max_scans=max_scans)
        self.every_n_epochs = max(1, int(every_n_epochs))
        if combos is None:
            self.combos = paper_combos()
        else:
            self.combos = combos_from_mapping(combos)
        self.fixed_sr, self.fixed_colorizer = list(sr or []), colorizer
        self.sampling = sampling or SamplingSettings()
        self.odometry = odometry or OdometrySettings()
        self.last: dict[str, float] = {}
        self.scored_epoch: int | None = None  # the epoch `last` was scored on

    def enhancer(self, pl_module) -> Enhancer:
        """An Enhancer with a CPU copy of the module's network (and the fixed checkpoints)."""
        resolvers = {sr.channel: sr for sr in map(load_super_resolver, self.fixed_sr)}
        colorizer = load_colorizer(self.fixed_colorizer) if self.fixed_colorizer else None
        net = copy.deepcopy(pl_module.net).cpu().eval()
        hp = pl_module.hparams
        if "scale" in hp and "channel" in hp:  # an SR module
            info = {
                "channel": hp["channel"],
                "scale": hp["scale"],
                "normalization": dict(hp.get("normalization") or {}),
            }
            resolvers[hp["channel"]] = SuperResolver(net, info, "training")
        else:  # a colorization module
            colorizer = ColorizerModel(net, {}, "training")
        return Enhancer(
            resolvers, colorizer, self.sampling.signal_channel, dict(self.sampling.preprocess)
        )

    def score(self, pl_module) -> dict[str, float]:
        """Run the pipeline once; means over the combinations that ran."""
        result = evaluate_recording(
            self.spec,
            [("training", self.enhancer(pl_module))],
            self.combos,
            [],
            [],
            self.sampling,
            self.odometry,
            None,
        )
        rows = [r for r in result["rows"] if r["group"] == "combo" and "ape_trans_rmse" in r]
        out = {k: float(np.mean([r[k] for r in rows])) for k in KEYS} if rows else {}
        if rows:
            out["points_per_frame"] = float(np.mean([r["points_per_frame"] for r in rows]))
        if result["repeatability"]:
            out["repeatability"] = float(np.nanmean(list(result["repeatability"].values())))
        return out

    def on_validation_epoch_end(self, trainer, pl_module) -> None:
        if trainer.sanity_checking:
            return
        if (trainer.current_epoch + 1) % self.every_n_epochs == 0 or not self.last:
            import torch

            threads = torch.get_num_threads()
            self.last = self.score(pl_module)
            self.scored_epoch = int(trainer.current_epoch)
            torch.set_num_threads(threads)  # the pipeline runs single-threaded
        for key, value in self.last.items():
            pl_module.log(f"downstream/{key}", value, prog_bar=key == "ape_trans_rmse")

    def state_dict(self) -> dict:
        """The latest score and its epoch: saved in every checkpoint, so `lidarenh export`
        puts what the checkpoint scored into the card's ``downstream`` field."""
        return {"last": dict(self.last), "epoch": self.scored_epoch}

    def load_state_dict(self, state: dict) -> None:
        self.last = {k: float(v) for k, v in (state.get("last") or {}).items()}
        self.scored_epoch = state.get("epoch")
