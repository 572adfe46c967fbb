"""How far a range-corrected signal rank alone predicts the lab2 colour target: no network.

    python eval/studies/colour_range_rule.py ../shared/data/bags/os0-128-lab-2scans \
        ../shared/data/ouster/OS-0-32-U1_v2.2.0_1024x10.pcap --score-only outputs/sim/forest

The lab2 target's b is each pixel's rank of reflectivity within its scan, and reflectivity is
signal corrected for range. The rule predicts a = 0 (grey: lab2's mean colour) and
b = rank(signal x max(range, r0)^2): r0 = 0 is the 1/range^2 law, r0 = inf the signal rank
alone (what the rank-input colorizer sees), and a finite r0 a sensor whose return does not
grow as 1/range^2 closer than r0 (the near field). For every recording and r0 it prints the
chroma L1 over the grey baseline (the ratio eval/colorize_holdout.py reports), pooled as
that script pools: the sum over scans of L1 over the sum of the baseline's. Then, leave one
recording out, r0 is fitted (lowest mean ratio) on the other recordings given as RECORDING
and scored on the one left out; --score-only recordings are scored with r0 fitted on all
RECORDINGs and never fitted on. Scans without signal, near-IR or reflectivity are skipped with
one line each.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from lidarenh.errors import LidarEnhError, fail
from lidarenh.io.sources import open_recording
from lidarenh.preprocess.colour import AB_UNIT, pseudo_colour, resolve_spec
from lidarenh.preprocess.colour_input import range_corrected, rank_contrast
from lidarenh.training.colour_metrics import chroma_l1

R0_DEFAULT = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, math.inf]


def rule_chroma(signal: np.ndarray, rng: np.ndarray, valid: np.ndarray, r0: float, spec):
    """(2, H, W) float32 chroma in AB units of the rule: a = 0, b = rank(signal x g(range))."""
    values = signal if math.isinf(r0) else range_corrected(signal, rng, r0)
    b = spec.chroma * rank_contrast(values, valid) / AB_UNIT
    return np.stack([np.zeros_like(b), b]).astype(np.float32)


def scan_errors(frame, r0s: list[float]) -> tuple[list[float], float]:
    """(chroma L1 of the rule per r0, L1 of grey) of one frame, Lab units."""
    import torch

    spec = resolve_spec("lab2")
    if getattr(frame, "signal", None) is None:
        raise LidarEnhError(f"{frame.source or 'frame'}: expected a signal channel, found none")
    pc = pseudo_colour(frame, spec)
    target, mask = pc.chroma[None], pc.valid[None, None]
    signal = np.asarray(frame.signal, np.float32)
    rng, valid = np.asarray(frame.range, np.float32), pc.valid.numpy()
    errors = [float(chroma_l1(torch.from_numpy(rule_chroma(signal, rng, valid, r0, spec))[None],
                              target, mask)) for r0 in r0s]
    return errors, float(chroma_l1(0 * target, target, mask))


def recording_ratios(path: str, r0s: list[float]) -> np.ndarray | None:
    """Pooled ratio per r0 over the scorable scans of a recording (None when none is)."""
    recording = open_recording(path)
    sums, base = np.zeros(len(r0s)), 0.0
    for i in range(len(recording)):
        try:
            errors, grey = scan_errors(recording[i], r0s)
        except LidarEnhError as exc:
            print(f"skipping {Path(path).name}:{i}: {exc}", file=sys.stderr)
            continue
        sums += errors
        base += grey
    return sums / base if base > 0 else None


def fitted(ratios: dict[str, np.ndarray], names: list[str]) -> int:
    """Index of the r0 with the lowest mean ratio over `names`."""
    return int(np.argmin(np.mean([ratios[n] for n in names], axis=0)))


def report(ratios: dict[str, np.ndarray], fit_names: list[str], r0s: list[float]) -> None:
    labels = ["inf" if math.isinf(r) else f"{r:g}" for r in r0s]
    print(f"{'recording':34} " + " ".join(f"{'r0=' + s:>7}" for s in labels))
    for name, row in ratios.items():
        print(f"{name:34} " + " ".join(f"{x:7.3f}" for x in row))
    print("leave one recording out (r0 fitted on the other RECORDINGs):")
    for name in ratios:
        others = [n for n in fit_names if n != name]
        if not others:
            continue
        j = fitted(ratios, others)
        role = "fitted on the others" if name in fit_names else "score only, fitted on all"
        print(f"{name:34} r0 = {labels[j]:>4} ({role}): {ratios[name][j]:.3f}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("recordings", nargs="+", help="recordings fitted on and scored")
    parser.add_argument("--score-only", nargs="*", default=[], help="scored, never fitted on")
    parser.add_argument("--r0", nargs="*", type=float, default=R0_DEFAULT,
                        help="near-field ranges to try, metres (inf: no range correction)")
    args = parser.parse_args(argv)
    ratios: dict[str, np.ndarray] = {}
    try:
        for path in [*args.recordings, *args.score_only]:
            row = recording_ratios(path, args.r0)
            if row is None:
                raise fail(path, "a recording with signal, near-IR and reflectivity",
                           "no scan with all three")
            ratios[Path(path.rstrip("/")).name] = row
    except LidarEnhError as exc:
        print(f"colour_range_rule: error: {exc}", file=sys.stderr)
        return 2
    report(ratios, [Path(p.rstrip("/")).name for p in args.recordings], args.r0)
    return 0


if __name__ == "__main__":
    sys.exit(main())
