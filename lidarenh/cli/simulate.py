"""`lidarenh simulate --scene NAME --scans N --out PATH`: write a simulated Ouster sequence.

Writes a ROS2 bag folder (``--layout ouster-ros``) or a ROS1 .bag (``--layout tiers``; the
default for an --out ending in .bag) plus a TUM ground-truth file beside it; see
:mod:`lidarenh.sim`.
"""

from __future__ import annotations

import argparse

from lidarenh.sim.geometry import sim_geometry
from lidarenh.sim.scenes import SCENES
from lidarenh.sim.sequence import check_arguments, layout_for, simulate_sequence, tum_path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scene", required=True, help=f"one of: {', '.join(SCENES)}")
    parser.add_argument("--scans", type=int, required=True, help="number of scans (> 0)")
    parser.add_argument("--sensor", default="os0-128", help="Ouster model (default os0-128)")
    parser.add_argument("--out", required=True, help="output .bag (tiers) or bag folder")
    parser.add_argument(
        "--layout",
        default=None,
        choices=("ouster-ros", "tiers"),
        help="ouster-ros: ROS2 folder; tiers: ROS1 .bag (default: from --out, .bag -> tiers)",
    )
    parser.add_argument("--seed", type=int, default=0, help="scene and noise seed (default 0)")
    parser.add_argument("--columns", type=int, default=1024, help="512, 1024 or 2048")
    parser.add_argument("--frequency", type=float, default=10.0, help="10 or 20 Hz")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing output")
    parser.add_argument(
        "--workers", type=int, default=None, help="simulation processes (default: 2 if 2 cores)"
    )
    parser.add_argument(
        "--near-field-m", type=float, default=0.0, metavar="R0",
        help="the signal stops growing as 1/range^2 closer than R0 m, as real OS0s do "
             "(default 0: the inverse-square law at every range)",
    )


def run(args: argparse.Namespace) -> int:
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn

    # bad arguments fail before the progress bar is drawn
    check_arguments(args.scene, args.scans, args.layout, args.out, args.overwrite,
                    args.near_field_m)
    sim_geometry(args.sensor, args.columns, args.frequency)
    columns = (
        "[progress.description]{task.description}",
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
    )
    with Progress(*columns, transient=True) as bar:
        task = bar.add_task(f"simulating {args.scene}", total=max(args.scans, 0))
        out = simulate_sequence(
            args.scene,
            args.scans,
            sensor=args.sensor,
            out=args.out,
            layout=args.layout,
            seed=args.seed,
            columns=args.columns,
            frequency_hz=args.frequency,
            overwrite=args.overwrite,
            workers=args.workers,
            near_field_m=args.near_field_m,
            progress=lambda done, total: bar.update(task, completed=done),
        )
    print(f"wrote {out} ({args.scans} scans, {layout_for(out, args.layout)}) and {tum_path(out)}")
    return 0
