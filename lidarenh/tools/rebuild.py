"""Rebuild a shipped model with one command: ``python train/rebuild.py NAME``.

    python train/rebuild.py sr-range-x2-fast             # train, strip, export
    python train/rebuild.py sr-signal-x2 --dry-run       # print the commands only

Every shipped model NAME (checkpoints/reference/NAME.ckpt) has its config
``configs/models/NAME.yaml``, whose header holds the whole recipe as commands: the training
run (or its stages, each with its own config, in order), the colorizers' simulated
calibration scenes and chroma calibration, then ``train/reference_checkpoint.py`` and
``lidarenh export``. This tool reads those commands from the header and runs them in order
from the repository root, stopping at the first that fails; ``python`` is this interpreter.
The shipped files in checkpoints/reference/ are then replaced by the rebuilt ones (git shows
what changed). Bad input (an unknown NAME, a header without commands) and a failed command are one
sentence, exit 2.
"""

from __future__ import annotations

import argparse
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

from lidarenh.errors import LidarEnhError, exit_status

ROOT = Path(__file__).resolve().parents[2]
MODELS = ROOT / "configs" / "models"
COMMAND = re.compile(r"^#\s{2,}((python|lidarenh)\s|[A-Z]\w*=)")


def header_commands(config: Path) -> list[str]:
    """The shell commands of a config's header comment, continuation lines joined."""
    commands, current = [], None
    for line in config.read_text().splitlines():
        if not line.startswith("#"):
            break
        text = line[1:].strip()
        if current is not None:  # the previous line ended in a backslash
            current += " " + text.rstrip("\\").strip()
            if not text.endswith("\\"):
                commands.append(current)
                current = None
            continue
        if COMMAND.match(line):
            if text.endswith("\\"):
                current = text.rstrip("\\").strip()
            else:
                commands.append(text)
    return commands


def recipe(name: str, models: Path = MODELS) -> list[str]:
    """The commands that rebuild shipped model `name` (its config in `models`), in order."""
    config = models / f"{name}.yaml"
    if not config.is_file():
        known = sorted(p.stem for p in models.glob("*.yaml") if "-stage" not in p.stem)
        raise LidarEnhError(f"{config}: no such model config (shipped models: "
                            f"{', '.join(known)})")
    commands = header_commands(config)
    if not any(" fit " in c for c in commands) or not any("lidarenh export" in c
                                                          for c in commands):
        raise LidarEnhError(f"{config}: expected a header with the training and export "
                            f"commands, found {len(commands)} commands")
    return commands


def run(commands: list[str]) -> int:
    """Run `commands` in one bash from the repository root (``python`` = this interpreter)."""
    python = shlex.quote(sys.executable)
    lines = ["set -euo pipefail"]
    for command in commands:
        if command.startswith("python "):
            command = python + command[len("python"):]
        lines += [f"echo {shlex.quote('rebuild: ' + command)}", command]
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}"
           f"{os.environ.get('PATH', '')}"}
    return subprocess.run(["bash", "-c", "\n".join(lines)], cwd=ROOT, env=env).returncode


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("name", help="a shipped model, e.g. sr-range-x2-fast")
    parser.add_argument("--dry-run", action="store_true", help="print the commands only")
    args = parser.parse_args(argv)

    def work() -> None:
        commands = recipe(args.name)
        if args.dry_run:
            print("\n".join(commands))
            return
        rc = run(commands)
        if rc:
            raise LidarEnhError(f"a command of {args.name}'s recipe failed (exit {rc}; the "
                                f"commands before it finished, their files are kept)")

    return exit_status("train/rebuild.py", work)


if __name__ == "__main__":
    sys.exit(main())
