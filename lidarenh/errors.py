"""The one exception type the library raises for bad input.

Every reader, loader and command raises :class:`LidarEnhError` (or a subclass) with one
sentence that names the file and says what was expected and what was found. The CLI prints
that sentence and exits with status 2; it never shows a traceback for bad input.
"""

from __future__ import annotations

import warnings


class LidarEnhError(Exception):
    """Bad input: a file, argument or checkpoint that lidarenh cannot use.

    The message is a single sentence meant for the user, e.g.
    ``"scan.bag: expected a ROS1 or ROS2 bag, found random bytes"``.
    """


class InputFileError(LidarEnhError):
    """A recording, side file or checkpoint is missing, truncated, corrupt or of the wrong kind."""


class ConfigError(LidarEnhError):
    """An argument or configuration value is out of range or inconsistent."""


class LidarEnhWarning(UserWarning):
    """Input that lidarenh reads but that the user should know is off: a skipped scan, a
    ring count that is not stable, a projection that loses points. Shown as one line."""


def warn(message: str) -> None:
    """Warn the user in one line (``warning: <message>`` on stderr, once per message)."""
    warnings.warn(LidarEnhWarning(message), stacklevel=2)


_plain_format = warnings.formatwarning


def _one_line(message, category, filename, lineno, line=None):
    """A LidarEnhWarning as ``warning: <message>``; any other warning as Python formats it."""
    if issubclass(category, LidarEnhWarning):
        return f"warning: {message}\n"
    return _plain_format(message, category, filename, lineno, line)


warnings.formatwarning = _one_line


def fail(path: object, expected: str, found: str) -> InputFileError:
    """Build the standard one-sentence error ``"<path>: expected <expected>, found <found>"``."""
    return InputFileError(f"{path}: expected {expected}, found {found}")


# torch's DataLoader re-raises a worker's exception with this line and the worker's traceback
WORKER_TRACEBACK = "Original Traceback (most recent call last):"
DEBUG_ENV = "LIDARENH_DEBUG"


def debug_requested() -> bool:
    """Whether ``LIDARENH_DEBUG`` is set (to anything but empty or 0): show tracebacks."""
    import os

    return os.environ.get(DEBUG_ENV, "") not in ("", "0")


def user_sentence(exc: LidarEnhError) -> str:
    """The one sentence of `exc`, also when torch's DataLoader re-raised it from a worker.

    torch rebuilds a worker's exception as ``type(exc)("Caught X in DataLoader worker process
    0.\nOriginal Traceback ...\n<module>.X: <sentence>")``; the sentence is that last line.
    """
    text = str(exc)
    if WORKER_TRACEBACK not in text:
        return text
    last = [line for line in text.splitlines() if line.strip()][-1]
    name, sep, sentence = last.partition(": ")
    return sentence if sep and name.endswith(type(exc).__name__) else last


def exit_status(prog: str, run, *args, **kwargs) -> int:
    """Call ``run(*args, **kwargs)`` for an entry point; bad input -> one sentence, status 2.

    Shared by ``train/*.py`` and ``eval/*.py``: a LidarEnhError is printed as
    ``"<prog>: error: <sentence>"`` on stderr (no traceback) and gives 2; success gives 0.
    With ``LIDARENH_DEBUG=1`` the error is re-raised instead, traceback and all.
    """
    import sys

    try:
        run(*args, **kwargs)
    except LidarEnhError as exc:
        if debug_requested():
            raise
        print(f"{prog}: error: {user_sentence(exc)}", file=sys.stderr)
        return 2
    return 0
