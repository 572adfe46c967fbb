"""Colorization training: ``python train/colorize.py fit --config configs/trainer/default.yaml
--config configs/colorize/quickstart.yaml``.

A thin LightningCLI over :class:`lidarenh.training.colorize.ColorizeModule` (generator and
critic injected by ``model.net`` / ``model.critic`` class paths, NoGAN phases in
``model.phases``) and :class:`lidarenh.data.colour_pairs.ColourDataModule` (the pseudo-colour
spec is ``data.spec``). The resolved config is written as ``config.yaml`` beside the run.
``--data.sources='[PATH]'`` runs a shipped config on your own recording, with the hold-out
rules of train/sr.py.

Resume with ``--ckpt_path last`` (same config: the phase follows from the epoch); fine-tune
with ``--model.init_from PATH`` (generator weights only) and freeze the encoder by adding the
callback ``lidarenh.training.finetune.FreezeEncoder`` to ``trainer.callbacks``.
"""

from __future__ import annotations

import sys

from lidarenh.data.colour_pairs import ColourDataModule
from lidarenh.errors import exit_status
from lidarenh.training.colorize import ColorizeModule
from lidarenh.training.config_errors import ConfigCheckedCLI
from lidarenh.training.summary import RunSummaryCLI
from lidarenh.training.trainer_flags import TrainerFlagsCLI


class ColorizeCLI(RunSummaryCLI, TrainerFlagsCLI, ConfigCheckedCLI):
    """Bad model values are one sentence; callbacks a trainer flag turned off are left out;
    a fit ends with lidarenh.training.summary.FitSummary."""


def cli_main(args: list[str] | None = None, run: bool = True) -> ColorizeCLI:
    """Run the CLI on `args` (sys.argv when None); returns it (tests read ``cli.trainer``)."""
    return ColorizeCLI(
        ColorizeModule,
        ColourDataModule,
        args=args,
        run=run,
        save_config_kwargs={"overwrite": True},
    )


def main() -> int:
    """Console entry: bad input (LidarEnhError) is one sentence on stderr and exit status 2."""
    return exit_status("train/colorize.py", cli_main)


if __name__ == "__main__":
    sys.exit(main())
