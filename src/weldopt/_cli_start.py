"""Ctrl-C while the ``weldopt`` command is still importing: one line and exit 130, no traceback.

The command (the console script ``weldopt``, ``python -m weldopt``, ``python -m weldopt.cli``)
imports ``weldopt`` and its heavy dependencies (NumPy, Pinocchio, CasADi, ...) before
:func:`weldopt.cli.entry` runs and can catch a ``KeyboardInterrupt``: a SIGINT in those first
few tenths of a second used to end in a traceback. Importing this module (the first thing
``weldopt/__init__.py`` does) installs, for the command only, a SIGINT handler that prints
``weldopt: interrupted`` and leaves with status 130; :func:`release`, the first thing
:func:`~weldopt.cli.entry` does, puts Python's own handler back, so that the CLI's cleanup runs
as before. Nothing is left to clean up while importing. A library import (a script, a notebook,
pytest) is not the command and keeps Python's handler; a SIGINT that is ignored (a job started
in the background) stays ignored.

What comes before ``weldopt/__init__.py`` is the interpreter's own start-up (``site`` and the
environment's ``.pth`` files): a SIGINT there is Python's to report.
"""

import os  # no __future__ import: nothing before the guard that need not be
import sys

__all__ = ["is_weldopt_command", "release", "EXIT_INTERRUPTED", "MESSAGE"]

EXIT_INTERRUPTED = 130
"""Exit status after Ctrl-C (128 + SIGINT), as :data:`weldopt.cli.EXIT_INTERRUPTED`."""
MESSAGE = "weldopt: interrupted\n"
"""What an interrupt during the imports prints on stderr."""

_MODULES = ("weldopt", "weldopt.cli")
_OPTIONS_WITH_VALUE = ("-X", "-W", "-Q")


def is_weldopt_command(argv: list[str] | None = None) -> bool:
    """Whether this process is the ``weldopt`` command (judged from ``sys.orig_argv``).

    Args:
        argv: The interpreter's command line (default ``sys.orig_argv``).

    Returns:
        True for ``python [options] -m weldopt`` or ``-m weldopt.cli``, and for the console
        script (``.../bin/weldopt``); False otherwise (``-c``, another module or script).
    """
    args = list(getattr(sys, "orig_argv", ()) if argv is None else argv)
    i = 1
    while i < len(args):
        a = args[i]
        if a == "-m":
            return i + 1 < len(args) and args[i + 1] in _MODULES
        if a.startswith("-m"):
            return a[2:] in _MODULES
        if a == "-c" or a.startswith("-c") or a == "-":
            return False
        if not a.startswith("-"):  # a script: the console script is named weldopt
            return os.path.splitext(os.path.basename(a))[0] in ("weldopt", "weldopt-script")
        i += 2 if a in _OPTIONS_WITH_VALUE else 1
    return False


def _on_sigint(signum: int, frame: object) -> None:
    try:
        sys.stderr.write(MESSAGE)
        sys.stderr.flush()
    except Exception:  # noqa: BLE001 - leaving anyway; the status says it
        pass
    os._exit(EXIT_INTERRUPTED)


def _guard() -> None:
    """Install :func:`_on_sigint` when this is the command and SIGINT has Python's handler."""
    if not is_weldopt_command():
        return
    import signal

    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        try:
            signal.signal(signal.SIGINT, _on_sigint)
        except ValueError:  # pragma: no cover - imported outside the main thread
            pass


def release() -> None:
    """Python's own SIGINT handler back, if the import guard is still installed."""
    import signal

    if signal.getsignal(signal.SIGINT) is _on_sigint:
        signal.signal(signal.SIGINT, signal.default_int_handler)


_guard()
