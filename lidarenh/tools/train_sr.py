"""Super-resolution training: ``python train/sr.py fit --config configs/trainer/default.yaml
--config configs/sr/quickstart.yaml``.

A thin LightningCLI over :class:`lidarenh.training.sr.SRModule` (network injected by
``model.net.class_path``) and :class:`lidarenh.data.datamodule.LidarImageDataModule`. Values
that must agree are linked, so they are set once under ``data``: the upsampling factor
(``data.scale`` -> ``model.scale`` and ``model.net.init_args.scale``; the column factor from
the degradation, 1 for ``beams``), the channel, the
degradation, and the normalisation constants the datamodule uses (read from the instantiated
datamodule). The resolved config is written as ``config.yaml`` beside the run's checkpoints.

A shipped config trains on your own recording with one flag, ``--data.sources='[PATH]'``: the
config's hold-out of recordings you do not have is left out (one line says so), and a run with
no validation scan holds out the last ones of each recording itself and names them
(:class:`~lidarenh.data.datamodule.LidarImageDataModule`, ``holdout`` and ``val_fraction``).

Resume a run with ``--ckpt_path last`` (same config: the run folder is named by
``trainer.logger.init_args.version``); fine-tune from other weights with
``--model.init_from PATH`` (weights only, new optimizer and step count).
"""

from __future__ import annotations

import sys

from lidarenh.data.datamodule import LidarImageDataModule
from lidarenh.errors import exit_status
from lidarenh.preprocess.degrade import scale_factors
from lidarenh.training.config_errors import ConfigCheckedCLI
from lidarenh.training.sr import SRModule
from lidarenh.training.summary import RunSummaryCLI
from lidarenh.training.trainer_flags import TrainerFlagsCLI


def column_scale(scale: int, degradation: str) -> int:
    """The network's column factor for a degradation (rows are always `scale`)."""
    return scale_factors(degradation, scale)[1]


class SRCLI(RunSummaryCLI, TrainerFlagsCLI, ConfigCheckedCLI):
    """LightningCLI with the links between data and model arguments (bad model values:
    one sentence naming the key, see lidarenh.training.config_errors); a fit ends with
    lidarenh.training.summary.FitSummary."""

    def add_arguments_to_parser(self, parser) -> None:
        parser.link_arguments("data.scale", "model.scale")
        parser.link_arguments("data.scale", "model.net.init_args.scale")
        # `beams` keeps every column: the network then upsamples rows only
        parser.link_arguments(
            ("data.scale", "data.degradation"),
            "model.net.init_args.column_scale",
            compute_fn=column_scale,
        )
        parser.link_arguments("data.channel", "model.channel")
        parser.link_arguments("data.degradation", "model.degradation")
        parser.link_arguments("data.normalization", "model.normalization", apply_on="instantiate")


def cli_main(args: list[str] | None = None, run: bool = True) -> SRCLI:
    """Run the CLI on `args` (sys.argv when None); returns it (tests read ``cli.trainer``)."""
    return SRCLI(
        SRModule,
        LidarImageDataModule,
        args=args,
        run=run,
        save_config_kwargs={"overwrite": True},
    )


def main() -> int:
    """Console entry: bad input (LidarEnhError) is one sentence on stderr and exit status 2."""
    return exit_status("train/sr.py", cli_main)


if __name__ == "__main__":
    sys.exit(main())
