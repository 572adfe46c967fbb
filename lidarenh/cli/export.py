"""`lidarenh export CKPT --format onnx|torchscript --out DIR`: a checkpoint for the sampler.

Writes ``DIR/model.onnx`` or ``DIR/model.pt`` plus ``DIR/model.json`` (the model card: kind,
channel, scale, normalisation, shapes, training summary, metrics, versions, sha256 of the
weights) after checking that the exported model gives the checkpoint's output on a real scan
(``--check-on RECORDING [--scan N]``) or, without one, on a simulated OS0-128 scan. A model
that differs by more than 1e-4 (normalised units) is not written; see :mod:`lidarenh.export`.

``--quantize int8`` (ONNX only) then replaces the graph by its int8 version, calibrated on
frames of ``--calibrate-on RECORDING`` (default: the ``--check-on`` recording without its parity
scan, else the checkpoint's training data, else simulated scans); its parity is PSNR / MAE
against the float model, and one under ``--min-psnr`` dB is not written (:mod:`lidarenh.quantize`).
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
    parser.add_argument("--quantize", choices=("int8",), default=None,
                        help="int8 static quantization of the ONNX graph (onnxruntime)")
    parser.add_argument("--calibrate-on", nargs="+", default=None, metavar="RECORDING",
                        help="recordings (PATH or PATH:A-B, scans A..B) whose frames calibrate "
                        "the int8 activation ranges; one per sensor / signal scale")
    parser.add_argument("--calibration-frames", type=int, default=8, metavar="N",
                        help="calibration frames per recording, evenly spread (default 8)")
    parser.add_argument("--quant-format", choices=("qdq", "qoperator"), default="qdq",
                        help="QDQ (default; faster on this CPU) or QOperator int8 graph")
    parser.add_argument("--min-psnr", type=float, default=30.0, metavar="DB",
                        help="least int8 PSNR against the float model (default 30 dB)")


def run(args: argparse.Namespace) -> int:
    from lidarenh.export import export_checkpoint  # deferred: torch, not for --help

    result = export_checkpoint(args.checkpoint, args.format, args.out, check_on=args.check_on,
                               scan=args.scan, overwrite=args.overwrite, int8=_int8(args))
    card, parity = result.card, result.card["parity"]
    print(f"exported {card['kind']} model ({card['backend']}) to {result.out / card['file']}")
    if "quantization" in card:
        quant = card["quantization"]
        print(f"int8 ({quant['format']}, calibrated on {quant['calibration']['input']}): "
              f"{quant['bytes']} bytes (float {quant['float_bytes']}); parity on "
              f"{parity['input']} against the float model: PSNR {parity['psnr_db']:.2f} dB, "
              f"MAE {parity['mae']:.2e} (normalised units)")
    else:
        print(f"parity on {parity['input']}: max |eager - exported| = "
              f"{parity['max_abs_diff']:.2e} (tolerance {parity['tolerance']:.0e}, normalised "
              "units)")
    print(f"model card: {result.out / 'model.json'}")
    return 0


def _int8(args: argparse.Namespace):
    """The Int8Settings `--quantize int8` asks for, or None."""
    if args.quantize is None:
        return None
    from lidarenh.quantize import Int8Settings  # deferred: onnxruntime.quantization

    calibrate_on = tuple(args.calibrate_on) if args.calibrate_on else None
    return Int8Settings(calibrate_on=calibrate_on, frames=args.calibration_frames,
                        quant_format=args.quant_format, min_psnr_db=args.min_psnr)
