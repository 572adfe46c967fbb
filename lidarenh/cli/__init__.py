"""`lidarenh` command line: one module per subcommand, each with `add_arguments` and `run`.

Bad input raises :class:`lidarenh.errors.LidarEnhError`; `main` prints its one sentence and
returns 2 (never a traceback). Every subcommand module is imported only when it is used, so
`lidarenh info` does not pay for importing torch.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from lidarenh.errors import LidarEnhError, debug_requested, user_sentence

# name -> (module under lidarenh.cli, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "info": ("info", "describe a recording: sensor, size, scans, channels, stagger, ground truth"),
    "view": ("view", "write the four channels of one scan as a labelled PNG"),
    "prepare": ("prepare", "write recordings into a prepared training store"),
    "colorize": ("colorize", "colour PNGs of scans or SR outputs with a colorization checkpoint"),
    "simulate": ("simulate", "write a simulated Ouster sequence (ROS bag + TUM ground truth)"),
    "upsample": ("upsample", "super-resolve the scans of a recording with an SR checkpoint"),
    "export": ("export", "export an SR / colorization checkpoint to ONNX or TorchScript + card"),
    "sample": ("sample", "keypoint-sample a recording with exported models; write a bag or .npz"),
    "convert-spec": ("convert_spec", "rewrite an older colorizer at the current colour spec"),
}


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The top-level parser; only `command`'s module is imported and given its arguments.

    Every command is listed (with its help line) so ``lidarenh --help`` shows them all, but a
    command's module, and what it imports, is loaded only when that command runs.
    """
    parser = argparse.ArgumentParser(
        prog="lidarenh",
        description="Lidar-image super-resolution and colorization, trained on lidar data and "
        "scored by keypoint odometry.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (module, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if name == command:
            mod = importlib.import_module(f"lidarenh.cli.{module}")
            mod.add_arguments(p)
            p.set_defaults(_run=mod.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the `lidarenh` console script; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    command = next((a for a in argv if not a.startswith("-")), None)
    parser = build_parser(command if command in COMMANDS else None)
    args = parser.parse_args(argv)
    try:
        return int(args._run(args) or 0)
    except LidarEnhError as exc:
        if debug_requested():  # LIDARENH_DEBUG=1: the traceback, for a bug report
            raise
        print(f"lidarenh {args.command}: error: {user_sentence(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"lidarenh {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `lidarenh info ... | head`: the reader went away, not an error
        sys.stderr.close()
        return 0


if __name__ == "__main__":
    sys.exit(main())
