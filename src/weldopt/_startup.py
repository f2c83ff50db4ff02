"""Ctrl-C while the ``weldopt`` command starts: one line and status 130, never a traceback.

``weldopt``'s imports (NumPy, Pinocchio, CasADi, ...) take about a second, before the command's
own handling of Ctrl-C (:func:`weldopt.cli.main`) is in place; a Ctrl-C then would print the
traceback of an import. Imported first by ``weldopt/__init__.py``, this module installs, only
when this process is the ``weldopt`` command (``python -m weldopt`` or the console script), a
``SIGINT`` handler that says ``weldopt CMD: interrupted`` and leaves at once (nothing has been
written yet); :func:`command_started` puts Python's own handler back when the command runs.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
from types import FrameType

__all__ = ["command_started"]


def _is_command() -> bool:
    argv = list(getattr(sys, "orig_argv", []))
    if "-m" in argv:
        i = argv.index("-m")
        return i + 1 < len(argv) and argv[i + 1] in ("weldopt", "weldopt.cli")
    return bool(sys.argv) and os.path.basename(sys.argv[0]) == "weldopt"


def _interrupted(signum: int, frame: FrameType | None) -> None:  # noqa: ARG001
    name = next((a for a in sys.argv[1:] if not a.startswith("-")), "")
    try:
        sys.stderr.write(f"weldopt{' ' + name if name.isidentifier() else ''}: interrupted\n")
        sys.stderr.flush()
    finally:
        os._exit(130)


def command_started() -> None:
    """Python's ``KeyboardInterrupt`` again, from here on (the command handles it)."""
    if signal.getsignal(signal.SIGINT) is _interrupted:
        signal.signal(signal.SIGINT, signal.default_int_handler)


if threading.current_thread() is threading.main_thread() and _is_command():
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:  # not ignored (nohup, &)
        signal.signal(signal.SIGINT, _interrupted)
