"""`DownstreamScore`: score the model being trained by odometry, and keep the judge's choice.

Every `every_n_epochs` validation epochs the callback runs the downstream pipeline
(lidarenh.odometry.pipeline) on one validation recording with the network being trained, with
the downstream judge's equal-budget partner and block-bootstrap intervals
(lidarenh.training.downstream_judge), and logs, as means over the combinations that ran:
``downstream/ape_trans_rmse`` (with ``ape_lo`` / ``ape_hi``), ``ape_trans_mean``,
``ape_rot_mean``, ``rpe_trans_rmse``, ``points_per_frame``, ``repeatability``,
``vs_<partner>_eq`` (keypoint set minus its equal-budget partner, m, with ``_lo`` / ``_hi``),
``vs_best`` (minus the best checkpoint so far, paired, with ``_lo`` / ``_hi``) and
``selections``: how many times a checkpoint was judged better than the best so far. A
``ModelCheckpoint(monitor="downstream/selections", mode="max")`` therefore saves exactly the
checkpoints the judge chose: the first scored, then each one whose paired interval against
the best lies below 0 (ties keep the earlier one). ``select: ape`` chooses by the point
estimate instead (monitor ``downstream/ape_trans_rmse``, mode min). On epochs it skips, the
callback re-logs the last figures, so the monitored keys never go missing.

The recording should be a validation sequence with ground truth and at least
``bootstrap.min_frames`` frames (10) that training never sees, and not the scans a report
measures on: it chooses the checkpoint.

YAML (LightningCLI)::

    trainer:
      callbacks:
        - class_path: lidarenh.training.downstream.DownstreamScore
          init_args: {recording: ../shared/data/real/balm-os0-64-70scans, max_scans: 30,
                      every_n_epochs: 5}
        - class_path: lightning.pytorch.callbacks.ModelCheckpoint
          init_args: {monitor: downstream/selections, mode: max, save_top_k: 1}
"""

from __future__ import annotations

import copy

import numpy as np
from lightning.pytorch import Callback

from lidarenh.errors import ConfigError
from lidarenh.odometry.bootstrap import BootstrapSettings
from lidarenh.odometry.equal_budget import BudgetPlan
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
from lidarenh.training.downstream_judge import (
    Judged,
    from_state,
    judge_rows,
    judged_better,
    to_state,
)

KEYS = ("ape_trans_rmse", "ape_trans_mean", "ape_rot_mean", "rpe_trans_rmse")
PARTNERS = ("fps", "random", "voxel")


