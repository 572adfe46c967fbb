"""The one exception type the library raises for bad input.

Every reader, loader and command raises :class:`LidarEnhError` (or a subclass) with one
sentence that names the file and says what was expected and what was found. The CLI prints
that sentence and exits with status 2; it never shows a traceback for bad input.
"""

from __future__ import annotations


class LidarEnhError(Exception):
    """Bad input: a file, argument or checkpoint that lidarenh cannot use.

    The message is a single sentence meant for the user, e.g.
    ``"scan.bag: expected a ROS1 or ROS2 bag, found random bytes"``.
    """


class InputFileError(LidarEnhError):
    """A recording, side file or checkpoint is missing, truncated, corrupt or of the wrong kind."""


class ConfigError(LidarEnhError):
    """An argument or configuration value is out of range or inconsistent."""


def fail(path: object, expected: str, found: str) -> InputFileError:
    """Build the standard one-sentence error ``"<path>: expected <expected>, found <found>"``."""
    return InputFileError(f"{path}: expected {expected}, found {found}")


def exit_status(prog: str, run, *args, **kwargs) -> int:
    """Call ``run(*args, **kwargs)`` for an entry point; bad input -> one sentence, status 2.

    Shared by ``train/*.py`` and ``eval/*.py``: a LidarEnhError is printed as
    ``"<prog>: error: <sentence>"`` on stderr (no traceback) and gives 2; success gives 0.
    """
    import sys

    try:
        run(*args, **kwargs)
    except LidarEnhError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    return 0
