"""What a training run prints: the network's FLOPs per frame at the start, an answer at the end.

:class:`FrameModelSummary` is Lightning's model summary with real FLOPs: it runs the network
once on the input of one 128 x 1024 output frame (1 x 1 x 64 x 512 for x2 SR of rows
and columns, 1 x 1 x 64 x 1024 for x2 beams), so the
FLOPs column and "Total FLOPs" count one frame (FLOPs = 2 x multiply-accumulates).

:class:`FitSummary` ends every fit, after the progress bar, with the best and last checkpoint
paths, the validation metrics of the best epoch beside their baselines (bicubic and nearest
upsampling for SR, grey and mean chroma for colorization), the time taken and the commands
that use the checkpoint next.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import lightning as L
import torch
from lightning.pytorch.callbacks import Callback, ModelCheckpoint, ModelSummary, RichModelSummary
from lightning.pytorch.cli import LightningCLI

FRAME = (128, 1024)  # output rows x columns the FLOPs are counted for
# baseline suffixes of the validation keys each LightningModule logs (val/<name>_<suffix>)
BASELINES = {"sr": ("bicubic", "nearest"), "colorize": ("grey", "mean")}


def frame_input(module: L.LightningModule, frame: tuple[int, int] = FRAME) -> torch.Tensor:
    """(1, 1, rows / fy, cols / fx) zeros: the network input of one `frame` output, where
    (fy, fx) is the module's upsampling factors (``factors``; 1 x 1 without)."""
    fy, fx = getattr(module, "factors", (1, 1))
    return torch.zeros(1, 1, frame[0] // fy, frame[1] // fx, device=module.device)


class FrameModelSummary(RichModelSummary):
    """Lightning's (rich) model summary, FLOPs counted on one 128 x 1024 output frame.

    A module without an ``example_input_array`` gets :func:`frame_input` for the summary's
    forward pass only (Lightning counts FLOPs on that input and reports 0 without one).
    """

    def __init__(self, max_depth: int = 1, frame: tuple[int, int] = FRAME) -> None:
        super().__init__(max_depth=max_depth)
        self.frame = tuple(frame)

    def on_fit_start(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if not self._max_depth:
            return
        own = pl_module.example_input_array
        if own is None:
            pl_module.example_input_array = frame_input(pl_module, self.frame)
        try:
            super().on_fit_start(trainer, pl_module)
        finally:
            pl_module.example_input_array = own
        if own is None and trainer.is_global_zero:
            shape = " x ".join(map(str, frame_input(pl_module, self.frame).shape))
            print(f"FLOPs: one {self.frame[0]} x {self.frame[1]} frame (input {shape})")


class RunSummaryCLI(LightningCLI):
    """LightningCLI whose trainer counts FLOPs per frame in its model summary (when the
    summary is on) and ends every fit with :class:`FitSummary`."""

    def instantiate_trainer(self, **kwargs) -> L.Trainer:
        trainer = super().instantiate_trainer(**kwargs)
        add_run_summaries(trainer)
        return trainer


def add_run_summaries(trainer: L.Trainer) -> None:
    """Swap Lightning's model summary for :class:`FrameModelSummary` (same depth) and add a
    :class:`FitSummary` last, so its teardown runs after the progress bar's and after the
    checkpoints' hooks (Lightning orders the list once, at Trainer construction)."""
    callbacks = trainer.callbacks
    for i, cb in enumerate(callbacks):
        if isinstance(cb, ModelSummary) and not isinstance(cb, FrameModelSummary):
            callbacks[i] = FrameModelSummary(max_depth=cb._max_depth)
    if not any(isinstance(cb, FitSummary) for cb in callbacks):
        callbacks.append(FitSummary())


class FitSummary(Callback):
    """Print the answer of a fit on rank zero once Lightning's progress bar is gone."""

    def __init__(self) -> None:
        self.started = time.monotonic()
        self.by_epoch: dict[int, dict[str, float]] = {}  # validated epoch -> scalar metrics
        self._validated: int | None = None
        self._finished = False

    def on_fit_start(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        self.started, self.by_epoch, self._validated = time.monotonic(), {}, None
        self._finished = False

    def on_validation_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if not trainer.sanity_checking:
            self._validated = trainer.current_epoch
            self._snapshot(trainer)

    def on_train_epoch_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        # values logged after validation (the downstream score, ...) join that epoch's numbers
        if self._validated == trainer.current_epoch:
            self._snapshot(trainer)

    def _snapshot(self, trainer: L.Trainer) -> None:
        self.by_epoch[self._validated] = {
            k: float(v) for k, v in trainer.callback_metrics.items() if torch.numel(v) == 1
        }

    def on_fit_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        self._finished = True  # a fit that raised or was interrupted gets no summary

    def teardown(self, trainer: L.Trainer, pl_module: L.LightningModule, stage: str) -> None:
        # printed at teardown, after the progress bar's (earlier in the list) final frame
        if stage == "fit" and self._finished and trainer.is_global_zero:
            print("\n".join(self.lines(trainer, pl_module)), flush=True)
        self._finished = False

    def lines(self, trainer: L.Trainer, pl_module: L.LightningModule) -> list[str]:
        """The summary, one string per line."""
        kind = module_kind(pl_module)
        best = monitored_checkpoint(trainer)
        epoch = self.best_epoch(best)
        last = last_checkpoint(trainer)
        best_path = best.best_model_path if best is not None else ""
        out = [f"Fit finished in {duration(time.monotonic() - self.started)} "
               f"({trainer.current_epoch} epochs, {trainer.global_step} steps)."]
        if best is not None and epoch is not None:
            score = self.by_epoch[epoch].get(best.monitor, math.nan)
            out.append(f"best checkpoint: {best_path or '(none written)'} "
                       f"({best.monitor} {score:.4g}, epoch {epoch})")
        out.append(f"last checkpoint: {last or '(none written)'}")
        if epoch is not None:
            out += metric_table(self.by_epoch[epoch], BASELINES.get(kind, ()), epoch)
        out += next_commands(kind, best_path or last or "CHECKPOINT")
        return out

    def best_epoch(self, best: ModelCheckpoint | None) -> int | None:
        """The validated epoch with the best monitored value (the last one without a monitor)."""
        if not self.by_epoch:
            return None
        epochs = sorted(self.by_epoch)
        if best is None:
            return epochs[-1]
        scored = [e for e in epochs if math.isfinite(self.by_epoch[e].get(best.monitor, math.nan))]
        if not scored:
            return epochs[-1]
        sign = 1.0 if best.mode == "min" else -1.0
        return min(scored, key=lambda e: sign * self.by_epoch[e][best.monitor])


def module_kind(pl_module: L.LightningModule) -> str:
    """"sr" (a module with a channel and a scale), "colorize" (one with a mean chroma) or ""."""
    hp = getattr(pl_module, "hparams", {})
    if "scale" in hp and "channel" in hp:
        return "sr"
    return "colorize" if hasattr(pl_module, "mean_chroma") else ""


def last_checkpoint(trainer: L.Trainer) -> str:
    """The checkpoint of the last epoch: a ``last.ckpt``, else what an unmonitored
    ModelCheckpoint saved last ("" when none was written)."""
    paths = [getattr(c, "last_model_path", "") for c in trainer.checkpoint_callbacks]
    paths += [c.best_model_path for c in trainer.checkpoint_callbacks
              if not getattr(c, "monitor", None)]
    return next((p for p in paths if p), "")


def monitored_checkpoint(trainer: L.Trainer) -> ModelCheckpoint | None:
    """The first ModelCheckpoint that monitors a metric (the "best" one), or None."""
    return next((c for c in trainer.checkpoint_callbacks if getattr(c, "monitor", None)), None)


def metric_table(metrics: dict[str, float], baselines: tuple[str, ...], epoch: int) -> list[str]:
    """Rows ``name  model  baseline...`` for every val/ metric logged with all `baselines`,
    then the val/ comparisons (``*_vs_*``, ``*_gain_*``, ``*_reduction_*``) on one line."""
    keys = [k for k in metrics if k.startswith("val/")]
    rows = [k for k in keys if baselines and all(f"{k}_{b}" in metrics for b in baselines)]
    title = f"validation, epoch {epoch}:"
    width = max([len(title)] + [len(k) + 2 for k in rows])  # the label column
    out = [title.ljust(width) + "".join(f"{c:>12}" for c in ("model", *baselines))] if rows else []
    for k in rows:
        values = [metrics[k], *(metrics[f"{k}_{b}"] for b in baselines)]
        out.append(f"  {k}".ljust(width) + "".join(f"{v:>12.4g}" for v in values))
    compared = [k for k in keys if any(w in k for w in ("_vs_", "_gain_", "_reduction_"))]
    if compared:
        out.append("  " + ", ".join(f"{k} {metrics[k]:.4g}" for k in compared))
    if not rows and not compared:
        out += [f"  {k} {metrics[k]:.4g}" for k in keys]
    return out


def next_commands(kind: str, checkpoint: str) -> list[str]:
    """The commands that use `checkpoint` next, for an SR or a colorization checkpoint."""
    ckpt = str(Path(checkpoint)) if checkpoint else "CHECKPOINT"
    use = (f"lidarenh upsample {ckpt} RECORDING --out OUT       # super-resolve scans"
           if kind == "sr" else
           f"lidarenh colorize {ckpt} RECORDING --out OUT       # colour PNGs of scans")
    models = f"sr: [{ckpt}]" if kind == "sr" else f"colorizer: {ckpt}"
    return [
        "next:",
        f"  {use}",
        f"  lidarenh export {ckpt} --format onnx --out EXPORTED   # model for the sampler",
        "  python eval/odometry.py --config configs/eval/paper.yaml "
        f"--models '[{{name: mine, {models}}}]'   # downstream score",
    ]


def duration(seconds: float) -> str:
    """"42 s", "3 min 05 s" or "2 h 07 min"."""
    s = int(round(seconds))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {s % 3600 // 60:02d} min"
