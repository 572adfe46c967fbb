"""Fit a colorizer's chroma gains on recordings it never saw, and write the checkpoint with them.

    python train/calibrate_chroma.py checkpoints/colorize/loo_range_city/checkpoints/last.ckpt \\
        checkpoints/colorize/loo_range_city/calibrated.ckpt --on RECORDING [RECORDING ...]

Each output channel (a = near-IR, b = reflectivity) is scaled by the factor in [0, 1] with the
least chroma L1 over the valid pixels of every scan of the ``--on`` recordings
(:mod:`lidarenh.training.calibrate`): a channel that is worse than grey there is drawn
towards grey. The gains become the network's ``chroma_gain`` argument, so the written
checkpoint gives the calibrated colours everywhere a colorize checkpoint is taken; the fit
(gains, recordings, L1 before and after) is kept in its ``calibration`` record, and the rest of
the run's checkpoint is copied as it is (``train/reference_checkpoint.py`` accepts it).

With ``--mix`` (a network that sees ranks: range-rank or rank input), each channel may also
take part of the input's own rank contrast: ``g ((1 - w) p + w peak c)``, w on a grid in
[0, 1] and g the least-L1 gain of each mix, fitted on the same recordings; the weights become
the network's ``input_chroma`` (lidarenh.training.calibrate).

With ``--objective worst`` the coefficients are those whose worst recording is best (the least
L1 over grey on the validation recording where it is largest: a channel that one of them
contradicts stays grey) instead of those with the least L1 over all their pixels; the record
keeps each recording's L1 and the worst ratio.

The source must be a training run's checkpoint: its datamodule's hyper-parameters say which
recordings it trained on, and a ``--on`` recording among them is refused in one sentence.
Written atomically; exit 2 on bad input.
"""

from __future__ import annotations

import argparse
import copy
import sys
from pathlib import Path

import torch

from lidarenh.checkpoint import checkpoint_spec, load_checkpoint, read_checkpoint
from lidarenh.errors import LidarEnhError, fail
from lidarenh.io.atomic import AtomicOutput
from lidarenh.io.sources import open_recording
from lidarenh.preprocess.colour import describe_spec
from lidarenh.training.calibrate import OBJECTIVES, calibrate, ranks_seen, trained_names


def calibrated_checkpoint(source: Path, recordings: list[str], mix: bool = False,
                          objective: str = "pooled") -> dict:
    """The checkpoint dict of `source` with chroma gains (and with `mix` input weights)
    fitted on `recordings` by `objective` (lidarenh.training.calibrate.OBJECTIVES)."""
    ckpt = read_checkpoint(source)
    net, info, _ = load_checkpoint(source, expected_kind="colorize")
    args = info["net"].get("init_args", {})
    if args.get("chroma_gain") is not None or args.get("input_chroma") is not None:
        raise fail(source, "a colorizer without chroma gains (fit them once, on the run's "
                   "own checkpoint)", f"chroma_gain {info['net']['init_args']['chroma_gain']}")
    datamodule = ckpt.get("datamodule_hyper_parameters")
    if not isinstance(datamodule, dict):
        raise fail(source, "a training run's checkpoint (its datamodule's hyper-parameters "
                   "say which recordings it trained on)", "none")
    trained = trained_names(datamodule)
    opened = []
    for path in recordings:
        name = Path(path.rstrip("/")).name
        if name in trained:
            raise fail(path, "a recording the checkpoint never trained on", "one of its "
                       "training recordings")
        recording = open_recording(path)
        opened.append((name, lambda rec=recording: iter(rec)))
    spec = checkpoint_spec(info, str(source))
    if mix and not ranks_seen(net, spec):
        raise fail(source, "a colorizer that sees ranks for --mix (net_input range_rank or "
                   "luminance_rank)",
                   "one that sees luminance")
    fitted = calibrate(net.eval(), spec, opened, mix=mix, objective=objective,
                       progress=lambda line: print(line, file=sys.stderr, flush=True))
    out = copy.copy(ckpt)
    new_info = copy.deepcopy(info)
    new_info["net"].setdefault("init_args", {})["chroma_gain"] = fitted["gains"]
    if mix:
        new_info["net"]["init_args"]["input_chroma"] = fitted["input_chroma"]
    new_info["calibration"] = fitted
    new_info["spec_doc"] = describe_spec(spec)  # the sentence of this lidarenh version
    out["lidarenh"] = new_info
    return out


def _print_fit(fit: dict) -> None:
    """The fitted coefficients and L1 (pooled, and per recording for the worst objective)."""
    weights = fit.get("input_weight")
    print(f"{'channel':8} {'gain':>6} {'input':>6} {'L1 before':>9} {'after':>7} {'grey':>7}  "
          f"(Lab, {fit['pixels']} pixels of {len(fit['recordings'])} recordings)")
    for c, name in enumerate(("a", "b")[:len(fit["gains"])]):
        weight = f"{weights[c]:6.3f}" if weights else f"{'-':>6}"
        print(f"{name:8} {fit['gains'][c]:6.3f} {weight} {fit['l1_before'][c]:9.2f} "
              f"{fit['l1_after'][c]:7.2f} {fit['l1_grey'][c]:7.2f}")
    for name, l1 in fit.get("recording_l1", {}).items():
        print(f"  {name}: L1 " + " ".join(f"{v:.2f}" for v in l1))
    if "worst_ratio" in fit:
        print("worst recording's L1 over grey: "
              + " ".join(f"{v:.3f}" for v in fit["worst_ratio"]))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint", type=Path, help="a colorize run's checkpoint (last.ckpt)")
    parser.add_argument("out", type=Path, help="the calibrated checkpoint to write")
    parser.add_argument("--on", nargs="+", required=True, metavar="RECORDING",
                        help="recordings the checkpoint never trained on (every scan is used)")
    parser.add_argument("--mix", action="store_true",
                        help="also fit how much of each channel comes from the input's rank")
    parser.add_argument("--objective", choices=OBJECTIVES, default="pooled",
                        help="least L1 over all validation pixels (pooled) or over grey on the "
                             "worst validation recording (worst)")
    args = parser.parse_args(argv)
    try:
        ckpt = calibrated_checkpoint(args.checkpoint, args.on, mix=args.mix,
                                     objective=args.objective)
        with AtomicOutput(args.out, overwrite=True, what="calibrated checkpoint") as path:
            torch.save(ckpt, path)
    except LidarEnhError as exc:
        print(f"calibrate_chroma: error: {exc}", file=sys.stderr)
        return 2
    _print_fit(ckpt["lidarenh"]["calibration"])
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
