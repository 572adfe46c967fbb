"""Downstream score: keypoint sampling -> KISS-ICP -> trajectory errors and the paper's tables.

    python eval/odometry.py --config configs/eval/odometry.yaml
    python eval/odometry.py --recordings '[{path: ../shared/data/bags/os1-128-city-3scans.bag}]'

The options are the arguments of lidarenh.odometry.evaluate.evaluate_odometry. Bad input (a
recording that cannot be read, ground truth that does not overlap the scans, a checkpoint of the
wrong kind) prints one sentence and exits with status 2.
"""

from __future__ import annotations

import os
import sys


def cli_main(args: list[str] | None = None) -> int:
    """Parse `args` (default sys.argv[1:]), run, return the exit status."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    from jsonargparse import CLI

    from lidarenh.errors import exit_status
    from lidarenh.odometry.evaluate import evaluate_odometry

    return exit_status("eval/odometry.py", CLI, evaluate_odometry, args=args, as_positional=False)


if __name__ == "__main__":
    sys.exit(cli_main())
