"""`CheckpointOnInterrupt`: a killed training run leaves a checkpoint it can resume from.

Lightning turns SIGTERM (what schedulers and `kill` send) into a ``SIGTERMException`` at the end
of the current batch on every rank, and Ctrl-C into ``KeyboardInterrupt``; both reach the
callbacks' ``on_exception``. This callback then writes the run's ``last.ckpt`` (the file
``ModelCheckpoint(save_last=True)`` keeps), so ``--ckpt_path last`` continues mid-epoch with the
same step count, optimizer and scheduler state.
"""

from __future__ import annotations

from pathlib import Path

import lightning as L
from lightning.pytorch.callbacks import Callback, ModelCheckpoint
from lightning.pytorch.trainer.states import TrainerFn
from lightning.pytorch.utilities.exceptions import SIGTERMException
from lightning.pytorch.utilities.rank_zero import rank_zero_info

INTERRUPTS = (SIGTERMException, KeyboardInterrupt)


class CheckpointOnInterrupt(Callback):
    """On SIGTERM or Ctrl-C during fit, save ``last.ckpt`` in the ModelCheckpoint's folder.

    Other exceptions (bad data, NaNs) are not saved over the last good checkpoint.
    """

    def on_exception(
        self, trainer: L.Trainer, pl_module: L.LightningModule, exception: BaseException
    ) -> None:
        if not isinstance(exception, INTERRUPTS) or trainer.state.fn != TrainerFn.FITTING:
            return
        checkpoints = trainer.checkpoint_callbacks
        ckpt = next((c for c in checkpoints if isinstance(c, ModelCheckpoint)), None)
        if ckpt is None or ckpt.dirpath is None:
            return
        path = Path(ckpt.dirpath) / f"{ckpt.CHECKPOINT_NAME_LAST}{ckpt.FILE_EXTENSION}"
        trainer.save_checkpoint(path)
        step = trainer.global_step
        rank_zero_info(f"interrupted at step {step}: saved {path}; resume with --ckpt_path last")
