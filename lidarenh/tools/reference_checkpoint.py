"""Make a weights-only reference checkpoint from a training run's checkpoint.

    python train/reference_checkpoint.py checkpoints/sr/sr-range-x2/checkpoints/last.ckpt \\
        checkpoints/reference/sr-range-x2.ckpt --config configs/models/sr-range-x2.yaml

A run made by stacked configs names them all, in the order it stacked them (``--config A
--config B``): ``trained_by`` is the last, ``config_stack`` lists them, and ``held_out`` is the
``data.holdout`` of the last one that sets it (what the stack trained with).

Keeps what inference needs and nothing else: the network's weights (``state_dict`` entries
under the checkpoint's ``state_prefix``) and the ``"lidarenh"`` dict (network class and
arguments, channel, scale, normalisation, degradation), to which it adds ``trained_by`` (the
committed config), ``held_out`` (the scans that config never trained on, ``data.holdout``),
``epoch`` and ``global_step``. Optimizer and scheduler states, callbacks, loops and
hyper-parameters are dropped, so the file is a few MB and loads with ``weights_only=True``
wherever an SR checkpoint is taken (``lidarenh upsample``, ``eval/sr_quality.py``,
``lidarenh export``, odometry model sets, ``--model.init_from``). Written atomically.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import torch
import yaml

from lidarenh.checkpoint import load_checkpoint, read_checkpoint
from lidarenh.errors import LidarEnhError, fail
from lidarenh.io.atomic import AtomicOutput

LIMIT_BYTES = 10 * 2**20  # reference checkpoints are committed: each under 10 MB


def strip(source: Path, config: Path | list[Path]) -> dict:
    """The weights-only checkpoint dict of `source`, trained by `config` (or a stack of
    configs, in their order)."""
    stack = [config] if isinstance(config, Path) else list(config)
    ckpt = read_checkpoint(source)
    load_checkpoint(source)  # the network rebuilds and every weight fits, or one sentence
    info = dict(ckpt["lidarenh"])
    prefix = info.get("state_prefix", "")
    holdout = [h for h in map(_holdout, stack) if h]
    if not holdout:
        raise fail(stack[-1], "a data.holdout list (the scans the model never saw)"
                   + (" in one of its stacked configs" if len(stack) > 1 else ""), "none")
    info.update(trained_by=str(stack[-1]), held_out=holdout[-1],
                epoch=int(ckpt.get("epoch", -1)), global_step=int(ckpt.get("global_step", -1)))
    if len(stack) > 1:
        info["config_stack"] = [str(c) for c in stack]
    info.pop("data", None)  # the datamodule's hyper-parameters: the config says it all
    state = {k: v.clone() for k, v in ckpt["state_dict"].items() if k.startswith(prefix)}
    return {"state_dict": state, "lidarenh": info}


def _holdout(config: Path) -> list | None:
    """The data.holdout list of a YAML training config (None when it sets none)."""
    try:
        data = (yaml.safe_load(config.read_text()) or {}).get("data", {})
    except (OSError, yaml.YAMLError, AttributeError) as exc:
        raise fail(config, "a readable YAML training config", str(exc).splitlines()[0]) from None
    holdout = data.get("holdout") if isinstance(data, dict) else None
    return list(holdout) if holdout else None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint", type=Path, help="a run's checkpoint (last.ckpt)")
    parser.add_argument("out", type=Path, help="the reference checkpoint to write")
    parser.add_argument("--config", type=Path, required=True, action="append",
                        help="the committed config; repeated for a stack, in its order")
    args = parser.parse_args(argv)
    try:
        slim = strip(args.checkpoint, args.config)
        args.out.parent.mkdir(parents=True, exist_ok=True)
        with AtomicOutput(args.out, overwrite=True, what="reference checkpoint") as path:
            torch.save(slim, path)
            size = path.stat().st_size
            if size > LIMIT_BYTES:
                raise fail(args.out, "a checkpoint under 10 MB", f"{size / 2**20:.1f} MB")
    except LidarEnhError as exc:
        print(f"reference_checkpoint: error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {args.out} ({size / 2**20:.2f} MB, epoch {slim['lidarenh']['epoch']}, "
          f"held out {', '.join(slim['lidarenh']['held_out'])})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
