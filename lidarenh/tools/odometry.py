"""Downstream score: keypoint sampling -> KISS-ICP -> trajectory errors and the paper's tables.

    python eval/odometry.py --config configs/eval/real.yaml
    python eval/odometry.py --recordings '[{path: ../shared/data/bags/os1-128-city-3scans.bag}]'
    python eval/odometry.py --config configs/eval/real.yaml --shard 2/4 --out results/part2
    python eval/odometry.py --merge results/part1 results/part2 ... --out results/all

The options are the arguments of lidarenh.odometry.evaluate.evaluate_odometry. Bad input (a
recording that cannot be read, ground truth that does not overlap the scans, a checkpoint of the
wrong kind) prints one sentence and exits with status 2.
"""

from __future__ import annotations

import os
import sys

from lidarenh.errors import exit_status


def merge_folders(args: list[str]) -> list[str]:
    """``--merge A B C`` (folders as separate words, as a shell glob gives them) rewritten as
    the one list value jsonargparse reads: ``--merge=[A, B, C]``."""
    out, i = [], 0
    while i < len(args):
        if args[i] == "--merge":
            j = i + 1
            while j < len(args) and not args[j].startswith("--"):
                j += 1
            if j - i > 2 or (j - i == 2 and not args[i + 1].lstrip().startswith("[")):
                out.append("--merge=[" + ", ".join(args[i + 1 : j]) + "]")
                i = j
                continue
        out.append(args[i])
        i += 1
    return out


def cli_main(args: list[str] | None = None) -> int:
    """Parse `args` (default sys.argv[1:]), run, return the exit status."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    from jsonargparse import CLI

    from lidarenh.odometry.evaluate import evaluate_odometry

    args = merge_folders(sys.argv[1:] if args is None else list(args))
    return exit_status("eval/odometry.py", CLI, evaluate_odometry, args=args, as_positional=False)


if __name__ == "__main__":
    sys.exit(cli_main())