class DownstreamScore(Callback):
    """Run Algorithm 1 with the module's network on a validation recording; judge it.

    Args:
        recording: path of a recording with ground truth (anything open_recording reads).
        every_n_epochs: score every n-th validation epoch.
        max_scans: scans of the recording used, from `first_scan` (keeps the callback short).
        first_scan: first scan used (e.g. past the scans the model trains on).
        ground_truth: side file of poses, if the recording has none of its own.
        signal_channel: the recording's signal image channel (None: ``sampling``'s).
        combos: name -> image kinds; default: the paper's combinations, run where possible.
        sr: fixed SR checkpoints to use beside a colorization module being trained.
        colorizer: fixed colorization checkpoint to use beside an SR module being trained.
        sampling: detector settings (default ORB, 500 keypoints per plane).
        odometry: KISS-ICP settings.
        equal_budget: the sampler of the equal-budget partner (fps, random, voxel; None:
            none).
        bootstrap: the judge's block-bootstrap settings.
        select: ``judge`` (a checkpoint becomes the best only when its paired interval
            against the best so far lies below 0) or ``ape`` (the lower point estimate).
    """

    def __init__(
        self,
        recording: str,
        every_n_epochs: int = 1,
        max_scans: int | None = 30,
        first_scan: int = 0,
        ground_truth: str | None = None,
        signal_channel: str | None = None,
        combos: dict | None = None,
        sr: list[str] | None = None,
        colorizer: str | None = None,
        sampling: SamplingSettings | None = None,
        odometry: OdometrySettings | None = None,
        equal_budget: str | None = "fps",
        bootstrap: BootstrapSettings | None = None,
        select: str = "judge",
    ):
        super().__init__()
        if equal_budget is not None and equal_budget not in PARTNERS:
            raise ConfigError(f"DownstreamScore: equal_budget must be one of {PARTNERS} or "
                              f"null, found {equal_budget!r}")
        if select not in ("judge", "ape"):
            raise ConfigError(f"DownstreamScore: select must be 'judge' or 'ape', found "
                              f"{select!r}")
        self.spec = RecordingSpec(recording, ground_truth=ground_truth, max_scans=max_scans,
                                  first_scan=first_scan, signal_channel=signal_channel)
        self.every_n_epochs = max(1, int(every_n_epochs))
        if combos is None:
            self.combos = paper_combos()
        else:
            self.combos = combos_from_mapping(combos)
        self.fixed_sr, self.fixed_colorizer = list(sr or []), colorizer
        self.sampling = sampling or SamplingSettings()
        self.odometry = odometry or OdometrySettings()
        self.partner, self.select = equal_budget, select
        self.bootstrap = bootstrap or BootstrapSettings()
        self.last: dict[str, float] = {}
        self.scored_epoch: int | None = None  # the epoch `last` was scored on
        self.best: Judged | None = None  # the judged best so far
        self.best_epoch: int | None = None
        self.selections = 0
        self.warned_short = False
        self.judged: Judged | None = None  # the latest scoring, judged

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
        """Run the pipeline once; means over the combinations that ran (and, with ground
        truth, the judged figures; :attr:`judged` holds their intervals)."""
        result = evaluate_recording(
            self.spec,
            [("training", self.enhancer(pl_module))],
            self.combos,
            [],
            [],
            self.sampling,
            self.odometry,
            None,
            budgets=BudgetPlan(samplers=[self.partner] if self.partner else []),
        )
        rows = [r for r in result["rows"] if r["group"] == "combo" and "ape_trans_rmse" in r]
        out = {k: float(np.mean([r[k] for r in rows])) for k in KEYS} if rows else {}
        if rows:
            out["points_per_frame"] = float(np.mean([r["points_per_frame"] for r in rows]))
        if result["repeatability"]:
            out["repeatability"] = float(np.nanmean(list(result["repeatability"].values())))
        self.judged = judge_rows(result["rows"], self.bootstrap, self.sampling.detector,
                                 self.partner)
        if self.judged is not None:
            out.update(self.judged.figures(self.partner or ""))
        return out

    def choose(self, epoch: int) -> dict[str, float]:
        """Judge the latest scoring against the best so far; the selection figures."""
        new = self.judged
        if new is None:
            return {"selections": float(self.selections)}
        if new.frames < self.bootstrap.min_frames and not self.warned_short:
            print(f"DownstreamScore: {self.spec.label} has {new.frames} frames (< "
                  f"bootstrap.min_frames {self.bootstrap.min_frames}): too short for intervals, "
                  f"the lower APE point estimate chooses the checkpoint")
            self.warned_short = True
        if self.select == "ape":
            better = self.best is None or new.ape.value < self.best.ape.value
            _, diff = judged_better(new, self.best, self.bootstrap)
        else:
            better, diff = judged_better(new, self.best, self.bootstrap)
        out = {}
        if diff is not None:
            out = {"vs_best": diff.value, "vs_best_lo": diff.lo, "vs_best_hi": diff.hi}
        if better:
            self.best, self.best_epoch = new, epoch
            self.selections += 1
        out["selections"] = float(self.selections)
        out["best_epoch"] = float(self.best_epoch)
        return out

    def on_validation_epoch_end(self, trainer, pl_module) -> None:
        if trainer.sanity_checking:
            return
        if (trainer.current_epoch + 1) % self.every_n_epochs == 0 or not self.last:
            import torch

            threads = torch.get_num_threads()
            self.last = self.score(pl_module)
            self.scored_epoch = int(trainer.current_epoch)
            self.last.update(self.choose(self.scored_epoch))
            torch.set_num_threads(threads)  # the pipeline runs single-threaded
        for key, value in self.last.items():
            pl_module.log(f"downstream/{key}", value, prog_bar=key == "ape_trans_rmse")

    def state_dict(self) -> dict:
        """The latest figures and their epoch (`lidarenh export` puts them into the card's
        ``downstream`` field), and the judged best so far (a resumed run keeps judging
        against it)."""
        return {"last": dict(self.last), "epoch": self.scored_epoch,
                "best": to_state(self.best), "best_epoch": self.best_epoch,
                "selections": self.selections}

    def load_state_dict(self, state: dict) -> None:
        self.last = {k: float(v) for k, v in (state.get("last") or {}).items()}
        self.scored_epoch = state.get("epoch")
        self.best = from_state(state.get("best"))
        self.best_epoch = state.get("best_epoch")
        self.selections = int(state.get("selections") or 0)
