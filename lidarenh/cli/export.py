"""`lidarenh export CKPT --format onnx|torchscript --out DIR`: a checkpoint for the sampler.

Writes ``DIR/model.onnx`` or ``DIR/model.pt`` plus ``DIR/model.json`` (the model card: kind,
channel, scale, normalisation, shapes, training summary, metrics, versions, sha256 of the
weights) after checking that the exported model gives the checkpoint's output on a real scan
(``--check-on RECORDING [--scan N]``) or, without one, on a simulated OS0-128 scan. A model
that differs by more than 1e-4 (normalised units) is not written; see :mod:`lidarenh.export`.
"""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("checkpoint", help="an SR or colorization checkpoint (.ckpt)")
    parser.add_argument("--format", required=True, choices=("onnx", "torchscript"),
                        help="onnx (onnxruntime) or torchscript (torch.jit)")
    parser.add_argument("--out", required=True, help="output folder (must not exist)")
    parser.add_argument("--check-on", default=None, metavar="RECORDING",
                        help="recording whose scan runs the parity check (default: simulated)")
    parser.add_argument("--scan", type=int, default=0, help="scan of --check-on (default 0)")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing --out")


def run(args: argparse.Namespace) -> int:
    from lidarenh.export import export_checkpoint  # deferred: torch, not for --help

    result = export_checkpoint(args.checkpoint, args.format, args.out, check_on=args.check_on,
                               scan=args.scan, overwrite=args.overwrite)
    card, parity = result.card, result.card["parity"]
    print(f"exported {card['kind']} model ({card['backend']}) to {result.out / card['file']}")
    print(f"parity on {parity['input']}: max |eager - exported| = {parity['max_abs_diff']:.2e} "
          f"(tolerance {parity['tolerance']:.0e}, normalised units)")
    print(f"model card: {result.out / 'model.json'}")
    return 0
