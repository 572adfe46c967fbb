"""`lidarenh prepare SOURCES... --out DIR`: write recordings into a prepared training store."""

from __future__ import annotations

import argparse

from lidarenh.data.store import prepare_store


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("sources", nargs="+", help="recordings: bags, pcap/osf, cloud folders")
    parser.add_argument("--out", required=True, help="store directory to write")
    parser.add_argument(
        "--holdout",
        default=None,
        help="validation scans as NAME:IDX,... (NAME = file or folder name, with or without "
        "suffix; NAME alone holds out the whole recording)",
    )
    parser.add_argument(
        "--val-fraction",
        type=float,
        default=0.0,
        help="tail fraction of every other recording used for validation (default 0)",
    )
    parser.add_argument(
        "--overwrite", action="store_true", help="rebuild even when the store is up to date"
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar or summary")


def run(args: argparse.Namespace) -> int:
    prepare_store(
        args.sources,
        args.out,
        holdout=args.holdout,
        val_fraction=args.val_fraction,
        overwrite=args.overwrite,
        progress=not args.quiet,
    )
    return 0
