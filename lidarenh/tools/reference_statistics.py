"""Add the training data's value statistics to a reference model that predates them.

    python train/reference_statistics.py checkpoints/reference/sr-signal-x2.ckpt \\
        --config configs/models/sr-signal-x2.yaml \\
        --card checkpoints/reference/sr-signal-x2
    python train/reference_statistics.py --camera-card checkpoints/reference/camera-carn-m-x2
    python train/reference_statistics.py CKPT --config ... --check  # compare, write nothing

Training runs record ``value_statistics`` (lidarenh.data.value_stats) themselves; this measures
them for an older checkpoint as its run would have: the datamodule of its config stack (the
``data`` sections merged in order: ``data.sources`` with ``data.simulate``, minus
``data.holdout``; the prepared store in ``data.store_dir``) and its training split. It writes
them into the checkpoint's ``"lidarenh"`` dict and into the ``model.json`` of each ``--card``
folder (``lidarenh export`` would copy them there); the weights and the exported graph are not
touched: the state dict's sha256 is compared before and after, and a card's ``sha256`` must
still match its model file. The camera CARN-M card gets the facts of its DIV2K 8-bit domain
(lidarenh.nets.paper_domain.camera_statistics). Every file is written atomically.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

import torch
import yaml

from lidarenh.checkpoint import read_checkpoint
from lidarenh.errors import LidarEnhError, fail
from lidarenh.io.atomic import AtomicOutput
from lidarenh.runtime import read_card, sha256_file

LIMIT_BYTES = 10 * 2**20  # reference checkpoints are committed: each under 10 MB


def state_sha256(state: dict) -> str:
    """sha256 over a state dict's names, dtypes, shapes and tensor bytes, in key order."""
    digest = hashlib.sha256()
    for key in sorted(state):
        t = state[key].detach().cpu().contiguous()
        digest.update(f"{key}|{t.dtype}|{tuple(t.shape)}|".encode())
        digest.update(t.view(torch.uint8).numpy().tobytes() if t.numel() else b"")
    return digest.hexdigest()


def config_data(stack: list[Path]) -> dict:
    """The ``data`` sections of a config stack, merged in order (later keys win)."""
    data: dict = {}
    for config in stack:
        try:
            section = (yaml.safe_load(config.read_text()) or {}).get("data") or {}
        except (OSError, yaml.YAMLError, AttributeError) as exc:
            raise fail(config, "a readable YAML training config",
                       str(exc).splitlines()[0]) from None
        data.update(section)
    if not data.get("holdout"):
        raise fail(stack[-1], "a data.holdout list (the scans the model never saw)", "none")
    return data


def measure(kind: str, stack: list[Path], store_dir: Path | None = None) -> dict:
    """The value statistics of the training split of the stack's datamodule (prepared in
    `store_dir` instead of its data.store_dir when given)."""
    from lidarenh.data.colour_pairs import ColourDataModule
    from lidarenh.data.datamodule import LidarImageDataModule

    data = config_data(stack)
    data.pop("class_path", None)
    data = dict(data.pop("init_args", data))
    if store_dir is not None:
        data["store_dir"] = str(store_dir)
    module = ColourDataModule if kind == "colorize" else LidarImageDataModule
    dm = module(**data)
    dm.setup("fit")
    return dm.training_statistics()


def write_checkpoint(path: Path, stats: dict) -> str:
    """Put `stats` into the checkpoint at `path`; returns its state dict's sha256 (unchanged)."""
    ckpt = read_checkpoint(path)
    before = state_sha256(ckpt["state_dict"])
    ckpt["lidarenh"] = {**ckpt["lidarenh"], "value_statistics": stats}
    with AtomicOutput(path, overwrite=True, what="reference checkpoint") as staged:
        torch.save(ckpt, staged)
        size = staged.stat().st_size
        if size > LIMIT_BYTES:
            raise fail(path, "a checkpoint under 10 MB", f"{size / 2**20:.1f} MB")
    after = state_sha256(read_checkpoint(path)["state_dict"])
    if after != before:
        raise LidarEnhError(f"{path}: the weights changed while adding statistics")
    return after


def write_card(folder: Path, stats: dict) -> str:
    """Put `stats` into `folder`/model.json; returns the model file's sha256 (the card's)."""
    card = read_card(folder)
    model = folder / card["file"]
    if sha256_file(model) != card["sha256"]:
        raise fail(model, f"the file of sha256 {card['sha256']} the card records", "another")
    card["value_statistics"] = stats
    with AtomicOutput(folder / "model.json", overwrite=True, what="model card") as staged:
        staged.write_text(json.dumps(card, indent=2) + "\n")
    return card["sha256"]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint", type=Path, nargs="?", help="a reference checkpoint")
    parser.add_argument("--config", type=Path, action="append", default=[],
                        help="its training config; repeated for a stack, in its order")
    parser.add_argument("--card", type=Path, action="append", default=[],
                        help="an exported folder of the checkpoint whose model.json gets them")
    parser.add_argument("--camera-card", type=Path, default=None,
                        help="the exported camera CARN-M folder (DIV2K 8-bit facts)")
    parser.add_argument("--store-dir", type=Path, default=None,
                        help="prepare the sources here instead of the config's data.store_dir")
    parser.add_argument("--check", action="store_true",
                        help="measure and compare with the checkpoint's; write nothing")
    args = parser.parse_args(argv)
    try:
        if args.camera_card is not None:
            from lidarenh.nets.paper_domain import camera_statistics

            sha = write_card(args.camera_card, camera_statistics())
            print(f"{args.camera_card}: model sha256 {sha}")
        if args.checkpoint is None:
            return 0
        if not args.config:
            parser.error("a checkpoint needs its --config stack")
        info = read_checkpoint(args.checkpoint).get("lidarenh") or {}
        stats = measure(info.get("kind", "sr"), args.config, args.store_dir)
        if args.check:
            same = info.get("value_statistics") == stats
            print(f"{args.checkpoint}: statistics {'reproduced' if same else 'DIFFER'}")
            print(json.dumps(stats["channels"], indent=1))
            return 0 if same else 1
        print(f"{args.checkpoint}: state dict sha256 {write_checkpoint(args.checkpoint, stats)}")
        for folder in args.card:
            print(f"{folder}: model sha256 {write_card(folder, stats)}")
        print(json.dumps(stats["channels"], indent=1))
    except LidarEnhError as exc:
        print(f"reference_statistics: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
