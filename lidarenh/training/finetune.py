"""Fine-tuning callbacks: :class:`FreezeEncoder` keeps a colorizer's encoder fixed.

YAML (train/colorize.py)::

    trainer:
      callbacks:
        - class_path: lidarenh.training.finetune.FreezeEncoder
          init_args: {unfreeze_at_epoch: 4}
"""

from __future__ import annotations

import lightning as L
from lightning.pytorch.callbacks import BaseFinetuning
from torch import nn


class FreezeEncoder(BaseFinetuning):
    """Freeze the colorizer's stem and encoder for fine-tuning; optionally thaw them later.

    Args:
        unfreeze_at_epoch: epoch at which the encoder joins training (at ``lr x
            unfreeze_lr_factor``); None keeps it frozen.
        train_bn: keep batch norm of the frozen encoder updating its statistics.
    """

    def __init__(self, unfreeze_at_epoch: int | None = None, unfreeze_lr_factor: float = 0.1,
                 train_bn: bool = False) -> None:
        super().__init__()
        self.unfreeze_at_epoch = unfreeze_at_epoch
        self.unfreeze_lr_factor = unfreeze_lr_factor
        self.train_bn = train_bn

    @staticmethod
    def encoder(pl_module: L.LightningModule) -> list[nn.Module]:
        net = pl_module.net
        return [net.stem, net.encoder]

    def freeze_before_training(self, pl_module: L.LightningModule) -> None:
        self.freeze(self.encoder(pl_module), train_bn=self.train_bn)

    def finetune_function(self, pl_module, current_epoch: int, optimizer) -> None:
        if optimizer is not pl_module.trainer.optimizers[0]:
            return  # the encoder belongs to the generator's optimiser, not the critic's
        if self.unfreeze_at_epoch is not None and current_epoch == self.unfreeze_at_epoch:
            lr = optimizer.param_groups[0]["lr"] * self.unfreeze_lr_factor
            self.unfreeze_and_add_param_group(self.encoder(pl_module), optimizer, lr=lr,
                                              train_bn=True)
